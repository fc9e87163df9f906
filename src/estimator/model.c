/* SPDX-License-Identifier: Apache-2.0 */
/* Residuals and analytic Jacobians. Each evaluation computes the derivative
 * with respect to every quantity (calibration and curve) and then picks the
 * free ones: one code path serves step 1, step 2, the baselines and the FIM.
 * The two steps' free sets also have a specialised pass (model_pass.c) that
 * gives the same sums bit for bit, faster; this per-item path is what it is
 * tested against. */
#include "radalign/model.h"
#include "estimator/model_priv.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "util/units.h"

unsigned ra_model_resid_dim(enum ra_model_kind kind)
{
	switch (kind) {
	case RA_MODEL_POINT_CIRCLE: return 2;
	case RA_MODEL_RCS: return 1;
	case RA_MODEL_PLANAR: return 2;
	case RA_MODEL_POINT_POINT: return 3;
	}
	return 0;
}

/* The specialised pass for the two steps' free sets, in the solvers' order. */
static unsigned pass_kind(enum ra_model_kind kind, const unsigned *free_idx, unsigned n_free)
{
	static const unsigned pc[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX, RA_DR};
	static const unsigned rcs[] = {RA_PZ, RA_TY, RA_TX, RA_FULL_C0, RA_FULL_C2, RA_FULL_CPHI};
	const unsigned *want = kind == RA_MODEL_POINT_CIRCLE ? pc : kind == RA_MODEL_RCS ? rcs : NULL;
	unsigned lo = kind == RA_MODEL_POINT_CIRCLE ? 6 : 5;
	if (!want || n_free < lo || n_free > lo + 1)
		return RA_PASS_NONE;
	for (unsigned i = 0; i < n_free; i++)
		if (free_idx[i] != want[i])
			return RA_PASS_NONE;
	if (kind == RA_MODEL_POINT_CIRCLE)
		return n_free == 6 ? RA_PASS_PC6 : RA_PASS_PC7;
	return n_free == 5 ? RA_PASS_RCS5 : RA_PASS_RCS6;
}

unsigned ra_model_rcs_free(bool azimuth, bool psi4, unsigned *idx)
{
	static const unsigned base[] = {RA_PZ, RA_TY, RA_TX, RA_FULL_C0, RA_FULL_C2};
	unsigned n = 0;
	for (; n < RA_NSTEP2; n++)
		idx[n] = base[n];
	if (azimuth)
		idx[n++] = RA_FULL_CPHI;
	if (psi4)
		idx[n++] = RA_FULL_C4;
	return n;
}

unsigned ra_model_pc_free(bool range_offset, bool azimuth_scale, unsigned *idx)
{
	static const unsigned base[] = {RA_PX, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX};
	unsigned n = 0;
	for (; n < 6; n++)
		idx[n] = base[n];
	if (range_offset)
		idx[n++] = RA_DR;
	if (azimuth_scale)
		idx[n++] = RA_FULL_KPHI;
	return n;
}

int ra_model_init(struct ra_model *m, enum ra_model_kind kind,
		  const struct ra_corr *corr, size_t n, const double *full,
		  const unsigned *free_idx, unsigned n_free)
{
	if (!m || !full || (n && !corr) || n_free == 0 || n_free > RA_LM_MAX_PARAMS ||
	    ra_model_resid_dim(kind) == 0)
		return -EINVAL;
	memset(m, 0, sizeof *m);
	m->kind = kind;
	m->corr = corr;
	m->n = n;
	m->n_free = n_free;
	for (unsigned i = 0; i < n_free; i++) {
		if (free_idx[i] >= RA_NFULL)
			return -EINVAL;
		m->map[i] = free_idx[i];
	}
	memcpy(m->full, full, sizeof m->full);
	bool cphi_free = false, c4_free = false, kphi_free = false;
	for (unsigned i = 0; i < n_free; i++) {
		cphi_free |= free_idx[i] == RA_FULL_CPHI;
		c4_free |= free_idx[i] == RA_FULL_C4;
		kphi_free |= free_idx[i] == RA_FULL_KPHI;
	}
	if (!kphi_free)
		m->full[RA_FULL_KPHI] = 0.0;
	if (!cphi_free)
		m->full[RA_FULL_CPHI] = 0.0;
	if (!c4_free)
		m->full[RA_FULL_C4] = 0.0;
	ra_rot_build(m->full[RA_TZ], m->full[RA_TY], m->full[RA_TX], &m->rot);
	m->pass_kind = pass_kind(kind, free_idx, n_free);
	return 0;
}

void ra_model_get_x(const struct ra_model *m, double *x)
{
	for (unsigned i = 0; i < m->n_free; i++)
		x[i] = m->full[m->map[i]];
}

void ra_model_set_x(struct ra_model *m, const double *x)
{
	for (unsigned i = 0; i < m->n_free; i++)
		m->full[m->map[i]] = x[i];
	ra_rot_build(m->full[RA_TZ], m->full[RA_TY], m->full[RA_TX], &m->rot);
}

static int prepare(void *ctx, const double *x)
{
	ra_model_set_x(ctx, x);
	return 0;
}

void ra_transform_point_rot(const struct ra_rot *rot, const double *calib, const double *xs, double *xr)
{
	ra_mat3_apply(rot->r, xs, xr);
	for (int k = 0; k < 3; k++)
		xr[k] += calib[RA_PX + k];
}

void ra_transform_point(const double *calib, const double *xs, double *xr)
{
	struct ra_rot rot;
	ra_rot_build(calib[RA_TZ], calib[RA_TY], calib[RA_TX], &rot);
	ra_transform_point_rot(&rot, calib, xs, xr);
}

double ra_elevation_deg(const double *xr)
{
	return atan2(xr[2], hypot(xr[0], xr[1])) * RA_RAD2DEG;
}

double ra_reprojection_error(const struct ra_rot *rot, const double *calib, const struct ra_corr *c)
{
	return ra_model_reprojection_error(rot, calib, c, cos(c->azimuth_rad), sin(c->azimuth_rad));
}

double ra_model_reprojection_error(const struct ra_rot *rot, const double *calib, const struct ra_corr *c, double cs,
				   double sn)
{
	double xr[3];
	ra_transform_point_rot(rot, calib, c->x, xr);
	double rho = hypot(xr[0], xr[1]);
	if (rho == 0.0)
		return NAN;
	double s = sqrt(rho * rho + xr[2] * xr[2]) / rho;
	double mr = c->range_m - calib[RA_DR];
	double ex = mr * cs - s * xr[0];
	double ey = mr * sn - s * xr[1];
	return hypot(ex, ey);
}

bool ra_model_has_x_cov(const struct ra_corr *c)
{
	for (int k = 0; k < 9; k++)
		if (c->x_cov[k] != 0.0)
			return true;
	return false;
}

/* u·Σ·vᵀ for 3-vectors u, v and Σ 3×3 row-major */
double ra_model_quad3(const double *u, const double *S, const double *v)
{
	double q = 0.0;
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			q += u[a] * S[a * 3 + b] * v[b];
	return q;
}

/* Whitening of a radar-plane residual. Its covariance, in the measured
 * point's radial/tangential axes, is diag(σ_r², r²·σ_φ²) from the radar plus,
 * when the 3D point has a covariance, Uᵀ·G·Σ_x·Gᵀ·U (G = d residual / d x_s
 * at the current estimate, U the axes): the effective variance of an
 * errors-in-variables fit. W = L⁻¹·Uᵀ with L the Cholesky factor of that
 * 2×2, so WᵀW is its inverse; without Σ_x, L = diag(σ_r, r·σ_φ) as before.
 * The 2×2 is kept whole (not its diagonal): a depth error along the camera's
 * ray moves the residual radially and tangentially together. */
static int whitening(const struct ra_noise *noise, const struct ra_corr *c, double cs, double sn,
		     const double gx[2][3], double W[4])
{
	double vr = c->range_var > 0 ? c->range_var : noise->range_sigma * noise->range_sigma;
	double va = c->azimuth_var > 0 ? c->azimuth_var : noise->azimuth_sigma * noise->azimuth_sigma;
	if (!(vr > 0) || !(va > 0) || !(c->range_m > 0))
		return -EINVAL;
	double a = vr, b = 0.0, d = c->range_m * c->range_m * va; /* [[a, b], [b, d]] */
	if (gx) {
		/* the residual's x_s-gradient along the radial and tangential axes */
		double ur[3], ut[3];
		for (int k = 0; k < 3; k++) {
			ur[k] = cs * gx[0][k] + sn * gx[1][k];
			ut[k] = -sn * gx[0][k] + cs * gx[1][k];
		}
		a += ra_model_quad3(ur, c->x_cov, ur);
		b += ra_model_quad3(ur, c->x_cov, ut);
		d += ra_model_quad3(ut, c->x_cov, ut);
	}
	double l11 = sqrt(a), l21 = b / l11, e = d - l21 * l21;
	if (!(e > 0))
		return -EINVAL; /* Σ_x not positive semi-definite */
	double l22 = sqrt(e);
	/* L⁻¹ = [[1/l11, 0], [−l21/(l11·l22), 1/l22]], times Uᵀ = [[cs, sn], [−sn, cs]] */
	double i21 = -l21 / (l11 * l22);
	W[0] = cs / l11;
	W[1] = sn / l11;
	W[2] = i21 * cs - sn / l22;
	W[3] = i21 * sn + cs / l22;
	return 0;
}

int ra_model_whitening(const struct ra_noise *noise, const struct ra_corr *c, double cs, double sn,
		       const double gx[2][3], double W[4])
{
	return whitening(noise, c, cs, sn, gx, W);
}

double ra_model_rcs_var(const struct ra_noise *noise, const struct ra_corr *c, const double *extra, size_t item)
{
	double v = c->rcs_var > 0 ? c->rcs_var : noise->rcs_sigma * noise->rcs_sigma;
	if (extra)
		v += extra[item];
	return v;
}

/* eval's weighted residuals: r and, when jac, full[dim][RA_NFULL] whitened
 * by the item's noise (the RCS's 1/σ; step 1's W on the reported azimuth's
 * cs0, sn0), with the 3D point's covariance through g when it has one. */
static int eval_whiten(const struct ra_model *m, const struct ra_corr *c, size_t item, unsigned dim,
		       const double (*g)[3], double cs0, double sn0, bool jac, double *r,
		       double (*full)[RA_NFULL])
{
	/* gx[k] = d prediction_k / d x_s = g[k]·R: how the 3D point's error
	 * moves residual k (the sign does not matter for a variance) */
	double gx[RA_LM_MAX_RESID][3];
	bool eiv = ra_model_has_x_cov(c);
	if (eiv)
		for (unsigned k = 0; k < dim; k++)
			for (int b = 0; b < 3; b++)
				gx[k][b] = g[k][0] * m->rot.r[b] + g[k][1] * m->rot.r[3 + b] +
					   g[k][2] * m->rot.r[6 + b];
	if (m->kind == RA_MODEL_RCS) {
		double v = ra_model_rcs_var(&m->noise, c, m->rcs_extra_var, item);
		/* through the elevation and the curve's slope 2·c2·ψ */
		if (eiv)
			v += ra_model_quad3(gx[0], c->x_cov, gx[0]);
		if (!(v > 0))
			return -EINVAL;
		double w = 1.0 / sqrt(v);
		r[0] *= w;
		for (unsigned j = 0; jac && j < RA_NFULL; j++)
			full[0][j] *= w;
	} else if (dim == 2) {
		double W[4];
		int rc = whitening(&m->noise, c, cs0, sn0, eiv ? (const double(*)[3])gx : NULL, W);
		if (rc)
			return rc;
		double r0 = r[0], r1 = r[1];
		r[0] = W[0] * r0 + W[1] * r1;
		r[1] = W[2] * r0 + W[3] * r1;
		for (unsigned j = 0; jac && j < RA_NFULL; j++) {
			double a = full[0][j], b = full[1][j];
			full[0][j] = W[0] * a + W[1] * b;
			full[1][j] = W[2] * a + W[3] * b;
		}
	}
	return 0;
}

/* One item's point in the radar frame and its distances. */
struct eval_geom {
	double xr[3], rho2, rho, rng;
};

/* The point–circle residual (measured − predicted) and g = d(prediction)/d(x_r). */
static int eval_point_circle(const struct eval_geom *e, double mr, double cs, double sn, double *r,
			     double g[][3], double full[][RA_NFULL])
{
	const double *xr = e->xr;
	if (!(e->rho > 0))
		return -EDOM;
	/* prediction q = s·(x, y) with s = |x_r|/ρ: the point rotated down onto
	 * the radar plane along its range circle */
	double s = e->rng / e->rho;
	double k = -xr[2] * xr[2] / (e->rng * e->rho2 * e->rho);
	double ds[3] = {xr[0] * k, xr[1] * k, xr[2] / (e->rng * e->rho)};
	for (int a = 0; a < 3; a++) {
		g[0][a] = xr[0] * ds[a] + (a == 0 ? s : 0.0);
		g[1][a] = xr[1] * ds[a] + (a == 1 ? s : 0.0);
	}
	r[0] = mr * cs - s * xr[0];
	r[1] = mr * sn - s * xr[1];
	full[0][RA_DR] = -cs;
	full[1][RA_DR] = -sn;
	return 0;
}

/* The RCS residual against the curve at the item's elevation ψ (and its
 * reported azimuth, for c_φ). */
static int eval_rcs(const struct eval_geom *e, const struct ra_corr *c, const double *f, double *r,
		    double g[][3], double full[][RA_NFULL])
{
	const double *xr = e->xr;
	double rho = e->rho, rng = e->rng;
	if (!(rho > 0))
		return -EDOM;
	double psi = atan2(xr[2], rho) * RA_RAD2DEG;
	double c2 = f[RA_FULL_C2];
	/* dψ/dx_r in degrees per metre */
	double dpsi[3] = {-xr[0] * xr[2] / (rho * rng * rng) * RA_RAD2DEG,
			  -xr[1] * xr[2] / (rho * rng * rng) * RA_RAD2DEG, rho / (rng * rng) * RA_RAD2DEG};
	/* the quartic term (0 unless c4 is free: then each sum below gains an
	 * exact +0 and the paper's curve is bit for bit as it was) */
	double q = psi / RA_C4_REF_DEG, q4 = q * q * q * q, dq4 = 4.0 * q * q * q / RA_C4_REF_DEG;
	for (int a = 0; a < 3; a++)
		g[0][a] = (2.0 * c2 * psi + f[RA_FULL_C4] * dq4) * dpsi[a];
	/* the azimuth term on the radar's own azimuth: no derivative with
	 * respect to the calibration (0 unless c_φ is free) */
	double phi = c->azimuth_rad * RA_RAD2DEG;
	r[0] = c->rcs_dbsm - (c2 * psi * psi + f[RA_FULL_C0] + f[RA_FULL_CPHI] * phi * phi + f[RA_FULL_C4] * q4);
	full[0][RA_FULL_C0] = -1.0;
	full[0][RA_FULL_C2] = -psi * psi;
	full[0][RA_FULL_CPHI] = -phi * phi;
	full[0][RA_FULL_C4] = -q4;
	return 0;
}

/* The planar and point–point residuals: the prediction is x_r itself. */
static void eval_direct(const struct eval_geom *e, enum ra_model_kind kind, double mr, double cs, double sn,
			double *r, double g[][3], double full[][RA_NFULL])
{
	unsigned n = kind == RA_MODEL_POINT_POINT ? 3 : 2;
	for (unsigned a = 0; a < n; a++)
		g[a][a] = 1.0;
	r[0] = mr * cs - e->xr[0];
	r[1] = mr * sn - e->xr[1];
	if (kind == RA_MODEL_POINT_POINT)
		r[2] = -e->xr[2];
	full[0][RA_DR] = -cs;
	full[1][RA_DR] = -sn;
}

static int eval(const void *ctx, size_t item, const double *x, double *r, double *J)
{
	const struct ra_model *m = ctx;
	const struct ra_corr *c = &m->corr[item];
	const double *f = m->full;
	struct eval_geom e;
	double dx[3][3]; /* dx[j]: d x_r / d θ_j (z, y, x) */
	double full[RA_LM_MAX_RESID][RA_NFULL];
	unsigned dim = ra_model_resid_dim(m->kind);
	int rc = 0;
	(void)x;

	ra_mat3_apply(m->rot.r, c->x, e.xr);
	for (int k = 0; k < 3; k++)
		e.xr[k] += f[RA_PX + k];
	for (int j = 0; j < 3; j++)
		ra_mat3_apply(m->rot.d[j], c->x, dx[j]);
	memset(full, 0, sizeof full);

	/* g[k][a] = d(prediction_k)/d(x_r[a]); the residual is measured − predicted */
	double g[RA_LM_MAX_RESID][3];
	memset(g, 0, sizeof g);
	e.rho2 = e.xr[0] * e.xr[0] + e.xr[1] * e.xr[1];
	e.rho = sqrt(e.rho2);
	e.rng = sqrt(e.rho2 + e.xr[2] * e.xr[2]);
	/* the true azimuth under the scale error k_φ (exactly the reported one
	 * when k_φ is 0, as it is unless free); daz: its derivative in k_φ. The
	 * whitening stays on the reported azimuth (cs0, sn0): the noise's
	 * directions, not a function of the estimate */
	double kp = 1.0 + f[RA_FULL_KPHI], az = c->azimuth_rad / kp, daz = -az / kp;
	double cs = cos(az), sn = sin(az), cs0 = cs, sn0 = sn;
	if (kp != 1.0) /* az/1.0 is the reported azimuth exactly: its cos, sin once */
		cs0 = cos(c->azimuth_rad), sn0 = sin(c->azimuth_rad);
	double mr = c->range_m - f[RA_DR];

	if (m->kind == RA_MODEL_POINT_CIRCLE)
		rc = eval_point_circle(&e, mr, cs, sn, r, g, full);
	else if (m->kind == RA_MODEL_RCS)
		rc = eval_rcs(&e, c, f, r, g, full);
	else
		eval_direct(&e, m->kind, mr, cs, sn, r, g, full);
	if (rc)
		return rc;

	if (m->kind != RA_MODEL_RCS) /* the measured point's (mr·cos, mr·sin) under k_φ */
		full[0][RA_FULL_KPHI] = -mr * sn * daz, full[1][RA_FULL_KPHI] = mr * cs * daz;
	if (J) {
		for (unsigned k = 0; k < dim; k++) {
			for (int a = 0; a < 3; a++)
				full[k][RA_PX + a] = -g[k][a];
			for (int j = 0; j < 3; j++)
				full[k][RA_TZ + j] = -(g[k][0] * dx[j][0] + g[k][1] * dx[j][1] + g[k][2] * dx[j][2]);
		}
	}

	if (m->weighted) {
		rc = eval_whiten(m, c, item, dim, (const double(*)[3])g, cs0, sn0, J != NULL, r, full);
		if (rc)
			return rc;
	}

	if (J)
		for (unsigned k = 0; k < dim; k++)
			for (unsigned i = 0; i < m->n_free; i++)
				J[k * m->n_free + i] = full[k][m->map[i]];
	return 0;
}

void ra_model_problem(struct ra_model *m, const uint32_t *multiplicity,
		      struct ra_lm_problem *p)
{
	memset(p, 0, sizeof *p);
	p->n_params = m->n_free;
	p->resid_dim = ra_model_resid_dim(m->kind);
	p->n_items = m->n;
	p->multiplicity = multiplicity;
	p->prepare = prepare;
	p->eval = eval;
	p->pass = m->pass_kind ? ra_model_pass : NULL;
	p->ctx = m;
}
