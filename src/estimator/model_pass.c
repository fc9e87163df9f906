/* SPDX-License-Identifier: Apache-2.0 */
/* The two steps' passes over all items at once (issue #20): model.c's eval
 * written out for the point–circle model over p, θ (and Δr) and the RCS
 * model over p_z, θy, θx, c0, c2 (and c_φ), with only the free columns'
 * derivatives, no call per item, and the per-correspondence constants
 * (the azimuth's cos and sin, a weighted fit's whitening) read from a table
 * made once per solve. Every value is computed by the same expression as in
 * eval, in the same order, so the sums are eval's bit for bit (the
 * estimator's tests compare them, and the solvers' results, exactly). */
#include "estimator/lm_priv.h"
#include "estimator/model_priv.h"
#include "util/units.h"

#include <errno.h>
#include <math.h>

/* ra_mat3_apply written out (the same products, summed in the same order):
 * the compiler does not unroll its loop at -O2. */
static inline __attribute__((always_inline)) void mv3(const double *m, const double *x, double *y)
{
	y[0] = m[0] * x[0] + m[1] * x[1] + m[2] * x[2];
	y[1] = m[3] * x[0] + m[4] * x[1] + m[5] * x[2];
	y[2] = m[6] * x[0] + m[7] * x[1] + m[8] * x[2];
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
	double xr[3], g[2][3];
	mv3(m->rot.r, c->x, xr);
	for (int a = 0; a < 3; a++)
		xr[a] += f[RA_PX + a];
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
		for (int a = 0; a < 3; a++) {
			g[0][a] = xr[0] * ds[a] + (a == 0 ? s : 0.0);
			g[1][a] = xr[1] * ds[a] + (a == 1 ? s : 0.0);
		}
	}
	if (J) {
		double dx[3][3];
		for (int j = 0; j < 3; j++)
			mv3(m->rot.d[j], c->x, dx[j]);
		for (unsigned q = 0; q < 2; q++) {
			double *Jq = J + q * ld;
			for (int a = 0; a < 3; a++)
				Jq[a] = -g[q][a];
			for (int j = 0; j < 3; j++)
				Jq[3 + j] = -(g[q][0] * dx[j][0] + g[q][1] * dx[j][1] + g[q][2] * dx[j][2]);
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
		mv3(m->rot.d[2], c->x, dx);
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
static inline __attribute__((always_inline)) void acc_item(struct acc *s, unsigned nb, unsigned dim, const double *J,
							    const double *r, double w, bool mult)
{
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
	for (unsigned a = 0; a < 2 * nb; a++)
#pragma GCC unroll 4
		for (unsigned B = a / 2; B < nb; B++) {
			v2d t = J[a] * Jv[0][B];
			if (dim > 1)
				t += J[2 * nb + a] * Jv[1][B];
			s->A[a * nb + B] += mult ? w * t : t;
		}
}

/* The pass of one model (pc: point–circle, else RCS) over np parameters,
 * with or without multiplicities: lm.c's loop over eval, written out. */
static inline __attribute__((always_inline)) int run_pass(const struct ra_model *m, const uint32_t *mult, double *jtj,
							   double *jtr, double *sum, bool pc, unsigned np)
{
	const unsigned dim = pc ? 2 : 1, nb = (np + 1) / 2, ld = 2 * nb;
	struct acc s = {.c = 0.0};
	for (size_t i = 0; i < m->n; i++) {
		double w = mult ? (double)mult[i] : 1.0;
		if (w == 0.0)
			continue;
		struct ra_corr_const one;
		const struct ra_corr_const *k = m->consts ? &m->consts[i] : &one;
		if (!m->consts) {
			ra_corr_consts_fill(&m->corr[i], 1, m->kind, m->weighted, &m->noise,
					    m->rcs_extra_var ? m->rcs_extra_var + i : NULL, &one);
		}
		double r[2], J[2 * 8] = {0};
		int rc = pc ? pc_item(m, &m->corr[i], k, np, ld, r, jtj ? J : NULL)
			    : rcs_item(m, &m->corr[i], k, np, r, jtj ? J : NULL);
		if (rc < 0)
			return rc;
		for (unsigned q = 0; q < dim; q++)
			s.c += mult ? w * r[q] * r[q] : r[q] * r[q];
		if (jtj)
			acc_item(&s, nb, dim, J, r, w, mult != NULL);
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
