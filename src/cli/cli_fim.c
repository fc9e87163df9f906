/* SPDX-License-Identifier: Apache-2.0 */
/* radalign fim: identifiability of a set of target positions, before or
 * after a session: singular values, condition number, rank, diagonal, CRLB. */
#include "radalign/calib.h"
#include "cli/cli.h"
#include "radalign/corr_csv.h"
#include "radalign/fim.h"
#include "radalign/model.h"
#include "radalign/rotation.h"
#include "radalign/version.h"

#include <cjson/cJSON.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/units.h"
#define CMD "fim"

static const char fim_help[] =
	"usage: radalign fim --in FILE.csv --sigma SIGMA [options]\n"
	"  --in FILE              target positions (the correspondence CSV; only x_m,y_m,z_m matter)\n"
	"  --sigma SIGMA          residual noise: metres for step 1, dB for step 2\n"
	"  --at P                 evaluate at px,py,pz,tz,ty,tx (m, deg); default identity\n"
	"  --translation radar|sensor  translation as the 3D sensor in the radar frame (default)\n"
	"                         or as the radar in the 3D-sensor frame (step 1)\n"
	"  --range-offset         include the radar range offset (step 1)\n"
	"  --step 1|2             which calibration step (default 1)\n"
	"  --curve C0,C2          RCS curve for step 2 (default 18.47,-0.0833)\n"
	"  --json                 one JSON object on stdout\n";

enum { O_IN = 256, O_SIGMA, O_AT, O_TRANS, O_RO, O_STEP, O_CURVE, O_JSON, O_HELP };
static const struct option fim_opts[] = {
	{"in", required_argument, 0, O_IN},
	{"sigma", required_argument, 0, O_SIGMA},
	{"at", required_argument, 0, O_AT},
	{"translation", required_argument, 0, O_TRANS},
	{"range-offset", no_argument, 0, O_RO},
	{"step", required_argument, 0, O_STEP},
	{"curve", required_argument, 0, O_CURVE},
	{"json", no_argument, 0, O_JSON},
	{"help", no_argument, 0, O_HELP},
	{"version", no_argument, 0, RA_CLI_OPT_VERSION},
	{0, 0, 0, 0}};

/* full with its translation as the 3D sensor in the radar frame. */
static void to_radar_frame(const double *full, enum ra_translation tr, double *radar_full)
{
	memcpy(radar_full, full, sizeof(double) * RA_NFULL);
	if (tr != RA_TRANSLATION_SENSOR)
		return;
	struct ra_rot rot;
	double p[3];
	ra_rot_build(full[RA_TZ], full[RA_TY], full[RA_TX], &rot);
	ra_mat3_apply(rot.r, full, p);
	for (int k = 0; k < 3; k++)
		radar_full[k] = -p[k];
}

/* Each item's range and azimuth as the radar would measure its position
 * x at the calibration full (radar-frame translation, no range offset);
 * the RCS is left: no derivative reads it. */
static void predict_radar(struct ra_corr *c, size_t n, const double *full)
{
	struct ra_rot rot;
	ra_rot_build(full[RA_TZ], full[RA_TY], full[RA_TX], &rot);
	for (size_t i = 0; i < n; i++) {
		double xr[3];
		ra_transform_point_rot(&rot, full, c[i].x, xr);
		c[i].range_m = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]);
		c[i].azimuth_rad = atan2(xr[1], xr[0]);
	}
}

static cJSON *num(double v) { return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull(); }

/* What the command line asked for. */
struct fim_args {
	const char *in;
	double sigma, at[6], curve[2];
	bool json;
	struct ra_fim_options fo;
};

/* One option into a: 0, or a usage error's exit code (never 0). */
static int fim_option(int c, char **argv, struct fim_args *a)
{
	switch (c) {
	case O_IN: a->in = optarg; return 0;
	case O_SIGMA:
		if (ra_cli_parse_double(optarg, &a->sigma) || !(a->sigma > 0))
			return ra_cli_usage_error(CMD, "--sigma: expected a positive number, got '%s'", optarg);
		return 0;
	case O_AT:
		if (ra_cli_parse_list(optarg, a->at, 6))
			return ra_cli_usage_error(CMD, "--at: expected px,py,pz,tz,ty,tx (6 numbers), got '%s'", optarg);
		return 0;
	case O_TRANS:
		if (!strcmp(optarg, "radar"))
			a->fo.translation = RA_TRANSLATION_RADAR;
		else if (!strcmp(optarg, "sensor"))
			a->fo.translation = RA_TRANSLATION_SENSOR;
		else
			return ra_cli_usage_error(CMD, "--translation: expected 'radar' or 'sensor', got '%s'", optarg);
		return 0;
	case O_RO: a->fo.range_offset = true; return 0;
	case O_STEP:
		if (strcmp(optarg, "1") && strcmp(optarg, "2"))
			return ra_cli_usage_error(CMD, "--step: expected 1 or 2, got '%s'", optarg);
		a->fo.step = optarg[0] - '0';
		return 0;
	case O_CURVE:
		if (ra_cli_parse_list(optarg, a->curve, 2))
			return ra_cli_usage_error(CMD, "--curve: expected C0,C2, got '%s'", optarg);
		return 0;
	case O_JSON: a->json = true; return 0;
	default:
		return ra_cli_usage_error(CMD, "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
	}
}

/* The command line into a: -1 to go on, else the exit code. */
static int fim_parse(int argc, char **argv, struct fim_args *a)
{
	int c;
	memset(a, 0, sizeof *a);
	ra_fim_options_default(&a->fo);
	a->curve[0] = ra_reflector_rcs_dbsm(0.32, 24e9);
	a->curve[1] = ra_curve_c2_init(12.0);
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", fim_opts, NULL)) != -1) {
		if (c == 'h' || c == O_HELP) {
			fputs(fim_help, stdout);
			return RA_EXIT_OK;
		}
		if (c == RA_CLI_OPT_VERSION)
			return ra_cli_version();
		int rc = fim_option(c, argv, a);
		if (rc)
			return rc;
	}
	if (optind < argc)
		return ra_cli_usage_error(CMD, "unexpected argument '%s'", argv[optind]);
	if (!a->in)
		return ra_cli_usage_error(CMD, "--in FILE.csv is required");
	if (!(a->sigma > 0))
		return ra_cli_usage_error(CMD, "--sigma is required (metres for step 1, dB for step 2)");
	if (a->fo.step == 2 && a->fo.translation == RA_TRANSLATION_SENSOR)
		return ra_cli_usage_error(CMD, "--translation sensor applies to step 1 only");
	a->fo.sigma = a->sigma;
	return -1;
}

static void fim_print_json(const struct fim_args *a, size_t n, const struct ra_fim *f, enum ra_ident id,
			   const char *msg)
{
	cJSON *root = cJSON_CreateObject(), *sv = cJSON_CreateArray();
	cJSON *dg = cJSON_CreateObject(), *cr = cJSON_CreateObject();
	cJSON_AddStringToObject(root, "program", "radalign fim");
	cJSON_AddNumberToObject(root, "schema_version", RA_CLI_JSON_SCHEMA);
	cJSON_AddStringToObject(root, "version", RA_VERSION);
	cJSON_AddStringToObject(root, "file", a->in);
	cJSON_AddNumberToObject(root, "points", (double)n);
	cJSON_AddNumberToObject(root, "step", a->fo.step);
	cJSON_AddStringToObject(root, "translation", a->fo.translation == RA_TRANSLATION_RADAR ? "radar" : "sensor");
	cJSON_AddNumberToObject(root, "sigma", a->sigma);
	for (unsigned k = 0; k < f->n_params; k++) {
		unsigned q = f->index[k];
		bool ang = q >= RA_TZ && q <= RA_TX;
		cJSON_AddItemToArray(sv, num(f->sv[k]));
		cJSON_AddItemToObject(dg, ra_fim_param_name(f, k), num(f->diag[k]));
		cJSON_AddItemToObject(cr, ra_fim_param_name(f, k), num(ang ? f->crlb_sigma[k] / RA_DEG : f->crlb_sigma[k]));
	}
	cJSON_AddItemToObject(root, "singular_values", sv);
	cJSON_AddItemToObject(root, "condition_number", num(f->condition));
	cJSON_AddNumberToObject(root, "rank", f->rank);
	cJSON_AddNumberToObject(root, "n_params", f->n_params);
	cJSON_AddItemToObject(root, "rank_tolerance", num(f->rank_tol));
	cJSON_AddNumberToObject(root, "rank_rtol", RA_FIM_RANK_RTOL);
	cJSON_AddItemToObject(root, "diagonal", dg);
	cJSON_AddItemToObject(root, "crlb_sigma", cr);
	cJSON_AddStringToObject(root, "verdict", ra_ident_name(id));
	cJSON_AddStringToObject(root, "message", msg);
	char *text = cJSON_Print(root);
	if (text)
		printf("%s\n", text);
	free(text);
	cJSON_Delete(root);
}

static void fim_print_text(const struct fim_args *a, size_t n, const struct ra_fim *f, const char *msg)
{
	printf("radalign fim: %zu points from %s, step %d, translation in the %s frame, sigma %g\n", n, a->in,
	       a->fo.step, a->fo.translation == RA_TRANSLATION_RADAR ? "radar" : "3D-sensor", a->sigma);
	printf("singular values:");
	for (unsigned k = 0; k < f->n_params; k++)
		printf(" %.3e", f->sv[k]);
	printf("\ncondition number %.3e, rank %u of %u (singular values <= %.3g = %g x largest count as zero)\n",
	       f->condition, f->rank, f->n_params, f->rank_tol, RA_FIM_RANK_RTOL);
	for (unsigned k = 0; k < f->n_params; k++) {
		unsigned q = f->index[k];
		bool ang = q >= RA_TZ && q <= RA_TX;
		printf("  %-13s FIM diagonal %.3e   CRLB sigma %.3g %s\n", ra_fim_param_name(f, k), f->diag[k],
		       ang ? f->crlb_sigma[k] / RA_DEG : f->crlb_sigma[k],
		       ang ? "deg" : q == RA_FULL_C0 ? "dBsm" : q == RA_FULL_C2 ? "dBsm/deg^2" : "m");
	}
	printf("%s\n", msg);
}

int ra_cli_fim(int argc, char **argv)
{
	struct fim_args a;
	int prc = fim_parse(argc, argv, &a);
	if (prc >= 0)
		return prc;

	struct ra_corr_set set;
	char err[512], msg[512];
	if (ra_corr_read_file(a.in, &set, err, sizeof err)) {
		fprintf(stderr, "radalign fim: %s\n", err);
		return RA_EXIT_USAGE;
	}
	if (set.n == 0) {
		fprintf(stderr, "radalign fim: %s: no target positions\n", a.in);
		ra_corr_set_free(&set);
		return RA_EXIT_USAGE;
	}
	double full[RA_NFULL] = {0};
	for (int k = 0; k < 6; k++)
		full[k] = k >= RA_TZ ? a.at[k] * RA_DEG : a.at[k];
	full[RA_FULL_C0] = a.curve[0];
	full[RA_FULL_C2] = a.curve[1];
	/* the verdict's geometry is judged in the radar frame */
	double radar_full[RA_NFULL];
	to_radar_frame(full, a.fo.translation, radar_full);
	/* only the positions count (--help): the radar's values are the ones
	 * the positions give at --at (the range offset's derivative follows the
	 * azimuth, which a positions-only file leaves 0) */
	predict_radar(set.items, set.n, radar_full);
	struct ra_fim f;
	int rc = ra_fim_compute(set.items, set.n, NULL, full, &a.fo, &f);
	if (rc) {
		fprintf(stderr, "radalign fim: %s: the FIM could not be computed (%s)\n", a.in, strerror(-rc));
		ra_corr_set_free(&set);
		return RA_EXIT_FAIL;
	}
	enum ra_ident id = ra_ident_verdict(&f, set.items, set.n, radar_full, NULL, msg, sizeof msg);
	if (a.json)
		fim_print_json(&a, set.n, &f, id, msg);
	else
		fim_print_text(&a, set.n, &f, msg);
	ra_corr_set_free(&set);
	return id == RA_IDENT_NONE ? RA_EXIT_FAIL : RA_EXIT_OK;
}
