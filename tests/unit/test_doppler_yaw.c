/* SPDX-License-Identifier: Apache-2.0 */
/* The Doppler yaw estimator (radalign/doppler_yaw.h): the model's Jacobian
 * against finite differences, the fit on synthetic static worlds with
 * moving objects and ghosts, its σ against the spread over many trials, the
 * refusals, and a tilted radar's bias (ra_dop_tilted_psi) against job/yaw.c's
 * derivation. */
#include "harness.h"
#include "radalign/doppler_yaw.h"
#include "util/rng.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#define DEG (M_PI / 180.0)
#define MAXN 4000

static struct ra_dop_det det[MAXN];
static unsigned char in[MAXN];
static unsigned char truth_static[MAXN];

static void test_jacobian(void)
{
	const double h = 1e-6;
	for (int k = 0; k < 50; k++) {
		double psi = (k - 25) * 1.7 * DEG, v = 0.5 + 0.3 * k, az = (k * 37 % 150 - 75) * DEG, J[2];
		ra_dop_model(psi, v, az, J);
		double dp = (ra_dop_model(psi + h, v, az, NULL) - ra_dop_model(psi - h, v, az, NULL)) / (2 * h);
		double dv = (ra_dop_model(psi, v + h, az, NULL) - ra_dop_model(psi, v - h, az, NULL)) / (2 * h);
		CHECK(fabs(J[0] - dp) < 1e-7 * (1 + fabs(dp)), "d/dpsi %g vs %g", J[0], dp);
		CHECK(fabs(J[1] - dv) < 1e-7 * (1 + fabs(dv)), "d/dv %g vs %g", J[1], dv);
	}
	/* the model itself: straight ahead at ψ = 0 the world closes at v */
	CHECK_NEAR(ra_dop_model(0, 2.0, 0, NULL), -2.0, 1e-12, "v_r ahead");
	/* the boresight left of travel (ψ > 0): the fastest closing is at φ = −ψ */
	CHECK_NEAR(ra_dop_model(3 * DEG, 2.0, -3 * DEG, NULL), -2.0, 1e-12, "v_r along travel");
}

/* A drive's detections: static ones over ±70°, some moving, some ghosts.
 * Quantised like a layout (rr_step m/s, az_step rad). */
static size_t make_world(struct ra_rng *g, size_t n, double psi, double v, double rr_noise, double rr_step,
			 double az_step, double moving_share, double ghost_share)
{
	for (size_t i = 0; i < n; i++) {
		double az = (ra_rng_uniform(g) - 0.5) * 140 * DEG, rr;
		double u = ra_rng_uniform(g);
		truth_static[i] = 0;
		if (u < moving_share) /* another car: its own velocity on top */
			rr = ra_dop_model(psi, v, az, NULL) + (ra_rng_uniform(g) < 0.5 ? -1 : 1) * (2 + 8 * ra_rng_uniform(g));
		else if (u < moving_share + ghost_share)
			rr = 2 * ra_dop_model(psi, v, az, NULL);
		else {
			rr = ra_dop_model(psi, v, az, NULL);
			truth_static[i] = 1;
		}
		rr += rr_noise * ra_rng_normal(g);
		if (rr_step > 0)
			rr = rr_step * round(rr / rr_step);
		if (az_step > 0)
			az = az_step * round(az / az_step);
		det[i] = (struct ra_dop_det){.t = i * 0.001, .azimuth = az, .range_rate = rr};
	}
	return n;
}

static void test_fit_outliers(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 11);
	struct ra_dop_opts o;
	ra_dop_opts_default(&o);
	o.rr_sigma = sqrt(0.02 * 0.02 + 0.05 * 0.05 / 12);
	o.az_sigma = 0.5 * DEG;
	size_t n = make_world(&g, 3000, 2.3 * DEG, 1.8, 0.02, 0.05, 0, 0.15, 0.05);
	struct ra_dop_fit f;
	int rc = ra_dop_fit(det, n, &o, in, &f);
	CHECK(rc == 0, "fit: %d", rc);
	CHECK_NEAR(f.psi / DEG, 2.3, 4 * f.sigma_psi / DEG + 1e-3, "psi (deg)");
	CHECK_NEAR(f.v, 1.8, 4 * f.sigma_v + 1e-4, "v");
	CHECK(f.sigma_psi > 0 && f.sigma_psi < 0.1 * DEG, "sigma psi %g deg", f.sigma_psi / DEG);
	/* the moving ones and the ghosts are left out, the static ones kept,
	 * but for those a mover happens to match (near its own v_r) */
	size_t wrong_in = 0, static_out = 0, n_static = 0;
	for (size_t i = 0; i < n; i++) {
		n_static += truth_static[i];
		wrong_in += in[i] && !truth_static[i];
		static_out += !in[i] && truth_static[i];
	}
	CHECK(wrong_in <= n / 100, "outliers kept: %zu", wrong_in);
	CHECK(static_out <= n_static / 50, "static left out: %zu of %zu", static_out, n_static);
	CHECK(f.used + f.rejected == n, "used %zu + rejected %zu", f.used, f.rejected);
	CHECK(f.rejected >= (n - n_static) * 8 / 10, "rejected %zu of %zu outliers", f.rejected, n - n_static);
	/* a least-squares fit on everything is pulled away: the rejection matters */
	memset(in, 1, n);
	double psi_all = 0; /* the LM from the truth, all detections in, via a fit with k huge */
	struct ra_dop_opts big = o;
	big.inlier_k = 1e9;
	struct ra_dop_fit fa;
	if (ra_dop_fit(det, n, &big, in, &fa) == 0)
		psi_all = fa.psi;
	CHECK(fabs(psi_all - 2.3 * DEG) > 5 * f.sigma_psi || fabs(fa.v - 1.8) > 5 * f.sigma_v,
	      "without rejection psi %g deg v %g", psi_all / DEG, fa.v);
}

/* σ is honest: the spread over trials matches the CRLB. */
static void test_sigma(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 5);
	struct ra_dop_opts o;
	ra_dop_opts_default(&o);
	o.rr_sigma = 0.03;
	o.az_sigma = 0.3 * DEG;
	double s2 = 0, z2 = 0;
	int trials = 60;
	for (int k = 0; k < trials; k++) {
		double psi = (ra_rng_uniform(&g) - 0.5) * 6 * DEG;
		size_t n = 400;
		for (size_t i = 0; i < n; i++) {
			double az_true = (ra_rng_uniform(&g) - 0.5) * 140 * DEG;
			double rr = ra_dop_model(psi, 2.0, az_true, NULL) + o.rr_sigma * ra_rng_normal(&g);
			det[i] = (struct ra_dop_det){0, az_true + o.az_sigma * ra_rng_normal(&g), rr, 0};
		}
		struct ra_dop_fit f;
		o.seed = (uint64_t)k + 1;
		if (ra_dop_fit(det, n, &o, in, &f)) {
			CHECK(0, "trial %d did not fit", k);
			continue;
		}
		double e = f.psi - psi;
		s2 += e * e;
		z2 += (e / f.sigma_psi) * (e / f.sigma_psi);
	}
	double rms_z = sqrt(z2 / trials);
	CHECK(rms_z > 0.75 && rms_z < 1.3, "RMS(error/sigma) %.3f over %d trials (RMS error %.4f deg)", rms_z, trials,
	      sqrt(s2 / trials) / DEG);
}

static void test_refusals(void)
{
	struct ra_dop_opts o;
	ra_dop_opts_default(&o);
	struct ra_dop_fit f;
	CHECK(ra_dop_fit(det, 5, &o, in, &f) == -ENODATA, "too few");
	/* all at one azimuth: no pair tells ψ from v */
	for (size_t i = 0; i < 100; i++)
		det[i] = (struct ra_dop_det){0, 0.3, -1.5, 0};
	int rc = ra_dop_fit(det, 100, &o, in, &f);
	CHECK(rc == -ENODATA || rc == -EDOM, "one azimuth: %d", rc);
	/* standing: every v_r 0; the fit finds nothing, or a speed that the
	 * job's too-slow test refuses */
	struct ra_rng g;
	ra_rng_seed(&g, 3);
	for (size_t i = 0; i < 200; i++)
		det[i] = (struct ra_dop_det){0, (ra_rng_uniform(&g) - 0.5) * 2, 0.01 * ra_rng_normal(&g), 0};
	rc = ra_dop_fit(det, 200, &o, in, &f);
	CHECK(rc == -ENODATA || (rc == 0 && f.v < 0.3), "standing still: rc %d v %g", rc, f.v);
	/* driving backwards is a forward speed with ψ turned by 180° */
	for (size_t i = 0; i < 200; i++) {
		double az = (ra_rng_uniform(&g) - 0.5) * 2;
		det[i] = (struct ra_dop_det){0, az, -ra_dop_model(0.01, 1.5, az, NULL), 0};
	}
	rc = ra_dop_fit(det, 200, &o, in, &f);
	CHECK(rc == 0 && f.v > 0 && fabs(fabs(f.psi) - M_PI) < 0.05, "backwards: rc %d psi %g v %g", rc, f.psi, f.v);
}

/* The same seed gives the same answer. */
static void test_deterministic(void)
{
	struct ra_rng g;
	ra_rng_seed(&g, 8);
	size_t n = make_world(&g, 1000, -1.1 * DEG, 2.5, 0.02, 0.05, 2 * DEG, 0.1, 0.03);
	struct ra_dop_opts o;
	ra_dop_opts_default(&o);
	o.rr_sigma = 0.025;
	o.az_sigma = 0.6 * DEG;
	struct ra_dop_fit a, b;
	CHECK(ra_dop_fit(det, n, &o, in, &a) == 0 && ra_dop_fit(det, n, &o, in, &b) == 0, "fits");
	CHECK(a.psi == b.psi && a.v == b.v && a.used == b.used, "same answer");
	/* 2° azimuth steps (SRR208) still find ψ within a few σ */
	CHECK_NEAR(a.psi / DEG, -1.1, 5 * a.sigma_psi / DEG + 0.02, "psi with 2 deg azimuth steps");
}

/* The travel (1, 0, 0) and the ground's normal (0, 0, 1) of the vehicle in
 * the frame of a radar pitched θ (nose down) and rolled ρ (R = Ry(θ)·Rx(ρ)). */
static void tilted_frame(double th, double rho, double dir[3], double up[3])
{
	dir[0] = cos(th), dir[1] = sin(th) * sin(rho), dir[2] = sin(th) * cos(rho);
	up[0] = -sin(th), up[1] = sin(rho) * cos(th), up[2] = cos(rho) * cos(th);
}

/* Upright: the exact model's ψ back. Tilted, a world at the radar's
 * height: −k·θρ with k = Σ sin²φ cos²φ / Σ sin²φ (0.408 over ±70°, equal
 * weights), not the −θρ of the travel's own azimuth. Rolled alone, a world
 * above the radar (sin ε = dh / r): −ρ·sin ε·Σ sin²φ cos φ / Σ sin²φ. */
static void test_tilted(void)
{
	const size_t n = 1401;
	double s2 = 0, s2c2 = 0, s2c = 0;
	for (size_t i = 0; i < n; i++) {
		double az = (-70 + 140.0 * (double)i / (double)(n - 1)) * DEG, s = sin(az), c = cos(az);
		det[i] = (struct ra_dop_det){.azimuth = az, .range_rate = 0, .range = 10};
		in[i] = 1;
		s2 += s * s, s2c2 += s * s * c * c, s2c += s * s * c;
	}
	struct ra_dop_opts o;
	ra_dop_opts_default(&o);
	o.az_sigma = 0; /* equal weights */
	double dir[3] = {cos(-1.5 * DEG), sin(-1.5 * DEG), 0}, up[3] = {0, 0, 1};
	CHECK_NEAR(ra_dop_tilted_psi(det, n, in, &o, 2.0, dir, up, 0, NULL, NULL) / DEG, 1.5, 1e-9, "upright: the model's psi");
	double th = 6 * DEG, rho = 4 * DEG, k = s2c2 / s2;
	CHECK_NEAR(k, 0.408, 0.002, "k over +-70 deg");
	tilted_frame(th, rho, dir, up);
	double p = ra_dop_tilted_psi(det, n, in, &o, 2.0, dir, up, 0, NULL, NULL);
	CHECK(fabs(p / (-k * th * rho) - 1) < 0.05, "pitch 6 roll 4, a world at the radar's height: psi %.4f deg", p / DEG);
	tilted_frame(0, rho, dir, up);
	p = ra_dop_tilted_psi(det, n, in, &o, 2.0, dir, up, 0.5, NULL, NULL);
	CHECK(fabs(p / (-rho * 0.05 * s2c / s2) - 1) < 0.05, "roll 4, a world 0.5 m above at 10 m: psi %.4f deg", p / DEG);
	CHECK_NEAR(ra_dop_tilted_psi(det, n, in, &o, 2.0, dir, up, 0, NULL, NULL), 0, 1e-12, "roll alone, at the radar's height");
	/* pitched, a world above: the range rates' constant gains −v·θ·sin ε·(1 − a): θ·sin e's own, and
	 * cos e ≈ cos ε − θ sin ε cos φ's v·θ·sin ε·cos²φ, whose fit on (1, cos φ) has the constant a */
	static double scratch[MAXN];
	double c = NAN, c2 = NAN, sc = NAN, m1 = 0, m2 = 0, m3 = 0;
	for (size_t i = 0; i < n; i++) {
		double x = cos(det[i].azimuth);
		m1 += x / (double)n, m2 += x * x / (double)n, m3 += x * x * x / (double)n;
	}
	double bb = (m3 - m1 * m2) / (m2 - m1 * m1), aa = m2 - bb * m1;
	double c0 = NAN;
	tilted_frame(th, 0, dir, up);
	ra_dop_tilted_psi(det, n, in, &o, 2.0, dir, up, 0, scratch, &c0); /* θ²'s own: cos³φ in cos e·cos φ */
	ra_dop_tilted_psi(det, n, in, &o, 2.0, dir, up, 0.5, scratch, &c);
	CHECK(fabs((c - c0) / (-2.0 * sin(th) * 0.05 * (1 - aa)) - 1) < 0.02, "pitch 6, a world 0.5 m above at 10 m: "
	      "offset %.5f m/s less %.5f (a %.3f)", c, c0, aa);
	for (size_t i = 0; i < n; i++)
		det[i].range_rate = scratch[i];
	CHECK(ra_dop_offset(det, n, in, &o, 0, 2.0, scratch, &c2, &sc) == 0 && fabs(c2 - c) < 1e-9 && sc > 0,
	      "the offset read back: %.5f (%.5f), sigma %g", c2, c, sc);
}

int main(void)
{
	test_jacobian();
	test_fit_outliers();
	test_sigma();
	test_refusals();
	test_deterministic();
	test_tilted();
	return t_finish();
}
