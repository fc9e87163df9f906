/* SPDX-License-Identifier: Apache-2.0 */
/* Monte Carlo on simulated noisy data: for both steps, unweighted and
 * weighted, the estimates are unbiased (within 3 standard errors) and their
 * variance is close to the Cramér–Rao bound (1.5× unweighted, 1.1× weighted).
 * The target positions stay fixed; only the radar noise is redrawn. A third
 * case also draws the 3D point's error (a camera-like covariance, long along
 * the ray) and gives the fit and the FIM that covariance: the bound must
 * still hold, and the bound that ignores it must be clearly beaten. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/calib.h"
#include "radalign/fim.h"
#include "util/rng.h"

#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

enum { N = 150 };
/* tangential noise (0.2° at 2–7 m) about 1.6× the range noise: the regime
 * where the unweighted fit of the paper loses efficiency */
static const double range_sigma = 0.01, az_sigma_deg = 0.2, rcs_sigma = 0.5;

/* the 3D point's noise in the eiv case: along the radar ray, across it
 * horizontally, vertically (m) */
static const double xs_ray = 0.012, xs_lat = 0.004, xs_vert = 0.008;

/* The point's noise axes (radar frame, unit columns of E, scaled by σ) and its
 * covariance in the sensor frame, Σ_s = Rᵀ·E·Eᵀ·R. */
static void point_noise(const double *truth, const double *xs, double E[9], double cov[9])
{
	struct ra_rot rot;
	double xr[3];
	ra_rot_build(truth[RA_TZ], truth[RA_TY], truth[RA_TX], &rot);
	ra_transform_point_rot(&rot, truth, xs, xr);
	double h = hypot(xr[0], xr[1]);
	const double u[3] = {xr[0] / h, xr[1] / h, 0}, v[3] = {-xr[1] / h, xr[0] / h, 0}, w[3] = {0, 0, 1};
	double Er[9];
	for (int a = 0; a < 3; a++) {
		Er[a * 3 + 0] = xs_ray * u[a];
		Er[a * 3 + 1] = xs_lat * v[a];
		Er[a * 3 + 2] = xs_vert * w[a];
	}
	/* to the sensor frame: E = Rᵀ·Er */
	for (int a = 0; a < 3; a++)
		for (int j = 0; j < 3; j++) {
			E[a * 3 + j] = 0;
			for (int b = 0; b < 3; b++)
				E[a * 3 + j] += rot.r[b * 3 + a] * Er[b * 3 + j];
		}
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++) {
			cov[a * 3 + b] = 0;
			for (int j = 0; j < 3; j++)
				cov[a * 3 + b] += E[a * 3 + j] * E[b * 3 + j];
		}
}

/* Returns the largest step-1 variance/CRLB ratio. eiv: the 3D points are
 * noisy too, and the correspondences carry their covariance. */
static double run(bool weighted, bool eiv, unsigned runs)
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
	static double E[N][9];
	if (eiv)
		for (int i = 0; i < N; i++)
			point_noise(so.truth, base[i].x, E[i], base[i].x_cov);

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
	/* for the eiv case: the bounds that ignore the points' covariance */
	struct ra_fim g1, g2;
	if (eiv) {
		static struct ra_corr bare[N];
		memcpy(bare, base, sizeof bare);
		for (int i = 0; i < N; i++)
			memset(bare[i].x_cov, 0, sizeof bare[i].x_cov);
		fo.step = 1;
		CHECK(ra_fim_compute(bare, N, NULL, full, &fo, &g1) == 0 && g1.invertible, "step 1 bare CRLB");
		fo.step = 2;
		CHECK(ra_fim_compute(bare, N, NULL, full, &fo, &g2) == 0 && g2.invertible, "step 2 bare CRLB");
	}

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
			if (eiv) {
				double z[3] = {ra_rng_normal(&rng), ra_rng_normal(&rng), ra_rng_normal(&rng)};
				for (int a = 0; a < 3; a++)
					c[i].x[a] += E[i][a * 3] * z[0] + E[i][a * 3 + 1] * z[1] + E[i][a * 3 + 2] * z[2];
			}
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
	double worst1 = 0, bare_worst[3] = {0};
	printf("%s fit%s, %u runs, N = %d, sigma range %.3g m, azimuth %.3g deg, RCS %.3g dB\n",
	       weighted ? "weighted" : "unweighted", eiv ? " with noisy 3D points" : "", used, N, range_sigma,
	       az_sigma_deg, rcs_sigma);
	for (int step = 1; step <= 2; step++) {
		const struct ra_fim *f = step == 1 ? &f1 : &f2;
		const double *s = step == 1 ? s1 : s2, *q = step == 1 ? q1 : q2;
		for (unsigned k = 0; k < f->n_params; k++) {
			double mean = s[k] / used, var = (q[k] - used * mean * mean) / (used - 1);
			double se = sqrt(var / used), crlb = f->crlb[k * f->n_params + k];
			if (step == 1)
				worst1 = fmax(worst1, var / crlb);
			if (eiv) {
				const struct ra_fim *g = step == 1 ? &g1 : &g2;
				double r = var / g->crlb[k * g->n_params + k];
				bare_worst[step] = fmax(bare_worst[step], r);
				printf("  step %d %-8s bias %+.3g (%.2f SE)  var/CRLB %.3f (%.3f against the bound without "
				       "the points' covariance)\n",
				       step, ra_fim_param_name(f, k), mean, mean / se, var / crlb, r);
			} else {
				printf("  step %d %-8s bias %+.3g (%.2f SE)  var/CRLB %.3f\n", step,
				       ra_fim_param_name(f, k), mean, mean / se, var / crlb);
			}
			/* with noisy points the curve's c0, c2 take the classic errors-in-variables
			 * bias (E[(ψ + δ)²] = ψ² + σ_δ²: a few thousandths of a dB here); the
			 * calibration's parameters must stay unbiased */
			bool curve = step == 2 && f->index[k] >= RA_FULL_C0;
			CHECK((eiv && curve) || fabs(mean) <= 3 * se, "step %d %s: bias %g is %.2f standard errors", step,
			      ra_fim_param_name(f, k), mean, mean / se);
			CHECK(var <= limit * crlb, "step %d %s: variance %g is %.3f x CRLB (limit %.2f)", step,
			      ra_fim_param_name(f, k), var, var / crlb, limit);
			/* an estimator cannot beat the bound by more than the sampling error */
			CHECK(var >= 0.85 * crlb, "step %d %s: variance %.3f x CRLB is below the bound", step,
			      ra_fim_param_name(f, k), var / crlb);
		}
	}
	/* the points' error is not negligible here: the bare bound is beaten
	 * (what the camera's CRLB did before the correspondences carried x_cov) */
	if (eiv)
		CHECK(bare_worst[1] > 1.5 && bare_worst[2] > 1.05, "without the points' covariance: step 1 %.3f, step 2 "
		      "%.3f x CRLB", bare_worst[1], bare_worst[2]);
	return worst1;
}

int main(int argc, char **argv)
{
	unsigned runs = argc > 1 ? (unsigned)atoi(argv[1]) : 3000;
	double unweighted = run(false, false, runs), weighted = run(true, false, runs);
	run(true, true, runs);
	printf("step 1 worst variance/CRLB: unweighted %.3f, weighted %.3f\n", unweighted, weighted);
	/* the weighting is what buys the efficiency */
	CHECK(unweighted > 1.15 && weighted < unweighted - 0.1, "unweighted %.3f vs weighted %.3f", unweighted, weighted);
	return t_finish();
}
