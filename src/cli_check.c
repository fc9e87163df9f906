/* radalign check: the main job, from a recorded (or simulated) session to a
 * verdict: registration, both calibration steps, identifiability, bootstrap,
 * the ground over the drive, pitch and roll against the tolerance, and the
 * report. */
#include "radalign/bootstrap.h"
#include "radalign/cli.h"
#include "radalign/core.h"
#include "radalign/report.h"
#include "radalign/verdict.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (M_PI / 180.0)

static const char check_help[] =
	"usage: radalign check --config FILE --can radar.log --lidar lidar.pcap --out DIR\n"
	"                      [--tolerance DEG] [--bootstrap N] [--seed S] [--drive-from T] [--quiet]\n"
	"  --tolerance DEG  mounting tolerance for pitch and roll (default 1)\n"
	"  --bootstrap N    bootstrap runs for the calibration's uncertainty (default 200; 0: CRLB)\n"
	"  --drive-from T   ground plane from this time on (epoch s; default: 2 s after the last target pose)\n"
	"  writes DIR/correspondences.csv, DIR/report.json and DIR/report.html\n";

static void progress(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	(void)g;
	if (!*(bool *)ctx)
		fprintf(stderr, "\rradalign check: %zu target poses registered", c->reg.n_out);
}

int ra_cli_check(int argc, char **argv)
{
	static const struct option opts[] = {{"config", required_argument, 0, 'c'}, {"can", required_argument, 0, 'r'},
					     {"lidar", required_argument, 0, 'l'},  {"camera", required_argument, 0, 'm'},
					     {"out", required_argument, 0, 'o'},    {"tolerance", required_argument, 0, 't'},
					     {"bootstrap", required_argument, 0, 'b'}, {"seed", required_argument, 0, 's'},
					     {"drive-from", required_argument, 0, 'd'}, {"quiet", no_argument, 0, 'q'},
					     {"help", no_argument, 0, 'h'},         {0, 0, 0, 0}};
	const char *cfgp = NULL, *can = NULL, *lidar = NULL, *out = NULL;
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
		case 'm': return ra_cli_usage_error("check", "--camera: the camera path is not available yet");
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
		case 'q': quiet = true; break;
		case 'h': fputs(check_help, stdout); return RA_EXIT_OK;
		default: return ra_cli_usage_error("check", "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error("check", "unexpected argument '%s'", argv[optind]);
	if (!cfgp || !can || !lidar || !out)
		return ra_cli_usage_error("check", "--config, --can, --lidar and --out are required");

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
	if (ra_core_run_files(&core, can, lidar, err, sizeof err)) {
		fprintf(stderr, "radalign check: %s\n", err);
		ra_core_free(&core);
		return RA_EXIT_USAGE;
	}
	if (!quiet)
		fprintf(stderr, "\rradalign check: %zu target poses registered from %lu revolutions and %lu radar cycles\n",
			core.reg.n_out, core.stats.revolutions, core.stats.radar_cycles);
	memset(&r, 0, sizeof r);
	r.config = cfgp, r.can = can, r.lidar = lidar, r.core = &core;
	r.corr = core.corr;
	r.n = core.reg.n_out;
	if (r.n < 7) {
		fprintf(stderr, "radalign check: only %zu target poses were registered (at least 7 are needed): is the target "
				"in view of both sensors, and the rough calibration in %s close enough?\n", r.n, cfgp);
		ra_core_free(&core);
		return RA_EXIT_FAIL;
	}

	/* both steps, weighted by the groups' variances */
	struct ra_calib_options o;
	ra_calib_options_default(&o);
	o.weighted = true;
	o.c0_init = ra_reflector_rcs_dbsm(cfg.target.reflector_edge_m, 24e9);
	int rc = ra_step1_solve(r.corr, r.n, NULL, &o, cfg.reg.init, &r.s1);
	if (!rc)
		rc = ra_step2_solve(r.corr, r.n, NULL, &o, &r.s1, &r.s2);
	if (rc || r.s1.status != RA_LM_CONVERGED || r.s2.status != RA_LM_CONVERGED) {
		fprintf(stderr, "radalign check: the calibration did not converge (step 1 %s, step 2 %s)\n",
			ra_lm_status_name(r.s1.status), ra_lm_status_name(r.s2.status));
		ra_core_free(&core);
		return RA_EXIT_FAIL;
	}
	ra_final_calibration(&r.s1, &r.s2, r.calib);
	struct ra_fim_options fo;
	double full[RA_NFULL];
	ra_fim_options_default(&fo);
	fo.weighted = true;
	memcpy(full, r.s1.calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = r.s2.curve[0];
	full[RA_FULL_C2] = r.s2.curve[1];
	ra_fim_compute(r.corr, r.n, NULL, full, &fo, &r.f1);
	r.id1 = ra_ident_verdict(&r.f1, r.corr, r.n, full, NULL, r.ident_msg, sizeof r.ident_msg);
	memcpy(full, r.s2.calib, sizeof(double) * RA_NCALIB);
	fo.step = 2;
	ra_fim_compute(r.corr, r.n, NULL, full, &fo, &r.f2);
	/* the calibration's covariance: bootstrap, or the CRLB of each step */
	memset(r.cov6, 0, sizeof r.cov6);
	if (boot) {
		static uint32_t mult[RA_CORE_MAX_CORR];
		r.samples = calloc(boot * RA_BOOT_SAMPLE_LEN, sizeof(double));
		ra_bootstrap(r.corr, r.n, &o, &r.s1, &r.s2, (unsigned)boot, seed, mult, r.samples, &r.boot);
	}
	if (r.boot.used > 10) {
		memcpy(r.cov6, r.boot.cov6, sizeof r.cov6);
	} else {
		const unsigned strong[3] = {RA_PX, RA_PY, RA_TZ}, weak[3] = {RA_PZ, RA_TY, RA_TX};
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++) {
				r.cov6[strong[a] * 6 + strong[b]] = r.f1.crlb[strong[a] * r.f1.n_params + strong[b]];
				r.cov6[weak[a] * 6 + weak[b]] = r.f2.crlb[a * r.f2.n_params + b];
			}
	}
	/* baselines */
	ra_baseline_2d(r.corr, r.n, &o, cfg.reg.init, &r.b2d);
	static uint32_t sel[RA_CORE_MAX_CORR];
	r.man_rc = ra_baseline_man(r.corr, r.n, o.c0_init - 2.5, &o, cfg.reg.init, sel, &r.man);

	/* the ground over the drive: after the last target pose */
	double last_group = 0;
	for (size_t i = 0; i < core.reg.n_groups; i++)
		if (core.groups[i].status == RA_GROUP_ACCEPTED && core.groups[i].t_end > last_group)
			last_group = core.groups[i].t_end;
	r.drive_from = isfinite(drive_from) ? drive_from : last_group + 2.0;
	struct ra_ground_opts go;
	ra_ground_opts_default(&go);
	r.ground_rc = ra_ground_average(core.ground, core.n_ground, r.drive_from, &go, &r.ground);
	if (r.ground_rc) {
		fprintf(stderr, "radalign check: no usable ground plane after %.1f (drive after the target poses)\n",
			r.drive_from);
		free(r.samples);
		ra_core_free(&core);
		return RA_EXIT_FAIL;
	}
	ra_misalign_compute(r.ground.n, r.ground.cov, r.calib, r.cov6, &r.mis);
	ra_verdict_decide(&r.mis, tol, 2.0, &r.verdict);
	if (r.man_rc == 0) {
		ra_misalign_compute(r.ground.n, r.ground.cov, r.man.calib, NULL, &r.mis_man);
		ra_verdict_decide(&r.mis_man, tol, 2.0, &r.verdict_man);
	}
	rc = ra_report_write(&r, out, err, sizeof err);
	free(r.samples);
	if (rc) {
		fprintf(stderr, "radalign check: %s\n", err);
		ra_core_free(&core);
		return RA_EXIT_FAIL;
	}
	const struct ra_verdict *v = &r.verdict;
	printf("%s: radar pitch %+.2f +- %.2f deg, roll %+.2f +- %.2f deg (tolerance +-%.1f deg)\n", ra_verdict_name(v->status),
	       v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg, tol);
	printf("  %s; %s\n", v->advice, v->correction);
	printf("  from %zu target poses and %u drive revolutions; report: %s/report.html\n", r.n, r.ground.used, out);
	ra_core_free(&core);
	return v->status == RA_VERDICT_PASS ? RA_EXIT_OK : RA_EXIT_FAIL;
}
