/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw from its Doppler (radalign/doppler_yaw.h). */
#include "radalign/doppler_yaw.h"

#include <errno.h>
#include <stdbool.h>
#include <math.h>
#include <string.h>

#include "util/rng.h"

#define MIN_INLIERS 10
#define LM_MAX_ITER 50
#define OUTER_PASSES 4

void ra_dop_opts_default(struct ra_dop_opts *o)
{
	o->rr_sigma = 0.05;
	o->az_sigma = 0.01;
	o->inlier_k = 3.0;
	o->iterations = 300;
	o->seed = 17;
	o->min_speed = 0.2;
}

double ra_dop_model(double psi, double v, double az, double jac[2])
{
	double c = cos(az + psi), s = sin(az + psi);
	if (jac) {
		jac[0] = v * s;
		jac[1] = -c;
	}
	return -v * c;
}

double ra_dop_sigma(const struct ra_dop_opts *o, double psi, double v, double az)
{
	double a = v * sin(az + psi) * o->az_sigma;
	return sqrt(o->rr_sigma * o->rr_sigma + a * a);
}

/* (a, b) = (v·cos ψ, −v·sin ψ) make the model linear: v_r = −a·cos φ − b·sin φ. */
static void from_ab(double a, double b, double *psi, double *v)
{
	*v = hypot(a, b);
	*psi = atan2(-b, a);
}

/* The minimal model through detections i and j; false when their azimuths
 * are too close to tell the two components apart. */
static int pair_model(const struct ra_dop_det *di, const struct ra_dop_det *dj, double *psi, double *v)
{
	double ci = cos(di->azimuth), si = sin(di->azimuth), cj = cos(dj->azimuth), sj = sin(dj->azimuth);
	double det = ci * sj - si * cj;
	if (fabs(det) < 0.05) /* about 3° apart */
		return 0;
	/* −[ci si; cj sj]·[a b]ᵀ = [ri rj]ᵀ */
	double a = -(di->range_rate * sj - dj->range_rate * si) / det;
	double b = -(ci * dj->range_rate - cj * di->range_rate) / det;
	from_ab(a, b, psi, v);
	return 1;
}

/* MSAC's cost of a model: each detection's (e/σ)², capped at k². */
static double msac_cost(const struct ra_dop_det *d, size_t n, const struct ra_dop_opts *o, double psi, double v)
{
	double cost = 0, k2 = o->inlier_k * o->inlier_k;
	for (size_t i = 0; i < n; i++) {
		double e = (d[i].range_rate - ra_dop_model(psi, v, d[i].azimuth, NULL)) / ra_dop_sigma(o, psi, v, d[i].azimuth);
		cost += e * e < k2 ? e * e : k2;
	}
	return cost;
}

static size_t mark_inliers(const struct ra_dop_det *d, size_t n, const struct ra_dop_opts *o, double psi, double v,
			   unsigned char *in)
{
	size_t m = 0;
	for (size_t i = 0; i < n; i++) {
		double e = (d[i].range_rate - ra_dop_model(psi, v, d[i].azimuth, NULL)) / ra_dop_sigma(o, psi, v, d[i].azimuth);
		in[i] = fabs(e) <= o->inlier_k;
		m += in[i];
	}
	return m;
}

static int ransac(const struct ra_dop_det *d, size_t n, const struct ra_dop_opts *o, double *psi, double *v)
{
	struct ra_rng g;
	ra_rng_seed(&g, o->seed);
	double best = INFINITY;
	for (unsigned it = 0; it < o->iterations; it++) {
		size_t i = (size_t)ra_rng_below(&g, n), j = (size_t)ra_rng_below(&g, n);
		double p, s;
		if (i == j || !pair_model(&d[i], &d[j], &p, &s) || s < o->min_speed)
			continue;
		double c = msac_cost(d, n, o, p, s);
		if (c < best) {
			best = c;
			*psi = p;
			*v = s;
		}
	}
	return isfinite(best) ? 0 : -ENODATA;
}

/* JᵀWJ, JᵀWe and χ² over the inliers at (ψ, v), with σ_i at (ψ0, v0). */
static double normal_eq(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
			double psi, double v, double psi0, double v0, double H[4], double g[2])
{
	double chi2 = 0;
	memset(H, 0, 4 * sizeof *H);
	g[0] = g[1] = 0;
	for (size_t i = 0; i < n; i++) {
		if (!in[i])
			continue;
		double J[2], s = ra_dop_sigma(o, psi0, v0, d[i].azimuth), w = 1.0 / (s * s);
		double e = d[i].range_rate - ra_dop_model(psi, v, d[i].azimuth, J);
		chi2 += e * e * w;
		H[0] += J[0] * J[0] * w, H[1] += J[0] * J[1] * w, H[3] += J[1] * J[1] * w;
		g[0] += J[0] * e * w, g[1] += J[1] * e * w;
	}
	H[2] = H[1];
	return chi2;
}

/* Levenberg–Marquardt on (ψ, v) over the inliers, their weights held at
 * the start (the outer passes update them). Iterations used, or -EDOM. */
static int lm(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o, double *psi,
	      double *v, double *chi2)
{
	double p0 = *psi, v0 = *v, lambda = 1e-3, H[4], g[2];
	double c = normal_eq(d, n, in, o, *psi, *v, p0, v0, H, g);
	for (int it = 1; it <= LM_MAX_ITER; it++) {
		double A0 = H[0] * (1 + lambda), A3 = H[3] * (1 + lambda), det = A0 * A3 - H[1] * H[1];
		if (!(fabs(det) > 0))
			return -EDOM;
		double dp = (A3 * g[0] - H[1] * g[1]) / det, dv = (A0 * g[1] - H[1] * g[0]) / det;
		double H2[4], g2[2];
		double c2 = normal_eq(d, n, in, o, *psi + dp, *v + dv, p0, v0, H2, g2);
		if (c2 <= c) {
			*psi += dp, *v += dv;
			memcpy(H, H2, sizeof H2);
			memcpy(g, g2, sizeof g2);
			bool done = c - c2 <= 1e-10 * (1 + c) && fabs(dp) < 1e-9 && fabs(dv) < 1e-9;
			c = c2;
			lambda = fmax(lambda / 10, 1e-12);
			if (done) {
				*chi2 = c;
				return it;
			}
		} else {
			lambda *= 10;
			if (lambda > 1e12) { /* no step lowers χ²: at the minimum to rounding */
				*chi2 = c;
				return it;
			}
		}
	}
	*chi2 = c;
	return LM_MAX_ITER;
}

/* v > 0 and ψ in (−π, π]: (ψ + π, −v) is the same motion. */
static void normalise(double *psi, double *v)
{
	if (*v < 0) {
		*v = -*v;
		*psi += M_PI;
	}
	*psi = atan2(sin(*psi), cos(*psi));
}

/* The result at (ψ, v) over the inliers: the CRLB and the residuals. */
static int finish(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
		  double psi, double v, struct ra_dop_fit *f)
{
	double H[4], g[2], ss = 0;
	f->chi2 = normal_eq(d, n, in, o, psi, v, psi, v, H, g);
	double det = H[0] * H[3] - H[1] * H[1];
	if (!(det > 0) || !isfinite(det))
		return -EDOM;
	f->cov[0] = H[3] / det, f->cov[1] = f->cov[2] = -H[1] / det, f->cov[3] = H[0] / det;
	f->psi = psi, f->v = v;
	f->sigma_psi = sqrt(f->cov[0]);
	f->sigma_v = sqrt(f->cov[3]);
	f->used = 0;
	for (size_t i = 0; i < n; i++) {
		if (!in[i])
			continue;
		double e = d[i].range_rate - ra_dop_model(psi, v, d[i].azimuth, NULL);
		ss += e * e;
		f->used++;
	}
	f->rejected = n - f->used;
	f->rms_mps = f->used ? sqrt(ss / (double)f->used) : NAN;
	return 0;
}

int ra_dop_fit(const struct ra_dop_det *d, size_t n, const struct ra_dop_opts *o, unsigned char *inlier,
	       struct ra_dop_fit *out)
{
	memset(out, 0, sizeof *out);
	double psi = 0, v = 0, chi2 = 0;
	if (n < MIN_INLIERS || ransac(d, n, o, &psi, &v))
		return -ENODATA;
	size_t m = mark_inliers(d, n, o, psi, v, inlier);
	/* refit, take the static set again with the better model, until it settles */
	for (int pass = 0; pass < OUTER_PASSES; pass++) {
		if (m < MIN_INLIERS)
			return -ENODATA;
		int it = lm(d, n, inlier, o, &psi, &v, &chi2);
		if (it < 0)
			return it;
		out->lm_iterations += (unsigned)it;
		size_t before = m, changed = 0;
		for (size_t i = 0; i < n; i++) {
			double e = (d[i].range_rate - ra_dop_model(psi, v, d[i].azimuth, NULL)) /
				   ra_dop_sigma(o, psi, v, d[i].azimuth);
			unsigned char now = fabs(e) <= o->inlier_k;
			changed += now != inlier[i];
			inlier[i] = now;
		}
		m = 0;
		for (size_t i = 0; i < n; i++)
			m += inlier[i];
		if (!changed && m == before)
			break;
	}
	if (m < MIN_INLIERS)
		return -ENODATA;
	normalise(&psi, &v);
	return finish(d, n, inlier, o, psi, v, out);
}

/* The elevation e in the radar's frame of the direction at azimuth az whose
 * elevation over the ground (normal up) is el: up·u(az, e) = sin el, i.e.
 * A·cos e + B·sin e = sin el, the root near el. */
static double radar_elevation(const double up[3], double az, double el)
{
	double A = up[0] * cos(az) + up[1] * sin(az), B = up[2], R = hypot(A, B), s = sin(el) / R;
	return atan2(B, A) - acos(s > 1 ? 1 : s < -1 ? -1 : s);
}

/* Weighted least squares of rr on (1, cos φ, sin φ) over the inliers, the
 * weights at (psi0, v): x and, if inv is given, the normal matrix's inverse.
 * false when singular. */
static bool lsq3(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
		 double psi0, double v, const double *rr, double x[3], double inv[9])
{
	double H[9] = {0}, g[3] = {0};
	for (size_t i = 0; i < n; i++) {
		if (!in[i])
			continue;
		double sg = ra_dop_sigma(o, psi0, v, d[i].azimuth), w = 1 / (sg * sg);
		double J[3] = {1, cos(d[i].azimuth), sin(d[i].azimuth)};
		for (int a = 0; a < 3; a++) {
			g[a] += w * J[a] * rr[i];
			for (int b = 0; b < 3; b++)
				H[a * 3 + b] += w * J[a] * J[b];
		}
	}
	double c[9] = {H[4] * H[8] - H[5] * H[7], H[2] * H[7] - H[1] * H[8], H[1] * H[5] - H[2] * H[4],
		       H[5] * H[6] - H[3] * H[8], H[0] * H[8] - H[2] * H[6], H[2] * H[3] - H[0] * H[5],
		       H[3] * H[7] - H[4] * H[6], H[1] * H[6] - H[0] * H[7], H[0] * H[4] - H[1] * H[3]};
	double det = H[0] * c[0] + H[1] * c[3] + H[2] * c[6];
	if (!(fabs(det) > 0))
		return false;
	for (int a = 0; a < 3; a++)
		x[a] = (c[a * 3] * g[0] + c[a * 3 + 1] * g[1] + c[a * 3 + 2] * g[2]) / det;
	for (int k = 0; inv && k < 9; k++)
		inv[k] = c[k] / det;
	return true;
}

int ra_dop_offset(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
		  double psi, double v, double *scratch, double *offset, double *sigma)
{
	for (size_t i = 0; i < n; i++)
		scratch[i] = d[i].range_rate;
	double x[3], inv[9];
	if (!lsq3(d, n, in, o, psi, v, scratch, x, inv))
		return -EDOM;
	*offset = x[0];
	*sigma = sqrt(fmax(0, inv[0]));
	return 0;
}

double ra_dop_tilted_psi(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
			 double v, const double dir[3], const double up[3], double dh, double *scratch, double *offset)
{
	/* v_r = −a·cos φ − b·sin φ, linear in (a, b): the fit's minimum in closed form */
	double psi0 = atan2(-dir[1], dir[0]), Scc = 0, Scs = 0, Sss = 0, Sc = 0, Ss = 0;
	for (size_t i = 0; i < n; i++) {
		if (!in[i])
			continue;
		double r = d[i].range, el = r > 0 && isfinite(r) ? asin(fmax(-1, fmin(1, dh / r))) : 0;
		double az = d[i].azimuth, e = radar_elevation(up, az, el), c = cos(az), s = sin(az);
		double rr = -v * (dir[0] * cos(e) * c + dir[1] * cos(e) * s + dir[2] * sin(e));
		if (scratch)
			scratch[i] = rr;
		double sg = ra_dop_sigma(o, psi0, v, az), w = 1 / (sg * sg);
		Scc += w * c * c, Scs += w * c * s, Sss += w * s * s, Sc += w * c * rr, Ss += w * s * rr;
	}
	double det = Scc * Sss - Scs * Scs;
	if (!(det > 0))
		return NAN;
	double a = -(Sss * Sc - Scs * Ss) / det, b = -(Scc * Ss - Scs * Sc) / det, x[3];
	if (scratch && offset)
		*offset = lsq3(d, n, in, o, psi0, v, scratch, x, NULL) ? x[0] : NAN;
	return atan2(-b, a);
}
