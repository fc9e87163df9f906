/* Monte Carlo on simulated noisy data: for both steps, unweighted and
 * weighted, the estimates are unbiased (within 3 standard errors) and their
 * variance is close to the Cramér–Rao bound (1.5× unweighted, 1.1× weighted).
 * The target positions stay fixed; only the radar noise is redrawn. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/rng.h"

#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

enum { N = 150 };
/* tangential noise (0.2° at 2–7 m) about 1.6× the range noise: the regime
 * where the unweighted fit of the paper loses efficiency */
static const double range_sigma = 0.01, az_sigma_deg = 0.2, rcs_sigma = 0.5;

/* Returns the largest step-1 variance/CRLB ratio. */
static double run(bool weighted, unsigned runs)
{
	struct sim_opts so;
	struct ra_rng rng;
	static struct ra_corr base[N], c[N];
	sim_default(&so);
	so.set_variances = true;
	so.range_sigma = range_sigma;
	so.az_sigma_deg = az_sigma_deg;
	so.rcs_sigma = rcs_sigma;
	ra_rng_seed(&rng, 77);
	sim_generate(&so, &rng, base, N);

	/* CRLB at the truth with the true noise model */
	double full[RA_NFULL];
	memcpy(full, so.truth, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = so.c0;
	full[RA_FULL_C2] = so.c2;
	struct ra_fim_options fo;
	struct ra_fim f1, f2;
	ra_fim_options_default(&fo);
	fo.weighted = true;
	CHECK(ra_fim_compute(base, N, NULL, full, &fo, &f1) == 0 && f1.invertible, "step 1 CRLB");
	fo.step = 2;
	CHECK(ra_fim_compute(base, N, NULL, full, &fo, &f2) == 0 && f2.invertible, "step 2 CRLB");

	struct ra_calib_options o;
	ra_calib_options_default(&o);
	o.weighted = weighted;
	double s1[6] = {0}, q1[6] = {0}, s2[5] = {0}, q2[5] = {0};
	unsigned used = 0, bad = 0;
	for (unsigned run = 0; run < runs; run++) {
		/* fresh radar noise on the fixed positions */
		memcpy(c, base, sizeof c);
		for (int i = 0; i < N; i++) {
			double xr[3];
			ra_transform_point(so.truth, c[i].x, xr);
			double r = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]);
			double el = ra_elevation_deg(xr);
			c[i].range_m = r + range_sigma * ra_rng_normal(&rng);
			c[i].azimuth_rad = atan2(xr[1], xr[0]) + az_sigma_deg * DEG * ra_rng_normal(&rng);
			c[i].rcs_dbsm = so.c2 * el * el + so.c0 + rcs_sigma * ra_rng_normal(&rng);
		}
		struct ra_step_result r1, r2;
		if (ra_step1_solve(c, N, NULL, &o, so.truth, &r1) || r1.status != RA_LM_CONVERGED ||
		    ra_step2_solve(c, N, NULL, &o, &r1, &r2) || r2.status != RA_LM_CONVERGED) {
			bad++;
			continue;
		}
		used++;
		for (int k = 0; k < 6; k++) {
			double d = r1.calib[k] - so.truth[k];
			s1[k] += d;
			q1[k] += d * d;
		}
		const double e2[5] = {r2.calib[RA_PZ] - so.truth[RA_PZ], r2.calib[RA_TY] - so.truth[RA_TY],
				      r2.calib[RA_TX] - so.truth[RA_TX], r2.curve[0] - so.c0, r2.curve[1] - so.c2};
		for (int k = 0; k < 5; k++) {
			s2[k] += e2[k];
			q2[k] += e2[k] * e2[k];
		}
	}
	CHECK(bad == 0, "%u of %u runs did not converge", bad, runs);
	const double limit = weighted ? 1.1 : 1.5;
	double worst1 = 0;
	printf("%s fit, %u runs, N = %d, sigma range %.3g m, azimuth %.3g deg, RCS %.3g dB\n",
	       weighted ? "weighted" : "unweighted", used, N, range_sigma, az_sigma_deg, rcs_sigma);
	for (int step = 1; step <= 2; step++) {
		const struct ra_fim *f = step == 1 ? &f1 : &f2;
		const double *s = step == 1 ? s1 : s2, *q = step == 1 ? q1 : q2;
		for (unsigned k = 0; k < f->n_params; k++) {
			double mean = s[k] / used, var = (q[k] - used * mean * mean) / (used - 1);
			double se = sqrt(var / used), crlb = f->crlb[k * f->n_params + k];
			if (step == 1)
				worst1 = fmax(worst1, var / crlb);
			printf("  step %d %-8s bias %+.3g (%.2f SE)  var/CRLB %.3f\n", step, ra_fim_param_name(f, k),
			       mean, mean / se, var / crlb);
			CHECK(fabs(mean) <= 3 * se, "step %d %s: bias %g is %.2f standard errors", step,
			      ra_fim_param_name(f, k), mean, mean / se);
			CHECK(var <= limit * crlb, "step %d %s: variance %g is %.3f x CRLB (limit %.2f)", step,
			      ra_fim_param_name(f, k), var, var / crlb, limit);
			/* an estimator cannot beat the bound by more than the sampling error */
			CHECK(var >= 0.85 * crlb, "step %d %s: variance %.3f x CRLB is below the bound", step,
			      ra_fim_param_name(f, k), var / crlb);
		}
	}
	return worst1;
}

int main(int argc, char **argv)
{
	unsigned runs = argc > 1 ? (unsigned)atoi(argv[1]) : 3000;
	double unweighted = run(false, runs), weighted = run(true, runs);
	printf("step 1 worst variance/CRLB: unweighted %.3f, weighted %.3f\n", unweighted, weighted);
	/* the weighting is what buys the efficiency */
	CHECK(unweighted > 1.15 && weighted < unweighted - 0.1, "unweighted %.3f vs weighted %.3f", unweighted, weighted);
	return t_finish();
}
