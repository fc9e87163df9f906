/* SPDX-License-Identifier: Apache-2.0 */
/* The LiDAR path of the yaw (radalign/lidar_yaw.h) on synthetic motions: a
 * 2-D yard of walls and parked boxes ray-cast from a sensor driving a
 * straight line at a known direction (and turned against it), scans built,
 * matched and fitted; the direction against the truth and its σ against
 * the spread over many drives; a turning drive seen as one; the geometry of
 * the yaw on the ground plane through a calibration, and the Doppler's
 * azimuth on a pitched and rolled radar. */
#include "harness.h"
#include "radalign/lidar_yaw.h"
#include "radalign/rotation.h"
#include "util/rng.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)
#define MAXP 60000
#define NSEG 64
#define NMOT 64

static double seg[NSEG][4];
static unsigned nseg;
static struct ra_lidar_pt pts[MAXP];
static struct ra_lyaw_ctx ctx;
static struct ra_lyaw_scan scan[2];
static struct ra_lyaw_motion mot[NMOT];

static void wall(double x0, double y0, double x1, double y1)
{
	seg[nseg][0] = x0, seg[nseg][1] = y0, seg[nseg][2] = x1, seg[nseg][3] = y1;
	nseg++;
}

static void box(double cx, double cy, double lx, double ly)
{
	wall(cx - lx / 2, cy - ly / 2, cx + lx / 2, cy - ly / 2);
	wall(cx + lx / 2, cy - ly / 2, cx + lx / 2, cy + ly / 2);
	wall(cx + lx / 2, cy + ly / 2, cx - lx / 2, cy + ly / 2);
	wall(cx - lx / 2, cy + ly / 2, cx - lx / 2, cy - ly / 2);
}

/* A yard like the simulator's yaw scenario: a wall each side far off and
 * parked cars along the way. */
static void yard(void)
{
	nseg = 0;
	wall(-60, 11, 20, 11);
	wall(14, -12, 14, 11);
	for (int k = 0; k < 4; k++) {
		box(-12 - 15 * k, 6.5, 4.5, 1.8);
		box(-12 - 15 * k, -7, 4.5, 1.8);
	}
	box(9, -7.5, 4.5, 1.8);
	box(10.5, 5.5, 0.8, 0.8);
}

/* The nearest hit of the ray o + r·(c, s). */
static double cast(double ox, double oy, double c, double s)
{
	double best = INFINITY;
	for (unsigned i = 0; i < nseg; i++) {
		double ax = seg[i][0], ay = seg[i][1], dx = seg[i][2] - ax, dy = seg[i][3] - ay;
		double den = c * dy - s * dx;
		if (fabs(den) < 1e-12)
			continue;
		double r = ((ax - ox) * dy - (ay - oy) * dx) / den, u = ((ax - ox) * s - (ay - oy) * c) / den;
		if (r > 0.5 && u >= 0 && u <= 1 && r < best)
			best = r;
	}
	return best;
}

/* A revolution from (px, py) with the sensor turned by head (its x axis
 * at head in the world), 0.7 m above a level ground: 8 rings above it,
 * one on the ground, 0.2° steps, 2 cm range noise. */
static size_t revolution(struct ra_rng *g, double px, double py, double head)
{
	static const double elev[] = {-45, -8, -5, -3, -1.5, 0, 1.5, 3, 5};
	size_t n = 0;
	for (unsigned k = 0; k < sizeof elev / sizeof elev[0]; k++) {
		double ce = cos(elev[k] * DEG), se = sin(elev[k] * DEG);
		for (int a = 0; a < 1800 && n < MAXP; a++) {
			double az = a * 0.2 * DEG, wa = az + head;
			double r = elev[k] < -30 ? 0.7 / -se : cast(px, py, cos(wa), sin(wa)) / ce;
			if (!isfinite(r) || r > 70)
				continue;
			r += 0.02 * ra_rng_normal(g);
			double h = 0.7 + r * se;
			if (h > 3.0)
				continue;
			pts[n++] = (struct ra_lidar_pt){(float)(r * ce * cos(az)), (float)(r * ce * sin(az)), (float)(r * se),
							(float)(az / DEG), (uint8_t)k, 50};
		}
	}
	return n;
}

/* A drive of n keyframe pairs step m apart along gamma (world) with the
 * sensor at head, turning by turn rad per step: the motions. */
static size_t drive(struct ra_rng *g, double gamma, double head, double step, double turn, size_t n)
{
	const double up[3] = {0, 0, 1};
	double x = 0, y = 0, guess[3] = {0, 0, 0};
	size_t got = 0;
	for (size_t k = 0; k <= n; k++) {
		struct ra_lyaw_scan *s = &scan[k % 2];
		ra_lyaw_scan_build(&ctx, pts, revolution(g, x, y, head), up, 0.7, k * 0.5, s);
		if (k && ra_lyaw_match(&ctx, &scan[(k + 1) % 2], s, got ? guess : NULL, &mot[k - 1]) == 0) {
			guess[0] = mot[k - 1].tx, guess[1] = mot[k - 1].ty, guess[2] = mot[k - 1].th;
			got++;
		}
		x -= step * cos(gamma), y -= step * sin(gamma); /* along −x: out of the yard past the cars */
		head += turn;
		gamma += turn;
	}
	return got;
}

static void test_drives(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 17);
	double scratch[NMOT], ss = 0, se = 0, sz = 0;
	unsigned trials = 12;
	for (unsigned t = 0; t < trials; t++) {
		yard();
		double head = (ra_rng_uniform(&g) - 0.5) * 6 * DEG, gamma = (ra_rng_uniform(&g) - 0.5) * 1 * DEG;
		size_t got = drive(&g, gamma, head, 1.0, 0, 30);
		struct ra_lyaw_fit f;
		int rc = ra_lyaw_fit(mot, 30, 0, 100, scratch, &f);
		CHECK(rc == 0 && got >= 27, "trial %u: fit %d, %zu of 30 pairs matched", t, rc, got);
		if (rc)
			continue;
		/* travel along −gamma's direction in the world: in the sensor frame at gamma + π − head */
		double truth = ra_angle_wrap(gamma + M_PI - head), e = ra_angle_diff(f.beta, truth);
		CHECK(fabs(e) < 0.15 * DEG, "trial %u: direction %.4f deg, truth %.4f", t, f.beta / DEG, truth / DEG);
		CHECK(f.sigma_beta > 0 && f.sigma_beta < 0.1 * DEG, "trial %u: sigma %.4f deg", t, f.sigma_beta / DEG);
		CHECK_NEAR(f.distance_m, 30.0 * got / 30, 0.3, "distance");
		CHECK(fabs(f.heading_change_deg) < 0.5, "trial %u: heading change %.3f deg", t, f.heading_change_deg);
		/* σ as the job takes it: the scatter's ⊕ the floor (check.yaw_lidar_sigma_floor_deg
		 * 0.03: the scatter alone misses the thinning's and the viewpoints' bias) */
		double s2 = f.sigma_beta * f.sigma_beta + pow(0.03 * DEG, 2);
		ss += e * e / s2;
		sz += e * e / (f.sigma_beta * f.sigma_beta);
		se += e * e;
	}
	double rz = sqrt(ss / trials), rse = sqrt(se / trials);
	CHECK(rse < 0.05 * DEG, "RMS error %.4f deg over %u drives", rse / DEG, trials);
	CHECK(rz > 0.4 && rz < 1.6, "RMS(error/sigma) %.2f over %u drives (the scatter's alone %.2f, RMS error %.4f deg)",
	      rz, trials, sqrt(sz / trials), rse / DEG);
}

/* Steering 1° per metre: the summed turn and the rate say so. */
static void test_turn(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 5);
	yard();
	double scratch[NMOT];
	drive(&g, 0, 0, 1.0, 1.0 * DEG, 20);
	struct ra_lyaw_fit f;
	CHECK(ra_lyaw_fit(mot, 20, 0, 100, scratch, &f) == 0, "turning drive fitted");
	CHECK(fabs(f.heading_change_deg - 20) < 1.0, "heading change %.2f deg (20)", f.heading_change_deg);
	CHECK(f.turn_deg_per_m > 0.8 && f.turn_deg_per_m < 1.2, "turn %.3f deg/m (1)", f.turn_deg_per_m);
}

/* An empty world (the floor only): nothing to match. */
static void test_degenerate(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 9);
	nseg = 0;
	const double up[3] = {0, 0, 1};
	ra_lyaw_scan_build(&ctx, pts, revolution(&g, 0, 0, 0), up, 0.7, 0, &scan[0]);
	ra_lyaw_scan_build(&ctx, pts, revolution(&g, -1, 0, 0), up, 0.7, 0.5, &scan[1]);
	CHECK(scan[0].n_pts == 0, "the floor left out: %zu points", scan[0].n_pts);
	CHECK(ra_lyaw_match(&ctx, &scan[0], &scan[1], NULL, &mot[0]) == -ENODATA && !mot[0].ok, "no match on the floor");
	/* one long wall: slides along itself */
	wall(-100, 5, 100, 5);
	ra_lyaw_scan_build(&ctx, pts, revolution(&g, 0, 0, 0), up, 0.7, 0, &scan[0]);
	ra_lyaw_scan_build(&ctx, pts, revolution(&g, -1, 0, 0), up, 0.7, 0.5, &scan[1]);
	CHECK(ra_lyaw_match(&ctx, &scan[0], &scan[1], NULL, &mot[0]) == -ENODATA, "a corridor refused (sigma %.3f m)",
	      sqrt(mot[0].cov[0]));
	double scratch[4];
	struct ra_lyaw_fit f;
	CHECK(ra_lyaw_fit(mot, 1, 0, 100, scratch, &f) == -ENODATA && f.pairs == 1 && f.failed == 1, "fit refused");
}

/* The yaw on the ground plane, through a calibration: a radar mounted
 * Rz(ψ)·Ry(θ)·Rx(ρ) in a level vehicle that drives along its x axis turned
 * by the thrust angle τ has the yaw ψ − τ against the thrust line. */
static void test_geometry(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 3);
	double worst_az = 0;
	for (int k = 0; k < 40; k++) {
		double psi = (ra_rng_uniform(&g) - 0.5) * 6 * DEG, th = (ra_rng_uniform(&g) - 0.5) * 12 * DEG;
		double rho = (ra_rng_uniform(&g) - 0.5) * 6 * DEG, tau = (ra_rng_uniform(&g) - 0.5) * 0.6 * DEG;
		struct ra_rot M;
		ra_rot_build(psi, th, rho, &M); /* radar → vehicle */
		double dv[3] = {cos(tau), sin(tau), 0}, up[3] = {0, 0, 1}, dr[3], nr[3];
		ra_mat3_apply_t(M.r, dv, dr);
		ra_mat3_apply_t(M.r, up, nr);
		CHECK_NEAR(ra_lyaw_ground_yaw(dr, nr), psi - tau, 1e-12, "ground yaw");
		/* the Doppler's azimuth of travel, on the radar's own x–y plane */
		double az = atan2(dr[1], dr[0]);
		double gd[3];
		ra_lyaw_ground_dir(az, nr, gd);
		CHECK_NEAR(ra_lyaw_ground_yaw(gd, nr), psi - tau, 1e-12, "ground yaw from the azimuth");
		worst_az = fmax(worst_az, fabs(-az - (psi - tau)));
		/* a LiDAR mounted Rz(−90°) and tilted a little: calib = radar ← LiDAR */
		double lz = -M_PI / 2 + (ra_rng_uniform(&g) - 0.5) * 0.1, ly = 0.01, lx = -0.02;
		struct ra_rot L, C;
		ra_rot_build(lz, ly, lx, &L); /* LiDAR → vehicle */
		double RC[9];                 /* radar ← LiDAR = Mᵀ·L */
		for (int i = 0; i < 3; i++)
			for (int j = 0; j < 3; j++)
				RC[i * 3 + j] = M.r[i] * L.r[j] + M.r[3 + i] * L.r[3 + j] + M.r[6 + i] * L.r[6 + j];
		double t[3] = {atan2(RC[3], RC[0]), asin(-RC[6]), atan2(RC[7], RC[8])};
		ra_rot_build(t[0], t[1], t[2], &C);
		CHECK(fabs(C.r[1] - RC[1]) < 1e-12 && fabs(C.r[5] - RC[5]) < 1e-12, "Euler angles of the calibration");
		double dl[3], nl[3], e1[3], e2[3];
		ra_mat3_apply_t(L.r, dv, dl);
		ra_mat3_apply_t(L.r, up, nl);
		ra_lyaw_basis(nl, e1, e2);
		double beta = atan2(dl[0] * e2[0] + dl[1] * e2[1] + dl[2] * e2[2], dl[0] * e1[0] + dl[1] * e1[1] + dl[2] * e1[2]);
		double calib[6] = {0, 0, 0, t[0], t[1], t[2]}, cov6[36] = {0}, sc;
		cov6[3 * 6 + 3] = pow(0.3 * DEG, 2);
		double y = ra_lyaw_radar_yaw(beta, nl, calib, cov6, &sc);
		CHECK_NEAR(y, psi - tau, 1e-9, "the LiDAR path's yaw through the calibration");
		CHECK_NEAR(sc, 0.3 * DEG, 0.02 * DEG, "sigma from theta_z");
	}
	/* what the Doppler's azimuth alone misses on a pitched and rolled radar (roll·tan(pitch), up to ~0.3°) */
	CHECK(worst_az > 0.05 * DEG, "the azimuth plane differs from the ground's by %.3f deg", worst_az / DEG);
}

int main(void)
{
	test_geometry();
	test_degenerate();
	test_turn();
	test_drives();
	return t_finish();
}
