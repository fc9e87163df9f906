/* SPDX-License-Identifier: Apache-2.0 */
/* The LiDAR path of the yaw (radalign/lidar_yaw.h): scans in the ground
 * plane, a planar point-to-line ICP between them, the direction of travel
 * over the drive and its yaw through the calibration. */
#include "radalign/lidar_yaw.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/sort.h"

#define H_MIN_M 0.25        /* above the ground: kerbs, the ground's own noise and slope left out */
#define H_MAX_M 2.5
#define R_MIN_M 2.0         /* nearer: the vehicle itself */
#define LINE_R_M 0.5        /* the neighbourhood of a line normal */
#define LINE_RATIO 0.15     /* λmin/λmax below it: line-like */
#define MIN_MATCHED 60
#define MAX_AXIS_SIGMA_M 0.05

_Static_assert(RA_LYAW_NN_SIDE * RA_LYAW_NN_CELL_MM >= 2 * RA_LYAW_RANGE_MM, "the neighbour grid covers the scan");
_Static_assert(RA_LYAW_VOX_SIDE * RA_LYAW_VOXEL_MM >= 2 * RA_LYAW_RANGE_MM, "the voxel grid covers the scan");
_Static_assert(RA_LYAW_MAX_PTS < 65535, "point indices fit uint16_t");

static double dot3(const double *a, const double *b)
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double *a, const double *b, double *c)
{
	c[0] = a[1] * b[2] - a[2] * b[1];
	c[1] = a[2] * b[0] - a[0] * b[2];
	c[2] = a[0] * b[1] - a[1] * b[0];
}

void ra_lyaw_basis(const double n[3], double e1[3], double e2[3])
{
	/* the LiDAR's x axis on the plane (an upright sensor: never along n) */
	double x[3] = {1, 0, 0}, k = n[0];
	double l = 0;
	for (int i = 0; i < 3; i++) {
		e1[i] = x[i] - k * n[i];
		l += e1[i] * e1[i];
	}
	l = sqrt(l);
	for (int i = 0; i < 3; i++)
		e1[i] /= l;
	cross3(n, e1, e2);
}

static int vox_cell(double u, double v)
{
	int ix = (int)floor((u + RA_LYAW_RANGE_M) / RA_LYAW_VOXEL_M);
	int iy = (int)floor((v + RA_LYAW_RANGE_M) / RA_LYAW_VOXEL_M);
	if (ix < 0 || iy < 0 || ix >= RA_LYAW_VOX_SIDE || iy >= RA_LYAW_VOX_SIDE)
		return -1;
	return iy * RA_LYAW_VOX_SIDE + ix;
}

static int nn_cell_xy(double u, double v, int *ix, int *iy)
{
	*ix = (int)floor((u + RA_LYAW_RANGE_M) / RA_LYAW_NN_CELL_M);
	*iy = (int)floor((v + RA_LYAW_RANGE_M) / RA_LYAW_NN_CELL_M);
	return *ix >= 0 && *iy >= 0 && *ix < RA_LYAW_NN_SIDE && *iy < RA_LYAW_NN_SIDE;
}

/* The neighbour grid of s's points (a counting sort into the cells). */
static void nn_build(struct ra_lyaw_ctx *c, const struct ra_lyaw_scan *s)
{
	const size_t cells = (size_t)RA_LYAW_NN_SIDE * RA_LYAW_NN_SIDE;
	memset(c->nn_start, 0, sizeof c->nn_start);
	int ix, iy;
	for (size_t i = 0; i < s->n_pts; i++)
		if (nn_cell_xy(s->xy[i][0], s->xy[i][1], &ix, &iy))
			c->nn_start[(size_t)iy * RA_LYAW_NN_SIDE + (size_t)ix + 1]++;
	for (size_t k = 0; k < cells; k++)
		c->nn_start[k + 1] += c->nn_start[k];
	/* fill: nn_start[k] walks to the next cell's start, then is restored */
	for (size_t i = 0; i < s->n_pts; i++)
		if (nn_cell_xy(s->xy[i][0], s->xy[i][1], &ix, &iy))
			c->nn_idx[c->nn_start[(size_t)iy * RA_LYAW_NN_SIDE + (size_t)ix]++] = (uint16_t)i;
	for (size_t k = cells; k > 0; k--)
		c->nn_start[k] = c->nn_start[k - 1];
	c->nn_start[0] = 0;
}

/* The line normal at point i from its neighbours within LINE_R_M (2 × 2 PCA). */
static void line_normal(const struct ra_lyaw_ctx *c, struct ra_lyaw_scan *s, size_t i)
{
	double mx = 0, my = 0, sxx = 0, sxy = 0, syy = 0, w = 0;
	const float *p = s->xy[i];
	int ix, iy;
	s->nrm[i][0] = s->nrm[i][1] = 0;
	if (!nn_cell_xy(p[0], p[1], &ix, &iy))
		return;
	for (int y = iy - 1; y <= iy + 1; y++)
		for (int x = ix - 1; x <= ix + 1; x++) {
			if (x < 0 || y < 0 || x >= RA_LYAW_NN_SIDE || y >= RA_LYAW_NN_SIDE)
				continue;
			size_t k = (size_t)y * RA_LYAW_NN_SIDE + (size_t)x;
			for (uint32_t j = c->nn_start[k]; j < c->nn_start[k + 1]; j++) {
				const float *q = s->xy[c->nn_idx[j]];
				double dx = q[0] - p[0], dy = q[1] - p[1];
				if (dx * dx + dy * dy > LINE_R_M * LINE_R_M)
					continue;
				w++, mx += dx, my += dy, sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
			}
		}
	if (w < 4)
		return;
	mx /= w, my /= w;
	sxx = sxx / w - mx * mx, sxy = sxy / w - mx * my, syy = syy / w - my * my;
	double tr = sxx + syy, det = sxx * syy - sxy * sxy, disc = sqrt(fmax(0, tr * tr / 4 - det));
	double lmax = tr / 2 + disc, lmin = tr / 2 - disc;
	if (!(lmax > 0) || lmin > LINE_RATIO * lmax)
		return;
	/* the normal: the eigenvector of lmin */
	double nx = sxy, ny = lmin - sxx;
	if (fabs(nx) + fabs(ny) < 1e-12)
		nx = lmin - syy, ny = sxy;
	double l = hypot(nx, ny);
	if (l < 1e-12)
		return;
	s->nrm[i][0] = (float)(nx / l);
	s->nrm[i][1] = (float)(ny / l);
}

void ra_lyaw_scan_build(struct ra_lyaw_ctx *c, const struct ra_lidar_pt *pts, size_t n, const double gn[3],
			double gd, double t, struct ra_lyaw_scan *s)
{
	s->t = t;
	for (int k = 0; k < 3; k++)
		s->n[k] = gn[k];
	ra_lyaw_basis(s->n, s->e1, s->e2);
	s->n_pts = 0;
	for (size_t i = 0; i < n; i++) {
		double p[3] = {pts[i].x, pts[i].y, pts[i].z};
		double h = dot3(s->n, p) + gd;
		if (h < H_MIN_M || h > H_MAX_M)
			continue;
		double u = dot3(s->e1, p), v = dot3(s->e2, p);
		int k = u * u + v * v < R_MIN_M * R_MIN_M ? -1 : vox_cell(u, v);
		if (k < 0)
			continue;
		uint16_t j = c->vox[k];
		if (!j) {
			if (s->n_pts == RA_LYAW_MAX_PTS)
				continue;
			j = (uint16_t)(++s->n_pts);
			c->vox[k] = j;
			c->cell[j - 1] = (uint32_t)k;
			c->acc[j - 1][0] = c->acc[j - 1][1] = 0;
			s->cnt[j - 1] = 0;
		}
		c->acc[j - 1][0] += (float)u, c->acc[j - 1][1] += (float)v;
		if (s->cnt[j - 1] < UINT16_MAX)
			s->cnt[j - 1]++;
	}
	for (size_t i = 0; i < s->n_pts; i++) {
		s->xy[i][0] = c->acc[i][0] / s->cnt[i];
		s->xy[i][1] = c->acc[i][1] / s->cnt[i];
		c->vox[c->cell[i]] = 0; /* the grid clean for the next scan */
	}
	nn_build(c, s);
	for (size_t i = 0; i < s->n_pts; i++)
		line_normal(c, s, i);
}

/* The nearest of a's points with a line normal to (u, v) within gate: its
 * index, or -1. */
static int nearest(const struct ra_lyaw_ctx *c, const struct ra_lyaw_scan *a, double u, double v, double gate)
{
	int ix, iy, best = -1, r = (int)ceil(gate / RA_LYAW_NN_CELL_M);
	double bd = gate * gate;
	nn_cell_xy(u, v, &ix, &iy);
	for (int y = iy - r; y <= iy + r; y++) {
		if (y < 0 || y >= RA_LYAW_NN_SIDE)
			continue;
		for (int x = ix - r; x <= ix + r; x++) {
			if (x < 0 || x >= RA_LYAW_NN_SIDE)
				continue;
			size_t k = (size_t)y * RA_LYAW_NN_SIDE + (size_t)x;
			for (uint32_t j = c->nn_start[k]; j < c->nn_start[k + 1]; j++) {
				unsigned q = c->nn_idx[j];
				if (a->nrm[q][0] == 0 && a->nrm[q][1] == 0)
					continue;
				double dx = a->xy[q][0] - u, dy = a->xy[q][1] - v, d = dx * dx + dy * dy;
				if (d < bd)
					bd = d, best = (int)q;
			}
		}
	}
	return best;
}

/* Solve the 3 × 3 symmetric H·x = g (Cramer); false when singular. inv: H⁻¹ (may be NULL). */
static bool solve3(const double H[9], const double g[3], double x[3], double inv[9])
{
	double c[9] = {H[4] * H[8] - H[5] * H[7], H[2] * H[7] - H[1] * H[8], H[1] * H[5] - H[2] * H[4],
		       H[5] * H[6] - H[3] * H[8], H[0] * H[8] - H[2] * H[6], H[2] * H[3] - H[0] * H[5],
		       H[3] * H[7] - H[4] * H[6], H[1] * H[6] - H[0] * H[7], H[0] * H[4] - H[1] * H[3]};
	double det = H[0] * c[0] + H[1] * c[3] + H[2] * c[6];
	if (!(fabs(det) > 1e-18))
		return false;
	for (int i = 0; i < 3; i++)
		x[i] = (c[i * 3] * g[0] + c[i * 3 + 1] * g[1] + c[i * 3 + 2] * g[2]) / det;
	if (inv)
		for (int i = 0; i < 9; i++)
			inv[i] = c[i] / det;
	return true;
}

struct icp_sums {
	double H[9], g[3], wrr;
	unsigned m;
};

/* One linearisation at x = (tx, ty, th): the weighted point-to-line sums
 * (Huber at k). */
static void icp_sums(const struct ra_lyaw_ctx *c, const struct ra_lyaw_scan *a, const struct ra_lyaw_scan *b,
		     const double x[3], double gate, double k, struct icp_sums *s)
{
	memset(s, 0, sizeof *s);
	double cs = cos(x[2]), sn = sin(x[2]);
	for (size_t i = 0; i < b->n_pts; i++) {
		double px = b->xy[i][0], py = b->xy[i][1];
		double u = cs * px - sn * py + x[0], v = sn * px + cs * py + x[1];
		int q = nearest(c, a, u, v, gate);
		if (q < 0)
			continue;
		double nx = a->nrm[q][0], ny = a->nrm[q][1];
		double r = nx * (u - a->xy[q][0]) + ny * (v - a->xy[q][1]);
		double J[3] = {nx, ny, nx * (-sn * px - cs * py) + ny * (cs * px - sn * py)};
		double w = fabs(r) <= k ? 1.0 : k / fabs(r);
		for (int p = 0; p < 3; p++) {
			s->g[p] -= w * J[p] * r;
			for (int q2 = 0; q2 < 3; q2++)
				s->H[p * 3 + q2] += w * J[p] * J[q2];
		}
		s->wrr += w * r * r;
		s->m++;
	}
}

int ra_lyaw_match(struct ra_lyaw_ctx *c, const struct ra_lyaw_scan *a, const struct ra_lyaw_scan *b,
		  const double guess[3], struct ra_lyaw_motion *m)
{
	static const double gates[] = {1.5, 1.0, 0.6, 0.35, 0.2, 0.2};
	double x[3] = {0, 0, 0};
	if (guess)
		memcpy(x, guess, sizeof x);
	memset(m, 0, sizeof *m);
	m->t0 = a->t, m->t1 = b->t;
	nn_build(c, a);
	struct icp_sums s = {0};
	for (size_t gi = 0; gi < sizeof gates / sizeof gates[0]; gi++) {
		double k = fmax(0.05, gates[gi] / 4);
		for (int it = 0; it < 10; it++) {
			icp_sums(c, a, b, x, gates[gi], k, &s);
			double dx[3];
			if (s.m < MIN_MATCHED || !solve3(s.H, s.g, dx, NULL))
				return -ENODATA;
			for (int p = 0; p < 3; p++)
				x[p] += dx[p];
			if (hypot(dx[0], dx[1]) < 1e-5 && fabs(dx[2]) < 1e-6)
				break;
		}
	}
	icp_sums(c, a, b, x, gates[sizeof gates / sizeof gates[0] - 1], 0.05, &s);
	double dx[3], inv[9];
	if (s.m < MIN_MATCHED || !solve3(s.H, s.g, dx, inv))
		return -ENODATA;
	double s2 = s.wrr / (s.m - 3);
	for (int i = 0; i < 9; i++)
		m->cov[i] = s2 * inv[i];
	m->tx = x[0], m->ty = x[1], m->th = x[2];
	m->rms_m = sqrt(s2);
	m->used = s.m;
	/* both axes held by the scene: a corridor of parallel walls slides along itself */
	m->ok = sqrt(m->cov[0]) < MAX_AXIS_SIGMA_M && sqrt(m->cov[4]) < MAX_AXIS_SIGMA_M;
	return m->ok ? 0 : -ENODATA;
}

static bool usable(const struct ra_lyaw_motion *m, double from, double to)
{
	return m->t0 >= from && m->t1 <= to && m->ok && hypot(m->tx, m->ty) > 1e-3;
}

/* The direction of the summed translations of the pairs flagged in use[lo, hi)
 * and its σ from the scatter of their steps across it; the summed step
 * along it. false with fewer than 3 pairs. */
static bool direction(const struct ra_lyaw_motion *m, const double *use, size_t lo, size_t hi, double *beta,
		      double *sigma, double *along, double *lat_rms)
{
	double sx = 0, sy = 0;
	size_t k = 0;
	for (size_t i = lo; i < hi; i++)
		if (use[i] > 0)
			sx += m[i].tx, sy += m[i].ty, k++;
	if (k < 3)
		return false;
	double b = atan2(sy, sx), cb = cos(b), sb = sin(b), a = 0, ee = 0;
	for (size_t i = lo; i < hi; i++)
		if (use[i] > 0) {
			double e = -m[i].tx * sb + m[i].ty * cb;
			a += m[i].tx * cb + m[i].ty * sb;
			ee += e * e;
		}
	double se = sqrt(ee / (double)(k - 1));
	*beta = b;
	*sigma = se * sqrt((double)k) / fmax(a, 1e-9);
	*along = a;
	if (lat_rms)
		*lat_rms = se;
	return true;
}

/* The turn: summed, and as a rate per metre over 2-s stretches (RMS). */
static void turns(const struct ra_lyaw_motion *m, size_t n, const double *use, double from, struct ra_lyaw_fit *f)
{
	double th[64] = {0}, len[64] = {0}, tot = 0, ss = 0;
	unsigned cnt[64] = {0};
	for (size_t i = 0; i < n; i++) {
		if (!(use[i] > 0))
			continue;
		unsigned b = (unsigned)fmin(63, (m[i].t0 - from) / 2.0);
		th[b] += m[i].th, len[b] += hypot(m[i].tx, m[i].ty), cnt[b]++;
		tot += m[i].th;
	}
	f->heading_change_deg = tot * 180 / M_PI;
	f->turn_stretches = 0;
	for (unsigned b = 0; b < 64; b++)
		if (cnt[b] >= 2 && len[b] > 0) {
			double r = th[b] / len[b] * 180 / M_PI;
			ss += r * r;
			f->turn_stretches++;
		}
	f->turn_deg_per_m = f->turn_stretches ? sqrt(ss / f->turn_stretches) : NAN;
}

/* Each quarter of the used pairs alone against the whole direction. */
static void quarters(const struct ra_lyaw_motion *m, size_t n, const double *use, struct ra_lyaw_fit *f)
{
	size_t bound[RA_LYAW_SEGMENTS + 1] = {0}, seen = 0;
	unsigned q = 1;
	for (size_t i = 0; i < n && q < RA_LYAW_SEGMENTS; i++) {
		seen += use[i] > 0;
		if (seen * RA_LYAW_SEGMENTS >= f->used * q)
			bound[q++] = i + 1;
	}
	while (q <= RA_LYAW_SEGMENTS)
		bound[q++] = n;
	f->segment_shift_deg = 0;
	for (unsigned k = 0; k < RA_LYAW_SEGMENTS; k++) {
		double b, s, a;
		f->segment_beta[k] = NAN;
		if (!direction(m, use, bound[k], bound[k + 1], &b, &s, &a, NULL))
			continue;
		f->segment_beta[k] = b;
		double dev = (fabs(ra_angle_diff(b, f->beta)) - 3 * s) * 180 / M_PI;
		if (dev > f->segment_shift_deg)
			f->segment_shift_deg = dev;
	}
}

int ra_lyaw_fit(const struct ra_lyaw_motion *m, size_t n, double from, double to, double *scratch,
		struct ra_lyaw_fit *f)
{
	memset(f, 0, sizeof *f);
	f->beta = f->sigma_beta = f->speed_mps = f->turn_deg_per_m = NAN;
	for (unsigned k = 0; k < RA_LYAW_SEGMENTS; k++)
		f->segment_beta[k] = NAN;
	double sx = 0, sy = 0;
	size_t k = 0;
	for (size_t i = 0; i < n; i++) {
		if (!(m[i].t0 >= from && m[i].t1 <= to))
			continue;
		f->pairs++;
		if (!usable(&m[i], from, to)) {
			f->failed++;
			continue;
		}
		sx += m[i].tx, sy += m[i].ty;
	}
	double ref = atan2(sy, sx);
	for (size_t i = 0; i < n; i++)
		if (usable(&m[i], from, to))
			scratch[k++] = ra_angle_diff(atan2(m[i].ty, m[i].tx), ref);
	if (k < 6)
		return -ENODATA;
	qsort(scratch, k, sizeof *scratch, ra_cmp_double);
	double med = scratch[k / 2];
	for (size_t i = 0; i < k; i++)
		scratch[i] = fabs(scratch[i] - med);
	qsort(scratch, k, sizeof *scratch, ra_cmp_double);
	double thr = fmax(4 * 1.4826 * scratch[k / 2], 0.5 * M_PI / 180);
	double t0 = INFINITY, t1 = -INFINITY, dt = 0;
	for (size_t i = 0; i < n; i++) {
		bool u = usable(&m[i], from, to) &&
			 fabs(ra_angle_diff(atan2(m[i].ty, m[i].tx), ref) - med) <= thr;
		scratch[i] = u ? 1.0 : 0.0;
		if (u) {
			f->used++;
			t0 = fmin(t0, m[i].t0), t1 = fmax(t1, m[i].t1), dt += m[i].t1 - m[i].t0;
		}
	}
	f->rejected = k - f->used;
	if (!direction(m, scratch, 0, n, &f->beta, &f->sigma_beta, &f->distance_m, &f->lateral_rms_m))
		return -ENODATA;
	f->speed_mps = f->distance_m / fmax(dt, 1e-9);
	f->duration_s = t1 - t0;
	turns(m, n, scratch, from, f);
	quarters(m, n, scratch, f);
	return 0;
}

double ra_lyaw_ground_yaw(const double d[3], const double n[3])
{
	double b[3] = {1 - n[0] * n[0], -n[0] * n[1], -n[0] * n[2]}, c[3];
	cross3(d, b, c);
	return atan2(dot3(n, c), dot3(d, b));
}

void ra_lyaw_ground_dir(double az, const double n[3], double d[3])
{
	d[0] = cos(az), d[1] = sin(az), d[2] = -(n[0] * d[0] + n[1] * d[1]) / n[2];
	double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
	for (int k = 0; k < 3; k++)
		d[k] /= l;
}

static double yaw_at(const double dl[3], const double nl[3], double tz, double ty, double tx)
{
	struct ra_rot R;
	ra_rot_build(tz, ty, tx, &R);
	double d[3], nr[3];
	ra_mat3_apply(R.r, dl, d);
	ra_mat3_apply(R.r, nl, nr);
	return ra_lyaw_ground_yaw(d, nr);
}

double ra_lyaw_radar_yaw(double beta, const double n_l[3], const double calib[6], const double *cov6,
			 double *sigma_cal)
{
	double e1[3], e2[3], d[3];
	ra_lyaw_basis(n_l, e1, e2);
	for (int i = 0; i < 3; i++)
		d[i] = cos(beta) * e1[i] + sin(beta) * e2[i];
	double y = yaw_at(d, n_l, calib[3], calib[4], calib[5]);
	if (sigma_cal) {
		/* the angles' covariance through the yaw's gradient (central differences) */
		double J[3], h = 1e-6, v = 0;
		for (int k = 0; k < 3; k++) {
			double a[3] = {calib[3], calib[4], calib[5]}, b[3] = {calib[3], calib[4], calib[5]};
			a[k] += h, b[k] -= h;
			J[k] = ra_angle_diff(yaw_at(d, n_l, a[0], a[1], a[2]), yaw_at(d, n_l, b[0], b[1], b[2])) / (2 * h);
		}
		for (int i = 0; cov6 && i < 3; i++)
			for (int j = 0; j < 3; j++)
				v += J[i] * cov6[(3 + i) * 6 + 3 + j] * J[j];
		*sigma_cal = sqrt(fmax(0, v));
	}
	return y;
}
