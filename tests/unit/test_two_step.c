/* SPDX-License-Identifier: Apache-2.0 */
/* ra_two_step against the individual steps it stands for: step 1, step 2,
 * the final calibration, each step's FIM and verdict, bit for bit, under
 * radalign solve's policies (unweighted with the residual σ, weighted with
 * an unweighted step 2, the range offset) and radalign check's (weighted,
 * c0 from the reflector, stop when a step did not converge); then the
 * options' other corners and the bad arguments. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/two_step.h"
#include "util/rng.h"
#include "util/units.h"

#include <errno.h>
#include <string.h>

enum { N = 60 };

static void data(struct ra_corr *c, size_t n, bool variances, bool range_offset, uint64_t seed)
{
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.03;
	so.az_sigma_deg = 0.4;
	so.rcs_sigma = 0.6;
	so.set_variances = variances;
	if (range_offset)
		so.truth[RA_DR] = 0.08;
	ra_rng_seed(&rng, seed);
	sim_generate(&so, &rng, c, n);
}

/* What ra_two_step should give, from the step functions one by one. */
struct expect {
	struct ra_step_result s1, s2;
	double calib[RA_NCALIB];
	struct ra_fim f1, f2;
	double sigma1, sigma2;
	enum ra_ident id1, id2;
	char msg1[RA_TWO_STEP_MSG_LEN], msg2[RA_TWO_STEP_MSG_LEN];
};

static void fim_by_hand(const struct ra_corr *c, size_t n, const struct ra_two_step_opts *o, int step, bool weighted,
			const struct ra_step_result *s, const double *full, struct ra_fim *f, double *sigma)
{
	struct ra_fim_options fo;
	ra_fim_options_default(&fo);
	fo.step = step;
	fo.range_offset = o->calib.range_offset;
	fo.weighted = weighted;
	fo.noise = o->calib.noise;
	*sigma = NAN;
	if (!weighted) {
		double m = step == 1 ? 2.0 * (double)n : (double)n;
		unsigned np = step == 2 ? RA_NSTEP2 : o->calib.range_offset ? 7 : 6;
		*sigma = sqrt(2.0 * s->cost / (m - np));
		fo.sigma = *sigma;
	}
	CHECK(ra_fim_compute(c, n, NULL, full, &fo, f) == 0, "FIM %d by hand", step);
}

static void by_hand(const struct ra_corr *c, size_t n, const struct ra_two_step_opts *o, struct expect *e)
{
	memset(e, 0, sizeof *e);
	CHECK(ra_step1_solve(c, n, NULL, &o->calib, o->init, &e->s1) == 0, "step 1 by hand");
	struct ra_calib_options o2 = o->calib;
	o2.weighted = o->calib.weighted && !o->step2_unweighted;
	CHECK(ra_step2_solve(c, n, NULL, &o2, &e->s1, &e->s2) == 0, "step 2 by hand");
	ra_final_calibration(&e->s1, &e->s2, e->calib);
	double full[RA_NFULL];
	memcpy(full, e->s1.calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = e->s2.curve[0];
	full[RA_FULL_C2] = e->s2.curve[1];
	fim_by_hand(c, n, o, 1, o->calib.weighted, &e->s1, full, &e->f1, &e->sigma1);
	e->id1 = ra_ident_verdict(&e->f1, c, n, full, o->ident_limits, e->msg1, sizeof e->msg1);
	memcpy(full, e->s2.calib, sizeof(double) * RA_NCALIB);
	fim_by_hand(c, n, o, 2, o2.weighted, &e->s2, full, &e->f2, &e->sigma2);
	e->id2 = ra_ident_verdict(&e->f2, c, n, full, o->ident_limits, e->msg2, sizeof e->msg2);
}

static bool same_step(const struct ra_step_result *a, const struct ra_step_result *b)
{
	return a->status == b->status && a->iterations == b->iterations && a->n_params == b->n_params &&
	       !memcmp(a->calib, b->calib, sizeof a->calib) && !memcmp(a->curve, b->curve, sizeof a->curve) &&
	       a->cost == b->cost && a->rms == b->rms && a->n_used == b->n_used;
}

static bool same_fim(const struct ra_fim *a, const struct ra_fim *b)
{
	unsigned np = a->n_params;
	return np == b->n_params && np > 0 && !memcmp(a->F, b->F, sizeof(double) * np * np) &&
	       !memcmp(a->sv, b->sv, sizeof(double) * np) && a->rank == b->rank &&
	       !memcmp(a->crlb_sigma, b->crlb_sigma, sizeof(double) * np);
}

static bool same_sigma(double a, double b) { return (isnan(a) && isnan(b)) || a == b; }

static void against_hand(const char *what, const struct ra_corr *c, size_t n, const struct ra_two_step_opts *o)
{
	struct expect e;
	struct ra_two_step_result r;
	by_hand(c, n, o, &e);
	CHECK(ra_two_step(c, n, o, &r) == 0, "%s: runs", what);
	CHECK(r.step_rc[0] == 0 && r.step_rc[1] == 0 && r.fim_rc[0] == 0 && r.fim_rc[1] == 0, "%s: no step failed", what);
	CHECK(r.s1.status == RA_LM_CONVERGED && r.s2.status == RA_LM_CONVERGED, "%s: converged", what);
	CHECK(same_step(&r.s1, &e.s1), "%s: step 1 as ra_step1_solve", what);
	CHECK(same_step(&r.s2, &e.s2), "%s: step 2 as ra_step2_solve", what);
	CHECK(!memcmp(r.calib, e.calib, sizeof r.calib), "%s: final calibration as ra_final_calibration", what);
	CHECK(same_fim(&r.f1, &e.f1), "%s: step-1 FIM", what);
	CHECK(same_fim(&r.f2, &e.f2), "%s: step-2 FIM", what);
	CHECK(same_sigma(r.sigma1, e.sigma1) && same_sigma(r.sigma2, e.sigma2), "%s: residual sigma %g %g vs %g %g",
	      what, r.sigma1, r.sigma2, e.sigma1, e.sigma2);
	CHECK(r.id1 == e.id1 && !strcmp(r.msg1, e.msg1), "%s: step-1 verdict '%s'", what, r.msg1);
	CHECK(r.id2 == e.id2 && !strcmp(r.msg2, e.msg2), "%s: step-2 verdict '%s'", what, r.msg2);
	CHECK(r.step2_weighted == (o->calib.weighted && !o->step2_unweighted), "%s: step 2's weighting", what);
}

/* radalign solve: unweighted (the residual σ), weighted, weighted with an
 * unweighted step 2 (no RCS variance), the range offset, its c0/c2 start. */
static void test_solve_policies(void)
{
	struct ra_corr c[N];
	struct ra_two_step_opts o;
	data(c, N, false, false, 3);
	ra_two_step_opts_default(&o);
	against_hand("unweighted", c, N, &o);

	struct ra_two_step_result r;
	ra_two_step(c, N, &o, &r);
	CHECK(r.sigma1 > 0.01 && r.sigma1 < 0.1 && r.sigma2 > 0.3 && r.sigma2 < 1.0,
	      "unweighted: the residual sigma is the noise's (%g m, %g dB)", r.sigma1, r.sigma2);
	CHECK_NEAR(r.calib[RA_TY], 4.81 * RA_DEG, 1.5 * RA_DEG, "unweighted theta_y near the truth");

	data(c, N, true, false, 3);
	o.calib.weighted = true;
	against_hand("weighted", c, N, &o);
	ra_two_step(c, N, &o, &r);
	CHECK(isnan(r.sigma1) && isnan(r.sigma2), "weighted: no residual sigma");

	o.step2_unweighted = true;
	against_hand("weighted, step 2 unweighted", c, N, &o);
	ra_two_step(c, N, &o, &r);
	CHECK(!r.step2_weighted && isnan(r.sigma1) && r.sigma2 > 0, "step 2 unweighted: its own residual sigma");

	data(c, N, true, true, 5);
	ra_two_step_opts_default(&o);
	o.calib.range_offset = true;
	o.calib.c0_init = 20.0;
	o.calib.c2_init = ra_curve_c2_init(10.0);
	o.init[RA_TZ] = -2 * RA_DEG;
	against_hand("range offset, c0/c2 start, init", c, N, &o);
	ra_two_step(c, N, &o, &r);
	CHECK(r.s1.n_params == 7 && r.f1.n_params == 7, "range offset: 7 parameters in step 1 and its FIM");
	CHECK_NEAR(r.calib[RA_DR], 0.08, 0.03, "range offset near the truth");
}

/* radalign check: weighted, c0 from the reflector, require convergence. */
static void test_check_policy(void)
{
	struct ra_corr c[N];
	struct ra_two_step_opts o;
	struct ra_two_step_result r;
	data(c, N, true, false, 7);
	ra_two_step_opts_default(&o);
	o.calib.weighted = true;
	o.calib.c0_init = ra_reflector_rcs_dbsm(0.25, 24e9);
	o.require_convergence = true;
	against_hand("check's policy", c, N, &o);

	/* one LM iteration cannot converge: -EDOM, the steps kept, nothing after */
	o.calib.lm.max_iterations = 1;
	CHECK(ra_two_step(c, N, &o, &r) == -EDOM, "require convergence: -EDOM");
	CHECK(r.s1.status != RA_LM_CONVERGED && r.s2.iterations > 0, "both steps ran and are kept");
	CHECK(r.f1.n_params == 0 && r.f2.n_params == 0 && r.calib[RA_TY] == 0 && r.msg1[0] == 0,
	      "no calibration, FIM or verdict after a step that did not converge");
	/* solve's policy goes on and reports them */
	o.require_convergence = false;
	CHECK(ra_two_step(c, N, &o, &r) == 0, "without require_convergence: 0");
	CHECK(r.s1.status != RA_LM_CONVERGED && r.f1.n_params == 6 && r.f2.n_params == RA_NSTEP2 && r.msg1[0],
	      "FIMs and verdicts of the unconverged steps");
}

static void test_options(void)
{
	struct ra_corr c[N];
	struct ra_two_step_opts o, d;
	struct ra_two_step_result r, rd;
	data(c, N, false, false, 9);
	ra_two_step_opts_default(&d);
	CHECK(!d.calib.weighted && !d.calib.range_offset && !d.step2_unweighted && !d.require_convergence && d.fim &&
	      !d.ident_limits, "the defaults as documented");
	for (int k = 0; k < RA_NCALIB; k++)
		CHECK(d.init[k] == 0, "init %d is 0", k);
	CHECK_NEAR(d.calib.c0_init, ra_reflector_rcs_dbsm(0.32, 24e9), 0, "default c0 start");
	CHECK(ra_two_step(c, N, NULL, &rd) == 0 && ra_two_step(c, N, &d, &r) == 0, "NULL options run");
	CHECK(same_step(&r.s2, &rd.s2) && same_fim(&r.f1, &rd.f1), "NULL options are the defaults");

	o = d;
	o.fim = false;
	CHECK(ra_two_step(c, N, &o, &r) == 0, "no FIM: runs");
	CHECK(same_step(&r.s2, &rd.s2) && !memcmp(r.calib, rd.calib, sizeof r.calib), "no FIM: the same steps");
	CHECK(r.f1.n_params == 0 && r.f2.n_params == 0 && r.msg1[0] == 0, "no FIM: none computed");

	/* limits no data can meet: a weak verdict, from the same FIM */
	struct ra_ident_limits tight = {1e-9, 1e-9, 0};
	o = d;
	o.ident_limits = &tight;
	CHECK(ra_two_step(c, N, &o, &r) == 0 && r.id1 == RA_IDENT_WEAK && rd.id1 == RA_IDENT_OK,
	      "ident limits reach the verdict (%d, default %d)", r.id1, rd.id1);
	against_hand("tight limits", c, N, &o);
}

static void test_errors(void)
{
	struct ra_corr c[N];
	struct ra_two_step_result r;
	data(c, N, false, false, 1);
	CHECK(ra_two_step(c, 0, NULL, &r) == -EINVAL, "no data");
	CHECK(ra_two_step(NULL, N, NULL, &r) == -EINVAL, "NULL data");
	CHECK(ra_two_step(c, N, NULL, NULL) == -EINVAL, "NULL result");
	/* two points for six parameters: step 1 refuses, step 2 never runs */
	int rc = ra_two_step(c, 2, NULL, &r);
	CHECK(rc == -ENODATA && r.step_rc[0] == -ENODATA && r.step_rc[1] == 0 && r.s2.iterations == 0,
	      "step 1's error: %d", rc);
	CHECK(r.f1.n_params == 0, "no FIM after step 1 failed");
	/* weighted without any variance: the steps diverge (status, not error),
	 * and the weighted FIM cannot whiten: its error, after both steps */
	struct ra_two_step_opts o;
	ra_two_step_opts_default(&o);
	o.calib.weighted = true;
	rc = ra_two_step(c, N, &o, &r);
	CHECK(rc == -EINVAL && r.step_rc[0] == 0 && r.step_rc[1] == 0 && r.fim_rc[0] == -EINVAL,
	      "the FIM's error: %d (steps %d %d)", rc, r.step_rc[0], r.step_rc[1]);
	CHECK(r.s1.status == RA_LM_DIVERGED, "step 1 diverged (%s)", ra_lm_status_name(r.s1.status));
}

/* Noise-free positions, then noise of its own per draw: the geometry fixed
 * as a Monte Carlo over one design needs. */
static void noisy_copy(const struct ra_corr *clean, struct ra_corr *c, size_t n, double rs, double az_deg,
		       double rcs, struct ra_rng *rng)
{
	for (size_t i = 0; i < n; i++) {
		c[i] = clean[i];
		c[i].range_m += rs * ra_rng_normal(rng);
		c[i].azimuth_rad += az_deg * RA_DEG * ra_rng_normal(rng);
		c[i].rcs_dbsm += rcs * ra_rng_normal(rng);
	}
}

/* #15: an unweighted step's σ under unequal range and azimuth noise. The
 * CRLB assumes an isotropic σ (its angle σ were 1.5× too small); the
 * sandwich with the noise estimated per component matches the spread of
 * 300 draws within ±15% (Monte Carlo's own error on a σ: ~4%). */
static void test_sandwich_montecarlo(void)
{
	enum { D = 300, M = 100 };
	struct ra_corr clean[M], c[M];
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	ra_rng_seed(&rng, 11);
	sim_generate(&so, &rng, clean, M);
	struct ra_two_step_opts o;
	ra_two_step_opts_default(&o);
	double sum[6] = {0}, sum2[6] = {0}, sw[6] = {0}, crlb[6] = {0};
	unsigned used = 0;
	for (unsigned d = 0; d < D; d++) {
		struct ra_two_step_result r;
		noisy_copy(clean, c, M, 0.01, 0.5, 0.5, &rng);
		if (ra_two_step(c, M, &o, &r) || r.s1.status != RA_LM_CONVERGED)
			continue;
		used++;
		for (int k = 0; k < 6; k++) {
			double v = r.s1.calib[k] - so.truth[k];
			sum[k] += v;
			sum2[k] += v * v;
			sw[k] += r.sigma_1[k] * r.sigma_1[k];
			crlb[k] += r.f1.crlb_sigma[k] * r.f1.crlb_sigma[k];
		}
		CHECK(r.cov1 == RA_COV_SANDWICH && r.sw_rc[0] == 0 && r.sw1.estimated[0] && r.sw1.estimated[1],
		      "draw %u: the sandwich from estimated noise", d);
	}
	CHECK(used >= 290, "%u of %d draws converged", used, D);
	for (int k = 0; k < 6; k++) {
		double mean = sum[k] / used, var = sum2[k] / used - mean * mean;
		double ratio_sw = sqrt(var / (sw[k] / used)), ratio_crlb = sqrt(var / (crlb[k] / used));
		printf("sandwich MC %-8s spread/sandwich sigma %.3f, spread/CRLB sigma %.3f\n", ra_calib_name(k), ratio_sw,
		       ratio_crlb);
		CHECK(ratio_sw > 0.85 && ratio_sw < 1.15, "%s: MC spread over the sandwich sigma %.3f", ra_calib_name(k),
		      ratio_sw);
	}
}

/* A weighted fit's χ² with the stated noise right, and far off; the
 * chi-square tail itself against table values. */
static void test_goodness_of_fit(void)
{
	CHECK_NEAR(ra_chi2_sf(3.841458820694124, 1), 0.05, 1e-12, "chi2(1) 95%");
	CHECK_NEAR(ra_chi2_sf(18.307038053275146, 10), 0.05, 1e-12, "chi2(10) 95%");
	CHECK_NEAR(ra_chi2_sf(2.0, 2), exp(-1.0), 1e-14, "chi2(2) = exp(-x/2)");
	CHECK_NEAR(ra_chi2_sf(400.0, 333), 0.00689, 1e-4, "chi2(333) tail");
	CHECK(ra_chi2_sf(0, 5) == 1.0 && ra_chi2_sf(1e6, 5) == 0.0 && isnan(ra_chi2_sf(1, 0)), "chi2 tail's ends");

	struct ra_corr c[N];
	struct ra_two_step_opts o;
	struct ra_two_step_result r;
	data(c, N, true, false, 21);
	ra_two_step_opts_default(&o);
	o.calib.weighted = true;
	CHECK(ra_two_step(c, N, &o, &r) == 0, "weighted runs");
	CHECK(r.s1.dof == 2 * N - 6 && r.s2.dof == N - 5, "dof %g %g", r.s1.dof, r.s2.dof);
	CHECK(r.s1.chi2 == 2 * r.s1.cost && r.s1.p_value > 1e-3 && !r.s1.poor_fit && !r.s2.poor_fit,
	      "stated noise right: chi2 %g p %g, %g p %g", r.s1.chi2, r.s1.p_value, r.s2.chi2, r.s2.p_value);
	CHECK(r.cov1 == RA_COV_CRLB && !memcmp(r.sigma_1, r.f1.crlb_sigma, sizeof r.sigma_1), "weighted: the CRLB");
	/* unweighted: tested against the stated noise, not at all without one */
	o.calib.weighted = false;
	CHECK(ra_two_step(c, N, &o, &r) == 0 && isfinite(r.s1.chi2) && !r.s1.poor_fit, "unweighted, variances stated");
	struct ra_corr bare[N];
	data(bare, N, false, false, 21);
	CHECK(ra_two_step(bare, N, &o, &r) == 0 && isnan(r.s1.chi2) && !r.s1.poor_fit, "no stated noise: not tested");
	/* noise 10× the stated: poor */
	for (int i = 0; i < N; i++) {
		c[i].range_var /= 100;
		c[i].azimuth_var /= 100;
	}
	o.calib.weighted = true;
	CHECK(ra_two_step(c, N, &o, &r) == 0 && r.s1.poor_fit && r.s1.status == RA_LM_CONVERGED,
	      "noise beyond the stated: poor fit (chi2 %g, p %g), the LM still converged", r.s1.chi2, r.s1.p_value);
	/* twice the stated (chi2/dof ~4): poor since the rests' variances are
	 * honest (the limit was 10 while they were 2-5x too small); 1.3x is not */
	struct ra_corr c2[N];
	const double scale[2] = {4.0, 1.7};
	for (int k = 0; k < 2; k++) {
		data(c2, N, true, false, 21);
		for (int i = 0; i < N; i++) {
			c2[i].range_var /= scale[k];
			c2[i].azimuth_var /= scale[k];
		}
		CHECK(ra_two_step(c2, N, &o, &r) == 0 && r.s1.poor_fit == (k == 0),
		      "noise %.1fx the stated: chi2/dof %.2f, p %g, poor fit %d", sqrt(scale[k]), r.s1.chi2 / r.s1.dof,
		      r.s1.p_value, r.s1.poor_fit);
	}
}

/* #15's reproducer: truth θz −90°, start θz +90°, weighted with the range
 * offset. One start ends in a wrong minimum that is now a poor fit; four
 * starts find the truth, and say which one won. */
static void test_poor_fit_and_starts(void)
{
	enum { M = 170 };
	static struct ra_corr c[M];
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.truth[RA_TZ] = -90 * RA_DEG;
	so.truth[RA_DR] = 0.1;
	so.range_sigma = 0.02;
	so.az_sigma_deg = 0.3;
	so.rcs_sigma = 0.5;
	so.set_variances = true;
	ra_rng_seed(&rng, 5);
	sim_generate(&so, &rng, c, M);
	struct ra_two_step_opts o;
	struct ra_two_step_result r;
	ra_two_step_opts_default(&o);
	o.calib.weighted = true;
	o.calib.range_offset = true;
	o.init[RA_TZ] = 90 * RA_DEG;
	o.multi_start = false;
	ra_two_step(c, M, &o, &r);
	CHECK(r.s1.poor_fit && r.starts == 1, "one start: poor fit (%s, chi2 %g for %g)", ra_lm_status_name(r.s1.status),
	      r.s1.chi2, r.s1.dof);
	o.multi_start = true;
	CHECK(ra_two_step(c, M, &o, &r) == 0, "four starts run");
	CHECK(r.starts == 4 && r.start != 0 && !r.s1.poor_fit && r.s1.status == RA_LM_CONVERGED,
	      "four starts: %u tried, %u won, %s", r.starts, r.start, ra_lm_status_name(r.s1.status));
	CHECK_NEAR(r.s1.calib[RA_TZ], so.truth[RA_TZ], 0.5 * RA_DEG, "theta_z found");
	CHECK_NEAR(r.s1.calib[RA_DR], 0.1, 0.02, "range offset found");
	/* a start that converges and fits: the only one tried */
	o.init[RA_TZ] = -88 * RA_DEG;
	CHECK(ra_two_step(c, M, &o, &r) == 0 && r.starts == 1 && r.start == 0, "good start: %u tried", r.starts);
}

/* #15: one 3 m outlier among 100 points; the outlier test names it and
 * the fit is as without it, and clean data is left bit for bit. */
static void test_outlier(void)
{
	enum { M = 100 };
	struct ra_corr c[M], bad[M];
	uint32_t mult[M];
	data(c, M, false, false, 31);
	memcpy(bad, c, sizeof c);
	bad[37].range_m += 3.0;
	for (int weighted = 0; weighted < 2; weighted++) {
		struct ra_two_step_opts o;
		struct ra_two_step_result ref, plain, rob, clean_rob;
		ra_two_step_opts_default(&o);
		o.calib.weighted = weighted;
		o.calib.noise.range_sigma = weighted ? 0.03 : 0.0;
		o.calib.noise.azimuth_sigma = weighted ? 0.4 * RA_DEG : 0.0;
		o.calib.noise.rcs_sigma = 0.6;
		/* the fit without the outlier's row: as the reference */
		struct ra_corr drop[M - 1];
		memcpy(drop, c, 37 * sizeof *c);
		memcpy(drop + 37, c + 38, (M - 38) * sizeof *c);
		ra_two_step(drop, M - 1, &o, &ref);
		ra_two_step(bad, M, &o, &plain);
		o.reject_outliers = true;
		o.mult = mult;
		CHECK(ra_two_step(bad, M, &o, &rob) == 0, "robust runs");
		printf("outlier (%s): p_y shift %.4f m (%.1f sigma), theta_z %.3f deg without the test; %zu rejected, "
		       "shift %.2g m, %.2g deg with it\n", weighted ? "weighted" : "unweighted",
		       plain.s1.calib[RA_PY] - ref.s1.calib[RA_PY],
		       (plain.s1.calib[RA_PY] - ref.s1.calib[RA_PY]) / ref.sigma_1[RA_PY],
		       (plain.s1.calib[RA_TZ] - ref.s1.calib[RA_TZ]) / RA_DEG, rob.n_rejected,
		       rob.s1.calib[RA_PY] - ref.s1.calib[RA_PY], (rob.s1.calib[RA_TZ] - ref.s1.calib[RA_TZ]) / RA_DEG);
		CHECK(fabs(plain.s1.calib[RA_PY] - ref.s1.calib[RA_PY]) > 3 * ref.sigma_1[RA_PY],
		      "the outlier moves p_y without the test");
		CHECK(rob.n_rejected == 1 && rob.rejected[0] == 37 && mult[37] == 0, "row 37 named (%zu rejected, first %zu)",
		      rob.n_rejected, rob.n_rejected ? rob.rejected[0] : 0);
		for (int k = 0; k < RA_NCALIB; k++)
			CHECK_NEAR(rob.calib[k], ref.calib[k], 1e-6, "as without the row");
		CHECK(rob.s1.n_used == M - 1 && rob.s2.n_used == M - 1, "both steps without it");
		/* clean data: nothing rejected, the same answer bit for bit */
		ra_two_step(c, M, &o, &clean_rob);
		o.reject_outliers = false;
		ra_two_step(c, M, &o, &plain);
		CHECK(clean_rob.n_rejected == 0 && !memcmp(clean_rob.calib, plain.calib, sizeof plain.calib) &&
		      same_fim(&clean_rob.f1, &plain.f1), "clean data: nothing rejected, the same fit");
	}
}

int main(void)
{
	test_solve_policies();
	test_check_policy();
	test_options();
	test_errors();
	test_sandwich_montecarlo();
	test_goodness_of_fit();
	test_poor_fit_and_starts();
	test_outlier();
	return t_finish();
}
