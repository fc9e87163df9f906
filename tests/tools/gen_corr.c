/* SPDX-License-Identifier: Apache-2.0 */
/* gen_corr: write a synthetic correspondence CSV (tests and the bundled demo
 * set). The truth goes into '#' comment lines at the top.
 * usage: gen_corr [--n N] [--seed S] [--range-sigma M] [--azimuth-sigma DEG]
 *                 [--rcs-sigma DB] [--truth px,py,pz,tz,ty,tx,dr] [--variances]
 *                 [--el-min DEG] [--el-max DEG] */
#include "simcorr.h"

#include "cli/cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

int main(int argc, char **argv)
{
	struct sim_opts so;
	struct ra_rng rng;
	unsigned long long n = 100, seed = 1;
	sim_default(&so);
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
		int bad = 0;
		if (!strcmp(a, "--variances")) {
			so.set_variances = true;
			continue;
		}
		if (!v)
			bad = 1;
		else if (!strcmp(a, "--n"))
			bad = ra_cli_parse_u64(v, &n);
		else if (!strcmp(a, "--seed"))
			bad = ra_cli_parse_u64(v, &seed);
		else if (!strcmp(a, "--range-sigma"))
			bad = ra_cli_parse_double(v, &so.range_sigma);
		else if (!strcmp(a, "--azimuth-sigma"))
			bad = ra_cli_parse_double(v, &so.az_sigma_deg);
		else if (!strcmp(a, "--rcs-sigma"))
			bad = ra_cli_parse_double(v, &so.rcs_sigma);
		else if (!strcmp(a, "--el-min"))
			bad = ra_cli_parse_double(v, &so.el_min_deg);
		else if (!strcmp(a, "--el-max"))
			bad = ra_cli_parse_double(v, &so.el_max_deg);
		else if (!strcmp(a, "--truth")) {
			bad = ra_cli_parse_list(v, so.truth, 7);
			for (int k = RA_TZ; k <= RA_TX; k++)
				so.truth[k] *= DEG;
		} else
			bad = 1;
		if (bad) {
			fprintf(stderr, "gen_corr: bad option %s\n", a);
			return 2;
		}
		i++;
	}
	struct ra_corr *c = calloc(n ? n : 1, sizeof *c);
	if (!c)
		return 1;
	ra_rng_seed(&rng, seed);
	sim_generate(&so, &rng, c, n);
	printf("# synthetic correspondences (gen_corr, seed %llu): %llu target positions, 2-7 m, +-45 deg, "
	       "elevation %g..%g deg\n", seed, n, so.el_min_deg, so.el_max_deg);
	printf("# truth: p_x %.4f p_y %.4f p_z %.4f m, theta_z %.3f theta_y %.3f theta_x %.3f deg, range_offset %.3f m\n",
	       so.truth[0], so.truth[1], so.truth[2], so.truth[3] / DEG, so.truth[4] / DEG, so.truth[5] / DEG,
	       so.truth[6]);
	printf("# truth: RCS curve c0 %.3f dBsm, c2 %.4f dBsm/deg^2; noise range %g m, azimuth %g deg, RCS %g dB\n",
	       so.c0, so.c2, so.range_sigma, so.az_sigma_deg, so.rcs_sigma);
	printf("range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m%s\n",
	       so.set_variances ? ",range_var_m2,azimuth_var_deg2,rcs_var_dbsm2" : "");
	for (unsigned long long i = 0; i < n; i++) {
		printf("%.6f,%.5f,%.3f,%.6f,%.6f,%.6f", c[i].range_m, c[i].azimuth_rad / DEG, c[i].rcs_dbsm, c[i].x[0],
		       c[i].x[1], c[i].x[2]);
		if (so.set_variances)
			printf(",%.6g,%.6g,%.6g", c[i].range_var, c[i].azimuth_var / (DEG * DEG), c[i].rcs_var);
		printf("\n");
	}
	free(c);
	return 0;
}
