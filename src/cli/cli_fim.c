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

int ra_cli_fim(int argc, char **argv)
{
	const char *in = NULL;
	double sigma = 0, at[6] = {0}, curve[2];
	bool json = false;
	struct ra_fim_options fo;
	int c;

	ra_fim_options_default(&fo);
	curve[0] = ra_reflector_rcs_dbsm(0.32, 24e9);
	curve[1] = ra_curve_c2_init(12.0);
	optind = 1;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", fim_opts, NULL)) != -1) {
		switch (c) {
		case O_IN: in = optarg; break;
		case O_SIGMA:
			if (ra_cli_parse_double(optarg, &sigma) || !(sigma > 0))
				return ra_cli_usage_error(CMD, "--sigma: expected a positive number, got '%s'", optarg);
			break;
		case O_AT:
			if (ra_cli_parse_list(optarg, at, 6))
				return ra_cli_usage_error(CMD, "--at: expected px,py,pz,tz,ty,tx (6 numbers), got '%s'", optarg);
			break;
		case O_TRANS:
			if (!strcmp(optarg, "radar"))
				fo.translation = RA_TRANSLATION_RADAR;
			else if (!strcmp(optarg, "sensor"))
				fo.translation = RA_TRANSLATION_SENSOR;
			else
				return ra_cli_usage_error(CMD, "--translation: expected 'radar' or 'sensor', got '%s'", optarg);
			break;
		case O_RO: fo.range_offset = true; break;
		case O_STEP:
			if (strcmp(optarg, "1") && strcmp(optarg, "2"))
				return ra_cli_usage_error(CMD, "--step: expected 1 or 2, got '%s'", optarg);
			fo.step = optarg[0] - '0';
			break;
		case O_CURVE:
			if (ra_cli_parse_list(optarg, curve, 2))
				return ra_cli_usage_error(CMD, "--curve: expected C0,C2, got '%s'", optarg);
			break;
		case O_JSON: json = true; break;
		case 'h':
		case O_HELP: fputs(fim_help, stdout); return RA_EXIT_OK;
		case RA_CLI_OPT_VERSION: return ra_cli_version();
		default:
			return ra_cli_usage_error(CMD, "unknown or incomplete option '%s' (see --help)", argv[optind - 1]);
		}
	}
	if (optind < argc)
		return ra_cli_usage_error(CMD, "unexpected argument '%s'", argv[optind]);
	if (!in)
		return ra_cli_usage_error(CMD, "--in FILE.csv is required");
	if (!(sigma > 0))
		return ra_cli_usage_error(CMD, "--sigma is required (metres for step 1, dB for step 2)");
	if (fo.step == 2 && fo.translation == RA_TRANSLATION_SENSOR)
		return ra_cli_usage_error(CMD, "--translation sensor applies to step 1 only");
	fo.sigma = sigma;

	struct ra_corr_set set;
	char err[512], msg[512];
	if (ra_corr_read_file(in, &set, err, sizeof err)) {
		fprintf(stderr, "radalign fim: %s\n", err);
		return RA_EXIT_USAGE;
	}
	unsigned np = fo.step == 2 ? RA_NSTEP2 : (fo.range_offset ? 7u : 6u);
	if (set.n == 0) {
		fprintf(stderr, "radalign fim: %s: no target positions\n", in);
		ra_corr_set_free(&set);
		return RA_EXIT_USAGE;
	}
	double full[RA_NFULL] = {0};
	for (int k = 0; k < 6; k++)
		full[k] = k >= RA_TZ ? at[k] * RA_DEG : at[k];
	full[RA_FULL_C0] = curve[0];
	full[RA_FULL_C2] = curve[1];
	/* the verdict's geometry is judged in the radar frame */
	double radar_full[RA_NFULL];
	to_radar_frame(full, fo.translation, radar_full);
	/* only the positions count (--help): the radar's values are the ones
	 * the positions give at --at (the range offset's derivative follows the
	 * azimuth, which a positions-only file leaves 0) */
	predict_radar(set.items, set.n, radar_full);
	struct ra_fim f;
	int rc = ra_fim_compute(set.items, set.n, NULL, full, &fo, &f);
	if (rc) {
		fprintf(stderr, "radalign fim: %s: the FIM could not be computed (%s)\n", in, strerror(-rc));
		ra_corr_set_free(&set);
		return RA_EXIT_FAIL;
	}
	enum ra_ident id = ra_ident_verdict(&f, set.items, set.n, radar_full, NULL, msg, sizeof msg);
	(void)np;

	if (json) {
		cJSON *root = cJSON_CreateObject(), *sv = cJSON_CreateArray();
		cJSON *dg = cJSON_CreateObject(), *cr = cJSON_CreateObject();
		cJSON_AddStringToObject(root, "program", "radalign fim");
		cJSON_AddNumberToObject(root, "schema_version", RA_CLI_JSON_SCHEMA);
		cJSON_AddStringToObject(root, "version", RA_VERSION);
		cJSON_AddStringToObject(root, "file", in);
		cJSON_AddNumberToObject(root, "points", (double)set.n);
		cJSON_AddNumberToObject(root, "step", fo.step);
		cJSON_AddStringToObject(root, "translation", fo.translation == RA_TRANSLATION_RADAR ? "radar" : "sensor");
		cJSON_AddNumberToObject(root, "sigma", sigma);
		for (unsigned k = 0; k < f.n_params; k++) {
			unsigned q = f.index[k];
			bool ang = q >= RA_TZ && q <= RA_TX;
			cJSON_AddItemToArray(sv, num(f.sv[k]));
			cJSON_AddItemToObject(dg, ra_fim_param_name(&f, k), num(f.diag[k]));
			cJSON_AddItemToObject(cr, ra_fim_param_name(&f, k), num(ang ? f.crlb_sigma[k] / RA_DEG : f.crlb_sigma[k]));
		}
		cJSON_AddItemToObject(root, "singular_values", sv);
		cJSON_AddItemToObject(root, "condition_number", num(f.condition));
		cJSON_AddNumberToObject(root, "rank", f.rank);
		cJSON_AddNumberToObject(root, "n_params", f.n_params);
		cJSON_AddItemToObject(root, "rank_tolerance", num(f.rank_tol));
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
	} else {
		printf("radalign fim: %zu points from %s, step %d, translation in the %s frame, sigma %g\n",
		       set.n, in, fo.step, fo.translation == RA_TRANSLATION_RADAR ? "radar" : "3D-sensor", sigma);
		printf("singular values:");
		for (unsigned k = 0; k < f.n_params; k++)
			printf(" %.3e", f.sv[k]);
		printf("\ncondition number %.3e, rank %u of %u (singular values <= %.3g = %g x largest count as zero)\n",
		       f.condition, f.rank, f.n_params, f.rank_tol, RA_FIM_RANK_RTOL);
		for (unsigned k = 0; k < f.n_params; k++) {
			unsigned q = f.index[k];
			bool ang = q >= RA_TZ && q <= RA_TX;
			printf("  %-13s FIM diagonal %.3e   CRLB sigma %.3g %s\n", ra_fim_param_name(&f, k), f.diag[k],
			       ang ? f.crlb_sigma[k] / RA_DEG : f.crlb_sigma[k],
			       ang ? "deg" : q == RA_FULL_C0 ? "dBsm" : q == RA_FULL_C2 ? "dBsm/deg^2" : "m");
		}
		printf("%s\n", msg);
	}
	ra_corr_set_free(&set);
	return id == RA_IDENT_NONE ? RA_EXIT_FAIL : RA_EXIT_OK;
}
