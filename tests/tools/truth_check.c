/* SPDX-License-Identifier: Apache-2.0 */
/* See truth_check.h. */
#include "truth_check.h"
#include "harness.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#define DEG (M_PI / 180.0)

void t_check_against_truth(const char *label, const struct ra_corr *c, size_t n, const double *init,
			   const double truth[6], double k_sigma, struct t_truth_run *out)
{
	memset(out, 0, sizeof *out);
	struct ra_calib_options o;
	ra_calib_options_default(&o);
	o.weighted = true;
	CHECK(ra_step1_solve(c, n, NULL, &o, init, &out->s1) == 0 && out->s1.status == RA_LM_CONVERGED, "%s: step 1",
	      label);
	CHECK(ra_step2_solve(c, n, NULL, &o, &out->s1, &out->s2) == 0 && out->s2.status == RA_LM_CONVERGED,
	      "%s: step 2", label);
	struct ra_fim_options fo;
	ra_fim_options_default(&fo);
	fo.weighted = true;
	memcpy(out->full1, out->s1.calib, sizeof(double) * RA_NCALIB);
	out->full1[RA_FULL_C0] = out->s2.curve[0];
	out->full1[RA_FULL_C2] = out->s2.curve[1];
	CHECK(ra_fim_compute(c, n, NULL, out->full1, &fo, &out->f1) == 0, "%s: fim 1", label);
	memcpy(out->full2, out->full1, sizeof out->full2);
	memcpy(out->full2, out->s2.calib, sizeof(double) * RA_NCALIB);
	fo.step = 2;
	CHECK(ra_fim_compute(c, n, NULL, out->full2, &fo, &out->f2) == 0, "%s: fim 2", label);
	static const char *const names[6] = {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"};
	for (int k = 0; k < 6; k++) {
		bool weak = k == RA_PZ || k == RA_TY || k == RA_TX;
		double est = weak ? out->s2.calib[k] : out->s1.calib[k];
		double sd = weak ? out->f2.crlb_sigma[k == RA_PZ ? 0 : k == RA_TY ? 1 : 2] : out->f1.crlb_sigma[k];
		double sc = k >= 3 ? 1 / DEG : 1, z = (est - truth[k]) / sd;
		printf("  %s %-8s estimate %10.4f truth %10.4f  error %+.4f = %+.2f sigma\n", label, names[k], est * sc,
		       truth[k] * sc, (est - truth[k]) * sc, z);
		CHECK(isfinite(sd) && sd > 0 && fabs(z) <= k_sigma, "%s %s: error %.2f sigma", label, names[k], z);
		if (fabs(z) > out->worst_sigma)
			out->worst_sigma = fabs(z);
	}
}
