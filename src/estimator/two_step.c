/* SPDX-License-Identifier: Apache-2.0 */
/* The one two-step pipeline: see two_step.h. */
#include "radalign/two_step.h"
#include "radalign/bootstrap.h"
#include "radalign/rotation.h"
#include "util/units.h"

#include <errno.h>
#include <math.h>
#include <string.h>

void ra_two_step_opts_default(struct ra_two_step_opts *o)
{
	memset(o, 0, sizeof *o);
	ra_calib_options_default(&o->calib);
	o->fim = true;
	o->multi_start = true;
}

const char *ra_cov_kind_name(enum ra_cov_kind k)
{
	return k == RA_COV_SANDWICH ? "sandwich" : "crlb";
}

/* Whether candidate a is a better step-1 fit than b: converged first, then
 * a fit the χ² test does not reject, then the lower cost. */
static bool better_fit(const struct ra_step_result *a, const struct ra_step_result *b)
{
	bool ca = a->status == RA_LM_CONVERGED, cb = b->status == RA_LM_CONVERGED;
	if (ca != cb)
		return ca;
	if (a->poor_fit != b->poor_fit)
		return !a->poor_fit;
	return a->cost < b->cost;
}

/* Step 1 from the caller's start and, when that one did not converge or
 * fits poorly, from the other three θz quadrants: a rough calibration far
 * off in yaw ends in a wrong minimum (the point–circle residual has one
 * per half-turn), never in the right one. */
static int step1_starts(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
			struct ra_two_step_result *r)
{
	int rc = ra_step1_solve(corr, n, NULL, &o->calib, o->init, &r->s1);
	r->starts = 1;
	r->start = 0;
	r->start_tz = o->init[RA_TZ];
	if (rc || !o->multi_start || (r->s1.status == RA_LM_CONVERGED && !r->s1.poor_fit))
		return rc;
	for (unsigned k = 1; k < RA_TWO_STEP_STARTS; k++) {
		double init[RA_NCALIB];
		struct ra_step_result c;
		memcpy(init, o->init, sizeof init);
		init[RA_TZ] = ra_angle_wrap(o->init[RA_TZ] + k * (M_PI / 2));
		if (ra_step1_solve(corr, n, NULL, &o->calib, init, &c))
			continue;
		r->starts++;
		if (better_fit(&c, &r->s1)) {
			r->s1 = c;
			r->start = k;
			r->start_tz = init[RA_TZ];
		}
	}
	return 0;
}

/* The outlier test of step 1 (see two_step.h): the worst row beyond the
 * threshold out, step 1 again from where it was, until none is beyond it.
 * o->mult ends 0 at the rows left out. */
static void reject_rows(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
			struct ra_two_step_result *r)
{
	if (!o->reject_outliers || !o->mult)
		return;
	for (size_t i = 0; i < n; i++)
		o->mult[i] = 1;
	size_t cap = n / 10 < RA_TWO_STEP_MAX_REJECTED ? n / 10 : RA_TWO_STEP_MAX_REJECTED;
	while (r->n_rejected < cap) {
		size_t idx;
		double t;
		struct ra_step_result c;
		if (ra_step1_worst_item(corr, n, o->mult, &o->calib, &r->s1, &idx, &t) ||
		    !(t > ra_outlier_threshold(n - r->n_rejected)))
			return;
		o->mult[idx] = 0;
		if (ra_step1_solve(corr, n, o->mult, &o->calib, r->s1.calib, &c)) {
			o->mult[idx] = 1;
			return;
		}
		r->rejected[r->n_rejected] = idx;
		r->rejected_t[r->n_rejected++] = t;
		r->s1 = c;
	}
}

/* Residual σ of an unweighted fit with m residuals and np parameters, and
 * the σ its FIM is scaled by. */
static double residual_sigma(double cost, double m, unsigned np, double *fim_sigma)
{
	double dof = m - np;
	double s = dof > 0 ? sqrt(2.0 * cost / dof) : NAN;
	*fim_sigma = s > 0 ? s : 1e-12; /* a perfect fit: information is unbounded */
	return s;
}

/* The FIM and the verdict of one step at full (calibration, c0, c2). */
static int step_fim(const struct ra_corr *corr, size_t n, const uint32_t *mult, const struct ra_two_step_opts *o,
		    int step, bool weighted, const struct ra_step_result *s, const double *full, struct ra_fim *f,
		    double *sigma, unsigned not_judged, enum ra_ident *id, char *msg)
{
	struct ra_fim_options fo;
	ra_fim_options_default(&fo);
	fo.step = step;
	fo.range_offset = o->calib.range_offset;
	fo.azimuth_scale = step == 1 && o->calib.azimuth_scale;
	fo.rcs_azimuth = step == 2 && o->calib.rcs_azimuth;
	fo.rcs_psi4 = step == 2 && o->calib.rcs_psi4;
	fo.rcs_extra_var = step == 2 ? o->calib.rcs_extra_var : NULL;
	fo.weighted = weighted;
	fo.noise = o->calib.noise;
	*sigma = NAN;
	if (!weighted)
		*sigma = step == 1 ? residual_sigma(s->cost, 2.0 * (double)s->n_used,
						    6 + o->calib.range_offset + o->calib.azimuth_scale, &fo.sigma)
				   : residual_sigma(s->cost, (double)s->n_used,
						    RA_NSTEP2 + fo.rcs_azimuth + fo.rcs_psi4, &fo.sigma);
	int rc = ra_fim_compute(corr, n, mult, full, &fo, f);
	struct ra_ident_limits lim;
	ra_ident_limits_default(&lim);
	if (o->ident_limits)
		lim = *o->ident_limits;
	lim.not_judged |= not_judged;
	*id = ra_ident_verdict(f, corr, n, full, &lim, msg, RA_TWO_STEP_MSG_LEN);
	return rc;
}

/* The covariance a step's σ come from: the CRLB of a weighted step, the
 * sandwich of an unweighted one (its σ infinite when it failed). */
static void step_cov(const struct ra_corr *corr, size_t n, const uint32_t *mult, const struct ra_two_step_opts *o,
		     int step, bool weighted, const double *full, const struct ra_fim *f, enum ra_cov_kind *kind,
		     struct ra_sandwich *sw, int *rc, double *sigma)
{
	*kind = weighted ? RA_COV_CRLB : RA_COV_SANDWICH;
	if (weighted) {
		memcpy(sigma, f->crlb_sigma, sizeof f->crlb_sigma);
		return;
	}
	struct ra_fim_options fo;
	ra_fim_options_default(&fo);
	fo.step = step;
	fo.range_offset = o->calib.range_offset;
	fo.azimuth_scale = step == 1 && o->calib.azimuth_scale;
	fo.rcs_azimuth = step == 2 && o->calib.rcs_azimuth;
	fo.rcs_psi4 = step == 2 && o->calib.rcs_psi4;
	fo.noise = o->calib.noise;
	*rc = ra_sandwich_compute(corr, n, mult, full, &fo, sw);
	memcpy(sigma, sw->sigma, sizeof sw->sigma);
}

/* Both FIMs: step 1's whenever step 1 ran, step 2's when step 2 did. */
static void both_fims(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
		      struct ra_two_step_result *r)
{
	double full[RA_NFULL];
	/* the point–circle model does not see c0, c2: step 1's FIM is the same
	 * at either curve; the start is what exists when step 2 failed */
	memcpy(full, r->s1.calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = r->step_rc[1] ? o->calib.c0_init : r->s2.curve[0];
	full[RA_FULL_C2] = r->step_rc[1] ? o->calib.c2_init : r->s2.curve[1];
	full[RA_FULL_CPHI] = r->step_rc[1] ? 0.0 : r->s2.curve[2];
	full[RA_FULL_C4] = r->step_rc[1] ? 0.0 : r->s2.curve[3];
	full[RA_FULL_KPHI] = r->s1.azimuth_scale;
	const uint32_t *mult = r->n_rejected ? o->mult : NULL;
	/* step 1's p_z, θy, θx are held to the limits only when step 2 did not
	 * refine them: otherwise their σ are step 2's, judged there */
	unsigned refined = r->step_rc[1] ? 0 : (1u << RA_PZ) | (1u << RA_TY) | (1u << RA_TX);
	r->fim_rc[0] = step_fim(corr, n, mult, o, 1, o->calib.weighted, &r->s1, full, &r->f1, &r->sigma1, refined,
				&r->id1, r->msg1);
	step_cov(corr, n, mult, o, 1, o->calib.weighted, full, &r->f1, &r->cov1, &r->sw1, &r->sw_rc[0], r->sigma_1);
	if (r->step_rc[1])
		return;
	memcpy(full, r->s2.calib, sizeof(double) * RA_NCALIB);
	r->fim_rc[1] = step_fim(corr, n, mult, o, 2, r->step2_weighted, &r->s2, full, &r->f2, &r->sigma2, 0, &r->id2,
				r->msg2);
	step_cov(corr, n, mult, o, 2, r->step2_weighted, full, &r->f2, &r->cov2, &r->sw2, &r->sw_rc[1], r->sigma_2);
}

/* Step 1 with Δr free from where it is (o->range_select), kept when the
 * likelihood-ratio test rejects Δr = 0: both fits weighted, so 2·cost is
 * each one's χ², one parameter apart. */
static void select_range(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
			 struct ra_two_step_result *r)
{
	struct ra_calib_options o1 = o->calib;
	struct ra_step_result s;
	if (!o->range_select || o->calib.range_offset || !o->calib.weighted || r->s1.status != RA_LM_CONVERGED)
		return;
	o1.range_offset = true;
	if (ra_step1_solve(corr, n, r->n_rejected ? o->mult : NULL, &o1, r->s1.calib, &s) ||
	    s.status != RA_LM_CONVERGED)
		return;
	double d = 2.0 * (r->s1.cost - s.cost);
	r->range_lr_p = ra_chi2_sf(d > 0 ? d : 0.0, 1.0);
	if (r->range_lr_p < RA_RCS_SELECT_P) {
		r->s1 = s;
		r->range_offset = true;
	}
}

/* The likelihood-ratio test's p-value of a one-parameter extension whose
 * weighted fit costs `with` against `without`. */
static double lr_p(double without, double with)
{
	double d = 2.0 * (without - with);
	return ra_chi2_sf(d > 0 ? d : 0.0, 1.0);
}

/* Step 1 with k_φ free over step 1 as chosen (o->range_select), kept by
 * the same test; then Δr, when the data kept it, again beside k_φ. */
static void select_scale(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
			 struct ra_two_step_result *r)
{
	struct ra_calib_options o1 = o->calib;
	struct ra_step_result s, t;
	const uint32_t *mult = r->n_rejected ? o->mult : NULL;
	if (!o->range_select || o->calib.azimuth_scale || !o->calib.weighted || r->s1.status != RA_LM_CONVERGED)
		return;
	o1.range_offset = o->calib.range_offset || r->range_offset;
	o1.azimuth_scale = true;
	if (ra_step1_solve(corr, n, mult, &o1, r->s1.calib, &s) || s.status != RA_LM_CONVERGED)
		return;
	r->scale_lr_p = lr_p(r->s1.cost, s.cost);
	if (!(r->scale_lr_p < RA_RCS_SELECT_P))
		return;
	r->s1 = s;
	r->azimuth_scale = true;
	if (!r->range_offset)
		return;
	o1.range_offset = false;
	double init[RA_NCALIB];
	memcpy(init, s.calib, sizeof init);
	init[RA_DR] = 0.0;
	if (ra_step1_solve(corr, n, mult, &o1, init, &t) || t.status != RA_LM_CONVERGED)
		return;
	r->range_lr_p = lr_p(t.cost, s.cost);
	if (!(r->range_lr_p < RA_RCS_SELECT_P)) {
		r->s1 = t;
		r->range_offset = false;
	}
}

/* Step 2's plain RCS residual of item c at s, and the item's stated
 * variance *v. */
static double rcs_residual(const struct ra_corr *c, const struct ra_calib_options *o, const struct ra_step_result *s,
			   double *v)
{
	double xr[3];
	ra_transform_point(s->calib, c->x, xr);
	double psi = ra_elevation_deg(xr), phi = c->azimuth_rad * RA_RAD2DEG, q = psi / RA_C4_REF_DEG;
	*v = c->rcs_var > 0 ? c->rcs_var : o->noise.rcs_sigma * o->noise.rcs_sigma;
	return c->rcs_dbsm - (s->curve[1] * psi * psi + s->curve[0] + s->curve[2] * phi * phi + s->curve[3] * (q * q * q * q));
}

/* The k-th smallest of a[0..n) (a is reordered). */
static double kth(double *a, size_t n, size_t k)
{
	size_t lo = 0, hi = n - 1;
	while (lo < hi) {
		double p = a[(lo + hi) / 2];
		size_t i = lo, j = hi;
		while (i <= j) {
			while (a[i] < p)
				i++;
			while (a[j] > p)
				j--;
			if (i <= j) {
				double t = a[i];
				a[i] = a[j], a[j] = t;
				i++;
				if (j == 0)
					break;
				j--;
			}
		}
		if (k <= j)
			hi = j;
		else if (k >= i)
			lo = i;
		else
			break;
	}
	return a[k];
}

/* Median over the rests left in of e²/(v + τ²), in scratch u. */
static double median_u(const struct ra_corr *corr, size_t n, const uint32_t *mult, const struct ra_calib_options *o,
		       const struct ra_step_result *s, double tau2, double *u)
{
	size_t k = 0;
	for (size_t i = 0; i < n; i++) {
		double v, e;
		if (mult && !mult[i])
			continue;
		e = rcs_residual(&corr[i], o, s, &v);
		u[k++] = e * e / (v + tau2);
	}
	return k ? kth(u, k, k / 2) : NAN;
}

/* One round of the robust weights at s: τ² so that the median of e²/(v+τ²)
 * is χ²₁'s (0.4549), then each rest's added variance for its Cauchy weight. */
static double robust_round(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			   const struct ra_calib_options *o, const struct ra_step_result *s, double *extra)
{
	const double med = 0.454936423119573;
	double lo = 0.0, hi = 100.0, tau2 = 0.0;
	if (median_u(corr, n, mult, o, s, 0.0, extra) > med) {
		for (int it = 0; it < 60; it++) {
			tau2 = 0.5 * (lo + hi);
			if (median_u(corr, n, mult, o, s, tau2, extra) > med)
				lo = tau2;
			else
				hi = tau2;
		}
	}
	for (size_t i = 0; i < n; i++) {
		double v, e = rcs_residual(&corr[i], o, s, &v);
		double u = e * e / (v + tau2);
		extra[i] = mult && !mult[i] ? 0.0 : (v + tau2) * (1.0 + u / (RA_RCS_CAUCHY_C * RA_RCS_CAUCHY_C)) - v;
	}
	return tau2;
}

/* Step 2 again under robust weights (o2->rcs_extra_var set to extra), four
 * rounds from step 1; r->s2 ends the last fit. */
static void robust_step2(const struct ra_corr *corr, size_t n, const uint32_t *mult, struct ra_calib_options *o2,
			 double *extra, struct ra_two_step_result *r)
{
	for (int round = 0; round < 4; round++) {
		struct ra_step_result s;
		r->rcs_tau2 = robust_round(corr, n, mult, o2, &r->s2, extra);
		o2->rcs_extra_var = extra;
		if (ra_step2_solve(corr, n, mult, o2, &r->s1, &s) || s.status != RA_LM_CONVERGED)
			break;
		r->s2 = s;
	}
	r->rcs_robust = true;
	r->rcs_downweighted = 0;
	for (size_t i = 0; i < n; i++) {
		double v;
		rcs_residual(&corr[i], o2, &r->s2, &v);
		r->rcs_downweighted += (!mult || mult[i]) && extra[i] > v + 2 * r->rcs_tau2;
	}
}

/* The RCS curve by the data (o->rcs_select): step 2 again with c_φ free,
 * kept when the likelihood-ratio test rejects the paper's curve. Both
 * fits are weighted, so 2·cost is each one's χ²; the nested models differ
 * by one parameter. */
static void select_curve(const struct ra_corr *corr, size_t n, const uint32_t *mult, const struct ra_calib_options *o2,
			 struct ra_two_step_result *r)
{
	struct ra_calib_options oa = *o2;
	struct ra_step_result a;
	r->rcs_lr_chi2 = r->rcs_lr_p = r->rcs_aic[0] = r->rcs_aic[1] = NAN;
	if (!o2->weighted || r->step_rc[1] || r->s2.status != RA_LM_CONVERGED)
		return;
	oa.rcs_azimuth = true;
	if (ra_step2_solve(corr, n, mult, &oa, &r->s1, &a) || a.status != RA_LM_CONVERGED)
		return;
	double c0 = 2.0 * r->s2.cost, c1 = 2.0 * a.cost;
	r->rcs_aic[0] = c0 + 2.0 * RA_NSTEP2;
	r->rcs_aic[1] = c1 + 2.0 * (RA_NSTEP2 + 1);
	r->rcs_lr_chi2 = c0 - c1;
	r->rcs_lr_p = ra_chi2_sf(r->rcs_lr_chi2 > 0 ? r->rcs_lr_chi2 : 0.0, 1.0);
	if (r->rcs_lr_p < RA_RCS_SELECT_P) {
		r->s2 = a;
		r->rcs_azimuth = true;
	}
}

/* Whether the weighted step-2 FIM of fit a under options o has full rank. */
static bool step2_full_rank(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			    const struct ra_calib_options *o, const struct ra_step_result *a)
{
	struct ra_fim_options fo;
	struct ra_fim f;
	double full[RA_NFULL];
	ra_fim_options_default(&fo);
	fo.step = 2;
	fo.rcs_azimuth = o->rcs_azimuth;
	fo.rcs_psi4 = o->rcs_psi4;
	fo.rcs_extra_var = o->rcs_extra_var;
	fo.weighted = true;
	fo.noise = o->noise;
	memcpy(full, a->calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = a->curve[0];
	full[RA_FULL_C2] = a->curve[1];
	full[RA_FULL_CPHI] = a->curve[2];
	full[RA_FULL_C4] = a->curve[3];
	full[RA_FULL_KPHI] = 0.0; /* not step 2's */
	return ra_fim_compute(corr, n, mult, full, &fo, &f) == 0 && f.rank == f.n_params;
}

/* The quartic elevation term by the data, after c_φ's test: step 2 again
 * with c4 free over the curve chosen so far, kept when the same test
 * rejects c4 = 0 (the nested weighted fits one parameter apart), the fit
 * with it passes the χ² test (a curve the data still reject is not a
 * smoother pattern: with a floor's multipath c4 only narrowed σ, the error
 * unchanged, and the robust weights are what answers there) and its FIM
 * has full rank (over a narrow band of elevations c4 is not told from c2
 * and c0, and a term the data cannot resolve would leave no CRLB). */
static void select_psi4(const struct ra_corr *corr, size_t n, const uint32_t *mult, const struct ra_calib_options *o2,
			struct ra_two_step_result *r)
{
	struct ra_calib_options oq = *o2;
	struct ra_step_result a;
	if (!o2->weighted || r->step_rc[1] || r->s2.status != RA_LM_CONVERGED)
		return;
	oq.rcs_azimuth = r->rcs_azimuth;
	oq.rcs_psi4 = true;
	if (ra_step2_solve(corr, n, mult, &oq, &r->s1, &a) || a.status != RA_LM_CONVERGED)
		return;
	r->psi4_lr_chi2 = 2.0 * (r->s2.cost - a.cost);
	r->psi4_lr_p = ra_chi2_sf(r->psi4_lr_chi2 > 0 ? r->psi4_lr_chi2 : 0.0, 1.0);
	if (r->psi4_lr_p < RA_RCS_SELECT_P && !(a.p_value < RA_RCS_SELECT_P) && step2_full_rank(corr, n, mult, &oq, &a)) {
		r->s2 = a;
		r->rcs_psi4 = true;
	}
}

int ra_two_step(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o_in,
		struct ra_two_step_result *r)
{
	struct ra_two_step_opts def;
	if (!r)
		return -EINVAL;
	memset(r, 0, sizeof *r);
	r->sigma1 = r->sigma2 = NAN;
	r->rcs_lr_chi2 = r->rcs_lr_p = r->rcs_aic[0] = r->rcs_aic[1] = NAN;
	r->psi4_lr_chi2 = r->psi4_lr_p = NAN;
	r->range_lr_p = r->scale_lr_p = NAN;
	if (!corr || n == 0)
		return -EINVAL;
	if (!o_in)
		ra_two_step_opts_default(&def);
	const struct ra_two_step_opts *o = o_in ? o_in : &def;

	/* 1. step 1 from the caller's start (or the best of four), without
	 * the rows the outlier test rejects */
	r->step_rc[0] = step1_starts(corr, n, o, r);
	if (r->step_rc[0])
		return r->step_rc[0];
	reject_rows(corr, n, o, r);
	select_range(corr, n, o, r);
	select_scale(corr, n, o, r);
	/* 2. step 2 from step 1, weighted unless the caller knows no RCS variance */
	struct ra_calib_options o2 = o->calib;
	r->step2_weighted = o2.weighted = o->calib.weighted && !o->step2_unweighted;
	r->step_rc[1] = ra_step2_solve(corr, n, r->n_rejected ? o->mult : NULL, &o2, &r->s1, &r->s2);
	r->rcs_azimuth = o2.rcs_azimuth;
	r->rcs_psi4 = o2.rcs_psi4;
	const uint32_t *m2 = r->n_rejected ? o->mult : NULL;
	/* the curve first (a gain falling with azimuth is a model error, not
	 * scatter), then the weights if the chosen curve still fits worse than
	 * the stated variances allow */
	if (o->rcs_select && !o2.rcs_azimuth)
		select_curve(corr, n, m2, &o2, r);
	if (o->rcs_select && !o2.rcs_psi4)
		select_psi4(corr, n, m2, &o2, r);
	o2.rcs_azimuth = r->rcs_azimuth;
	o2.rcs_psi4 = r->rcs_psi4;
	if (o->rcs_select && o->rcs_extra && o2.weighted && !r->step_rc[1] && r->s2.status == RA_LM_CONVERGED &&
	    r->s2.p_value < RA_RCS_SELECT_P)
		robust_step2(corr, n, m2, &o2, o->rcs_extra, r);
	bool converged = r->s1.status == RA_LM_CONVERGED && !r->step_rc[1] && r->s2.status == RA_LM_CONVERGED;
	if (o->require_convergence && !converged)
		return r->step_rc[1] ? r->step_rc[1] : -EDOM;
	/* 3. the final calibration */
	ra_final_calibration(&r->s1, r->step_rc[1] ? NULL : &r->s2, r->calib);
	/* 4. the information of each step and what it says, of the model fitted */
	struct ra_two_step_opts of = *o;
	of.calib.rcs_azimuth = r->rcs_azimuth;
	of.calib.rcs_psi4 = r->rcs_psi4;
	of.calib.rcs_extra_var = o2.rcs_extra_var;
	of.calib.range_offset = o->calib.range_offset || r->range_offset;
	of.calib.azimuth_scale = o->calib.azimuth_scale || r->azimuth_scale;
	if (o->fim)
		both_fims(corr, n, &of, r);
	if (r->step_rc[1])
		return r->step_rc[1];
	return r->fim_rc[0] ? r->fim_rc[0] : r->fim_rc[1];
}
