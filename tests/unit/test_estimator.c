/* SPDX-License-Identifier: Apache-2.0 */
/* The estimator's building blocks and both steps on noise-free data. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/linalg.h"
#include "radalign/lm.h"
#include "radalign/misalign.h"
#include "radalign/model.h"
#include "util/rng.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

static void test_linalg(void)
{
	/* A = Bᵀ·B + I is SPD; check inverse and eigen-decomposition */
	struct ra_rng rng;
	ra_rng_seed(&rng, 7);
	for (unsigned n = 1; n <= 8; n++) {
		double B[64], A[64], inv[64], prod[64], vals[8], vecs[64];
		for (unsigned i = 0; i < n * n; i++)
			B[i] = ra_rng_normal(&rng);
		for (unsigned i = 0; i < n; i++)
			for (unsigned j = 0; j < n; j++) {
				double s = i == j;
				for (unsigned k = 0; k < n; k++)
					s += B[k * n + i] * B[k * n + j];
				A[i * n + j] = s;
			}
		CHECK(ra_la_spd_inverse(A, n, inv) == 0, "n=%u", n);
		ra_la_matmul(A, inv, n, prod);
		double err = 0;
		for (unsigned i = 0; i < n; i++)
			for (unsigned j = 0; j < n; j++)
				err = fmax(err, fabs(prod[i * n + j] - (i == j)));
		CHECK(err < 1e-10, "n=%u inverse error %g", n, err);
		CHECK(ra_la_sym_eigen(A, n, vals, vecs) == 0, "n=%u", n);
		/* A·v = λ·v, descending, orthonormal */
		double e2 = 0;
		for (unsigned k = 0; k < n; k++) {
			for (unsigned i = 0; i < n; i++) {
				double s = 0;
				for (unsigned j = 0; j < n; j++)
					s += A[i * n + j] * vecs[j * n + k];
				e2 = fmax(e2, fabs(s - vals[k] * vecs[i * n + k]));
			}
			if (k)
				CHECK(vals[k] <= vals[k - 1], "descending");
		}
		CHECK(e2 < 1e-9 * vals[0], "n=%u eigen residual %g", n, e2);
	}
	/* a singular matrix is refused */
	double S[4] = {1, 2, 2, 4}, Si[4];
	CHECK(ra_la_spd_inverse(S, 2, Si) != 0, "singular accepted");
}

static void test_rotation(void)
{
	struct ra_rot r, rp, rm;
	double t[3] = {0.3, -0.2, 0.7}, h = 1e-6;
	ra_rot_build(t[0], t[1], t[2], &r);
	/* orthonormal with det +1, and Rz·Ry·Rx order: Rx alone rotates about x */
	double rt[9], p[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			rt[i * 3 + j] = r.r[j * 3 + i];
	ra_la_matmul(r.r, rt, 3, p);
	double e = 0;
	for (int i = 0; i < 9; i++)
		e = fmax(e, fabs(p[i] - (i % 4 == 0)));
	CHECK(e < 1e-14, "R·Rᵀ = I, error %g", e);
	struct ra_rot rx;
	ra_rot_build(0, 0, 0.5, &rx);
	CHECK_NEAR(rx.r[0], 1.0, 1e-15, "Rx keeps x");
	CHECK_NEAR(rx.r[7], sin(0.5), 1e-15, "Rx: y→z");
	for (int j = 0; j < 3; j++) {
		double tp[3] = {t[0], t[1], t[2]}, tm[3] = {t[0], t[1], t[2]};
		tp[j] += h;
		tm[j] -= h;
		ra_rot_build(tp[0], tp[1], tp[2], &rp);
		ra_rot_build(tm[0], tm[1], tm[2], &rm);
		double err = 0;
		for (int i = 0; i < 9; i++)
			err = fmax(err, fabs((rp.r[i] - rm.r[i]) / (2 * h) - r.d[j][i]));
		CHECK(err < 1e-9, "dR/dtheta_%d error %g", j, err);
	}
}

/* Analytic Jacobians of every model against central differences. */
static void test_jacobians(void)
{
	struct sim_opts so;
	struct ra_rng rng;
	struct ra_corr c[20];
	sim_default(&so);
	so.range_sigma = 0.05;
	so.az_sigma_deg = 0.5;
	so.rcs_sigma = 0.5;
	so.set_variances = true;
	ra_rng_seed(&rng, 11);
	sim_generate(&so, &rng, c, 20);
	static const unsigned all[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX, RA_DR, RA_FULL_C0, RA_FULL_C2};
	const enum ra_model_kind kinds[] = {RA_MODEL_POINT_CIRCLE, RA_MODEL_RCS, RA_MODEL_PLANAR, RA_MODEL_POINT_POINT};
	double full[RA_NFULL] = {0.1, -0.2, 0.3, 0.05, 0.08, -0.03, 0.12, 18.0, -0.08};
	for (int w = 0; w < 2; w++)
		for (unsigned k = 0; k < 4; k++) {
			struct ra_model m;
			struct ra_lm_problem p;
			double x[9], J[3 * 9], r0[3], rp[3], rm[3];
			/* the LM handles up to 8 parameters: test all but one at a time */
			for (unsigned skip = 0; skip < 2; skip++) {
				unsigned idx[8];
				unsigned nf = 0;
				for (unsigned i = 0; i < 9; i++)
					if (i != (skip ? 6u : 8u))
						idx[nf++] = all[i];
				CHECK(ra_model_init(&m, kinds[k], c, 20, full, idx, nf) == 0, "init");
				m.weighted = w;
				ra_model_problem(&m, NULL, &p);
				ra_model_get_x(&m, x);
				double worst = 0;
				for (size_t it = 0; it < 20; it++) {
					p.prepare(p.ctx, x);
					CHECK(p.eval(p.ctx, it, x, r0, J) == 0, "eval");
					for (unsigned j = 0; j < nf; j++) {
						double h = 1e-6, xp[9], xm[9];
						memcpy(xp, x, sizeof x);
						memcpy(xm, x, sizeof x);
						xp[j] += h;
						xm[j] -= h;
						p.prepare(p.ctx, xp);
						p.eval(p.ctx, it, xp, rp, NULL);
						p.prepare(p.ctx, xm);
						p.eval(p.ctx, it, xm, rm, NULL);
						for (unsigned d = 0; d < p.resid_dim; d++) {
							double fd = (rp[d] - rm[d]) / (2 * h);
							double a = J[d * nf + j];
							worst = fmax(worst, fabs(fd - a) / (1.0 + fabs(a)));
						}
					}
				}
				CHECK(worst < 1e-6, "model %u weighted %d: Jacobian vs finite differences %g", k, w, worst);
			}
		}
}

static void noise_free(struct ra_corr *c, size_t n, uint64_t seed, bool range_offset)
{
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	if (range_offset)
		so.truth[RA_DR] = 0.1;
	ra_rng_seed(&rng, seed);
	sim_generate(&so, &rng, c, n);
}

static void test_noise_free_recovery(void)
{
	enum { N = 120 };
	struct ra_corr c[N];
	struct sim_opts so;
	sim_default(&so);
	for (int ro = 0; ro < 2; ro++)
		for (uint64_t seed = 1; seed <= 10; seed++) {
			struct ra_rng rng;
			struct ra_calib_options o;
			struct ra_step_result s1, s2;
			double truth[RA_NCALIB], init[RA_NCALIB];
			noise_free(c, N, seed, ro);
			memcpy(truth, so.truth, sizeof truth);
			truth[RA_DR] = ro ? 0.1 : 0.0;
			/* rough start: ±0.2 m, ±5° */
			ra_rng_seed(&rng, 100 + seed);
			for (int k = 0; k < 6; k++)
				init[k] = truth[k] + (2 * ra_rng_uniform(&rng) - 1) * (k < 3 ? 0.2 : 5 * DEG);
			init[RA_DR] = 0.0;
			ra_calib_options_default(&o);
			o.range_offset = ro;
			CHECK(ra_step1_solve(c, N, NULL, &o, init, &s1) == 0, "step1 runs");
			CHECK(s1.status == RA_LM_CONVERGED, "seed %llu ro %d: step1 %s", (unsigned long long)seed, ro,
			      ra_lm_status_name(s1.status));
			double e1 = 0;
			for (int k = 0; k < (ro ? 7 : 6); k++)
				e1 = fmax(e1, fabs(s1.calib[k] - truth[k]));
			CHECK(e1 < 1e-9, "seed %llu ro %d: step1 max error %g", (unsigned long long)seed, ro, e1);

			/* step 2 from a step-1 result that is off in its weak parameters */
			struct ra_step_result rough = s1;
			rough.calib[RA_PZ] += 0.05;
			rough.calib[RA_TY] += 1.0 * DEG;
			rough.calib[RA_TX] -= 1.0 * DEG;
			o.c0_init = ra_reflector_rcs_dbsm(0.32, 24e9);
			o.c2_init = ra_curve_c2_init(12.0);
			CHECK(ra_step2_solve(c, N, NULL, &o, &rough, &s2) == 0, "step2 runs");
			CHECK(s2.status == RA_LM_CONVERGED, "step2 %s", ra_lm_status_name(s2.status));
			double e2 = fmax(fabs(s2.calib[RA_PZ] - truth[RA_PZ]),
					 fmax(fabs(s2.calib[RA_TY] - truth[RA_TY]), fabs(s2.calib[RA_TX] - truth[RA_TX])));
			e2 = fmax(e2, fmax(fabs(s2.curve[0] - so.c0) / 100, fabs(s2.curve[1] - so.c2)));
			CHECK(e2 < 1e-9, "seed %llu: step2 max error %g", (unsigned long long)seed, e2);
			/* the fixed parameters stay where step 1 put them */
			CHECK(s2.calib[RA_PX] == rough.calib[RA_PX] && s2.calib[RA_TZ] == rough.calib[RA_TZ], "fixed");
		}
}

static void test_status(void)
{
	/* all points in the radar plane: p_z, θy, θx are invisible → rank-deficient */
	enum { N = 12 };
	struct ra_corr c[N];
	double truth[RA_NCALIB] = {0}, init[RA_NCALIB] = {0.05, 0.02, 0.1, 0.02, 0.03, -0.02, 0};
	memset(c, 0, sizeof c);
	for (int i = 0; i < N; i++) {
		double az = -45 + 90.0 * i / (N - 1);
		sim_point(truth, 5.0, az, 0.0, c[i].x);
		c[i].range_m = 5.0;
		c[i].azimuth_rad = az * DEG;
		c[i].rcs_dbsm = 18;
	}
	struct ra_calib_options o;
	struct ra_step_result s1;
	ra_calib_options_default(&o);
	CHECK(ra_step1_solve(c, N, NULL, &o, init, &s1) == 0, "runs");
	CHECK(s1.status == RA_LM_RANK_DEFICIENT, "coplanar: status %s", ra_lm_status_name(s1.status));
	/* one target position seen many times: rank 2 of 6 wherever the solver goes */
	for (int i = 1; i < N; i++)
		c[i] = c[0];
	CHECK(ra_step1_solve(c, N, NULL, &o, init, &s1) == 0, "runs");
	CHECK(s1.status == RA_LM_RANK_DEFICIENT, "one position: status %s", ra_lm_status_name(s1.status));

	/* max iterations is reported as such */
	struct ra_corr d[60];
	noise_free(d, 60, 3, false);
	o.lm.max_iterations = 1;
	double far[RA_NCALIB] = {0.3, 0.3, 0.3, 0.2, 0.2, 0.2, 0};
	CHECK(ra_step1_solve(d, 60, NULL, &o, far, &s1) == 0, "runs");
	CHECK(s1.status == RA_LM_MAX_ITERATIONS, "status %s", ra_lm_status_name(s1.status));

	/* a point on the radar's z axis cannot be evaluated → diverged, not a crash */
	o.lm.max_iterations = 100;
	double zero[RA_NCALIB] = {0};
	d[5].x[0] = d[5].x[1] = 0.0;
	d[5].x[2] = 2.0;
	CHECK(ra_step1_solve(d, 60, NULL, &o, zero, &s1) == 0, "runs");
	CHECK(s1.status == RA_LM_DIVERGED, "status %s", ra_lm_status_name(s1.status));

	/* too few points */
	CHECK(ra_step1_solve(d, 2, NULL, &o, zero, &s1) == -ENODATA, "2 points");
	/* the options are checked before they are read (#15: o was used first) */
	CHECK(ra_step1_solve(d, 60, NULL, NULL, zero, &s1) == -EINVAL, "no options");
}

static void test_reflector(void)
{
	/* eq. (1) at 24 GHz, l = 0.32 m: 18.47 dBm² (DESIGN.md) */
	CHECK_NEAR(ra_reflector_rcs_dbsm(0.32, 24e9), 18.47, 0.01, "sigma_c");
	CHECK_NEAR(ra_curve_c2_init(12.0) * 36.0, -3.0, 1e-12, "-3 dB at the FoV edge");
}

static void test_misalign(void)
{
	/* a level radar: the normal is its z axis */
	double calib[6] = {0}, n[3] = {0, 0, 1};
	struct ra_misalign m;
	CHECK(ra_misalign_compute(n, NULL, calib, NULL, &m) == 0, "runs");
	CHECK_NEAR(m.pitch_rad, 0, 1e-15, "pitch");
	CHECK_NEAR(m.roll_rad, 0, 1e-15, "roll");

	/* the formula: pitch = −asin(n_x), roll = atan2(n_y, n_z) of R·n */
	double cal[6] = {0.1, 0.2, 0.3, 10 * DEG, 4.6 * DEG, -0.8 * DEG};
	double ns[3] = {0.02, -0.01, 0.99};
	CHECK(ra_misalign_compute(ns, NULL, cal, NULL, &m) == 0, "runs");
	double nr[3], u[3], len = sqrt(ns[0] * ns[0] + ns[1] * ns[1] + ns[2] * ns[2]);
	for (int k = 0; k < 3; k++)
		u[k] = ns[k] / len;
	struct ra_rot r;
	ra_rot_build(cal[3], cal[4], cal[5], &r);
	ra_mat3_apply(r.r, u, nr);
	CHECK_NEAR(m.pitch_rad, -asin(nr[0]), 1e-15, "pitch formula");
	CHECK_NEAR(m.roll_rad, atan2(nr[1], nr[2]), 1e-15, "roll formula");

	/* propagation against Monte Carlo of the inputs */
	double cov6[36] = {0}, ncov[9] = {0};
	cov6[3 * 7] = pow(0.05 * DEG, 2);
	cov6[4 * 7] = pow(0.2 * DEG, 2);
	cov6[5 * 7] = pow(0.1 * DEG, 2);
	cov6[4 * 6 + 5] = cov6[5 * 6 + 4] = 0.3 * 0.2 * 0.1 * DEG * DEG;
	ncov[0] = ncov[4] = pow(0.002, 2);
	ncov[8] = pow(0.001, 2);
	CHECK(ra_misalign_compute(ns, ncov, cal, cov6, &m) == 0, "runs");
	struct ra_rng rng;
	ra_rng_seed(&rng, 5);
	double sp = 0, sr = 0, spp = 0, srr = 0;
	const int M = 20000;
	for (int i = 0; i < M; i++) {
		double c2[6], n2[3];
		memcpy(c2, cal, sizeof c2);
		double z1 = ra_rng_normal(&rng), z2 = ra_rng_normal(&rng);
		c2[3] += 0.05 * DEG * ra_rng_normal(&rng);
		c2[4] += 0.2 * DEG * z1;
		/* correlation 0.3 between θy and θx */
		c2[5] += 0.1 * DEG * (0.3 * z1 + sqrt(1 - 0.09) * z2);
		n2[0] = ns[0] + 0.002 * ra_rng_normal(&rng);
		n2[1] = ns[1] + 0.002 * ra_rng_normal(&rng);
		n2[2] = ns[2] + 0.001 * ra_rng_normal(&rng);
		struct ra_misalign mm;
		ra_misalign_compute(n2, NULL, c2, NULL, &mm);
		sp += mm.pitch_rad;
		spp += mm.pitch_rad * mm.pitch_rad;
		sr += mm.roll_rad;
		srr += mm.roll_rad * mm.roll_rad;
	}
	double vp = spp / M - pow(sp / M, 2), vr = srr / M - pow(sr / M, 2);
	CHECK(fabs(sqrt(vp) / m.pitch_sigma - 1) < 0.03, "pitch sigma %g vs MC %g", m.pitch_sigma, sqrt(vp));
	CHECK(fabs(sqrt(vr) / m.roll_sigma - 1) < 0.03, "roll sigma %g vs MC %g", m.roll_sigma, sqrt(vr));

	double zero[3] = {0};
	CHECK(ra_misalign_compute(zero, NULL, cal, NULL, &m) == -EINVAL, "zero normal");
}

static void test_bootstrap(void)
{
	enum { N = 80 };
	struct ra_corr c[N];
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.03;
	so.az_sigma_deg = 0.3;
	so.rcs_sigma = 0.5;
	ra_rng_seed(&rng, 21);
	sim_generate(&so, &rng, c, N);
	struct ra_calib_options o;
	struct ra_step_result s1, s2;
	ra_calib_options_default(&o);
	CHECK(ra_step1_solve(c, N, NULL, &o, so.truth, &s1) == 0 && s1.status == RA_LM_CONVERGED, "s1");
	CHECK(ra_step2_solve(c, N, NULL, &o, &s1, &s2) == 0 && s2.status == RA_LM_CONVERGED, "s2");
	uint32_t mult[N];
	struct ra_bootstrap_result a, b, d;
	double samples[50 * RA_BOOT_SAMPLE_LEN];
	CHECK(ra_bootstrap(c, N, &o, &s1, &s2, 50, 9, mult, samples, &a) == 0, "runs");
	CHECK(ra_bootstrap(c, N, &o, &s1, &s2, 50, 9, mult, NULL, &b) == 0, "runs");
	CHECK(ra_bootstrap(c, N, &o, &s1, &s2, 50, 10, mult, NULL, &d) == 0, "runs");
	CHECK(a.used + a.failed == 50 && a.used >= 45, "used %u failed %u", a.used, a.failed);
	CHECK(memcmp(a.step1, b.step1, sizeof a.step1) == 0 && memcmp(a.step2, b.step2, sizeof a.step2) == 0,
	      "same seed, same result");
	CHECK(a.step1[RA_PX].mean != d.step1[RA_PX].mean, "another seed, another resample");
	/* mean and variance agree with the samples */
	double m = 0, v = 0;
	unsigned k = 0;
	for (unsigned i = 0; i < 50; i++)
		if (!isnan(samples[i * RA_BOOT_SAMPLE_LEN + RA_TZ])) {
			m += samples[i * RA_BOOT_SAMPLE_LEN + RA_TZ];
			k++;
		}
	m /= k;
	for (unsigned i = 0; i < 50; i++)
		if (!isnan(samples[i * RA_BOOT_SAMPLE_LEN + RA_TZ]))
			v += pow(samples[i * RA_BOOT_SAMPLE_LEN + RA_TZ] - m, 2);
	v /= (k - 1);
	CHECK_NEAR(a.step1[RA_TZ].mean, m, 1e-12, "mean");
	CHECK(fabs(a.step1[RA_TZ].var / v - 1) < 1e-9, "variance %g vs %g", a.step1[RA_TZ].var, v);
	/* the weak parameters spread more after step 1 than after step 2 */
	CHECK(a.step1[RA_TY].var > 10 * a.step2[RA_S2_TY].var, "step 2 tightens theta_y: %g vs %g",
	      a.step1[RA_TY].var, a.step2[RA_S2_TY].var);
	CHECK(a.cov6[4 * 6 + 4] == a.step2[RA_S2_TY].var || fabs(a.cov6[4 * 6 + 4] / a.step2[RA_S2_TY].var - 1) < 1e-9,
	      "cov6 uses step 2 for theta_y");

	/* the outlier rule: on these well-behaved runs it keeps every run and the
	 * same statistics; one run moved far away is rejected, and only that one */
	struct ra_bootstrap_result e = a;
	unsigned char rej[50];
	double scratch[50];
	CHECK(ra_bootstrap_reject(samples, RA_BOOT_OUTLIER_K, rej, scratch, &e) == 0 && e.used == a.used &&
	      e.rejected == 0, "no outlier among %u runs: %u rejected", a.used, e.rejected);
	CHECK(fabs(e.cov6[4 * 6 + 4] / a.cov6[4 * 6 + 4] - 1) < 1e-9 && fabs(e.step1[RA_TZ].var / a.step1[RA_TZ].var - 1) < 1e-9,
	      "the same statistics when nothing is rejected");
	unsigned far = 0;
	while (isnan(samples[far * RA_BOOT_SAMPLE_LEN + RA_TZ]))
		far++;
	samples[far * RA_BOOT_SAMPLE_LEN + RA_NCALIB + RA_S2_TY] += 3.0 * DEG;
	e = a;
	CHECK(ra_bootstrap_reject(samples, RA_BOOT_OUTLIER_K, rej, scratch, &e) == 1 && rej[far] == 1 &&
	      e.used == a.used - 1 && e.rejected == 1, "the moved run rejected: %u", e.rejected);
	for (unsigned i = 0; i < 50; i++)
		if (i != far && rej[i])
			CHECK(0, "run %u rejected as well", i);
	/* and the σ it would have inflated stays near the original */
	CHECK(fabs(sqrt(e.cov6[4 * 6 + 4] / a.cov6[4 * 6 + 4]) - 1) < 0.2, "theta_y sigma %g vs %g without the outlier",
	      sqrt(e.cov6[4 * 6 + 4]), sqrt(a.cov6[4 * 6 + 4]));
}

static void test_baselines(void)
{
	enum { N = 100 };
	struct ra_corr c[N];
	struct sim_opts so;
	struct ra_rng rng;
	struct ra_calib_options o;
	struct ra_step_result r;
	double init[RA_NCALIB] = {0};
	ra_calib_options_default(&o);

	/* 2D: with a level sensor and points at zero elevation it is exact */
	sim_default(&so);
	so.truth[RA_PZ] = so.truth[RA_TY] = so.truth[RA_TX] = 0;
	so.el_min_deg = so.el_max_deg = 0;
	ra_rng_seed(&rng, 4);
	sim_generate(&so, &rng, c, N);
	CHECK(ra_baseline_2d(c, N, &o, init, &r) == 0 && r.status == RA_LM_CONVERGED, "2d runs");
	CHECK_NEAR(r.calib[RA_PX], so.truth[RA_PX], 1e-9, "2d p_x");
	CHECK_NEAR(r.calib[RA_PY], so.truth[RA_PY], 1e-9, "2d p_y");
	CHECK_NEAR(r.calib[RA_TZ], so.truth[RA_TZ], 1e-9, "2d theta_z");

	/* MAN: uses only RCS ≥ threshold; exact when those are at zero elevation */
	sim_default(&so);
	ra_rng_seed(&rng, 5);
	sim_generate(&so, &rng, c, N);
	size_t strong = 0;
	for (int i = 0; i < N; i++) {
		if (i % 3 == 0) {
			/* strong return: put it exactly in the radar plane */
			double r0 = c[i].range_m, az = c[i].azimuth_rad / DEG;
			sim_point(so.truth, r0, az, 0.0, c[i].x);
			c[i].rcs_dbsm = 18.0;
			strong++;
		} else {
			c[i].rcs_dbsm = 10.0;
		}
	}
	uint32_t sel[N];
	CHECK(ra_baseline_man(c, N, 16.0, &o, init, sel, &r) == 0, "man runs");
	CHECK(r.n_used == strong, "man used %zu of %zu strong", r.n_used, strong);
	double e = 0;
	for (int k = 0; k < 6; k++)
		e = fmax(e, fabs(r.calib[k] - so.truth[k]));
	CHECK(e < 1e-8, "man error %g (%s)", e, ra_lm_status_name(r.status));
	CHECK(ra_baseline_man(c, N, 30.0, &o, init, sel, &r) == -ENODATA, "man without strong returns");
}

/* Canonical angles (#15): a fit from far off ends at the same rotation
 * written another way (truth θz −180°, θy 3°, θx −2° came out as θz 0°,
 * θy 537°, θx 178°); every step, and the bootstrap, returns θz, θx in
 * (−180°, 180°] and θy in [−90°, 90°], and a bootstrap whose θz straddles
 * ±180° keeps its true spread. */
static void test_canonical_angles(void)
{
	double t[3] = {0, 537 * DEG, 178 * DEG};
	ra_euler_canonical(t);
	CHECK(fabs(t[0] - M_PI) < 1e-12 && fabs(t[1] - 3 * DEG) < 1e-12 && fabs(t[2] + 2 * DEG) < 1e-12,
	      "canonical of (0, 537, 178): %g %g %g", t[0] / DEG, t[1] / DEG, t[2] / DEG);
	struct ra_rot a, b;
	ra_rot_build(0, 537 * DEG, 178 * DEG, &a);
	ra_rot_build(t[0], t[1], t[2], &b);
	double e = 0;
	for (int k = 0; k < 9; k++)
		e = fmax(e, fabs(a.r[k] - b.r[k]));
	CHECK(e < 1e-12, "the same rotation: %g", e);
	double same[3] = {-1.5, 0.01, 0.02};
	double copy[3] = {-1.5, 0.01, 0.02};
	ra_euler_canonical(same);
	CHECK(memcmp(same, copy, sizeof same) == 0, "canonical angles are left bit for bit");

	enum { N = 150 };
	struct ra_corr c[N];
	const double tz[2] = {-180 * DEG, -150 * DEG};
	for (int i = 0; i < 2; i++) {
		struct sim_opts so;
		struct ra_rng rng;
		sim_default(&so);
		so.truth[RA_TZ] = tz[i], so.truth[RA_TY] = 3 * DEG, so.truth[RA_TX] = -2 * DEG;
		so.range_sigma = 0.02, so.az_sigma_deg = 0.5, so.rcs_sigma = 0.5;
		ra_rng_seed(&rng, 7 + i);
		sim_generate(&so, &rng, c, N);
		struct ra_calib_options o;
		ra_calib_options_default(&o);
		o.c0_init = so.c0, o.c2_init = so.c2;
		double init[RA_NCALIB] = {0};
		struct ra_step_result s1, s2;
		CHECK(ra_step1_solve(c, N, NULL, &o, init, &s1) == 0 && s1.status == RA_LM_CONVERGED, "step 1 from 0");
		double *a3 = s1.calib + RA_TZ;
		CHECK(a3[0] > -M_PI && a3[0] <= M_PI && a3[1] >= -M_PI / 2 && a3[1] <= M_PI / 2 && a3[2] > -M_PI &&
			      a3[2] <= M_PI, "truth theta_z %g: step 1 angles %g %g %g not canonical", tz[i] / DEG, a3[0] / DEG,
		      a3[1] / DEG, a3[2] / DEG);
		CHECK(fabs(ra_angle_diff(a3[0], tz[i])) < 2 * DEG && fabs(a3[1] - 3 * DEG) < 2 * DEG &&
			      fabs(a3[2] + 2 * DEG) < 2 * DEG,
		      "truth theta_z %g: step 1 %g %g %g", tz[i] / DEG, a3[0] / DEG, a3[1] / DEG, a3[2] / DEG);
		CHECK(ra_step2_solve(c, N, NULL, &o, &s1, &s2) == 0 && s2.status == RA_LM_CONVERGED, "step 2");
		CHECK(fabs(s2.calib[RA_TY]) <= M_PI / 2 && fabs(s2.calib[RA_TX]) <= M_PI, "step 2 angles %g %g",
		      s2.calib[RA_TY] / DEG, s2.calib[RA_TX] / DEG);
		if (i)
			continue;
		/* θz at −180°: half the resamples land just below +180°, half above −180° */
		uint32_t mult[N];
		struct ra_bootstrap_result br;
		CHECK(ra_bootstrap(c, N, &o, &s1, &s2, 60, 3, mult, NULL, &br) == 0, "bootstrap runs");
		double sd = sqrt(br.step1[RA_TZ].var) / DEG, sd6 = sqrt(br.cov6[RA_TZ * 6 + RA_TZ]) / DEG;
		CHECK(br.used > 50 && sd < 1 && sd6 < 1, "bootstrap theta_z sigma %g / %g deg over %u runs (a turn: not continuous)",
		      sd, sd6, br.used);
		CHECK(fabs(ra_angle_diff(br.step1[RA_TZ].mean, s1.calib[RA_TZ])) < 1 * DEG &&
			      br.step1[RA_TZ].mean > -M_PI && br.step1[RA_TZ].mean <= M_PI,
		      "bootstrap mean theta_z %g", br.step1[RA_TZ].mean / DEG);
	}
}

/* A line fit r_i = a_i·x − b_i (two parameters) whose Jacobian can be made
 * wrong: the LM's statuses say what happened (#15). */
struct line_fit {
	double a[8], b[8];
	int mode; /* 0 right, 1 wrong-sign Jacobian, 2 residual only at the start, 3 NaN Jacobian */
	double x0[2];
};

static int line_eval(const void *ctx, size_t i, const double *x, double *r, double *J)
{
	const struct line_fit *f = ctx;
	if (f->mode == 2 && (x[0] != f->x0[0] || x[1] != f->x0[1]))
		return -EDOM;
	r[0] = f->a[i] * x[0] + x[1] - f->b[i];
	if (J) {
		double sg = f->mode == 1 ? -1.0 : 1.0;
		J[0] = f->mode == 3 ? NAN : sg * f->a[i];
		J[1] = sg;
	}
	return 0;
}

static void test_lm_statuses(void)
{
	struct line_fit f = {.x0 = {0, 0}};
	for (int i = 0; i < 8; i++) {
		f.a[i] = i;
		f.b[i] = 2.0 * i + 1.0 + 0.01 * ((i * 7) % 5 - 2); /* noisy: cost > 0 at the minimum */
	}
	struct ra_lm_problem p = {.n_params = 2, .resid_dim = 1, .n_items = 8, .eval = line_eval, .ctx = &f};
	const enum ra_lm_status want[4] = {RA_LM_CONVERGED, RA_LM_STALLED, RA_LM_STALLED, RA_LM_DIVERGED};
	const char *what[4] = {"right Jacobian", "wrong-sign Jacobian", "residual fails around the start", "NaN Jacobian"};
	for (int mode = 0; mode < 4; mode++) {
		f.mode = mode;
		double x[2] = {0, 0};
		struct ra_lm_summary s;
		CHECK(ra_lm_solve(&p, NULL, x, &s) == 0, "solve runs");
		CHECK(s.status == want[mode], "%s: status %s (stopped by %s, GN shift^2 %g), want %s", what[mode],
		      ra_lm_status_name(s.status), ra_lm_stop_name(s.stop), s.gn_shift, ra_lm_status_name(want[mode]));
		if (mode == 0) {
			CHECK(fabs(x[0] - 2) < 0.01 && fabs(x[1] - 1) < 0.02, "line fit %g %g", x[0], x[1]);
			CHECK(s.stop != RA_LM_STOP_ITERATIONS && s.gn_shift < 1e-6, "stopped by %s, shift^2 %g",
			      ra_lm_stop_name(s.stop), s.gn_shift);
		}
		if (mode == 3)
			CHECK(s.stop == RA_LM_STOP_EVALUATION, "NaN Jacobian stopped by %s", ra_lm_stop_name(s.stop));
	}
}

int main(void)
{
	test_linalg();
	test_rotation();
	test_jacobians();
	test_noise_free_recovery();
	test_status();
	test_reflector();
	test_misalign();
	test_bootstrap();
	test_baselines();
	test_canonical_angles();
	test_lm_statuses();
	return t_finish();
}
