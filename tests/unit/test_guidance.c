/* SPDX-License-Identifier: Apache-2.0 */
/* The live guidance (core/guidance.c): the judged σ of pitch and roll, the
 * next pose in the vehicle's words, and that following it reaches the σ
 * goal with fewer poses than the simulator's fixed grid. */
#include "harness.h"
#include "guided.h"

#include "radalign/fim.h"
#include "radalign/misalign.h"
#include "radalign/model.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* A pose is where it says: its height above the floor, its horizontal range
 * from the radar's foot, its azimuth from the boresight (a level radar). */
static void test_pose_words(void)
{
	struct guided_session s;
	guided_setup(3, &s);
	double level[RA_NCALIB] = {0};
	memcpy(level, s.rough, sizeof level);
	struct ra_guidance_pose p = {4.0, 20.0, 1.2};
	struct ra_corr c;
	ra_guidance_pose_corr(&p, level, &s.o, &s.floor, NULL, 0, &c);
	CHECK_NEAR(c.x[2] + s.floor.height, 1.2, 1e-12, "height above the floor");
	double radar[3] = {-level[RA_PX], -level[RA_PY], -level[RA_PZ]};
	double dx = c.x[0] - radar[0], dy = c.x[1] - radar[1];
	CHECK_NEAR(hypot(dx, dy), 4.0, 1e-12, "horizontal range from the radar");
	CHECK_NEAR(atan2(dy, dx) / DEG, 20.0, 1e-9, "azimuth, positive to the left");
	CHECK_NEAR(c.azimuth_rad / DEG, 20.0, 1e-9, "the radar's azimuth predicted");
	char t[120];
	ra_guidance_pose_text(&p, true, t, sizeof t);
	CHECK(strcmp(t, "target at 4.0 m, 20 deg left, reflector at 1.20 m above the floor") == 0, "%s", t);
	p.azimuth_deg = -15;
	ra_guidance_pose_text(&p, false, t, sizeof t);
	CHECK(strstr(t, "15 deg right") && strstr(t, "above the LiDAR"), "%s", t);
}

/* The verdict's σ for FIMs at full over c[0..n): step 1 with Δr and k_φ
 * as ext[0], ext[1], step 2 with c_φ and c4 as ext[2], ext[3], their CRLB
 * (p_x, p_y, θz from step 1; p_z, θy, θx from step 2) propagated through
 * ra_misalign_compute at calib and the floor's up. *n2: step 2's parameter
 * count. The FIMs' and the propagation's success are checked here. */
static void verdict_sigma(const struct ra_corr *c, size_t n, const double *full, const struct ra_guidance_opts *go,
			  const bool ext[4], const double *up, const double *calib, struct ra_misalign *m, unsigned *n2)
{
	struct ra_fim_options fo;
	struct ra_fim f1, f2;
	ra_fim_options_default(&fo);
	fo.weighted = true;
	fo.noise.range_sigma = go->range_sigma_m, fo.noise.azimuth_sigma = go->range_sigma_m / 5;
	fo.noise.rcs_sigma = go->rcs_sigma_db;
	fo.range_offset = ext[0], fo.azimuth_scale = ext[1];
	CHECK(ra_fim_compute(c, n, NULL, full, &fo, &f1) == 0 && f1.invertible, "step 1 FIM");
	fo.step = 2, fo.range_offset = fo.azimuth_scale = false;
	fo.rcs_azimuth = ext[2], fo.rcs_psi4 = ext[3];
	CHECK(ra_fim_compute(c, n, NULL, full, &fo, &f2) == 0 && f2.invertible, "step 2 FIM");
	*n2 = f2.n_params;
	double cov6[36] = {0};
	const unsigned strong[3] = {RA_PX, RA_PY, RA_TZ}, weak[3] = {RA_PZ, RA_TY, RA_TX};
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++) {
			cov6[strong[a] * 6 + strong[b]] = f1.crlb[strong[a] * f1.n_params + strong[b]];
			cov6[weak[a] * 6 + weak[b]] = f2.crlb[a * f2.n_params + b];
		}
	CHECK(ra_misalign_compute(up, NULL, calib, cov6, m) == 0, "propagates");
}

/* The judged σ is the verdict's propagation: step 1's p_x, p_y, θz and
 * step 2's p_z, θy, θx CRLB through ra_misalign_compute. */
static void test_sigma_matches_propagation(void)
{
	struct guided_session s;
	guided_setup(5, &s);
	struct ra_corr c[30];
	struct ra_rng rng;
	ra_rng_seed(&rng, 9);
	for (unsigned k = 0; k < 30; k++) {
		struct ra_guidance_pose p = {2.0 + 0.17 * k, -40 + 2.7 * k, 0.2 + 0.06 * k};
		guided_rest(&s, &p, &rng, c, k, &c[k]);
	}
	double sp, sr;
	CHECK(ra_guidance_sigma(c, 30, s.truth, &s.o, &s.floor, &sp, &sr) == 0, "identifiable");
	double full[RA_NFULL] = {0};
	memcpy(full, s.truth, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = s.o.c0_dbsm, full[RA_FULL_C2] = s.o.c2;
	const bool paper[4] = {false, false, false, false};
	double up[3] = {0, 0, 1};
	struct ra_misalign m;
	unsigned n2;
	verdict_sigma(c, 30, full, &s.o, paper, up, s.truth, &m, &n2);
	CHECK_NEAR(sp, m.pitch_sigma / DEG, 1e-9 * sp, "pitch σ as the verdict's");
	CHECK_NEAR(sr, m.roll_sigma / DEG, 1e-9 * sr, "roll σ as the verdict's");
	CHECK(ra_guidance_sigma(c, 3, s.truth, &s.o, &s.floor, &sp, &sr) == -EDOM && isinf(sp) && isinf(sr),
	      "three poses: not identifiable, σ infinite (%g %g)", sp, sr);
}

/* The next pose's σ is the σ with its rest added (the FIM's sum), and no
 * other pose of the workspace would leave less. */
static void test_next_is_greedy_best(void)
{
	struct guided_session s;
	guided_setup(11, &s);
	struct ra_corr c[13];
	struct ra_rng rng;
	ra_rng_seed(&rng, 4);
	for (unsigned k = 0; k < 12; k++) {
		struct ra_guidance_pose p = {3.0 + 0.3 * k, -30 + 5 * k, 0.4 + 0.1 * (k % 5)};
		guided_rest(&s, &p, &rng, c, k, &c[k]);
	}
	struct ra_guidance g;
	ra_guidance_compute(c, 12, s.truth, &s.o, &s.floor, &g);
	CHECK(g.have_next && g.candidates > 50, "a next pose among %u candidates", g.candidates);
	CHECK(isfinite(g.pitch_sigma_deg) && g.next_pitch_sigma_deg < g.pitch_sigma_deg, "it lowers pitch σ %.3f → %.3f",
	      g.pitch_sigma_deg, g.next_pitch_sigma_deg);
	/* at the guidance's own estimate and fitted curve */
	struct ra_guidance_opts o = s.o;
	o.c0_dbsm = g.c0_dbsm, o.c2 = g.c2;
	CHECK(g.estimated && fabs(g.calib[RA_TY] - s.truth[RA_TY]) < 0.5 * DEG, "the two steps solved: θy %.3f (truth %.3f)",
	      g.calib[RA_TY] / DEG, s.truth[RA_TY] / DEG);
	ra_guidance_pose_corr(&g.next, g.calib, &o, &s.floor, c, 12, &c[12]);
	double sp, sr;
	ra_guidance_sigma(c, 13, g.calib, &o, &s.floor, &sp, &sr);
	CHECK_NEAR(sp, g.next_pitch_sigma_deg, 1e-9 * sp, "the next pose's pitch σ, recomputed");
	CHECK_NEAR(sr, g.next_roll_sigma_deg, 1e-9 * sr, "the next pose's roll σ, recomputed");
	double best = sp * sp + sr * sr;
	unsigned worse = 0, tried = 0;
	for (unsigned k = 0; k < 40; k++) {
		struct ra_guidance_pose p = {2.0 + 5.0 * ra_rng_uniform(&rng), 80 * ra_rng_uniform(&rng) - 40,
					     0.15 + 1.85 * ra_rng_uniform(&rng)};
		ra_guidance_pose_corr(&p, g.calib, &o, &s.floor, c, 12, &c[12]);
		double h = hypot(c[12].x[0], c[12].x[1]);
		/* the guidance's limits with its margins (2°, 5 dB) */
		if (fabs(atan2(c[12].x[2], h)) > (o.lidar_elevation_max_deg - 2) * DEG ||
		    c[12].rcs_dbsm < o.c0_dbsm - (o.rcs_drop_max_db - 5))
			continue;
		tried++;
		ra_guidance_sigma(c, 13, g.calib, &o, &s.floor, &sp, &sr);
		/* the grid's best may sit a little off a random pose's optimum */
		worse += sp * sp + sr * sr >= 0.97 * best;
	}
	CHECK(tried >= 10 && worse == tried, "%u of %u random poses leave at least the chosen one's σ²", worse, tried);
}

/* The rests of a session over the workspace, their RCS with an antenna
 * gain falling with azimuth (c_φ·φ², −3 dB at ±40°) when cphi. */
static unsigned azimuth_rests(const struct guided_session *s, bool cphi, struct ra_corr *c, unsigned max)
{
	struct ra_rng rng;
	unsigned n = 0;
	ra_rng_seed(&rng, 21);
	for (unsigned k = 0; k < 60 && n < max; k++) {
		struct ra_guidance_pose p = {2.0 + 0.09 * k, -40 + (80.0 / 59) * k, 0.2 + 0.03 * (k % 40)};
		n += guided_rest(s, &p, &rng, c, n, &c[n]);
	}
	for (unsigned i = 0; cphi && i < n; i++) {
		double phi = c[i].azimuth_rad / DEG;
		c[i].rcs_dbsm += -3.0 / (40.0 * 40.0) * phi * phi;
	}
	return n;
}

/* With select_model the guidance bounds the model the data chose, as
 * radalign check fits it: with an azimuth gain c_φ is kept and the σ are
 * of the six-parameter step 2 (the verdict's propagation of that FIM),
 * larger than the paper's model claims; on the paper's own model nothing
 * is kept and the guidance is the paper's, byte for byte. */
static void test_fitted_model(void)
{
	struct guided_session s;
	struct ra_corr c[60];
	struct ra_guidance paper, fit, plain;
	guided_setup(7, &s);
	unsigned n = azimuth_rests(&s, true, c, 60);
	CHECK(n >= 30, "%u rests", n);
	ra_guidance_compute(c, n, s.rough, &s.o, &s.floor, &paper);
	struct ra_guidance_opts o = s.o;
	o.select_model = true;
	ra_guidance_compute(c, n, s.rough, &o, &s.floor, &fit);
	CHECK(fit.estimated && fit.rcs_azimuth && fabs(fit.c_phi + 3.0 / 1600) < 0.3 * 3.0 / 1600,
	      "c_phi kept: %d, %.5f", fit.rcs_azimuth, fit.c_phi);
	CHECK(paper.estimated && !paper.rcs_azimuth, "the paper's model without select_model");
	/* the σ: the fitted model's FIMs, inverted whole, through the verdict's propagation */
	double full[RA_NFULL] = {0};
	memcpy(full, fit.calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = fit.c0_dbsm, full[RA_FULL_C2] = fit.c2, full[RA_FULL_CPHI] = fit.c_phi;
	full[RA_FULL_C4] = fit.c4, full[RA_FULL_KPHI] = fit.k_phi;
	const bool ext[4] = {fit.range_offset, fit.azimuth_scale, fit.rcs_azimuth, fit.rcs_psi4};
	double up[3] = {s.floor.n[0], s.floor.n[1], s.floor.n[2]};
	struct ra_misalign m;
	unsigned n2;
	verdict_sigma(c, n, full, &s.o, ext, up, fit.calib, &m, &n2);
	CHECK(n2 == 5u + fit.rcs_azimuth + fit.rcs_psi4, "step 2 FIM of %u parameters", n2);
	CHECK_NEAR(fit.pitch_sigma_deg, m.pitch_sigma / DEG, 1e-6 * fit.pitch_sigma_deg, "pitch σ of the fitted model");
	CHECK_NEAR(fit.roll_sigma_deg, m.roll_sigma / DEG, 1e-6 * fit.roll_sigma_deg, "roll σ of the fitted model");
	CHECK(fit.pitch_sigma_deg > 1.05 * paper.pitch_sigma_deg, "c_phi's share: pitch σ %.4f against the paper's %.4f",
	      fit.pitch_sigma_deg, paper.pitch_sigma_deg);
	/* on the paper's model: nothing kept, the paper's guidance exactly */
	n = azimuth_rests(&s, false, c, 60);
	ra_guidance_compute(c, n, s.rough, &s.o, &s.floor, &plain);
	ra_guidance_compute(c, n, s.rough, &o, &s.floor, &fit);
	CHECK(!fit.rcs_azimuth && !fit.rcs_psi4 && !fit.range_offset && !fit.azimuth_scale, "in model: nothing kept");
	CHECK(memcmp(&fit, &plain, sizeof fit) == 0, "in model: the paper's guidance byte for byte");
}

/* Following the guidance reaches what the fixed 17 × 2 grid reaches with
 * fewer poses, session after session (the bench has 20+ and more figures). */
static void test_guided_beats_grid(void)
{
	unsigned fewer = 0, runs = 6, sum_g = 0;
	for (unsigned seed = 1; seed <= runs; seed++) {
		struct guided_session s;
		guided_setup(seed, &s);
		double grid[34];
		unsigned n = guided_run(&s, false, 17, 2, 0, 34, grid);
		CHECK(n == 35 && isfinite(grid[33]), "the grid ran its 34 poses (σ %.3f)", grid[33]);
		unsigned g = guided_run(&s, true, 0, 0, grid[33], 34, NULL);
		sum_g += g;
		fewer += g < 34;
	}
	CHECK(fewer == runs, "guided reached the grid's σ with fewer than 34 poses in %u of %u (mean %.1f)", fewer, runs,
	      (double)sum_g / runs);
}

static void test_enough(void)
{
	struct guided_session s;
	guided_setup(2, &s);
	s.o.goal_sigma_deg = 5.0; /* reached at once */
	struct ra_corr c[20];
	struct ra_rng rng;
	ra_rng_seed(&rng, 2);
	for (unsigned k = 0; k < 20; k++) {
		struct ra_guidance_pose p = {2.5 + 0.2 * k, -35 + 3.5 * k, 0.3 + 0.08 * k};
		guided_rest(&s, &p, &rng, c, k, &c[k]);
	}
	struct ra_guidance g;
	ra_guidance_compute(c, 20, s.rough, &s.o, &s.floor, &g);
	CHECK(g.enough && !g.have_next && g.progress == 1.0 && g.more_poses == 0, "enough: no next pose");
	s.o.goal_sigma_deg = 0.01;
	ra_guidance_compute(c, 20, s.rough, &s.o, &s.floor, &g);
	CHECK(!g.enough && g.have_next && g.more_poses > 20 && g.progress < 0.1, "far from the goal: %u more",
	      g.more_poses);
	ra_guidance_compute(c, 0, s.rough, &s.o, NULL, &g);
	CHECK(g.n_hints == 1 && isinf(g.pitch_sigma_deg) && !g.floor_known, "nothing yet: %s", g.hints[0]);
}

int main(void)
{
	test_fitted_model();
	test_pose_words();
	test_sigma_matches_propagation();
	test_next_is_greedy_best();
	test_guided_beats_grid();
	test_enough();
	return t_finish();
}
