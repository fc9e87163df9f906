/* SPDX-License-Identifier: Apache-2.0 */
/* radalign check: the main job, from a recorded (or simulated) session to a
 * verdict: registration, both calibration steps, identifiability, bootstrap,
 * the ground over the drive, pitch and roll against the tolerance, and the
 * report. Every run that has its --out directory leaves a report there, a
 * verdict or why it stopped short, written as one set (output/run_set.h). */
#include "output/atomic_file.h"
#include "output/run_set.h"
#include "radalign/check.h"
#include "cli/cli.h"
#include "radalign/core.h"
#include "radalign/corr_csv.h"
#include "radalign/reg_starts.h"
#include "radalign/rotation.h"
#include "output/report.h"
#include "radalign/verdict.h"
#include "radalign/version.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "util/file.h"
#include "util/sha256.h"

static const char check_help[] =
	"usage: radalign check --config FILE --can radar.log --lidar lidar.pcap [--camera DIR] --out DIR\n"
	"                      [--tolerance DEG] [--bootstrap N] [--seed S] [--drive-from T]\n"
	"                      [--vehicle ID] [--operator NAME] [--quiet]\n"
	"  --camera DIR     also calibrate the camera (DIR: the session or its camera/ directory,\n"
	"                   with intrinsics.json and frames.csv); the verdict stays the LiDAR's\n"
	"  --tolerance DEG  mounting tolerance for pitch and roll (default 1)\n"
	"  --bootstrap N    bootstrap runs for the calibration's uncertainty (default 200; 0: CRLB)\n"
	"  --drive-from T   ground plane from this time on (epoch s) for daemon.drive_s at most; default: the\n"
	"                   drive found in the data (the vehicle moving after the last target pose); the\n"
	"                   target poses until the daemon's collection would end (daemon.collect_idle_s\n"
	"                   after the last one): the daemon's answer, as radalignd gives it\n"
	"  --vehicle ID     the vehicle in the report's header (default: the config's vehicle.vin)\n"
	"  --operator NAME  who ran the check, in the report's header\n"
	"  writes DIR/report.json, DIR/report.html and DIR/correspondences.csv (as radalign solve reads it),\n"
	"  each with the run's id; a run that stops short writes its reason; report.json is written last:\n"
	"  without it the run did not finish\n"
	"exit status: 0 PASS, 1 FAIL, 3 INCONCLUSIVE (also: input degraded beyond its limits), 4 no result\n"
	"  (too few target poses, no drive, not identifiable, not converged), 2 unusable input or usage\n"
	"  (a wrong radar.layout or sensor id, no radar frames or Velodyne data, a bad option or file)\n";

/* The poses so far, rewritten in place: on a terminal only (a count has no
 * tenths; off a terminal the summary line after the session says it). */
static void progress(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	(void)g;
	if (*(bool *)ctx)
		fprintf(stderr, "\rradalign check: %zu target poses registered", c->reg.n_out);
}

/* The command line. */
struct check_args {
	const char *cfgp, *can, *lidar, *camera, *out, *vehicle, *operator_name;
	double tol, drive_from;
	unsigned long long boot, seed;
	bool quiet;
	bool tty_progress; /* not quiet, and stderr is a terminal */
};

/* One run: what the report is written from, whether the run ends in a
 * verdict or stops short. Large (the core, the result): one static. */
struct check_run {
	const struct check_args *a;
	struct ra_config cfg;
	struct ra_core core;
	bool core_open;            /* ra_core_open_config succeeded: core and cfg are valid */
	struct ra_check_opts co;
	struct ra_check_result r;
	struct ra_check_outcome outcome;
	struct ra_reg_start start;  /* the registration's start (tried 0: the recordings were not read) */
	char run_id[RA_RUN_ID_LEN + 1];
	int64_t started;
};

/* DIR/correspondences.csv as radalign solve reads it: the LiDAR's rows, then
 * the camera's; the run's id and start in a comment line. */
static int write_correspondences(const struct check_run *run, char *err, size_t errlen)
{
	const struct ra_core *c = &run->core;
	size_t n_cam = c->camera ? c->cam_reg.n_out : 0, n = c->reg.n_out + n_cam, used = 0;
	size_t cap = 512 + n * RA_CORR_CSV_ROW_MAX;
	char *csv = malloc(cap);
	if (!csv) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	char utc[32] = "";
	struct tm tm;
	time_t t0 = (time_t)run->started;
	if (gmtime_r(&t0, &tm))
		strftime(utc, sizeof utc, "%Y-%m-%dT%H:%M:%SZ", &tm);
	used += (size_t)snprintf(csv, cap, "# radalign check %s: %zu correspondences (%zu lidar, %zu camera)\n"
				 "# run_id %s started %s\n" RA_CORR_CSV_HEADER,
				 RA_VERSION, n, c->reg.n_out, n_cam, run->run_id, utc);
	int rc = ra_corr_csv_rows(csv, &used, cap, c->corr, c->reg.n_out);
	if (!rc && n_cam)
		rc = ra_corr_csv_rows(csv, &used, cap, c->cam_corr, n_cam);
	if (!rc)
		rc = ra_write_atomic(run->a->out, "correspondences.csv", csv, used, err, errlen);
	else
		snprintf(err, errlen, "correspondences.csv: %s", strerror(-rc));
	free(csv);
	return rc;
}
/* A header field from the command line: printable, 1 to max bytes (UTF-8
 * passes: only control characters are refused). */
static int header_text(const char *s, size_t max)
{
	size_t n = strlen(s);
	for (size_t i = 0; i < n; i++)
		if ((unsigned char)s[i] < 0x20 || s[i] == 0x7f)
			return -EINVAL;
	return n && n <= max ? 0 : -EINVAL;
}

/* The report's header: the vehicle (--vehicle, else the config's VIN), the
 * radar's part and serial from the config (cfg NULL: it could not be read),
 * the operator, when the check started, its run id and the SHA-256 of the
 * configuration file's bytes (as read now: "" when it cannot be read again). */
static void fill_header(struct ra_check_header *h, const struct ra_config *cfg, const char *cfgp,
			const struct check_run *run)
{
	memset(h, 0, sizeof *h);
	h->vehicle = run->a->vehicle ? run->a->vehicle : cfg ? cfg->vehicle.vin : NULL;
	h->radar_part = cfg ? cfg->vehicle.radar_part : NULL;
	h->radar_serial = cfg ? cfg->vehicle.radar_serial : NULL;
	h->operator_name = run->a->operator_name;
	h->time_s = run->started;
	snprintf(h->run_id, sizeof h->run_id, "%s", run->run_id);
	size_t len;
	char why[300];
	char *bytes = ra_read_file_alloc(cfgp, 1 << 20, &len, why, sizeof why);
	if (bytes)
		ra_sha256_hex(bytes, len, h->config_sha256);
	free(bytes);
}

/* What the fit itself said: a poor fit, poses the outlier test left out,
 * a start other than the configured one. */
static void print_fit_notes(const struct ra_check_result *r)
{
	if (r->fit_reason[0])
		printf("  Inconclusive because of the fit: %s\n", r->fit_reason);
	if (r->n_rejected)
		printf("  %zu target pose%s left out by the outlier test (see the report)\n", r->n_rejected,
		       r->n_rejected == 1 ? "" : "s");
	if (r->start)
		printf("  step 1 converged from theta_z %.0f deg, not from calibration.initial\n", r->start_tz * 180 / M_PI);
}

/* The options into a; -1 to go on, else the exit status (--help, a usage error). */
static int parse_args(int argc, char **argv, struct check_args *a)
{
	static const struct option opts[] = {{"config", required_argument, 0, 'c'}, {"can", required_argument, 0, 'r'},
					     {"lidar", required_argument, 0, 'l'},  {"camera", required_argument, 0, 'm'},
					     {"out", required_argument, 0, 'o'},    {"tolerance", required_argument, 0, 't'},
					     {"bootstrap", required_argument, 0, 'b'}, {"seed", required_argument, 0, 's'},
					     {"drive-from", required_argument, 0, 'd'}, {"quiet", no_argument, 0, 'q'},
					     {"vehicle", required_argument, 0, 'V'}, {"operator", required_argument, 0, 'P'},
					     {"help", no_argument, 0, 'h'}, {"version", no_argument, 0, RA_CLI_OPT_VERSION},         {0, 0, 0, 0}};
	*a = (struct check_args){.tol = 1.0, .drive_from = NAN, .boot = 200, .seed = 1};
	int c;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 'c': a->cfgp = optarg; break;
		case 'r': a->can = optarg; break;
		case 'l': a->lidar = optarg; break;
		case 'm': a->camera = optarg; break;
		case 'o': a->out = optarg; break;
		case 't':
			if (ra_cli_parse_double(optarg, &a->tol) || !(a->tol > 0 && a->tol < 45))
				return ra_cli_usage_error("check", "--tolerance: expected degrees in (0, 45), got '%s'", optarg);
			break;
		case 'b':
			if (ra_cli_parse_u64(optarg, &a->boot) || a->boot > 100000)
				return ra_cli_usage_error("check", "--bootstrap: expected 0..100000, got '%s'", optarg);
			break;
		case 's':
			if (ra_cli_parse_u64(optarg, &a->seed))
				return ra_cli_usage_error("check", "--seed: expected a non-negative integer, got '%s'", optarg);
			break;
		case 'd':
			if (ra_cli_parse_double(optarg, &a->drive_from))
				return ra_cli_usage_error("check", "--drive-from: expected a time in epoch seconds, got '%s'", optarg);
			break;
		case 'V':
			if (header_text(optarg, 63))
				return ra_cli_usage_error("check", "--vehicle: expected 1 to 63 printable characters, got '%s'", optarg);
			a->vehicle = optarg;
			break;
		case 'P':
			if (header_text(optarg, 127))
				return ra_cli_usage_error("check", "--operator: expected 1 to 127 printable characters, got '%s'", optarg);
			a->operator_name = optarg;
			break;
		case 'q': a->quiet = true; break;
		case 'h': fputs(check_help, stdout); return RA_EXIT_OK;
		case RA_CLI_OPT_VERSION: return ra_cli_version();
		default: return ra_cli_usage_error("check", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("check", "unexpected argument '%s'", argv[optind]);
	if (!a->cfgp || !a->can || !a->lidar || !a->out)
		return ra_cli_usage_error("check", "--config, --can, --lidar and --out are required");
	a->tty_progress = !a->quiet && isatty(STDERR_FILENO) == 1;
	return -1;
}

/* Before anything is read: the run's id and start, --out made, the previous
 * run's files removed (output/run_set.h), so nothing there looks current
 * while this run goes on or after it stops. */
static int begin_run(struct check_run *run, char *err, size_t errlen)
{
	const char *out = run->a->out;
	run->started = (int64_t)time(NULL);
	int rc = ra_run_id_new(run->run_id, err, errlen);
	if (rc)
		return rc;
	if (mkdir(out, 0777) && errno != EEXIST) {
		rc = -errno;
		snprintf(err, errlen, "%s: %s", out, strerror(-rc));
		return rc;
	}
	return ra_run_set_begin(out, err, errlen);
}

/* The session through the core again from another start (reg_starts.h):
 * a trial counts its poses only (no progress, no camera frames). */
static int rerun(struct ra_core *c, bool trial, void *ctx, char *err, size_t errlen)
{
	const struct check_run *run = ctx;
	c->on_group = trial ? NULL : progress;
	return ra_core_run_session(c, run->a->can, run->a->lidar, trial ? NULL : run->a->camera, err, errlen);
}

/* Too few poses from calibration.initial: the session again from θz
 * turned by each further 45°, the start with the most poses (if enough)
 * adopted for the registration and the estimator alike. */
static int other_starts(struct check_run *run, char *err, size_t errlen)
{
	struct ra_reg_start *s = &run->start;
	int rc = ra_reg_starts(&run->core, run->co.min_poses, rerun, run, s, err, errlen);
	if (rc)
		return rc;
	run->cfg.reg.init[RA_TZ] = s->theta_z;
	if (run->a->quiet || s->tried < 2)
		return 0;
	fprintf(stderr, "radalign check: target poses by the rough calibration's theta_z:");
	for (unsigned k = 0; k < s->tried; k++)
		fprintf(stderr, "%s %.6g deg: %zu", k ? "," : "",
			ra_angle_wrap(s->configured_theta_z + k * M_PI / 4) * 180 / M_PI, s->poses[k]);
	fprintf(stderr, "; %s\n", s->won ? "registered from the most" : "none has enough: calibration.initial's kept");
	return 0;
}

/* The configuration and the recordings through the streaming core, and the
 * job's options (the collection's and the drive's rules: the daemon's).
 * RA_CHECK_BAD_INPUT with err when they cannot be used. */
static enum ra_check_fail read_session(struct check_run *run, char *err, size_t errlen)
{
	const struct check_args *a = run->a;
	struct ra_check_opts *co = &run->co;
	ra_check_opts_default(co);
	co->tolerance_deg = a->tol, co->bootstrap = (unsigned)a->boot, co->seed = a->seed, co->drive_from = a->drive_from;
	if (ra_core_open_config(&run->core, a->cfgp, &run->cfg, err, errlen))
		return RA_CHECK_BAD_INPUT;
	run->core_open = true;
	co->min_poses = run->cfg.daemon.min_poses;
	co->drive_s = run->cfg.daemon.drive_s;
	co->drive.min_drive_s = run->cfg.daemon.min_drive_s, co->drive.wait_s = run->cfg.daemon.drive_wait_s;
	run->core.on_group = progress;
	run->core.ctx = (void *)&a->tty_progress;
	/* the registrar is sealed where the daemon's collection would end, so
	 * both give the same answer on the same recording */
	run->core.collect_rule = true;
	if (a->camera && !run->cfg.camera.have_initial) {
		snprintf(err, errlen, "%s: --camera needs calibration.initial_camera (the rough radar <- camera calibration)",
			 a->cfgp);
		return RA_CHECK_BAD_INPUT;
	}
	if (ra_core_run_session(&run->core, a->can, a->lidar, a->camera, err, errlen))
		return RA_CHECK_BAD_INPUT;
	if (!a->quiet)
		fprintf(stderr, "%sradalign check: %zu target poses registered from %lu revolutions and %lu radar cycles\n",
			a->tty_progress ? "\r" : "", run->core.reg.n_out, run->core.stats.revolutions, run->core.stats.radar_cycles);
	if (other_starts(run, err, errlen))
		return RA_CHECK_BAD_INPUT;
	return RA_CHECK_OK;
}

/* Both calibration steps, the ground and the verdict (and the camera's own
 * calibration, reported, not part of the verdict). RA_CHECK_OK, or why the
 * job stopped with its message in err. */
static enum ra_check_fail solve(struct check_run *run, char *err, size_t errlen)
{
	enum ra_check_fail why = RA_CHECK_OK;
	int rc = ra_check_calibrate(&run->core, &run->cfg, &run->co, &run->r, &why, err, errlen);
	if (!rc)
		rc = ra_check_ground(&run->core, &run->co, &run->r, &why, err, errlen);
	if (rc)
		return why;
	if (run->a->camera) {
		char e2[300];
		if (ra_check_camera(&run->core, &run->cfg, &run->co, &run->r, e2, sizeof e2))
			fprintf(stderr, "radalign check: %s\n", e2);
	}
	return RA_CHECK_OK;
}

/* One path's words for the yaw's line: its yaw and what it stood on, or
 * why it was not measured ("" when it could not run and says nothing). */
static void yaw_path_words(const struct ra_yaw_result *y, bool lidar, char *b, size_t n)
{
	const struct ra_yaw_path *p = lidar ? &y->lidar : &y->radar;
	const char *who = lidar ? "LiDAR" : "radar";
	if (p->measured && lidar)
		snprintf(b, n, "LiDAR %+.2f +- %.2f deg, %zu of %zu keyframe pairs", p->yaw_deg, p->sigma_deg, y->lid.used,
			 y->lid.pairs);
	else if (p->measured)
		snprintf(b, n, "radar %+.2f +- %.2f deg, %.2f m/s over %.0f m, %zu of %zu detections static", p->yaw_deg,
			 p->sigma_deg, y->speed_mps, y->distance_m, y->used, y->detections);
	else if (p->attempted || !lidar)
		snprintf(b, n, "%s not measured: %s", who, p->reason);
	else
		b[0] = 0;
}

/* The yaw's line: measured (with its verdict, both paths and the
 * correction), or why not. */
static void print_yaw(const struct ra_yaw_result *y)
{
	char r[320], l[320];
	yaw_path_words(y, false, r, sizeof r);
	yaw_path_words(y, true, l, sizeof l);
	if (y->measured)
		printf("  yaw %s: %+.2f +- %.2f deg against the thrust line (tolerance +-%.1f deg; %s%s%s; judged: %s); %s.\n",
		       ra_verdict_name(y->status), y->yaw_deg, y->sigma_deg, y->tolerance_deg, r, l[0] ? "; " : "", l,
		       y->judged, y->status == RA_VERDICT_PASS ? "no correction" : y->correction);
	else if (y->status == RA_VERDICT_INCONCLUSIVE)
		printf("  yaw INCONCLUSIVE: %s. %s\n", y->reason, y->advice);
	else
		printf("  %s.\n", y->reason);
}

/* The terminal's lines for a verdict; its exit status. */
static int print_verdict(const struct check_run *run)
{
	const struct ra_check_result *r = &run->r;
	const struct ra_verdict *v = &r->verdict;
	printf("%s: radar pitch %+.2f +- %.2f deg, roll %+.2f +- %.2f deg (tolerance +-%.1f deg)\n", ra_verdict_name(v->status),
	       v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg, run->a->tol);
	printf("  %s\n  Correction: %s.\n", v->advice, v->correction);
	print_yaw(&r->yaw);
	if (r->input_reason[0])
		printf("  Inconclusive because of the input: %s\n", r->input_reason);
	if (run->start.won)
		printf("  Warning: %s\n", run->start.note);
	print_fit_notes(r);
	printf("  from %zu target poses and %u drive revolutions; report: %s/report.html\n", r->n, r->ground.used,
	       run->a->out);
	if (run->a->camera && r->cam.rc == 0)
		printf("  camera (%zu poses, %s): p = [%.4f, %.4f, %.4f] m, theta = [%.3f, %.3f, %.3f] deg\n", r->cam.n,
		       ra_ident_name(r->cam.id1), r->cam.calib[RA_PX], r->cam.calib[RA_PY], r->cam.calib[RA_PZ],
		       r->cam.calib[RA_TZ] * 180 / M_PI, r->cam.calib[RA_TY] * 180 / M_PI, r->cam.calib[RA_TX] * 180 / M_PI);
	return (int)ra_check_exit_status(RA_CHECK_OK, v->status);
}

/* Every run that has its --out ends here: the report, with the verdict or
 * why the run stopped short (msg), what it saw and what to do next, as the
 * run set's last two files (report.json the very last); then the terminal
 * and the exit status. */
static int finish_run(struct check_run *run, enum ra_check_fail why, const char *msg)
{
	const struct check_args *a = run->a;
	struct ra_check_result *r = &run->r;
	struct ra_check_outcome *o = &run->outcome;
	if (why != RA_CHECK_OK)
		fprintf(stderr, "radalign check: %s\n", msg);
	if (why != RA_CHECK_OK && run->start.won)
		fprintf(stderr, "radalign check: warning: %s\n", run->start.note);
	o->stopped = why;
	snprintf(o->message, sizeof o->message, "%s", why != RA_CHECK_OK ? msg : "");
	ra_check_seen(run->core_open ? &run->core : NULL, &run->co, &o->seen);
	r->outcome = o;
	r->reg_start = run->start.tried ? &run->start : NULL;
	r->config = a->cfgp, r->can = a->can, r->lidar = a->lidar, r->camera = a->camera;
	fill_header(&r->header, run->core_open ? &run->cfg : NULL, a->cfgp, run);
	char err[512];
	int status;
	if (ra_report_write(r, a->out, err, sizeof err)) {
		fprintf(stderr, "radalign check: %s\n", err);
		status = RA_EXIT_NO_RESULT;
	} else if (why == RA_CHECK_OK) {
		status = print_verdict(run);
	} else {
		fprintf(stderr, "radalign check: no result (%s). %s\nradalign check: report: %s/report.html\n",
			ra_check_fail_name(why), ra_check_fail_next(why), a->out);
		status = (int)ra_check_exit_status(why, RA_VERDICT_NONE);
	}
	ra_check_result_free(r);
	if (run->core_open)
		ra_core_free(&run->core);
	return status;
}

int ra_cli_check(int argc, char **argv)
{
	struct check_args a;
	int status = parse_args(argc, argv, &a);
	if (status >= 0)
		return status;
	static struct check_run run;
	memset(&run, 0, sizeof run);
	run.a = &a;
	char err[512];
	if (begin_run(&run, err, sizeof err)) {
		fprintf(stderr, "radalign check: %s\n", err);
		return RA_EXIT_USAGE;
	}
	enum ra_check_fail why = read_session(&run, err, sizeof err);
	if (why == RA_CHECK_OK) {
		/* the correspondences first, so they are there to look at when the solve fails */
		if (write_correspondences(&run, err, sizeof err)) {
			/* no report.json: the run set is not complete, and says so */
			fprintf(stderr, "radalign check: %s\n", err);
			ra_core_free(&run.core);
			return RA_EXIT_NO_RESULT;
		}
		why = solve(&run, err, sizeof err);
	}
	return finish_run(&run, why, err);
}
