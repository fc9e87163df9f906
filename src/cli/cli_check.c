/* radalign check: the main job, from a recorded (or simulated) session to a
 * verdict: registration, both calibration steps, identifiability, bootstrap,
 * the ground over the drive, pitch and roll against the tolerance, and the
 * report. */
#include "output/atomic_file.h"
#include "radalign/check.h"
#include "cli/cli.h"
#include "radalign/core.h"
#include "radalign/corr_csv.h"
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
	"  --drive-from T   ground plane from this time on (epoch s; default: 2 s after the last target pose)\n"
	"                   for daemon.drive_s at most; the target poses until the daemon's collection would\n"
	"                   end (daemon.collect_idle_s after the last one): the daemon's answer, as radalignd gives it\n"
	"  --vehicle ID     the vehicle in the report's header (default: the config's vehicle.vin)\n"
	"  --operator NAME  who ran the check, in the report's header\n"
	"  writes DIR/report.json, DIR/report.html and DIR/correspondences.csv (as radalign solve reads it)\n"
	"exit status: 0 PASS, 1 FAIL, 3 INCONCLUSIVE (also: input degraded beyond its limits), 4 no result\n"
	"  (too few target poses, no drive, not identifiable, not converged), 2 unusable input or usage\n"
	"  (a wrong radar.layout or sensor id, no radar frames or Velodyne data, a bad option or file)\n";

static void progress(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	(void)g;
	if (!*(bool *)ctx)
		fprintf(stderr, "\rradalign check: %zu target poses registered", c->reg.n_out);
}

/* DIR/correspondences.csv as radalign solve reads it: the LiDAR's rows, then the camera's. */
static int write_correspondences(const struct ra_core *c, const char *dir, char *err, size_t errlen)
{
	size_t n_cam = c->camera ? c->cam_reg.n_out : 0, n = c->reg.n_out + n_cam, used = 0;
	size_t cap = 256 + n * RA_CORR_CSV_ROW_MAX;
	char *csv = malloc(cap);
	if (!csv) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	used += (size_t)snprintf(csv, cap, "# radalign check %s: %zu correspondences (%zu lidar, %zu camera)\n" RA_CORR_CSV_HEADER,
				 RA_VERSION, n, c->reg.n_out, n_cam);
	int rc = ra_corr_csv_rows(csv, &used, cap, c->corr, c->reg.n_out);
	if (!rc && n_cam)
		rc = ra_corr_csv_rows(csv, &used, cap, c->cam_corr, n_cam);
	if (!rc)
		rc = ra_write_atomic(dir, "correspondences.csv", csv, used, err, errlen);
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
 * radar's part and serial from the config, the operator, when the check
 * started and the SHA-256 of the configuration file's bytes (as read now:
 * "" when it cannot be read again). */
static void fill_header(struct ra_check_header *h, const struct ra_config *cfg, const char *cfgp,
			const char *vehicle, const char *operator_name, int64_t started)
{
	memset(h, 0, sizeof *h);
	h->vehicle = vehicle ? vehicle : cfg->vehicle.vin;
	h->radar_part = cfg->vehicle.radar_part;
	h->radar_serial = cfg->vehicle.radar_serial;
	h->operator_name = operator_name;
	h->time_s = started;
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

int ra_cli_check(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, 0, 'c'}, {"can", required_argument, 0, 'r'},
					     {"lidar", required_argument, 0, 'l'},  {"camera", required_argument, 0, 'm'},
					     {"out", required_argument, 0, 'o'},    {"tolerance", required_argument, 0, 't'},
					     {"bootstrap", required_argument, 0, 'b'}, {"seed", required_argument, 0, 's'},
					     {"drive-from", required_argument, 0, 'd'}, {"quiet", no_argument, 0, 'q'},
					     {"vehicle", required_argument, 0, 'V'}, {"operator", required_argument, 0, 'P'},
					     {"help", no_argument, 0, 'h'},         {0, 0, 0, 0}};
	const char *cfgp = NULL, *can = NULL, *lidar = NULL, *camera = NULL, *out = NULL;
	const char *vehicle = NULL, *operator_name = NULL;
	double tol = 1.0, drive_from = NAN;
	unsigned long long boot = 200, seed = 1;
	bool quiet = false;
	int c;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
		switch (c) {
		case 'c': cfgp = optarg; break;
		case 'r': can = optarg; break;
		case 'l': lidar = optarg; break;
		case 'm': camera = optarg; break;
		case 'o': out = optarg; break;
		case 't':
			if (ra_cli_parse_double(optarg, &tol) || !(tol > 0 && tol < 45))
				return ra_cli_usage_error("check", "--tolerance: expected degrees in (0, 45), got '%s'", optarg);
			break;
		case 'b':
			if (ra_cli_parse_u64(optarg, &boot) || boot > 100000)
				return ra_cli_usage_error("check", "--bootstrap: expected 0..100000, got '%s'", optarg);
			break;
		case 's':
			if (ra_cli_parse_u64(optarg, &seed))
				return ra_cli_usage_error("check", "--seed: expected a non-negative integer, got '%s'", optarg);
			break;
		case 'd':
			if (ra_cli_parse_double(optarg, &drive_from))
				return ra_cli_usage_error("check", "--drive-from: expected a time in epoch seconds, got '%s'", optarg);
			break;
		case 'V':
			if (header_text(optarg, 63))
				return ra_cli_usage_error("check", "--vehicle: expected 1 to 63 printable characters, got '%s'", optarg);
			vehicle = optarg;
			break;
		case 'P':
			if (header_text(optarg, 127))
				return ra_cli_usage_error("check", "--operator: expected 1 to 127 printable characters, got '%s'", optarg);
			operator_name = optarg;
			break;
		case 'q': quiet = true; break;
		case 'h': fputs(check_help, stdout); return RA_EXIT_OK;
		default: return ra_cli_usage_error("check", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("check", "unexpected argument '%s'", argv[optind]);
	if (!cfgp || !can || !lidar || !out)
		return ra_cli_usage_error("check", "--config, --can, --lidar and --out are required");

	int64_t started = (int64_t)time(NULL);
	static struct ra_config cfg;
	static struct ra_core core;
	static struct ra_check_result r;
	char err[512];
	if (ra_core_open_config(&core, cfgp, &cfg, err, sizeof err)) {
		fprintf(stderr, "radalign check: %s\n", err);
		return RA_EXIT_USAGE;
	}
	if (mkdir(out, 0777) && errno != EEXIST) {
		fprintf(stderr, "radalign check: %s: %s\n", out, strerror(errno));
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	core.on_group = progress;
	core.ctx = &quiet;
	/* the registrar is sealed where the daemon's collection would end, so
	 * both give the same answer on the same recording */
	core.collect_rule = true;
	if (camera && !cfg.camera.have_initial) {
		fprintf(stderr, "radalign check: %s: --camera needs calibration.initial_camera (the rough radar <- camera "
			"calibration)\n", cfgp);
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	if (ra_core_run_session(&core, can, lidar, camera, err, sizeof err)) {
		fprintf(stderr, "radalign check: %s\n", err);
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	if (!quiet)
		fprintf(stderr, "\rradalign check: %zu target poses registered from %lu revolutions and %lu radar cycles\n",
			core.reg.n_out, core.stats.revolutions, core.stats.radar_cycles);
	/* the correspondences first, so they are there to look at when the solve fails */
	if (write_correspondences(&core, out, err, sizeof err)) {
		fprintf(stderr, "radalign check: %s\n", err);
		ra_core_free(&core);
		return RA_EXIT_NO_RESULT;
	}
	struct ra_check_opts co;
	ra_check_opts_default(&co);
	co.tolerance_deg = tol, co.bootstrap = (unsigned)boot, co.seed = seed, co.drive_from = drive_from;
	co.min_poses = cfg.daemon.min_poses; /* the collection's and the drive's rules: the daemon's */
	co.drive_s = cfg.daemon.drive_s;
	enum ra_check_fail why = RA_CHECK_OK;
	int rc = ra_check_calibrate(&core, &cfg, &co, &r, &why, err, sizeof err);
	if (!rc)
		rc = ra_check_ground(&core, &co, &r, &why, err, sizeof err);
	if (!rc && camera) {
		/* the camera's own calibration: reported, not part of the verdict */
		char e2[300];
		if (ra_check_camera(&core, &cfg, &co, &r, e2, sizeof e2))
			fprintf(stderr, "radalign check: %s\n", e2);
	}
	if (rc) {
		fprintf(stderr, "radalign check: %s\n", err);
		ra_check_result_free(&r);
		ra_core_free(&core);
		return (int)ra_check_exit_status(why, RA_VERDICT_NONE);
	}
	r.config = cfgp, r.can = can, r.lidar = lidar, r.camera = camera;
	fill_header(&r.header, &cfg, cfgp, vehicle, operator_name, started);
	rc = ra_report_write(&r, out, err, sizeof err);
	ra_check_result_free(&r);
	if (rc) {
		fprintf(stderr, "radalign check: %s\n", err);
		ra_core_free(&core);
		return RA_EXIT_NO_RESULT;
	}
	const struct ra_verdict *v = &r.verdict;
	printf("%s: radar pitch %+.2f +- %.2f deg, roll %+.2f +- %.2f deg (tolerance +-%.1f deg)\n", ra_verdict_name(v->status),
	       v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg, tol);
	printf("  %s\n  Correction: %s.\n", v->advice, v->correction);
	if (r.input_reason[0])
		printf("  Inconclusive because of the input: %s\n", r.input_reason);
	print_fit_notes(&r);
	printf("  from %zu target poses and %u drive revolutions; report: %s/report.html\n", r.n, r.ground.used, out);
	if (camera && r.cam.rc == 0)
		printf("  camera (%zu poses, %s): p = [%.4f, %.4f, %.4f] m, theta = [%.3f, %.3f, %.3f] deg\n", r.cam.n,
		       ra_ident_name(r.cam.id1), r.cam.calib[RA_PX], r.cam.calib[RA_PY], r.cam.calib[RA_PZ],
		       r.cam.calib[RA_TZ] * 180 / M_PI, r.cam.calib[RA_TY] * 180 / M_PI, r.cam.calib[RA_TX] * 180 / M_PI);
	ra_core_free(&core);
	return (int)ra_check_exit_status(RA_CHECK_OK, v->status);
}
