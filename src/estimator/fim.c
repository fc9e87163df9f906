/* SPDX-License-Identifier: Apache-2.0 */
/* Fisher information from the models' analytic Jacobians: F = Σ Jᵢᵀ Q⁻¹ Jᵢ.
 * The weighted models are already whitened, so F is their JᵀJ; unweighted
 * ones scale JᵀJ by 1/σ². */
#include "radalign/fim.h"
#include "radalign/linalg.h"
#include "util/units.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

void ra_fim_options_default(struct ra_fim_options *o)
{
	memset(o, 0, sizeof *o);
	o->step = 1;
	o->translation = RA_TRANSLATION_RADAR;
	o->rank_rtol = RA_FIM_RANK_RTOL;
}

const char *ra_fim_param_name(const struct ra_fim *f, unsigned k)
{
	if (k >= f->n_params)
		return "?";
	unsigned q = f->index[k];
	if (q == RA_FULL_C0)
		return "c0";
	if (q == RA_FULL_C2)
		return "c2";
	if (q == RA_FULL_CPHI)
		return "c_phi";
	if (q == RA_FULL_C4)
		return "c4";
	if (q == RA_FULL_KPHI)
		return "k_phi";
	return ra_calib_name(q);
}

const char *ra_ident_name(enum ra_ident v)
{
	switch (v) {
	case RA_IDENT_OK: return "identifiable";
	case RA_IDENT_WEAK: return "weakly identifiable";
	case RA_IDENT_NONE: return "not identifiable";
	}
	return "?";
}

/* The FIM in the radar-frame translation taken to the 3D sensor's frame by
 * the chain rule through p = −R(θ)·p': F' = Tᵀ·F·T. */
static void to_sensor_translation(const struct ra_rot *rot, const double *pprime, unsigned np, double *F)
{
	double T[RA_FIM_MAX * RA_FIM_MAX] = {0}, Fp[RA_FIM_MAX * RA_FIM_MAX];
	for (unsigned i = 0; i < np; i++)
		T[i * np + i] = 1.0;
	for (int a = 0; a < 3; a++) {
		for (int b = 0; b < 3; b++)
			T[a * np + b] = -rot->r[a * 3 + b];
		for (int j = 0; j < 3; j++) {
			double d[3];
			ra_mat3_apply(rot->d[j], pprime, d);
			T[a * np + RA_TZ + j] = -d[a];
		}
	}
	ra_la_congruence(T, F, np, Fp);
	memcpy(F, Fp, sizeof Fp);
}

/* From out->F: its eigenvalues, rank, null directions' weights, condition
 * number and, when it is invertible, the CRLB. */
static int analyse(struct ra_fim *out, unsigned np, double rank_rtol)
{
	double vecs[RA_FIM_MAX * RA_FIM_MAX];
	int rc = ra_la_sym_eigen(out->F, np, out->sv, vecs);
	if (rc)
		return rc;
	for (unsigned i = 0; i < np; i++) {
		if (out->sv[i] < 0.0) /* PSD by construction: negatives are rounding */
			out->sv[i] = 0.0;
		out->diag[i] = out->F[i * np + i];
	}
	out->rank_tol = rank_rtol * out->sv[0];
	out->rank = 0;
	for (unsigned i = 0; i < np; i++)
		out->rank += out->sv[i] > out->rank_tol;
	for (unsigned j = out->rank < np ? out->rank : np - 1; j < np; j++)
		for (unsigned i = 0; i < np; i++)
			out->null_weight[i] += vecs[i * np + j] * vecs[i * np + j];
	out->condition = out->sv[np - 1] > 0 ? out->sv[0] / out->sv[np - 1] : INFINITY;
	out->invertible = out->rank == np && ra_la_spd_inverse(out->F, np, out->crlb) == 0;
	for (unsigned i = 0; i < np; i++) {
		if (!out->invertible) {
			for (unsigned j = 0; j < np; j++)
				out->crlb[i * np + j] = NAN;
			out->crlb_sigma[i] = INFINITY;
		} else {
			out->crlb_sigma[i] = sqrt(fmax(out->crlb[i * np + i], 0.0));
		}
	}
	return 0;
}

int ra_fim_compute(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const double *full_in, const struct ra_fim_options *o, struct ra_fim *out)
{
	unsigned step1_idx[8], step2_idx[RA_NSTEP2 + 2];
	struct ra_model m;
	struct ra_lm_problem p;
	double full[RA_NFULL], x[RA_FIM_MAX], cost;
	const unsigned *idx;
	unsigned np;
	int rc;

	if (!full_in || !o || !out || (o->step != 1 && o->step != 2))
		return -EINVAL;
	if (o->step == 2 && o->translation != RA_TRANSLATION_RADAR)
		return -ENOTSUP;
	if (!o->weighted && !(o->sigma > 0))
		return -EINVAL;
	memset(out, 0, sizeof *out);
	memcpy(full, full_in, sizeof full);

	struct ra_rot rot;
	ra_rot_build(full[RA_TZ], full[RA_TY], full[RA_TX], &rot);
	double pprime[3] = {full[RA_PX], full[RA_PY], full[RA_PZ]};
	if (o->translation == RA_TRANSLATION_SENSOR) {
		double p[3];
		ra_mat3_apply(rot.r, pprime, p);
		for (int k = 0; k < 3; k++)
			full[RA_PX + k] = -p[k];
	}

	if (o->step == 1) {
		idx = step1_idx;
		np = ra_model_pc_free(o->range_offset, o->azimuth_scale, step1_idx);
	} else {
		idx = step2_idx;
		np = ra_model_rcs_free(o->rcs_azimuth, o->rcs_psi4, step2_idx);
	}
	rc = ra_model_init(&m, o->step == 1 ? RA_MODEL_POINT_CIRCLE : RA_MODEL_RCS,
			   corr, n, full, idx, np);
	if (rc)
		return rc;
	m.weighted = o->weighted;
	m.noise = o->noise;
	if (o->step == 2)
		m.rcs_extra_var = o->rcs_extra_var;
	ra_model_problem(&m, mult, &p);
	ra_model_get_x(&m, x);
	rc = ra_lm_normal_equations(&p, x, out->F, NULL, &cost);
	if (rc)
		return rc;
	if (!o->weighted)
		for (unsigned i = 0; i < np * np; i++)
			out->F[i] /= o->sigma * o->sigma;
	if (o->translation == RA_TRANSLATION_SENSOR)
		to_sensor_translation(&rot, pprime, np, out->F);
	out->n_params = np;
	memcpy(out->index, idx, sizeof(unsigned) * np);
	return analyse(out, np, o->rank_rtol);
}

/* The plain residual of item i at the model's estimate and its Jacobian. */
static int plain_item(const struct ra_lm_problem *p, const double *x, size_t i, double *r, double *J)
{
	return p->eval(p->ctx, i, x, r, J);
}

/* Per-component noise from the residuals where the items and the options
 * give none: Σ e² over the component's share of the degrees of freedom. */
static int estimate_noise(const struct ra_lm_problem *p, const double *x, const struct ra_corr *corr,
			  const uint32_t *mult, int step, struct ra_sandwich *out)
{
	double r[RA_LM_MAX_RESID], s[3] = {0}, used = 0.0;
	for (size_t i = 0; i < p->n_items; i++) {
		double w = mult ? mult[i] : 1.0;
		if (w == 0.0)
			continue;
		int rc = plain_item(p, x, i, r, NULL);
		if (rc)
			return rc;
		used += w;
		if (step == 2) {
			s[2] += w * r[0] * r[0];
			continue;
		}
		double cs = cos(corr[i].azimuth_rad), sn = sin(corr[i].azimuth_rad);
		double er = cs * r[0] + sn * r[1], et = (-sn * r[0] + cs * r[1]) / corr[i].range_m;
		s[0] += w * er * er;
		s[1] += w * et * et;
	}
	double dof = step == 2 ? used - p->n_params : used - 0.5 * p->n_params;
	if (!(dof > 0))
		return -ENODATA;
	double *sig[3] = {&out->noise.range_sigma, &out->noise.azimuth_sigma, &out->noise.rcs_sigma};
	for (int k = step == 2 ? 2 : 0; k < (step == 2 ? 3 : 2); k++)
		if (!(*sig[k] > 0)) {
			*sig[k] = sqrt(s[k] / dof);
			out->estimated[k] = true;
		}
	return 0;
}

/* Σᵢ of one item's plain residual (resid_dim²) from its variances or the noise. */
static void item_cov(const struct ra_corr *c, const struct ra_noise *nz, int step, double *S)
{
	if (step == 2) {
		S[0] = c->rcs_var > 0 ? c->rcs_var : nz->rcs_sigma * nz->rcs_sigma;
		return;
	}
	double vr = c->range_var > 0 ? c->range_var : nz->range_sigma * nz->range_sigma;
	double va = c->azimuth_var > 0 ? c->azimuth_var : nz->azimuth_sigma * nz->azimuth_sigma;
	double vt = c->range_m * c->range_m * va;
	double cs = cos(c->azimuth_rad), sn = sin(c->azimuth_rad);
	S[0] = vr * cs * cs + vt * sn * sn;
	S[1] = S[2] = (vr - vt) * cs * sn;
	S[3] = vr * sn * sn + vt * cs * cs;
}

/* A = Σ JᵢᵀJᵢ and B = Σ Jᵢᵀ·Σᵢ·Jᵢ over the items. */
static int sandwich_terms(const struct ra_lm_problem *p, const double *x, const struct ra_corr *corr,
			  const uint32_t *mult, int step, const struct ra_noise *nz, double *A, double *B)
{
	const unsigned np = p->n_params, m = p->resid_dim;
	double r[RA_LM_MAX_RESID], J[RA_LM_MAX_RESID * RA_LM_MAX_PARAMS], S[4], SJ[RA_LM_MAX_RESID * RA_LM_MAX_PARAMS];
	memset(A, 0, sizeof(double) * np * np);
	memset(B, 0, sizeof(double) * np * np);
	for (size_t i = 0; i < p->n_items; i++) {
		double w = mult ? mult[i] : 1.0;
		if (w == 0.0)
			continue;
		int rc = plain_item(p, x, i, r, J);
		if (rc)
			return rc;
		item_cov(&corr[i], nz, step, S);
		for (unsigned k = 0; k < m; k++)
			for (unsigned a = 0; a < np; a++) {
				SJ[k * np + a] = 0.0;
				for (unsigned l = 0; l < m; l++)
					SJ[k * np + a] += S[k * m + l] * J[l * np + a];
			}
		for (unsigned a = 0; a < np; a++)
			for (unsigned b = 0; b < np; b++)
				for (unsigned k = 0; k < m; k++) {
					A[a * np + b] += w * J[k * np + a] * J[k * np + b];
					B[a * np + b] += w * J[k * np + a] * SJ[k * np + b];
				}
	}
	for (unsigned i = 0; i < np * np; i++)
		if (!isfinite(A[i]) || !isfinite(B[i]))
			return -ERANGE;
	return 0;
}

int ra_sandwich_compute(const struct ra_corr *corr, size_t n, const uint32_t *mult, const double *full,
			const struct ra_fim_options *o, struct ra_sandwich *out)
{
	unsigned step1_idx[8], step2_idx[RA_NSTEP2 + 2];
	struct ra_model m;
	struct ra_lm_problem p;
	double x[RA_FIM_MAX], A[RA_FIM_MAX * RA_FIM_MAX], B[RA_FIM_MAX * RA_FIM_MAX], Ai[RA_FIM_MAX * RA_FIM_MAX];
	double T[RA_FIM_MAX * RA_FIM_MAX];
	if (!corr || !full || !o || !out || (o->step != 1 && o->step != 2) || o->translation != RA_TRANSLATION_RADAR)
		return -EINVAL;
	memset(out, 0, sizeof *out);
	unsigned np2 = ra_model_rcs_free(o->rcs_azimuth, o->rcs_psi4, step2_idx);
	unsigned np1 = ra_model_pc_free(o->range_offset, o->azimuth_scale, step1_idx);
	unsigned np = o->step == 2 ? np2 : np1;
	int rc = ra_model_init(&m, o->step == 1 ? RA_MODEL_POINT_CIRCLE : RA_MODEL_RCS, corr, n, full,
			       o->step == 1 ? step1_idx : step2_idx, np);
	if (rc)
		return rc;
	out->n_params = np;
	for (unsigned i = 0; i < np * np; i++)
		out->cov[i] = NAN;
	for (unsigned i = 0; i < np; i++)
		out->sigma[i] = INFINITY;
	ra_model_problem(&m, mult, &p);
	ra_model_get_x(&m, x);
	if (p.prepare)
		p.prepare(p.ctx, x);
	out->noise = o->noise;
	if ((rc = estimate_noise(&p, x, corr, mult, o->step, out)) ||
	    (rc = sandwich_terms(&p, x, corr, mult, o->step, &out->noise, A, B)))
		return rc;
	if (ra_la_spd_inverse(A, np, Ai))
		return -EDOM;
	/* A⁻¹·B·A⁻¹ = (A⁻¹)ᵀ·B·A⁻¹, A⁻¹ symmetric */
	ra_la_congruence(Ai, B, np, T);
	memcpy(out->cov, T, sizeof(double) * np * np);
	for (unsigned i = 0; i < np; i++)
		out->sigma[i] = sqrt(fmax(out->cov[i * np + i], 0.0));
	return 0;
}

/* Scatter of the radar-frame points: eigenvalues of their covariance tell
 * whether they span a volume, a plane or a line. */
static void geometry(const struct ra_corr *corr, size_t n, const double *full,
		     size_t *distinct /* up to 4 */, double ev[3], double *max_abs_elev)
{
	double mean[3] = {0}, cov[9] = {0}, seen[4][3];
	struct ra_rot rot;
	ra_rot_build(full[RA_TZ], full[RA_TY], full[RA_TX], &rot);
	*distinct = 0;
	*max_abs_elev = 0.0;
	for (size_t i = 0; i < n; i++) {
		double xr[3];
		ra_transform_point_rot(&rot, full, corr[i].x, xr);
		*max_abs_elev = fmax(*max_abs_elev, fabs(ra_elevation_deg(xr)));
		for (int k = 0; k < 3; k++)
			mean[k] += xr[k];
		/* distinct (1 cm apart) positions, counted up to the 4 that matter */
		int dup = 0;
		for (size_t j = 0; j < *distinct && !dup; j++) {
			double d = 0.0;
			for (int k = 0; k < 3; k++)
				d += (corr[i].x[k] - seen[j][k]) * (corr[i].x[k] - seen[j][k]);
			dup = d < 1e-4;
		}
		if (!dup && *distinct < 4) {
			memcpy(seen[*distinct], corr[i].x, sizeof seen[0]);
			++*distinct;
		}
	}
	if (n == 0) {
		ev[0] = ev[1] = ev[2] = 0.0;
		return;
	}
	for (int k = 0; k < 3; k++)
		mean[k] /= (double)n;
	for (size_t i = 0; i < n; i++) {
		double xr[3];
		ra_transform_point_rot(&rot, full, corr[i].x, xr);
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++)
				cov[a * 3 + b] += (xr[a] - mean[a]) * (xr[b] - mean[b]) / (double)n;
	}
	if (ra_la_sym_eigen(cov, 3, ev, NULL))
		ev[0] = ev[1] = ev[2] = 0.0;
}

void ra_ident_limits_default(struct ra_ident_limits *lim)
{
	lim->translation_m = 0.25;
	lim->angle_rad = 5.0 / RA_RAD2DEG;
	lim->not_judged = 0;
}

enum ra_ident ra_ident_verdict(const struct ra_fim *f, const struct ra_corr *corr, size_t n,
			       const double *full, const struct ra_ident_limits *lim_in,
			       char *msg, size_t len)
{
	struct ra_ident_limits lim;
	size_t distinct;
	double ev[3], max_elev;
	ra_ident_limits_default(&lim);
	if (lim_in)
		lim = *lim_in;
	geometry(corr, n, full, &distinct, ev, &max_elev);

	if (f->rank < f->n_params) {
		/* name the parameters the data cannot tell apart */
		char names[128] = "";
		size_t used = 0;
		for (unsigned k = 0; k < f->n_params; k++)
			if (f->null_weight[k] > 0.05 && used < sizeof names)
				used += (size_t)snprintf(names + used, sizeof names - used, "%s%s",
							 used ? ", " : "", ra_fim_param_name(f, k));
		const char *why;
		if (distinct < 4)
			why = "fewer than 4 distinct target positions; at least 4 non-coplanar points are needed";
		else if (max_elev < 0.5)
			why = "all points lie in the radar plane (elevation 0) — raise or lower the target; at least 4 non-coplanar points are needed";
		else if (sqrt(ev[1]) < 0.02)
			why = "all points lie on one line — move the target sideways and up or down";
		else if (sqrt(ev[2]) < 0.02)
			why = "all points lie in one plane — raise or lower the target; at least 4 non-coplanar points are needed";
		else
			why = "the target positions do not constrain every parameter — spread them in range, azimuth and height";
		snprintf(msg, len, "not identifiable (FIM rank %u of %u; %s unresolved): %s",
			 f->rank, f->n_params, names[0] ? names : "a combination", why);
		return RA_IDENT_NONE;
	}
	for (unsigned k = 0; k < f->n_params; k++) {
		unsigned q = f->index[k];
		double s = f->crlb_sigma[k];
		bool judged = q >= 32 || !(lim.not_judged & (1u << q));
		bool trans = judged && (q <= RA_PZ || q == RA_DR);
		bool angle = judged && q >= RA_TZ && q <= RA_TX;
		if ((trans && s > lim.translation_m) || (angle && s > lim.angle_rad)) {
			snprintf(msg, len, "weakly identifiable: CRLB sigma of %s is %.3g %s (limit %.3g) — %s",
				 ra_fim_param_name(f, k), angle ? s * RA_RAD2DEG : s, angle ? "deg" : "m",
				 angle ? lim.angle_rad * RA_RAD2DEG : lim.translation_m,
				 max_elev < 3.0 ? "place the target higher and lower, across the vertical field of view"
						: "collect more target positions across range and azimuth");
			return RA_IDENT_WEAK;
		}
	}
	snprintf(msg, len, "identifiable: FIM full rank (%u), condition number %.3g", f->rank, f->condition);
	return RA_IDENT_OK;
}
