/* SPDX-License-Identifier: Apache-2.0 */
/* The two steps' passes over all items at once (issue #20): model.c's eval
 * written out for the point–circle model over p, θ (and Δr) and the RCS
 * model over p_z, θy, θx, c0, c2 (and c_φ), with only the free columns'
 * derivatives, no call per item, and the per-correspondence constants
 * (the azimuth's cos and sin, a weighted fit's whitening) read from a table
 * made once per solve; two items at a time in the two lanes of a vector,
 * so the chains of square roots and divisions of several items overlap.
 * Every value is computed by the same expression as in eval, in the same
 * order (a product with an exact zero aside, which only a −0 could tell),
 * and the items are added in eval's order, so the sums are eval's bit for
 * bit. That is required, not a nicety: the solvers stop where rounding
 * moves the estimate (a flat direction of step 1 at the stopping tests'
 * 1e-14), so a change of one ulp in a pass moves the parameters by up to
 * ~1e-7 (test_solver_equal compares the sums bit for bit, the solvers'
 * results with the frozen ones of the per-item path to 1e-10). */
#include "estimator/lm_priv.h"
#include "estimator/model_priv.h"
#include "util/units.h"

#include <errno.h>
#include <math.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

/* ra_mat3_apply written out (the same products, summed in the same order):
 * the compiler does not unroll its loop at -O2. */
static inline __attribute__((always_inline)) void mv3(const double *m, const double *x, double *y)
{
	y[0] = m[0] * x[0] + m[1] * x[1] + m[2] * x[2];
	y[1] = m[3] * x[0] + m[4] * x[1] + m[5] * x[2];
	y[2] = m[6] * x[0] + m[7] * x[1] + m[8] * x[2];
}

/* mv3 for dR/dθx, whose first column is 0 exactly (dRx's is): the same
 * sums without their first, zero, term. */
static inline __attribute__((always_inline)) void mv3_x(const double *m, const double *x, double *y)
{
	y[0] = m[1] * x[1] + m[2] * x[2];
	y[1] = m[4] * x[1] + m[5] * x[2];
	y[2] = m[7] * x[1] + m[8] * x[2];
}

void ra_corr_consts_fill(const struct ra_corr *corr, size_t n, enum ra_model_kind kind, bool weighted,
			 const struct ra_noise *noise, const double *extra, struct ra_corr_const *t)
{
	for (size_t i = 0; i < n; i++) {
		const struct ra_corr *c = &corr[i];
		struct ra_corr_const *k = &t[i];
		k->eiv = ra_model_has_x_cov(c);
		if (kind == RA_MODEL_RCS) {
			/* with x_cov the pass adds its share to this variance */
			double v = ra_model_rcs_var(noise, c, extra, i);
			k->w2 = v;
			k->rc2 = 0;
			if (weighted && !k->eiv) {
				k->rc2 = v > 0 ? 0 : -EINVAL;
				k->w2 = v > 0 ? 1.0 / sqrt(v) : NAN;
			}
			continue;
		}
		k->cs = cos(c->azimuth_rad);
		k->sn = sin(c->azimuth_rad);
		k->rc1 = weighted && !k->eiv ? ra_model_whitening(noise, c, k->cs, k->sn, NULL, k->w1) : 0;
	}
}

/* Step 1's whitening of r[2] and J[2][np] (eval's, free columns only):
 * W from the table, or made here from the estimate for an item with x_cov. */
static inline __attribute__((always_inline)) int pc_whiten(const struct ra_model *m, const struct ra_corr *c,
							    const struct ra_corr_const *k, const double g[2][3],
							    unsigned np, unsigned ld, double *r, double *J)
{
	double Wx[4];
	const double *W = k->w1;
	if (k->eiv) {
		const double *R = m->rot.r;
		double gx[2][3];
		for (unsigned q = 0; q < 2; q++)
			for (int b = 0; b < 3; b++)
				gx[q][b] = g[q][0] * R[b] + g[q][1] * R[3 + b] + g[q][2] * R[6 + b];
		int rc = ra_model_whitening(&m->noise, c, k->cs, k->sn, (const double(*)[3])gx, Wx);
		if (rc)
			return rc;
		W = Wx;
	} else if (k->rc1) {
		return k->rc1;
	}
	double r0 = r[0], r1 = r[1];
	r[0] = W[0] * r0 + W[1] * r1;
	r[1] = W[2] * r0 + W[3] * r1;
	for (unsigned j = 0; J && j < np; j++) {
		double a = J[j], b = J[ld + j];
		J[j] = W[0] * a + W[1] * b;
		J[ld + j] = W[2] * a + W[3] * b;
	}
	return 0;
}

/* One point–circle item: r[2] and, when J is not NULL, J[2][ld] over
 * [p, θ] (np 6) or [p, θ, Δr] (np 7). */
static inline __attribute__((always_inline)) int pc_item(const struct ra_model *m, const struct ra_corr *c,
							  const struct ra_corr_const *k, unsigned np, unsigned ld,
							  double *r, double *J)
{
	const double *f = m->full;
	double w[3], xr[3], g[2][3];
	mv3(m->rot.r, c->x, w);
	for (int a = 0; a < 3; a++)
		xr[a] = w[a] + f[RA_PX + a];
	double rho2 = xr[0] * xr[0] + xr[1] * xr[1];
	double rho = sqrt(rho2);
	double rng = sqrt(rho2 + xr[2] * xr[2]);
	double mr = c->range_m - f[RA_DR];
	if (!(rho > 0))
		return -EDOM;
	double s = rng / rho;
	r[0] = mr * k->cs - s * xr[0];
	r[1] = mr * k->sn - s * xr[1];
	bool eiv = m->weighted && k->eiv;
	if (J || eiv) {
		double kk = -xr[2] * xr[2] / (rng * rho2 * rho);
		double ds[3] = {xr[0] * kk, xr[1] * kk, xr[2] / (rng * rho)};
		/* eval adds 0.0 off the diagonal: that only makes a −0 +0,
		 * which no sum below can tell */
		for (int a = 0; a < 3; a++) {
			g[0][a] = xr[0] * ds[a];
			g[1][a] = xr[1] * ds[a];
		}
		g[0][0] += s;
		g[1][1] += s;
	}
	if (J) {
		double dy[3], dx[3];
		mv3(m->rot.d[1], c->x, dy);
		mv3_x(m->rot.d[2], c->x, dx);
		for (unsigned q = 0; q < 2; q++) {
			double *Jq = J + q * ld;
			for (int a = 0; a < 3; a++)
				Jq[a] = -g[q][a];
			/* dR/dθz = dRz·Ry·Rx has the rows −R₁, R₀, 0 exactly (dRz's rows
			 * are −Rz₁, Rz₀, 0), so dR/dθz·x_s is (−w₁, w₀, 0) bit for bit */
			Jq[3] = -(g[q][0] * -w[1] + g[q][1] * w[0]);
			Jq[4] = -(g[q][0] * dy[0] + g[q][1] * dy[1] + g[q][2] * dy[2]);
			Jq[5] = -(g[q][0] * dx[0] + g[q][1] * dx[1] + g[q][2] * dx[2]);
		}
		if (np == 7) {
			J[6] = -k->cs;
			J[ld + 6] = -k->sn;
		}
	}
	return m->weighted ? pc_whiten(m, c, k, (const double(*)[3])g, np, ld, r, J) : 0;
}

/* Step 2's weight 1/σ of an item: from the table, or with x_cov's share
 * through the curve's slope at the estimate (g = dψ-term/dx_r). */
static inline __attribute__((always_inline)) int rcs_weight(const struct ra_model *m, const struct ra_corr *c,
							     const struct ra_corr_const *k, const double *g,
							     double *w)
{
	if (!k->eiv) {
		*w = k->w2;
		return k->rc2;
	}
	const double *R = m->rot.r;
	double gx[3];
	for (int b = 0; b < 3; b++)
		gx[b] = g[0] * R[b] + g[1] * R[3 + b] + g[2] * R[6 + b];
	double v = k->w2 + ra_model_quad3(gx, c->x_cov, gx);
	if (!(v > 0))
		return -EINVAL;
	*w = 1.0 / sqrt(v);
	return 0;
}

/* One RCS item: r[1] and, when J is not NULL, J[np] over [p_z, θy, θx,
 * c0, c2] (np 5) or with c_φ (np 6). */
static inline __attribute__((always_inline)) int rcs_item(const struct ra_model *m, const struct ra_corr *c,
							   const struct ra_corr_const *k, unsigned np, double *r,
							   double *J)
{
	const double *f = m->full;
	double xr[3], g[3];
	mv3(m->rot.r, c->x, xr);
	for (int a = 0; a < 3; a++)
		xr[a] += f[RA_PX + a];
	double rho2 = xr[0] * xr[0] + xr[1] * xr[1];
	double rho = sqrt(rho2);
	double rng = sqrt(rho2 + xr[2] * xr[2]);
	if (!(rho > 0))
		return -EDOM;
	double psi = atan2(xr[2], rho) * RA_RAD2DEG;
	double c2 = f[RA_FULL_C2];
	double phi = c->azimuth_rad * RA_RAD2DEG;
	r[0] = c->rcs_dbsm - (c2 * psi * psi + f[RA_FULL_C0] + f[RA_FULL_CPHI] * phi * phi);
	bool eiv = m->weighted && k->eiv;
	if (J || eiv) {
		double dpsi[3] = {-xr[0] * xr[2] / (rho * rng * rng) * RA_RAD2DEG,
				  -xr[1] * xr[2] / (rho * rng * rng) * RA_RAD2DEG, rho / (rng * rng) * RA_RAD2DEG};
		for (int a = 0; a < 3; a++)
			g[a] = 2.0 * c2 * psi * dpsi[a];
	}
	if (J) {
		double dy[3], dx[3];
		mv3(m->rot.d[1], c->x, dy);
		mv3_x(m->rot.d[2], c->x, dx);
		J[0] = -g[2];
		J[1] = -(g[0] * dy[0] + g[1] * dy[1] + g[2] * dy[2]);
		J[2] = -(g[0] * dx[0] + g[1] * dx[1] + g[2] * dx[2]);
		J[3] = -1.0;
		J[4] = -psi * psi;
		if (np == 6)
			J[5] = -phi * phi;
	}
	if (!m->weighted)
		return 0;
	double w;
	int rc = rcs_weight(m, c, k, g, &w);
	if (rc)
		return rc;
	r[0] *= w;
	for (unsigned j = 0; J && j < np; j++)
		J[j] *= w;
	return 0;
}

/* Two doubles in one register (SSE2, NEON): JᵀJ and Jᵀr are summed two
 * columns at a time, each lane the scalar expression of lm_priv.h's
 * ra_lm_accumulate (products of the same operands, added in the same
 * order), so the sums are its own bit for bit. */
typedef double v2d __attribute__((vector_size(16)));

/* The normal equations of a pass, ld = 2·nb columns (np padded to even):
 * A[a·nb + B] holds JᵀJ[a][2B, 2B+1] for the blocks B ≥ a/2, g[B] Jᵀr. */
struct acc {
	v2d A[8 * 4], g[4];
	double c;
};

/* Add one item (J[dim][ld], r[dim], weight w; mult: w is not 1). */
static inline __attribute__((always_inline)) void acc_item(struct acc *s, unsigned np, unsigned dim, const double *J,
							    const double *r, double w, bool mult)
{
	const unsigned nb = (np + 1) / 2;
	v2d Jv[2][4];
#pragma GCC unroll 2
	for (unsigned q = 0; q < dim; q++)
#pragma GCC unroll 4
		for (unsigned B = 0; B < nb; B++)
			Jv[q][B] = (v2d){J[q * 2 * nb + 2 * B], J[q * 2 * nb + 2 * B + 1]};
#pragma GCC unroll 4
	for (unsigned B = 0; B < nb; B++) {
		v2d t = Jv[0][B] * r[0];
		if (dim > 1)
			t += Jv[1][B] * r[1];
		s->g[B] += mult ? w * t : t;
	}
#pragma GCC unroll 8
	for (unsigned a = 0; a < np; a++)
#pragma GCC unroll 4
		for (unsigned B = a / 2; B < nb; B++) {
			v2d t = J[a] * Jv[0][B];
			if (dim > 1)
				t += J[2 * nb + a] * Jv[1][B];
			s->A[a * nb + B] += mult ? w * t : t;
		}
}

/* Two items at once, one in each lane (the chains of square roots and
 * divisions of two items overlap): every lane computes pc_item's and
 * rcs_item's expressions on its own item, so each item's r and J are
 * those bit for bit; they are then added one item after the other. */
static inline __attribute__((always_inline)) v2d vsqrt(v2d x)
{
#if defined(__SSE2__)
	return _mm_sqrt_pd(x);
#elif defined(__aarch64__)
	return (v2d)vsqrtq_f64((float64x2_t)x);
#else
	return (v2d){sqrt(x[0]), sqrt(x[1])};
#endif
}

#define LANES(field) ((v2d){c0->field, c1->field})

/* w = R·x_s, x_r = w + p of two items; false when ρ is not positive in
 * either (the scalar path then gives eval's error at the right item). */
static inline __attribute__((always_inline)) bool pair_point(const struct ra_model *m, const struct ra_corr *c0,
							      const struct ra_corr *c1, v2d *w, v2d *xr, v2d *rho2,
							      v2d *rho, v2d *rng)
{
	const double *R = m->rot.r, *f = m->full;
	v2d x0 = LANES(x[0]), x1 = LANES(x[1]), x2 = LANES(x[2]);
	for (int a = 0; a < 3; a++) {
		w[a] = R[3 * a] * x0 + R[3 * a + 1] * x1 + R[3 * a + 2] * x2;
		xr[a] = w[a] + f[RA_PX + a];
	}
	*rho2 = xr[0] * xr[0] + xr[1] * xr[1];
	*rho = vsqrt(*rho2);
	*rng = vsqrt(*rho2 + xr[2] * xr[2]);
	return (*rho)[0] > 0 && (*rho)[1] > 0;
}

/* dR/dθy·x_s and dR/dθx·x_s of two items (mv3, mv3_x). */
static inline __attribute__((always_inline)) void pair_dyx(const struct ra_model *m, const struct ra_corr *c0,
							    const struct ra_corr *c1, v2d *dy, v2d *dx)
{
	const double *D = m->rot.d[1], *E = m->rot.d[2];
	v2d x0 = LANES(x[0]), x1 = LANES(x[1]), x2 = LANES(x[2]);
	for (int a = 0; a < 3; a++) {
		dy[a] = D[3 * a] * x0 + D[3 * a + 1] * x1 + D[3 * a + 2] * x2;
		dx[a] = E[3 * a + 1] * x1 + E[3 * a + 2] * x2;
	}
}

/* pc_item for two items, unweighted or weighted by the table's W (no
 * x_cov, no error); J[lane][2·ld]. */
static inline __attribute__((always_inline)) bool pc_pair(const struct ra_model *m, const struct ra_corr *c0,
							   const struct ra_corr *c1, const struct ra_corr_const *k0,
							   const struct ra_corr_const *k1, unsigned np, unsigned ld,
							   double r[2][2], double J[2][16])
{
	v2d w[3], xr[3], rho2, rho, rng, dy[3], dx[3], g[2][3], Jv[2][7], rv[2];
	if (!pair_point(m, c0, c1, w, xr, &rho2, &rho, &rng))
		return false;
	v2d mr = LANES(range_m) - m->full[RA_DR];
	v2d cs = {k0->cs, k1->cs}, sn = {k0->sn, k1->sn};
	v2d s = rng / rho;
	rv[0] = mr * cs - s * xr[0];
	rv[1] = mr * sn - s * xr[1];
	v2d kk = -xr[2] * xr[2] / (rng * rho2 * rho);
	v2d ds[3] = {xr[0] * kk, xr[1] * kk, xr[2] / (rng * rho)};
	for (int a = 0; a < 3; a++) {
		g[0][a] = xr[0] * ds[a];
		g[1][a] = xr[1] * ds[a];
	}
	g[0][0] += s;
	g[1][1] += s;
	pair_dyx(m, c0, c1, dy, dx);
	for (unsigned q = 0; q < 2; q++) {
		for (int a = 0; a < 3; a++)
			Jv[q][a] = -g[q][a];
		Jv[q][3] = -(g[q][0] * -w[1] + g[q][1] * w[0]);
		Jv[q][4] = -(g[q][0] * dy[0] + g[q][1] * dy[1] + g[q][2] * dy[2]);
		Jv[q][5] = -(g[q][0] * dx[0] + g[q][1] * dx[1] + g[q][2] * dx[2]);
	}
	Jv[0][6] = -cs;
	Jv[1][6] = -sn;
	if (m->weighted) {
		v2d W[4];
		for (int e = 0; e < 4; e++)
			W[e] = (v2d){k0->w1[e], k1->w1[e]};
		v2d r0 = rv[0], r1 = rv[1];
		rv[0] = W[0] * r0 + W[1] * r1;
		rv[1] = W[2] * r0 + W[3] * r1;
		for (unsigned j = 0; j < np; j++) {
			v2d a = Jv[0][j], b = Jv[1][j];
			Jv[0][j] = W[0] * a + W[1] * b;
			Jv[1][j] = W[2] * a + W[3] * b;
		}
	}
	for (int l = 0; l < 2; l++) {
		for (unsigned q = 0; q < 2; q++) {
			r[l][q] = rv[q][l];
			for (unsigned j = 0; j < np; j++)
				J[l][q * ld + j] = Jv[q][j][l];
		}
	}
	return true;
}

/* rcs_item for two items, unweighted or weighted by the table's 1/σ. */
static inline __attribute__((always_inline)) bool rcs_pair(const struct ra_model *m, const struct ra_corr *c0,
							    const struct ra_corr *c1, const struct ra_corr_const *k0,
							    const struct ra_corr_const *k1, unsigned np, double r[2][2],
							    double J[2][16])
{
	const double *f = m->full;
	v2d w[3], xr[3], rho2, rho, rng, dy[3], dx[3], g[3], Jv[6];
	if (!pair_point(m, c0, c1, w, xr, &rho2, &rho, &rng))
		return false;
	v2d psi = (v2d){atan2(xr[2][0], rho[0]), atan2(xr[2][1], rho[1])} * RA_RAD2DEG;
	double c2 = f[RA_FULL_C2];
	v2d phi = LANES(azimuth_rad) * RA_RAD2DEG;
	v2d rv = LANES(rcs_dbsm) - (c2 * psi * psi + f[RA_FULL_C0] + f[RA_FULL_CPHI] * phi * phi);
	v2d dpsi[3] = {-xr[0] * xr[2] / (rho * rng * rng) * RA_RAD2DEG,
		       -xr[1] * xr[2] / (rho * rng * rng) * RA_RAD2DEG, rho / (rng * rng) * RA_RAD2DEG};
	for (int a = 0; a < 3; a++)
		g[a] = 2.0 * c2 * psi * dpsi[a];
	pair_dyx(m, c0, c1, dy, dx);
	Jv[0] = -g[2];
	Jv[1] = -(g[0] * dy[0] + g[1] * dy[1] + g[2] * dy[2]);
	Jv[2] = -(g[0] * dx[0] + g[1] * dx[1] + g[2] * dx[2]);
	Jv[3] = (v2d){-1.0, -1.0};
	Jv[4] = -psi * psi;
	Jv[5] = -phi * phi;
	if (m->weighted) {
		v2d wt = {k0->w2, k1->w2};
		rv *= wt;
		for (unsigned j = 0; j < np; j++)
			Jv[j] *= wt;
	}
	for (int l = 0; l < 2; l++) {
		r[l][0] = rv[l];
		for (unsigned j = 0; j < np; j++)
			J[l][j] = Jv[j][l];
	}
	return true;
}

/* Whether two items can go through a pair: the table's weights hold
 * (no x_cov, whitening without error). */
static inline bool pair_ok(const struct ra_model *m, const struct ra_corr_const *k0, const struct ra_corr_const *k1,
			   bool pc)
{
	if (!m->weighted)
		return true;
	if (k0->eiv || k1->eiv)
		return false;
	return pc ? !k0->rc1 && !k1->rc1 : !k0->rc2 && !k1->rc2;
}

/* The constants of item i: the table's, or made in *one. */
static inline __attribute__((always_inline)) const struct ra_corr_const *item_consts(const struct ra_model *m, size_t i,
										       struct ra_corr_const *one)
{
	if (m->consts)
		return &m->consts[i];
	ra_corr_consts_fill(&m->corr[i], 1, m->kind, m->weighted, &m->noise,
			    m->rcs_extra_var ? m->rcs_extra_var + i : NULL, one);
	return one;
}

/* Add one item's r[dim] (and J) to s. */
static inline __attribute__((always_inline)) void add_item(struct acc *s, unsigned np, unsigned dim, const double *J,
							    const double *r, double w, bool mult)
{
	for (unsigned q = 0; q < dim; q++)
		s->c += mult ? w * r[q] * r[q] : r[q] * r[q];
	if (J)
		acc_item(s, np, dim, J, r, w, mult);
}

/* One item on its own (pc_item, rcs_item) into s. */
static inline __attribute__((always_inline)) int one_item(const struct ra_model *m, size_t i,
							   const struct ra_corr_const *k, double w, bool want_j,
							   struct acc *s, bool pc, unsigned np, bool mult)
{
	const unsigned dim = pc ? 2 : 1, ld = np + (np & 1);
	double r[2], J[2 * 8];
	J[ld - 1] = J[2 * ld - 1] = 0.0; /* the padding column of an odd np */
	int rc = pc ? pc_item(m, &m->corr[i], k, np, ld, r, want_j ? J : NULL)
		    : rcs_item(m, &m->corr[i], k, np, r, want_j ? J : NULL);
	if (rc < 0)
		return rc;
	add_item(s, np, dim, want_j ? J : NULL, r, w, mult);
	return 0;
}

static inline size_t next_item(const uint32_t *mult, size_t i, size_t n)
{
	while (mult && i < n && !mult[i])
		i++;
	return i;
}

/* Items i[0], i[1] as a pair into r, J, w (false: they cannot go as one). */
static inline __attribute__((always_inline)) bool try_pair(const struct ra_model *m, const uint32_t *mult,
							    const size_t *i, struct ra_corr_const *one, bool pc,
							    unsigned np, double r[2][2], double J[2][16], double *w)
{
	const unsigned ld = np + (np & 1);
	const struct ra_corr_const *k0 = item_consts(m, i[0], &one[0]), *k1 = item_consts(m, i[1], &one[1]);
	w[0] = mult ? (double)mult[i[0]] : 1.0;
	w[1] = mult ? (double)mult[i[1]] : 1.0;
	J[0][ld - 1] = J[0][2 * ld - 1] = J[1][ld - 1] = J[1][2 * ld - 1] = 0.0;
	if (!pair_ok(m, k0, k1, pc))
		return false;
	return pc ? pc_pair(m, &m->corr[i[0]], &m->corr[i[1]], k0, k1, np, ld, r, J)
		  : rcs_pair(m, &m->corr[i[0]], &m->corr[i[1]], k0, k1, np, r, J);
}

/* The pass of one model (pc: point–circle, else RCS) over np parameters,
 * with or without multiplicities: lm.c's loop over eval, written out. The
 * items go four at a time where they can, two pairs computed before
 * either is added, so four items' square roots and divisions are in
 * flight together; then one by one, in order, into the sums. */
static inline __attribute__((always_inline)) int run_pass(const struct ra_model *m, const uint32_t *mult, double *jtj,
							   double *jtr, double *sum, bool pc, unsigned np)
{
	const unsigned dim = pc ? 2 : 1, nb = (np + 1) / 2;
	struct acc s = {.c = 0.0};
	size_t i[4];
	i[0] = next_item(mult, 0, m->n);
	while (i[0] < m->n) {
		for (int q = 1; q < 4; q++)
			i[q] = next_item(mult, i[q - 1] + (i[q - 1] < m->n), m->n);
		struct ra_corr_const one[4];
		double r[4][2], J[4][16], w[4];
		if (jtj && i[1] < m->n && try_pair(m, mult, i, one, pc, np, r, J, w)) {
			int done = 2;
			if (i[3] < m->n && try_pair(m, mult, i + 2, one + 2, pc, np, r + 2, J + 2, w + 2))
				done = 4;
			for (int q = 0; q < done; q++)
				add_item(&s, np, dim, J[q], r[q], w[q], mult != NULL);
			i[0] = next_item(mult, i[done - 1] + 1, m->n);
			continue;
		}
		const struct ra_corr_const *k = item_consts(m, i[0], &one[0]);
		int rc = one_item(m, i[0], k, mult ? (double)mult[i[0]] : 1.0, jtj != NULL, &s, pc, np, mult != NULL);
		if (rc < 0)
			return rc;
		i[0] = i[1];
	}
	*sum = s.c;
	for (unsigned a = 0; jtj && a < np; a++) {
		jtr[a] += s.g[a / 2][a % 2];
		for (unsigned b = a; b < np; b++)
			jtj[a * np + b] += s.A[a * nb + b / 2][b % 2];
	}
	return 0;
}

int ra_model_pass(void *ctx, const uint32_t *mult, double *jtj, double *jtr, double *sum)
{
	const struct ra_model *m = ctx;
	/* each case its own copy of the loop, sizes and the weight constant */
	switch (m->pass_kind) {
	case RA_PASS_PC6:
		return mult ? run_pass(m, mult, jtj, jtr, sum, true, 6) : run_pass(m, NULL, jtj, jtr, sum, true, 6);
	case RA_PASS_PC7:
		return mult ? run_pass(m, mult, jtj, jtr, sum, true, 7) : run_pass(m, NULL, jtj, jtr, sum, true, 7);
	case RA_PASS_RCS5:
		return mult ? run_pass(m, mult, jtj, jtr, sum, false, 5) : run_pass(m, NULL, jtj, jtr, sum, false, 5);
	case RA_PASS_RCS6:
		return mult ? run_pass(m, mult, jtj, jtr, sum, false, 6) : run_pass(m, NULL, jtj, jtr, sum, false, 6);
	}
	return -EINVAL;
}
