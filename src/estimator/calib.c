/* SPDX-License-Identifier: Apache-2.0 */
/* The two calibration steps and the baselines, each an LM over one model. */
#include "radalign/calib.h"
#include "radalign/rotation.h"
#include "estimator/calib_priv.h"
#include "estimator/model_priv.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

static const char *const calib_names[RA_NCALIB] = {
	"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x", "range_offset"};
static const char *const step2_names[RA_NSTEP2] = {"p_z", "theta_y", "theta_x", "c0", "c2"};

const char *ra_calib_name(unsigned i) { return i < RA_NCALIB ? calib_names[i] : "?"; }
const char *ra_step2_name(unsigned i) { return i < RA_NSTEP2 ? step2_names[i] : "?"; }

double ra_reflector_rcs_dbsm(double edge_m, double frequency_hz)
{
	double lambda = 299792458.0 / frequency_hz;
	double l2 = edge_m * edge_m;
	return 10.0 * log10(M_PI * l2 * l2 / (3.0 * lambda * lambda));
}

double ra_curve_c2_init(double vfov_deg)
{
	double edge = 0.5 * vfov_deg;
	return -3.0 / (edge * edge);
}

void ra_calib_options_default(struct ra_calib_options *o)
{
	memset(o, 0, sizeof *o);
	o->noise.range_sigma = 0.0;
	o->noise.azimuth_sigma = 0.0;
	o->noise.rcs_sigma = 0.0;
	o->c0_init = ra_reflector_rcs_dbsm(0.32, 24e9);
	o->c2_init = ra_curve_c2_init(12.0);
	ra_lm_options_default(&o->lm);
}

/* The angles as a reader expects them (θz, θx in (−180°, 180°], θy in
 * [−90°, 90°]): the same rotation, only written canonically (a fit that
 * started far off can end at θy 537°). A model that holds θz fixed (step 2
 * keeps step 1's) only has its free angles wrapped, since turning to the
 * other branch would move θz; ra_final_calibration makes the combination
 * canonical. Angles already canonical are left bit for bit. */
static void canonical_angles(const struct ra_model *m, double *calib)
{
	bool is_free[RA_NFULL] = {0};
	for (unsigned i = 0; i < m->n_free; i++)
		is_free[m->map[i]] = true;
	if (is_free[RA_TZ] && is_free[RA_TY] && is_free[RA_TX]) {
		ra_euler_canonical(calib + RA_TZ);
		return;
	}
	for (unsigned k = RA_TZ; k <= RA_TX; k++)
		if (is_free[k])
			calib[k] = ra_angle_wrap(calib[k]);
}

/* ln Γ(a) without lgamma's global signgam, which two checks on two threads
 * (the daemon's solver and a test's) would both write: a data race under
 * ThreadSanitizer. a > 0 here, so the sign is not needed. */
static double log_gamma(double a)
{
	int sign;
	return lgamma_r(a, &sign);
}

/* The regularized incomplete gamma for the χ² tail: the series of
 * P(a, x) for x < a + 1, the continued fraction of Q(a, x) (modified
 * Lentz) beyond, each to 1e-15 relative. */
static double gamma_p_series(double a, double x)
{
	double term = 1.0 / a, sum = term;
	for (int k = 1; k < 10000 && fabs(term) > 1e-16 * fabs(sum); k++) {
		term *= x / (a + k);
		sum += term;
	}
	return sum * exp(-x + a * log(x) - log_gamma(a));
}

static double gamma_q_fraction(double a, double x)
{
	const double tiny = 1e-300;
	double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
	for (int i = 1; i < 10000; i++) {
		double an = -i * (i - a);
		b += 2.0;
		d = an * d + b;
		d = fabs(d) < tiny ? tiny : d;
		c = b + an / c;
		c = fabs(c) < tiny ? tiny : c;
		d = 1.0 / d;
		double del = d * c;
		h *= del;
		if (fabs(del - 1.0) < 1e-15)
			break;
	}
	return exp(-x + a * log(x) - log_gamma(a)) * h;
}

double ra_chi2_sf(double x, double dof)
{
	if (!(dof > 0) || isnan(x))
		return NAN;
	if (x <= 0)
		return 1.0;
	if (isinf(x))
		return 0.0;
	double a = 0.5 * dof, h = 0.5 * x;
	return h < a + 1.0 ? 1.0 - gamma_p_series(a, h) : gamma_q_fraction(a, h);
}

/* Σ whitened residual² at m's estimate over the items mult leaves in: the
 * weighted cost, or for an unweighted fit its residual against the stated
 * noise (NaN when an item has none). */
static double stated_chi2(const struct ra_model *m, const struct ra_lm_summary *s, const uint32_t *mult,
			  bool per_item)
{
	if (m->weighted)
		return 2.0 * s->final_cost;
	struct ra_model w = *m;
	struct ra_lm_problem p;
	double x[RA_LM_MAX_PARAMS], cost;
	w.weighted = true;
	w.consts = NULL; /* filled unweighted: no whitening in it */
	ra_model_problem(&w, mult, &p);
	if (per_item)
		p.pass = NULL;
	ra_model_get_x(&w, x);
	return ra_lm_normal_equations(&p, x, NULL, NULL, &cost) ? NAN : 2.0 * cost;
}

/* The goodness-of-fit fields of a step's result (the two steps' models). */
static void fit_test(const struct ra_model *m, const struct ra_lm_summary *s, const uint32_t *mult, bool per_item,
		     struct ra_step_result *out)
{
	out->chi2 = out->dof = out->p_value = NAN;
	out->poor_fit = false;
	if (m->kind != RA_MODEL_POINT_CIRCLE && m->kind != RA_MODEL_RCS)
		return;
	double dof = (double)ra_model_resid_dim(m->kind) * (double)s->used_items - (double)m->n_free;
	double chi2 = stated_chi2(m, s, mult, per_item);
	if (!(dof > 0) || !isfinite(chi2))
		return;
	out->chi2 = chi2;
	out->dof = dof;
	out->p_value = ra_chi2_sf(chi2, dof);
	out->poor_fit = out->p_value < RA_POOR_FIT_P && chi2 / dof > RA_POOR_FIT_RATIO;
}

/* Fill the result from a finished LM run over model m. */
static void finish(const struct ra_model *m, const struct ra_lm_summary *s,
		   const uint32_t *mult, bool per_item, struct ra_step_result *out)
{
	out->status = s->status;
	out->stop = s->stop;
	out->iterations = s->iterations;
	out->n_params = m->n_free;
	memcpy(out->calib, m->full, sizeof out->calib);
	canonical_angles(m, out->calib);
	out->curve[0] = m->full[RA_FULL_C0];
	out->curve[1] = m->full[RA_FULL_C2];
	out->curve[2] = m->full[RA_FULL_CPHI];
	out->curve[3] = m->full[RA_FULL_C4];
	out->azimuth_scale = m->full[RA_FULL_KPHI];
	out->cost = s->final_cost;
	out->n_used = s->used_items;

	/* RMS of the plain (unwhitened) residual, in the model's own unit */
	double sum = 0.0;
	size_t cnt = 0;
	for (size_t i = 0; i < m->n; i++) {
		uint32_t w = mult ? mult[i] : 1;
		if (!w)
			continue;
		const struct ra_corr *c = &m->corr[i];
		double e;
		if (m->kind == RA_MODEL_RCS) {
			double xr[3];
			ra_transform_point_rot(&m->rot, m->full, c->x, xr);
			double psi = ra_elevation_deg(xr);
			double phi = c->azimuth_rad * (180.0 / M_PI), q = psi / RA_C4_REF_DEG;
			e = c->rcs_dbsm - (m->full[RA_FULL_C2] * psi * psi + m->full[RA_FULL_C0] +
					   m->full[RA_FULL_CPHI] * phi * phi + m->full[RA_FULL_C4] * (q * q * q * q));
		} else if (m->full[RA_FULL_KPHI] != 0.0) { /* the azimuth under k_φ, as the model has it */
			double az = c->azimuth_rad / (1.0 + m->full[RA_FULL_KPHI]);
			e = ra_model_reprojection_error(&m->rot, m->full, c, cos(az), sin(az));
		} else if (m->consts) {
			e = ra_model_reprojection_error(&m->rot, m->full, c, m->consts[i].cs, m->consts[i].sn);
		} else {
			e = ra_reprojection_error(&m->rot, m->full, c);
		}
		sum += w * e * e;
		cnt += w;
	}
	out->rms = cnt ? sqrt(sum / (double)cnt) : NAN;
	fit_test(m, s, mult, per_item, out);
}

/* The per-correspondence constants of one step's model in o->consts. */
static void fill_consts(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
			enum ra_model_kind kind, bool weighted)
{
	if (o->consts && !o->per_item && (kind == RA_MODEL_POINT_CIRCLE || kind == RA_MODEL_RCS))
		ra_corr_consts_fill(corr, n, kind, weighted, &o->noise, kind == RA_MODEL_RCS ? o->rcs_extra_var : NULL,
				    o->consts);
}

void ra_calib_consts_fill(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o)
{
	fill_consts(corr, n, o, RA_MODEL_POINT_CIRCLE, o->weighted);
	fill_consts(corr, n, o, RA_MODEL_RCS, o->weighted);
}

/* One LM over model kind, o->consts filled for it when given. */
static int run(enum ra_model_kind kind, const struct ra_corr *corr, size_t n,
	       const uint32_t *mult, const struct ra_calib_options *o, bool weighted,
	       const double *full, const unsigned *free_idx, unsigned n_free,
	       struct ra_step_result *out)
{
	struct ra_model m;
	struct ra_lm_problem p;
	struct ra_lm_summary s;
	double x[RA_LM_MAX_PARAMS];
	int rc = ra_model_init(&m, kind, corr, n, full, free_idx, n_free);
	if (rc)
		return rc;
	m.weighted = weighted;
	m.noise = o->noise;
	if (kind == RA_MODEL_RCS)
		m.rcs_extra_var = o->rcs_extra_var;
	ra_model_problem(&m, mult, &p);
	if (o->per_item)
		p.pass = NULL;
	else if (kind == RA_MODEL_POINT_CIRCLE || kind == RA_MODEL_RCS)
		m.consts = o->consts;
	ra_model_get_x(&m, x);
	rc = ra_lm_solve(&p, &o->lm, x, &s);
	if (rc)
		return rc;
	ra_model_set_x(&m, x);
	finish(&m, &s, mult, o->per_item, out);
	return 0;
}

static size_t count_used(size_t n, const uint32_t *mult)
{
	size_t k = 0;
	for (size_t i = 0; i < n; i++)
		k += mult ? (mult[i] != 0) : 1;
	return k;
}

int ra_step1_solve(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const struct ra_calib_options *o, const double *init,
		   struct ra_step_result *out)
{
	if (corr && o && init && out)
		fill_consts(corr, n, o, RA_MODEL_POINT_CIRCLE, o->weighted);
	return ra_step1_solve_filled(corr, n, mult, o, init, out);
}

int ra_step1_solve_filled(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			  const struct ra_calib_options *o, const double *init, struct ra_step_result *out)
{
	unsigned free6[8];
	double full[RA_NFULL] = {0};
	if (!corr || !o || !init || !out)
		return -EINVAL;
	unsigned np = ra_model_pc_free(o->range_offset, o->azimuth_scale, free6);
	/* 2 residuals per distinct point: at least ceil(np/2) of them */
	if (2 * count_used(n, mult) < np)
		return -ENODATA;
	memcpy(full, init, sizeof(double) * RA_NCALIB);
	if (!o->range_offset)
		full[RA_DR] = init[RA_DR];
	full[RA_FULL_C0] = o->c0_init;
	full[RA_FULL_C2] = o->c2_init;
	return run(RA_MODEL_POINT_CIRCLE, corr, n, mult, o, o->weighted, full, free6, np, out);
}

int ra_step2_solve(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const struct ra_calib_options *o, const struct ra_step_result *step1,
		   struct ra_step_result *out)
{
	if (corr && o && step1 && out)
		fill_consts(corr, n, o, RA_MODEL_RCS, o->weighted);
	return ra_step2_solve_filled(corr, n, mult, o, step1, out);
}

int ra_step2_solve_filled(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			  const struct ra_calib_options *o, const struct ra_step_result *step1,
			  struct ra_step_result *out)
{
	unsigned idx[RA_NSTEP2 + 2];
	double full[RA_NFULL];
	if (!corr || !o || !step1 || !out)
		return -EINVAL;
	unsigned np = ra_model_rcs_free(o->rcs_azimuth, o->rcs_psi4, idx);
	if (count_used(n, mult) < (size_t)np)
		return -ENODATA;
	memcpy(full, step1->calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = o->c0_init;
	full[RA_FULL_C2] = o->c2_init;
	full[RA_FULL_CPHI] = 0.0;
	full[RA_FULL_C4] = 0.0;
	return run(RA_MODEL_RCS, corr, n, mult, o, o->weighted, full, idx, np, out);
}

int ra_baseline_2d(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
		   const double *init, struct ra_step_result *out)
{
	static const unsigned free3[] = {RA_PX, RA_PY, RA_TZ};
	double full[RA_NFULL] = {0};
	if (!corr || !o || !init || !out)
		return -EINVAL;
	if (n < 2)
		return -ENODATA;
	memcpy(full, init, sizeof(double) * RA_NCALIB);
	return run(RA_MODEL_PLANAR, corr, n, NULL, o, o->weighted, full, free3, 3, out);
}

int ra_baseline_man(const struct ra_corr *corr, size_t n, double rcs_threshold,
		    const struct ra_calib_options *o, const double *init,
		    uint32_t *sel, struct ra_step_result *out)
{
	static const unsigned free6[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX};
	double full[RA_NFULL] = {0};
	if (!corr || !o || !init || !sel || !out)
		return -EINVAL;
	/* the selection is a 0/1 multiplicity, so the data is not copied */
	size_t k = 0;
	for (size_t i = 0; i < n; i++) {
		sel[i] = corr[i].rcs_dbsm >= rcs_threshold;
		k += sel[i];
	}
	if (k < 3)
		return -ENODATA;
	memcpy(full, init, sizeof(double) * RA_NCALIB);
	full[RA_DR] = 0.0;
	return run(RA_MODEL_POINT_POINT, corr, n, sel, o, false, full, free6, 6, out);
}

double ra_outlier_threshold(size_t m)
{
	return 2.0 * log((double)(m ? m : 1) / RA_OUTLIER_ALPHA);
}

/* |r|² of every item left in at the model's estimate: the largest, where,
 * and the sum. -errno when an item cannot be evaluated. */
static int largest_residual(const struct ra_model *m, const uint32_t *mult, size_t *idx, double *smax, double *sum,
			    size_t *used)
{
	struct ra_lm_problem p;
	double x[RA_LM_MAX_PARAMS], r[RA_LM_MAX_RESID];
	ra_model_problem((struct ra_model *)m, mult, &p);
	ra_model_get_x(m, x);
	*smax = -1.0;
	*sum = 0.0;
	*used = 0;
	for (size_t i = 0; i < m->n; i++) {
		if (mult && !mult[i])
			continue;
		int rc = p.eval(m, i, x, r, NULL);
		if (rc)
			return rc;
		double w = mult ? mult[i] : 1.0, e = r[0] * r[0] + r[1] * r[1];
		*sum += w * e;
		*used += mult ? mult[i] : 1;
		if (e > *smax) {
			*smax = e;
			*idx = i;
		}
	}
	return 0;
}

int ra_step1_worst_item(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			const struct ra_calib_options *o, const struct ra_step_result *res, size_t *idx, double *t)
{
	unsigned free6[8];
	double full[RA_NFULL], smax, sum;
	size_t used;
	struct ra_model m;
	if (!corr || !o || !res || !idx || !t)
		return -EINVAL;
	memcpy(full, res->calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = res->curve[0];
	full[RA_FULL_C2] = res->curve[1];
	full[RA_FULL_CPHI] = full[RA_FULL_C4] = 0.0; /* not step 1's */
	full[RA_FULL_KPHI] = o->azimuth_scale ? res->azimuth_scale : 0.0;
	unsigned np = ra_model_pc_free(o->range_offset, o->azimuth_scale, free6);
	int rc = ra_model_init(&m, RA_MODEL_POINT_CIRCLE, corr, n, full, free6, np);
	if (rc)
		return rc;
	m.noise = o->noise;
	/* whitened by the stated noise where there is one: the fit's own
	 * variance factor can only widen it (variances stated too small must
	 * not make ordinary rows outliers) */
	m.weighted = true;
	bool whitened = largest_residual(&m, mult, idx, &smax, &sum, &used) == 0;
	if (!whitened) {
		m.weighted = false;
		if ((rc = largest_residual(&m, mult, idx, &smax, &sum, &used)))
			return rc;
	}
	double dof = 2.0 * (double)used - np - 2.0; /* without the item */
	if (!(dof >= 2.0) || smax < 0)
		return -ENODATA;
	double v = (sum - smax) / dof;
	if (whitened)
		v = fmax(v, 1.0);
	*t = v > 0 ? smax / v : INFINITY;
	return 0;
}
