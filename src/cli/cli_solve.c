/* SPDX-License-Identifier: Apache-2.0 */
/* radalign solve: both calibration steps, their identifiability and CRLB,
 * the bootstrap, and the paper's 2D and MAN baselines, from a CSV. */
#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "cli/cli.h"
#include "radalign/corr_csv.h"
#include "radalign/fim.h"
#include "radalign/two_step.h"
#include "radalign/version.h"

#include <cjson/cJSON.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/units.h"
#define CMD "solve"

static const char solve_help[] =
	"usage: radalign solve --in FILE.csv [options]\n"
	"  --in FILE            correspondences (range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m)\n"
	"  --init P             rough calibration px,py,pz,tz,ty,tx (m, deg); default 0\n"
	"  --range-offset       also estimate the radar range offset (7th parameter)\n"
	"  --weighted           weight residuals by the radar's range/azimuth (and RCS) variance\n"
	"  --range-sigma M      range noise for items without range_var_m2\n"
	"  --azimuth-sigma DEG  azimuth noise for items without azimuth_var_deg2\n"
	"  --rcs-sigma DB       RCS noise for items without rcs_var_dbsm2\n"
	"  --bootstrap N        bootstrap runs (default 0: none)\n"
	"  --seed S             bootstrap seed (default 1)\n"
	"  --reflector-edge M   corner reflector hypotenuse for the RCS start (default 0.32)\n"
	"  --frequency GHZ      radar frequency for the RCS start (default 24)\n"
	"  --target-rcs DBSM    RCS start c0 directly (overrides the two above)\n"
	"  --vfov DEG           radar vertical field of view for the c2 start (default 12)\n"
	"  --man-threshold DBSM RCS threshold of the MAN baseline (default 16)\n"
	"  --sensor lidar|camera  use that sensor's rows only (needed when the file holds both)\n"
	"  --reject-outliers    leave out step-1 rows whose residual fails the outlier test\n"
	"                       (whitened |r|^2 beyond the chi2(2) quantile at 1e-3/N) and name them\n"
	"  --json               one JSON object on stdout (an error too: {\"error\": ...})\n"
	"A fit whose chi2 (weighted, or against the stated noise) has p < 1e-3 and chi2/dof > 3\n"
	"is a poor fit: exit status 3. Step 1 is tried from the four theta_z quadrants of --init\n"
	"when the given start does not converge or fits poorly.\n";

struct solve_args {
	const char *in;
	double init[RA_NCALIB];
	bool range_offset, weighted, json, reject;
	double range_sigma, azimuth_sigma_deg, rcs_sigma;
	unsigned long long boot, seed;
	double edge, freq_ghz, target_rcs, vfov, man_threshold;
	bool have_target_rcs;
	int sensor; /* -1: the file's only sensor */
};

enum { O_IN = 256, O_INIT, O_RANGE_OFFSET, O_WEIGHTED, O_RSIG, O_ASIG, O_CSIG, O_BOOT, O_SEED,
       O_EDGE, O_FREQ, O_TRCS, O_VFOV, O_MAN, O_SENSOR, O_REJECT, O_JSON, O_HELP };

static const struct option solve_opts[] = {
	{"in", required_argument, 0, O_IN},
	{"init", required_argument, 0, O_INIT},
	{"range-offset", no_argument, 0, O_RANGE_OFFSET},
	{"weighted", no_argument, 0, O_WEIGHTED},
	{"range-sigma", required_argument, 0, O_RSIG},
	{"azimuth-sigma", required_argument, 0, O_ASIG},
	{"rcs-sigma", required_argument, 0, O_CSIG},
	{"bootstrap", required_argument, 0, O_BOOT},
	{"seed", required_argument, 0, O_SEED},
	{"reflector-edge", required_argument, 0, O_EDGE},
	{"frequency", required_argument, 0, O_FREQ},
	{"target-rcs", required_argument, 0, O_TRCS},
	{"vfov", required_argument, 0, O_VFOV},
	{"man-threshold", required_argument, 0, O_MAN},
	{"sensor", required_argument, 0, O_SENSOR},
	{"reject-outliers", no_argument, 0, O_REJECT},
	{"json", no_argument, 0, O_JSON},
	{"help", no_argument, 0, O_HELP},
	{"version", no_argument, 0, RA_CLI_OPT_VERSION},
	{0, 0, 0, 0}};

static int positive(const char *opt, const char *s, double *v)
{
	if (ra_cli_parse_double(s, v) || !(*v > 0))
		return ra_cli_usage_error(CMD, "%s: expected a positive number, got '%s'", opt, s);
	return 0;
}

static int parse_args(int argc, char **argv, struct solve_args *a)
{
	int c;
	memset(a, 0, sizeof *a);
	a->seed = 1;
	a->edge = 0.32;
	a->freq_ghz = 24.0;
	a->vfov = 12.0;
	a->man_threshold = 16.0;
	a->sensor = -1;
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", solve_opts, NULL)) != -1) {
		double v;
		switch (c) {
		case O_IN: a->in = optarg; break;
		case O_INIT:
			if (ra_cli_parse_list(optarg, a->init, 6))
				return ra_cli_usage_error(CMD, "--init: expected px,py,pz,tz,ty,tx (6 numbers), got '%s'", optarg);
			for (int k = RA_TZ; k <= RA_TX; k++)
				a->init[k] *= RA_DEG;
			break;
		case O_RANGE_OFFSET: a->range_offset = true; break;
		case O_WEIGHTED: a->weighted = true; break;
		case O_RSIG: if (positive("--range-sigma", optarg, &a->range_sigma)) return RA_EXIT_USAGE; break;
		case O_ASIG: if (positive("--azimuth-sigma", optarg, &a->azimuth_sigma_deg)) return RA_EXIT_USAGE; break;
		case O_CSIG: if (positive("--rcs-sigma", optarg, &a->rcs_sigma)) return RA_EXIT_USAGE; break;
		case O_BOOT:
			if (ra_cli_parse_u64(optarg, &a->boot) || a->boot > 1000000)
				return ra_cli_usage_error(CMD, "--bootstrap: expected a run count 0..1000000, got '%s'", optarg);
			break;
		case O_SEED:
			if (ra_cli_parse_u64(optarg, &a->seed))
				return ra_cli_usage_error(CMD, "--seed: expected a non-negative integer, got '%s'", optarg);
			break;
		case O_EDGE: if (positive("--reflector-edge", optarg, &a->edge)) return RA_EXIT_USAGE; break;
		case O_FREQ: if (positive("--frequency", optarg, &a->freq_ghz)) return RA_EXIT_USAGE; break;
		case O_TRCS:
			if (ra_cli_parse_double(optarg, &v))
				return ra_cli_usage_error(CMD, "--target-rcs: expected a number, got '%s'", optarg);
			a->target_rcs = v;
			a->have_target_rcs = true;
			break;
		case O_VFOV:
			if (positive("--vfov", optarg, &a->vfov))
				return RA_EXIT_USAGE;
			break;
		case O_MAN:
			if (ra_cli_parse_double(optarg, &a->man_threshold))
				return ra_cli_usage_error(CMD, "--man-threshold: expected a number, got '%s'", optarg);
			break;
		case O_SENSOR:
			if (!strcmp(optarg, "lidar"))
				a->sensor = RA_SENSOR_LIDAR;
			else if (!strcmp(optarg, "camera"))
				a->sensor = RA_SENSOR_CAMERA;
			else
				return ra_cli_usage_error(CMD, "--sensor: expected 'lidar' or 'camera', got '%s'", optarg);
			break;
		case O_REJECT: a->reject = true; break;
		case O_JSON: a->json = true; break;
		case 'h':
		case O_HELP: fputs(solve_help, stdout); return -1;
		case RA_CLI_OPT_VERSION: ra_cli_version(); return -1;
		default:
			return ra_cli_usage_error(CMD, "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error(CMD, "unexpected argument '%s'", argv[optind]);
	if (!a->in)
		return ra_cli_usage_error(CMD, "--in FILE.csv is required");
	return 0;
}

/* An error of the run, after the command line: on stderr and, with
 * --json, as the one JSON object on stdout ({"error": ...}) so a program
 * reading stdout sees why there is no result. Returns status. */
static int solve_error(const struct solve_args *a, int status, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
static int solve_error(const struct solve_args *a, int status, const char *fmt, ...)
{
	char msg[1024];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof msg, fmt, ap);
	va_end(ap);
	fprintf(stderr, "radalign solve: %s\n", msg);
	if (!a->json)
		return status;
	cJSON *root = cJSON_CreateObject();
	cJSON_AddStringToObject(root, "program", "radalign solve");
	cJSON_AddNumberToObject(root, "schema_version", RA_CLI_JSON_SCHEMA);
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	cJSON_AddStringToObject(root, "error", msg);
	cJSON_AddNumberToObject(root, "exit_status", status);
	if (a->in)
		cJSON_AddStringToObject(root, "file", a->in);
	char *text = cJSON_Print(root);
	if (text)
		printf("%s\n", text);
	free(text);
	cJSON_Delete(root);
	return status;
}

/* The quantities of step 2, in the order of ra_bootstrap_result.step2. */
static const unsigned s2q[RA_NSTEP2] = {RA_PZ, RA_TY, RA_TX, RA_FULL_C0, RA_FULL_C2};

/* Unit of a quantity and its value as reported (degrees for angles). */
static const char *unit_of(unsigned q)
{
	if (q >= RA_TZ && q <= RA_TX)
		return "deg";
	if (q == RA_FULL_C0)
		return "dBsm";
	if (q == RA_FULL_C2)
		return "dBsm/deg^2";
	return "m";
}
static double shown(unsigned q, double v) { return (q >= RA_TZ && q <= RA_TX) ? v / RA_DEG : v; }
static double shown_var(unsigned q, double v) { return (q >= RA_TZ && q <= RA_TX) ? v / (RA_DEG * RA_DEG) : v; }
static const char *qname(unsigned q)
{
	return q == RA_FULL_C0 ? "c0" : q == RA_FULL_C2 ? "c2" : ra_calib_name(q);
}
static double step_value(const struct ra_step_result *r, unsigned q)
{
	return q == RA_FULL_C0 ? r->curve[0] : q == RA_FULL_C2 ? r->curve[1] : r->calib[q];
}

static cJSON *num(double v) { return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull(); }

struct step_report {
	const char *title;
	const struct ra_step_result *res;
	const struct ra_fim *fim;
	enum ra_ident ident;
	const char *ident_msg;
	bool weighted;
	double sigma; /* residual σ used for the CRLB (unweighted), NaN if weighted */
	enum ra_cov_kind cov;   /* what sig holds */
	const double *sig;      /* the σ printed, the FIM's order */
	const struct ra_sandwich *sw; /* its noise (unweighted) */
};

/* The χ² test of a step, for the printers. */
static cJSON *fit_json(const struct ra_step_result *r)
{
	cJSON *o = cJSON_CreateObject();
	bool tested = isfinite(r->chi2);
	cJSON_AddStringToObject(o, "verdict", !tested ? "not_tested" : r->poor_fit ? "poor_fit" : "ok");
	cJSON_AddItemToObject(o, "chi2", num(r->chi2));
	cJSON_AddItemToObject(o, "dof", num(r->dof));
	cJSON_AddItemToObject(o, "chi2_per_dof", num(tested ? r->chi2 / r->dof : NAN));
	cJSON_AddItemToObject(o, "p_value", num(r->p_value));
	cJSON_AddItemToObject(o, "poor_fit_p", num(RA_POOR_FIT_P));
	cJSON_AddItemToObject(o, "poor_fit_chi2_per_dof", num(RA_POOR_FIT_RATIO));
	return o;
}

static void fit_text(FILE *f, const struct ra_step_result *r)
{
	if (!isfinite(r->chi2)) {
		fprintf(f, "  fit: not tested (no stated noise: give the variance columns or the --*-sigma options)\n");
		return;
	}
	fprintf(f, "  fit: chi2 %.4g for %.0f degrees of freedom (chi2/dof %.3g, p %.3g): %s\n", r->chi2, r->dof,
		r->chi2 / r->dof, r->p_value, r->poor_fit ? "POOR FIT" : "ok");
}

/* The noise behind a sandwich, each stated or estimated. */
static cJSON *noise_json(const struct ra_sandwich *sw, bool step2)
{
	cJSON *o = cJSON_CreateObject();
	if (step2) {
		cJSON_AddItemToObject(o, "rcs_sigma_dbsm", num(sw->noise.rcs_sigma));
		cJSON_AddBoolToObject(o, "rcs_estimated", sw->estimated[2]);
		return o;
	}
	cJSON_AddItemToObject(o, "range_sigma_m", num(sw->noise.range_sigma));
	cJSON_AddBoolToObject(o, "range_estimated", sw->estimated[0]);
	cJSON_AddItemToObject(o, "azimuth_sigma_deg", num(sw->noise.azimuth_sigma / RA_DEG));
	cJSON_AddBoolToObject(o, "azimuth_estimated", sw->estimated[1]);
	return o;
}

static cJSON *fim_json(const struct ra_fim *f)
{
	cJSON *o = cJSON_CreateObject(), *sv = cJSON_CreateArray(), *dg = cJSON_CreateObject();
	for (unsigned k = 0; k < f->n_params; k++) {
		cJSON_AddItemToArray(sv, num(f->sv[k]));
		cJSON_AddItemToObject(dg, ra_fim_param_name(f, k), num(f->diag[k]));
	}
	cJSON_AddItemToObject(o, "singular_values", sv);
	cJSON_AddItemToObject(o, "condition_number", num(f->condition));
	cJSON_AddNumberToObject(o, "rank", f->rank);
	cJSON_AddNumberToObject(o, "n_params", f->n_params);
	cJSON_AddItemToObject(o, "rank_tolerance", num(f->rank_tol));
	cJSON_AddNumberToObject(o, "rank_rtol", RA_FIM_RANK_RTOL);
	cJSON_AddItemToObject(o, "diagonal", dg);
	return o;
}

static cJSON *step_json(const struct step_report *s)
{
	cJSON *o = cJSON_CreateObject(), *params = cJSON_CreateObject();
	cJSON_AddStringToObject(o, "status", ra_lm_status_name(s->res->status));
	cJSON_AddStringToObject(o, "stopped_by", ra_lm_stop_name(s->res->stop));
	cJSON_AddNumberToObject(o, "iterations", s->res->iterations);
	cJSON_AddNumberToObject(o, "correspondences", (double)s->res->n_used);
	cJSON_AddBoolToObject(o, "weighted", s->weighted);
	cJSON_AddItemToObject(o, "cost", num(s->res->cost));
	cJSON_AddItemToObject(o, s->fim->index[0] == RA_PZ && s->fim->n_params == RA_NSTEP2
				     ? "rms_rcs_error_dbsm" : "rms_reprojection_error_m",
			      num(s->res->rms));
	if (!s->weighted)
		cJSON_AddItemToObject(o, "residual_sigma", num(s->sigma));
	cJSON_AddItemToObject(o, "fit", fit_json(s->res));
	cJSON_AddStringToObject(o, "covariance", ra_cov_kind_name(s->cov));
	if (s->cov == RA_COV_SANDWICH)
		cJSON_AddItemToObject(o, "noise", noise_json(s->sw, s->fim->n_params == RA_NSTEP2));
	for (unsigned k = 0; k < s->fim->n_params; k++) {
		unsigned q = s->fim->index[k];
		cJSON *p = cJSON_CreateObject();
		cJSON_AddItemToObject(p, "value", num(shown(q, step_value(s->res, q))));
		cJSON_AddItemToObject(p, "sigma", num(shown(q, s->sig[k])));
		cJSON_AddItemToObject(p, "crlb_sigma", num(shown(q, s->fim->crlb_sigma[k])));
		cJSON_AddStringToObject(p, "unit", unit_of(q));
		cJSON_AddItemToObject(params, qname(q), p);
	}
	cJSON_AddItemToObject(o, "parameters", params);
	cJSON *fj = fim_json(s->fim);
	cJSON_AddStringToObject(fj, "verdict", ra_ident_name(s->ident));
	cJSON_AddStringToObject(fj, "message", s->ident_msg);
	cJSON_AddItemToObject(o, "fim", fj);
	return o;
}

static void step_text(FILE *f, const struct step_report *s)
{
	fprintf(f, "%s: %s after %u iterations (stopped by the %s test), %zu correspondences, RMS %s %.4g %s\n",
		s->title, ra_lm_status_name(s->res->status), s->res->iterations, ra_lm_stop_name(s->res->stop),
		s->res->n_used,
		s->fim->n_params == RA_NSTEP2 ? "RCS error" : "reprojection error", s->res->rms,
		s->fim->n_params == RA_NSTEP2 ? "dBsm" : "m");
	for (unsigned k = 0; k < s->fim->n_params; k++) {
		unsigned q = s->fim->index[k];
		fprintf(f, "  %-13s %12.6f %-11s CRLB sigma %.3g", qname(q), shown(q, step_value(s->res, q)), unit_of(q),
			shown(q, s->fim->crlb_sigma[k]));
		if (s->cov == RA_COV_SANDWICH)
			fprintf(f, "  sandwich sigma %.3g", shown(q, s->sig[k]));
		fputc('\n', f);
	}
	if (s->cov == RA_COV_SANDWICH && s->fim->n_params == RA_NSTEP2)
		fprintf(f, "  sigma: sandwich (unweighted; RCS noise %.3g dBsm %s)\n", s->sw->noise.rcs_sigma,
			s->sw->estimated[2] ? "estimated" : "stated");
	else if (s->cov == RA_COV_SANDWICH)
		fprintf(f, "  sigma: sandwich (unweighted; range noise %.3g m %s, azimuth %.3g deg %s)\n",
			s->sw->noise.range_sigma, s->sw->estimated[0] ? "estimated" : "stated",
			s->sw->noise.azimuth_sigma / RA_DEG, s->sw->estimated[1] ? "estimated" : "stated");
	else
		fprintf(f, "  sigma: CRLB (weighted)\n");
	fit_text(f, s->res);
	fprintf(f, "  FIM: rank %u of %u (tolerance %.3g), condition number %.3g\n", s->fim->rank,
		s->fim->n_params, s->fim->rank_tol, s->fim->condition);
	fprintf(f, "  %s\n", s->ident_msg);
}

static cJSON *calib_json(const double *c, bool range_offset)
{
	cJSON *o = cJSON_CreateObject();
	for (unsigned k = 0; k < (range_offset ? RA_NCALIB : 6u); k++)
		cJSON_AddItemToObject(o, ra_calib_name(k), num(shown(k, c[k])));
	return o;
}

static cJSON *baseline_json(int rc, const struct ra_step_result *r, const unsigned *idx, unsigned n,
			    const char *why)
{
	cJSON *o = cJSON_CreateObject();
	if (rc) {
		cJSON_AddStringToObject(o, "status", "not_run");
		cJSON_AddStringToObject(o, "reason", why);
		return o;
	}
	cJSON_AddStringToObject(o, "status", ra_lm_status_name(r->status));
	cJSON_AddNumberToObject(o, "correspondences", (double)r->n_used);
	cJSON_AddItemToObject(o, "rms_reprojection_error_m", num(r->rms));
	cJSON *p = cJSON_CreateObject();
	for (unsigned k = 0; k < n; k++)
		cJSON_AddItemToObject(p, ra_calib_name(idx[k]), num(shown(idx[k], r->calib[idx[k]])));
	cJSON_AddItemToObject(o, "parameters", p);
	return o;
}

static cJSON *boot_json(const struct ra_bootstrap_result *b, unsigned long long seed, bool range_offset)
{
	cJSON *o = cJSON_CreateObject(), *s1 = cJSON_CreateObject(), *s2 = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "runs", b->runs);
	cJSON_AddNumberToObject(o, "used", b->used);
	cJSON_AddNumberToObject(o, "failed", b->failed);
	cJSON_AddNumberToObject(o, "seed", (double)seed);
	for (unsigned k = 0; k < (range_offset ? RA_NCALIB : 6u); k++) {
		cJSON *p = cJSON_CreateObject();
		cJSON_AddItemToObject(p, "mean", num(shown(k, b->step1[k].mean)));
		cJSON_AddItemToObject(p, "variance", num(shown_var(k, b->step1[k].var)));
		cJSON_AddItemToObject(s1, ra_calib_name(k), p);
	}
	for (unsigned k = 0; k < RA_NSTEP2; k++) {
		cJSON *p = cJSON_CreateObject();
		cJSON_AddItemToObject(p, "mean", num(shown(s2q[k], b->step2[k].mean)));
		cJSON_AddItemToObject(p, "variance", num(shown_var(s2q[k], b->step2[k].var)));
		cJSON_AddItemToObject(s2, ra_step2_name(k), p);
	}
	cJSON_AddItemToObject(o, "step1", s1);
	cJSON_AddItemToObject(o, "step2", s2);
	return o;
}

/* Everything the solve computed, for the printers. */
struct solve_run {
	struct ra_two_step_opts opts;
	struct ra_two_step_result ts;
	struct ra_step_result b2d, bman;
	int rc2d, rcman, rcboot; /* 0: that part ran */
	struct ra_bootstrap_result boot;
	char man_why[128];
	size_t n_in; /* the rows read (the outlier test's left out after the steps) */
};

static const unsigned idx2d[] = {RA_PX, RA_PY, RA_TZ};
static const unsigned idx6[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX};

/* --weighted needs a range and an azimuth variance for every item: from its
 * columns, or the sigma options for an item whose column is zero. */
static int check_weights(const struct solve_args *a, const struct ra_corr_set *set)
{
	if (!((set->has_range_var || a->range_sigma > 0) && (set->has_azimuth_var || a->azimuth_sigma_deg > 0))) {
		return solve_error(a, RA_EXIT_USAGE, "%s: --weighted needs the radar's variances: add columns "
				   "range_var_m2 and azimuth_var_deg2 or give --range-sigma and --azimuth-sigma", a->in);
	}
	for (size_t i = 0; i < set->n; i++) {
		const struct ra_corr *c = &set->items[i];
		if ((c->range_var == 0 && !(a->range_sigma > 0)) || (c->azimuth_var == 0 && !(a->azimuth_sigma_deg > 0))) {
			return solve_error(a, RA_EXIT_USAGE, "%s: correspondence %zu has a zero range or azimuth variance "
					   "and no --range-sigma/--azimuth-sigma to fall back on", a->in, i + 1);
		}
	}
	return 0;
}

/* Beyond this (m) a value is no workshop's: the squares of the residuals
 * would overflow or swamp every other row. */
#define SOLVE_MAX_COORD_M 1e6

/* Every range and position within SOLVE_MAX_COORD_M, the row named. */
static int check_range(const struct solve_args *a, const struct ra_corr_set *set)
{
	static const char *const xname[3] = {"x_m", "y_m", "z_m"};
	for (size_t i = 0; i < set->n; i++) {
		const struct ra_corr *c = &set->items[i];
		if (!(c->range_m <= SOLVE_MAX_COORD_M))
			return solve_error(a, RA_EXIT_USAGE, "%s: correspondence %zu: range_m %g is out of range (more "
					   "than %g m): the cost would overflow", a->in, i + 1, c->range_m, SOLVE_MAX_COORD_M);
		for (int k = 0; k < 3; k++)
			if (!(fabs(c->x[k]) <= SOLVE_MAX_COORD_M))
				return solve_error(a, RA_EXIT_USAGE, "%s: correspondence %zu: %s %g is out of range (more "
						   "than %g m from the sensor): the cost would overflow", a->in, i + 1,
						   xname[k], c->x[k], SOLVE_MAX_COORD_M);
	}
	return 0;
}

/* The CSV, one sensor's rows, enough of them for step 1, and the variances
 * --weighted needs. 0, or an exit code with set freed. */
static int read_input(const struct solve_args *a, struct ra_corr_set *set)
{
	char err[512];
	if (ra_corr_read_file(a->in, set, err, sizeof err)) {
		return solve_error(a, RA_EXIT_USAGE, "%s", err);
	}
	/* one 3D sensor per calibration: a LiDAR and a camera row describe
	 * different frames */
	size_t per[2] = {0, 0};
	for (size_t i = 0; i < set->n; i++)
		per[set->items[i].sensor == RA_SENSOR_CAMERA]++;
	int rc = 0;
	if (a->sensor < 0 && per[0] && per[1]) {
		rc = solve_error(a, RA_EXIT_USAGE, "%s: %zu LiDAR and %zu camera rows: choose one with --sensor lidar or "
				 "--sensor camera", a->in, per[0], per[1]);
	}
	if (!rc && a->sensor >= 0) {
		size_t keep = 0;
		for (size_t i = 0; i < set->n; i++)
			if ((int)set->items[i].sensor == a->sensor)
				set->items[keep++] = set->items[i];
		set->n = keep;
	}
	unsigned np1 = a->range_offset ? 7 : 6;
	if (!rc && set->n < np1) {
		rc = solve_error(a, RA_EXIT_USAGE, "%s: %zu correspondences, fewer than the %u parameters of step 1%s",
				 a->in, set->n, np1, a->range_offset ? " with the range offset" : "");
	}
	if (!rc)
		rc = check_range(a, set);
	if (!rc && a->weighted)
		rc = check_weights(a, set);
	if (rc)
		ra_corr_set_free(set);
	return rc;
}

/* solve's policy in ra_two_step's options: the command line's weighting,
 * noise, range offset and start; c0 from the reflector (or --target-rcs),
 * c2 from the vertical FoV; step 2 weighted only with an RCS variance. */
static void two_step_policy(const struct solve_args *a, const struct ra_corr_set *set, struct ra_two_step_opts *o)
{
	ra_two_step_opts_default(o);
	o->calib.range_offset = a->range_offset;
	o->calib.weighted = a->weighted;
	o->calib.noise.range_sigma = a->range_sigma;
	o->calib.noise.azimuth_sigma = a->azimuth_sigma_deg * RA_DEG;
	o->calib.noise.rcs_sigma = a->rcs_sigma;
	o->calib.c0_init = a->have_target_rcs ? a->target_rcs : ra_reflector_rcs_dbsm(a->edge, a->freq_ghz * 1e9);
	o->calib.c2_init = ra_curve_c2_init(a->vfov);
	memcpy(o->init, a->init, sizeof o->init);
	o->step2_unweighted = a->weighted && !(set->has_rcs_var || a->rcs_sigma > 0);
	o->reject_outliers = a->reject;
}

/* Both steps (ra_two_step); a step or a FIM that could not run is an error,
 * said in the order they depend on each other. */
static int solve_steps(const struct solve_args *a, const struct ra_corr_set *set, uint32_t *mult, struct solve_run *s)
{
	two_step_policy(a, set, &s->opts);
	s->opts.mult = mult;
	ra_two_step(set->items, set->n, &s->opts, &s->ts);
	const struct ra_two_step_result *t = &s->ts;
	if (t->step_rc[0])
		return solve_error(a, RA_EXIT_FAIL, "%s: step 1 could not run (%s)", a->in, strerror(-t->step_rc[0]));
	/* a cost that is not finite at the start is the input's or the start's
	 * fault, not the FIM's that follows it */
	if (t->s1.stop == RA_LM_STOP_EVALUATION)
		return solve_error(a, RA_EXIT_FAIL, "%s: step 1: the cost at --init is not finite (it overflowed, or a "
				   "point lies on the radar's vertical axis): an input or the start is out of range", a->in);
	if (t->fim_rc[0])
		return solve_error(a, RA_EXIT_FAIL, "%s: the step-1 FIM could not be computed (%s)", a->in,
				   strerror(-t->fim_rc[0]));
	if (t->step_rc[1])
		return solve_error(a, RA_EXIT_FAIL, "%s: step 2 could not run (%s)", a->in, strerror(-t->step_rc[1]));
	if (t->s2.stop == RA_LM_STOP_EVALUATION)
		return solve_error(a, RA_EXIT_FAIL, "%s: step 2: the cost at step 1's estimate is not finite (it "
				   "overflowed): an input is out of range", a->in);
	if (t->fim_rc[1])
		return solve_error(a, RA_EXIT_FAIL, "%s: the step-2 FIM could not be computed (%s)", a->in,
				   strerror(-t->fim_rc[1]));
	return 0;
}

/* The paper's 2D and MAN baselines, with step 1's options; sel: n entries. */
static void solve_baselines(const struct solve_args *a, const struct ra_corr_set *set, uint32_t *sel,
			    struct solve_run *s)
{
	const struct ra_calib_options *o = &s->opts.calib;
	s->rc2d = ra_baseline_2d(set->items, set->n, o, a->init, &s->b2d);
	s->rcman = sel ? ra_baseline_man(set->items, set->n, a->man_threshold, o, a->init, sel, &s->bman) : -1;
	snprintf(s->man_why, sizeof s->man_why, "fewer than 3 correspondences with RCS >= %g dBsm", a->man_threshold);
}

/* --bootstrap N: resamples from the two steps' estimates, with step 1's
 * options for both steps; mult: n entries. */
static void solve_bootstrap(const struct solve_args *a, const struct ra_corr_set *set, uint32_t *mult,
			    struct solve_run *s)
{
	s->rcboot = -1;
	if (a->boot && mult)
		s->rcboot = ra_bootstrap(set->items, set->n, &s->opts.calib, &s->ts.s1, &s->ts.s2, (unsigned)a->boot,
					 a->seed, mult, NULL, &s->boot);
}

/* Which of step 1's starts won (solve_run's multi-start). */
static cJSON *start_json(const struct ra_two_step_result *t)
{
	cJSON *o = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "tried", t->starts);
	cJSON_AddNumberToObject(o, "won", t->start);
	cJSON_AddItemToObject(o, "theta_z_deg", num(t->start_tz / RA_DEG));
	return o;
}

static void print_json(const struct solve_args *a, const struct solve_run *s)
{
	const struct ra_two_step_result *t = &s->ts;
	struct step_report r1 = {"", &t->s1, &t->f1, t->id1, t->msg1, a->weighted, t->sigma1, t->cov1, t->sigma_1, &t->sw1};
	struct step_report r2 = {"", &t->s2, &t->f2, t->id2, t->msg2, t->step2_weighted, t->sigma2, t->cov2, t->sigma_2,
				 &t->sw2};
	cJSON *root = cJSON_CreateObject();
	cJSON_AddStringToObject(root, "program", "radalign solve");
	cJSON_AddNumberToObject(root, "schema_version", RA_CLI_JSON_SCHEMA);
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	cJSON *in = cJSON_CreateObject();
	cJSON_AddStringToObject(in, "file", a->in);
	cJSON_AddNumberToObject(in, "correspondences", (double)s->n_in);
	cJSON_AddItemToObject(root, "input", in);
	cJSON *op = cJSON_CreateObject();
	cJSON_AddBoolToObject(op, "range_offset", a->range_offset);
	cJSON_AddBoolToObject(op, "weighted", a->weighted);
	cJSON_AddItemToObject(op, "c0_init_dbsm", num(s->opts.calib.c0_init));
	cJSON_AddItemToObject(op, "c2_init_dbsm_per_deg2", num(s->opts.calib.c2_init));
	cJSON_AddItemToObject(op, "init", calib_json(a->init, false));
	cJSON_AddItemToObject(root, "options", op);
	cJSON_AddItemToObject(root, "step1", step_json(&r1));
	cJSON_AddItemToObject(root, "step2", step_json(&r2));
	cJSON_AddItemToObject(root, "calibration", calib_json(t->calib, a->range_offset));
	cJSON_AddItemToObject(root, "start", start_json(t));
	if (a->reject) {
		cJSON *rj = cJSON_CreateArray();
		for (size_t k = 0; k < t->n_rejected; k++)
			cJSON_AddItemToArray(rj, cJSON_CreateNumber((double)(t->rejected[k] + 1)));
		cJSON_AddItemToObject(root, "rejected_rows", rj);
	}
	if (s->rcboot == 0)
		cJSON_AddItemToObject(root, "bootstrap", boot_json(&s->boot, a->seed, a->range_offset));
	cJSON *bl = cJSON_CreateObject();
	cJSON_AddItemToObject(bl, "2d", baseline_json(s->rc2d, &s->b2d, idx2d, 3, "fewer than 2 correspondences"));
	cJSON *man = baseline_json(s->rcman, &s->bman, idx6, 6, s->man_why);
	cJSON_AddItemToObject(man, "rcs_threshold_dbsm", num(a->man_threshold));
	cJSON_AddItemToObject(bl, "man", man);
	cJSON_AddItemToObject(root, "baselines", bl);
	char *text = cJSON_Print(root);
	if (text) {
		fputs(text, stdout);
		fputc('\n', stdout);
	}
	free(text);
	cJSON_Delete(root);
}

static void print_boot_text(const struct solve_args *a, const struct ra_bootstrap_result *b)
{
	printf("bootstrap: %u runs (seed %llu), %u failed\n", b->runs, a->seed, b->failed);
	for (unsigned k = 0; k < (a->range_offset ? 7u : 6u); k++)
		printf("  step 1 %-13s mean %12.6f variance %.3g (%s)^2\n", ra_calib_name(k), shown(k, b->step1[k].mean),
		       shown_var(k, b->step1[k].var), unit_of(k));
	for (unsigned k = 0; k < RA_NSTEP2; k++)
		printf("  step 2 %-13s mean %12.6f variance %.3g (%s)^2\n", ra_step2_name(k),
		       shown(s2q[k], b->step2[k].mean), shown_var(s2q[k], b->step2[k].var), unit_of(s2q[k]));
}

static void print_text(const struct solve_args *a, const struct solve_run *s)
{
	const struct ra_two_step_result *t = &s->ts;
	const double *calib = t->calib;
	struct step_report r1 = {"step 1 (point-circle reprojection)", &t->s1, &t->f1, t->id1, t->msg1, a->weighted,
				 t->sigma1, t->cov1, t->sigma_1, &t->sw1};
	struct step_report r2 = {"step 2 (RCS)", &t->s2, &t->f2, t->id2, t->msg2, t->step2_weighted, t->sigma2, t->cov2,
				 t->sigma_2, &t->sw2};
	printf("radalign solve: %zu correspondences from %s (%s%s)\n", s->n_in, a->in,
	       a->weighted ? "weighted" : "unweighted", a->range_offset ? ", range offset" : "");
	if (t->starts > 1)
		printf("step 1 started from %u theta_z quadrants (the given start did not converge or fit poorly): "
		       "the start at theta_z %.1f deg won%s\n", t->starts, t->start_tz / RA_DEG,
		       t->start ? "" : " (the given one)");
	if (a->reject) {
		printf("outlier test: %zu row%s left out", t->n_rejected, t->n_rejected == 1 ? "" : "s");
		for (size_t k = 0; k < t->n_rejected; k++)
			printf("%s correspondence %zu (statistic %.3g)", k ? "," : ":", t->rejected[k] + 1, t->rejected_t[k]);
		printf("\n");
	}
	step_text(stdout, &r1);
	step_text(stdout, &r2);
	printf("calibration (3D sensor in the radar frame): p = [%.4f, %.4f, %.4f] m, "
	       "theta_z,y,x = [%.3f, %.3f, %.3f] deg",
	       calib[0], calib[1], calib[2], calib[3] / RA_DEG, calib[4] / RA_DEG, calib[5] / RA_DEG);
	if (a->range_offset)
		printf(", range offset %.4f m", calib[RA_DR]);
	printf("\n");
	if (s->rcboot == 0)
		print_boot_text(a, &s->boot);
	const struct ra_step_result *b2d = &s->b2d, *bman = &s->bman;
	if (s->rc2d == 0)
		printf("baseline 2D (p_x, p_y, theta_z only): p_x %.4f m, p_y %.4f m, theta_z %.3f deg, RMS %.4g m\n",
		       b2d->calib[RA_PX], b2d->calib[RA_PY], b2d->calib[RA_TZ] / RA_DEG, b2d->rms);
	if (s->rcman == 0)
		printf("baseline MAN (%zu correspondences with RCS >= %g dBsm at zero elevation): "
		       "p = [%.4f, %.4f, %.4f] m, theta_z,y,x = [%.3f, %.3f, %.3f] deg\n",
		       bman->n_used, a->man_threshold, bman->calib[0], bman->calib[1], bman->calib[2],
		       bman->calib[3] / RA_DEG, bman->calib[4] / RA_DEG, bman->calib[5] / RA_DEG);
	else
		printf("baseline MAN: not run (%s)\n", s->man_why);
}

/* Leave out the rows mult marks 0 (the outlier test's). */
static void keep_rows(struct ra_corr_set *set, const uint32_t *mult)
{
	size_t k = 0;
	for (size_t i = 0; i < set->n; i++)
		if (mult[i])
			set->items[k++] = set->items[i];
	set->n = k;
}

/* A poor fit is a result no one should use unchecked: exit status 3, the
 * reason on stderr. */
static int poor_fit_status(const struct solve_args *a, const struct ra_two_step_result *t)
{
	const struct ra_step_result *r = t->s1.poor_fit ? &t->s1 : &t->s2;
	fprintf(stderr, "radalign solve: %s: step %d is a poor fit: chi2 %.4g for %.0f degrees of freedom (p %.3g): a "
			"start far off (a wrong minimum), an outlier (--reject-outliers) or noise larger than stated\n",
		a->in, t->s1.poor_fit ? 1 : 2, r->chi2, r->dof, r->p_value);
	return RA_EXIT_INCONCLUSIVE;
}

int ra_cli_solve(int argc, char **argv)
{
	struct solve_args a;
	struct ra_corr_set set;
	int rc = parse_args(argc, argv, &a);
	if (rc)
		return rc < 0 ? RA_EXIT_OK : rc;
	if ((rc = read_input(&a, &set)))
		return rc;
	/* the run is a few kilobytes of FIMs and messages: off the stack */
	struct solve_run *s = calloc(1, sizeof *s);
	if (!s) {
		ra_corr_set_free(&set);
		return solve_error(&a, RA_EXIT_FAIL, "out of memory");
	}
	/* the outlier test's rows, then the MAN selection, then the bootstrap's
	 * multiplicities */
	uint32_t *scratch = calloc(set.n, sizeof *scratch);
	s->n_in = set.n;
	rc = scratch ? solve_steps(&a, &set, scratch, s) : solve_error(&a, RA_EXIT_FAIL, "out of memory");
	if (!rc) {
		/* the baselines and the bootstrap without the rows left out */
		if (s->ts.n_rejected)
			keep_rows(&set, scratch);
		solve_baselines(&a, &set, scratch, s);
		solve_bootstrap(&a, &set, scratch, s);
		const struct ra_two_step_result *t = &s->ts;
		if (t->s1.status != RA_LM_CONVERGED || t->s2.status != RA_LM_CONVERGED || t->id1 == RA_IDENT_NONE)
			rc = RA_EXIT_FAIL;
		if (a.json)
			print_json(&a, s);
		else
			print_text(&a, s);
		if (!rc && (t->s1.poor_fit || t->s2.poor_fit))
			rc = poor_fit_status(&a, t);
	}
	free(scratch);
	free(s);
	ra_corr_set_free(&set);
	return rc;
}
