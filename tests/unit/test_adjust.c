/* SPDX-License-Identifier: Apache-2.0 */
/* The live adjustment (job/adjust.c) against a radar turned by its screws
 * (tests/tools/adjust_sim.h): the pitch and the yaw change it reads are the
 * truth's within their σ, the screw it names turns the right way, and it
 * says done only after the angles have stayed in tolerance. */
#include "harness.h"
#include "adjust_sim.h"

#include <errno.h>
#include <string.h>

#define DEG (M_PI / 180.0)

static void place(struct adjust_sim *s, const struct ra_adjust_ref *ref, const struct ra_adjust_opts *o, double range)
{
	double h;
	CHECK(ra_adjust_place(ref, o, range, &h) == 0, "a height");
	s->x[0] = 2.2 + range, s->x[1] = 0, s->x[2] = h - s->lidar_height_m;
}

static void test_place(void)
{
	struct adjust_sim s;
	struct ra_adjust_ref ref;
	struct ra_adjust_opts o;
	ra_adjust_opts_default(&o);
	adjust_sim_setup(&s, 3.0, 0.5, 0);
	adjust_sim_ref(&s, 0.1, &ref);
	CHECK_NEAR(ref.pitch_deg, 3.0, 1e-9, "the checked pitch (the setup's convention = the verdict's)");
	double h;
	CHECK(ra_adjust_place(&ref, &o, 4.0, &h) == 0, "placed");
	/* the radar 0.5 m above the floor, the reflector 5 deg above it at 4 m */
	CHECK_NEAR(h, 0.5 + 4.0 * tan(5 * DEG), 1e-9, "height");
	adjust_sim_setup(&s, -2.0, 0, 0);
	adjust_sim_ref(&s, 0.1, &ref);
	CHECK(ra_adjust_place(&ref, &o, 4.0, &h) == 0 && fabs(h - (0.5 - 4.0 * tan(5 * DEG))) < 1e-9,
	      "boresight up: below it (%.3f m)", h);
	ref.c2 = 0.01;
	struct ra_adjust a;
	CHECK(ra_adjust_init(&a, &ref, &o) == -EINVAL, "a curve that is not a peak is refused");
}

static void test_reads_the_turns(void)
{
	struct adjust_sim s;
	struct ra_adjust_ref ref;
	struct ra_adjust_opts o;
	struct ra_adjust a;
	struct ra_adjust_reading r;
	struct ra_rng rng;
	ra_rng_seed(&rng, 5);
	ra_adjust_opts_default(&o);
	o.azimuth_step_rad = s.az_step = 2.0 * DEG;
	unsigned within = 0, runs = 0;
	for (int k = 0; k < 30; k++) {
		double p0 = 1.5 + 3.0 * ra_rng_uniform(&rng), y0 = 4 * ra_rng_uniform(&rng) - 2;
		adjust_sim_setup(&s, p0, 0.8 * ra_rng_uniform(&rng) - 0.4, y0);
		adjust_sim_ref(&s, 0.05, &ref);
		place(&s, &ref, &o, 3.0 + 2.0 * ra_rng_uniform(&rng));
		s.x[1] = (s.x[0] - 2.2) * tan(y0 * DEG); /* straight ahead of the radar */
		CHECK(ra_adjust_init(&a, &ref, &o) == 0, "init");
		double dp = -p0 * ra_rng_uniform(&rng), dy = 1.6 * ra_rng_uniform(&rng) - 0.8;
		adjust_sim_turn(&s, dp, dy);
		adjust_sim_feed(&s, &a, 1.0, &rng);
		ra_adjust_read(&a, s.t, &r);
		double tp = adjust_sim_pitch(&s), ty = adjust_sim_yaw_change(&s);
		CHECK(r.status == RA_ADJUST_LIVE || r.status == RA_ADJUST_IN_TOLERANCE, "a reading: %d", r.status);
		CHECK(r.pairs >= 14 && r.pairs <= 16, "one second at 15 Hz: %u", r.pairs);
		CHECK_NEAR(ty, dy, 0.02, "the sim's yaw change is the turn");
		/* 3σ, with the σ given for the checked pitch (0.05) part of it; the yaw
		 * change of an SRR208 is coarse (2° steps against 0.5° of noise: a
		 * window's mean keeps up to ~0.6° of its quantiser) */
		runs += 2;
		within += fabs(r.pitch_deg - tp) <= 3 * r.pitch_sigma_deg;
		within += fabs(r.yaw_change_deg - ty) <= 3 * r.yaw_sigma_deg + 0.01;
		CHECK(fabs(r.pitch_deg - tp) < 0.6 && fabs(r.yaw_change_deg - ty) < 2.0 && r.yaw_sigma_deg < 0.7,
		      "pitch %.2f (truth %.2f, σ %.2f), yaw change %.2f (truth %.2f, σ %.2f)", r.pitch_deg, tp,
		      r.pitch_sigma_deg, r.yaw_change_deg, ty, r.yaw_sigma_deg);
	}
	CHECK(within >= runs - 2, "%u of %u readings within 3σ of the truth", within, runs);
}

static void test_screws_and_done(void)
{
	struct adjust_sim s;
	struct ra_adjust_ref ref;
	struct ra_adjust_opts o;
	struct ra_adjust a;
	struct ra_adjust_reading r;
	struct ra_rng rng;
	ra_rng_seed(&rng, 8);
	ra_adjust_opts_default(&o);
	adjust_sim_setup(&s, 3.0, 0, 0);
	adjust_sim_ref(&s, 0.05, &ref);
	place(&s, &ref, &o, 4.0);
	ra_adjust_init(&a, &ref, &o);
	adjust_sim_feed(&s, &a, 1.0, &rng);
	ra_adjust_read(&a, s.t, &r);
	CHECK(r.status == RA_ADJUST_LIVE && strstr(r.screw, "vertical screw clockwise") && strstr(r.screw, "boresight up"),
	      "pitched down 3 deg: raise it: %s", r.screw);
	double turns = 0;
	CHECK(sscanf(strstr(r.screw, "clockwise") + 10, "%lf", &turns) == 1 && fabs(turns - r.pitch_deg / 0.5) < 0.06,
	      "turns at 0.5 deg a turn: %.1f for %.2f deg", turns, r.pitch_deg);
	/* the technician turns it up; the yaw moved a little too far left */
	adjust_sim_turn(&s, -3.0, 1.5);
	adjust_sim_feed(&s, &a, 1.0, &rng);
	ra_adjust_read(&a, s.t, &r);
	CHECK(r.status == RA_ADJUST_LIVE && strstr(r.screw, "horizontal screw counter-clockwise") &&
		      strstr(r.screw, "to the right"),
	      "pitch in, yaw 1.5 left: back to the right: %s (pitch %.2f)", r.screw, r.pitch_deg);
	adjust_sim_turn(&s, 0, -1.5);
	unsigned done_at = 0;
	for (unsigned k = 1; k <= 12 && !done_at; k++) {
		adjust_sim_feed(&s, &a, 0.5, &rng);
		ra_adjust_read(&a, s.t, &r);
		CHECK(r.status == RA_ADJUST_IN_TOLERANCE || r.status == RA_ADJUST_DONE || k <= 2,
		      "in tolerance at %u: %d (%s)", k, r.status, r.screw);
		if (r.status == RA_ADJUST_DONE)
			done_at = k;
	}
	CHECK(done_at >= 7 && done_at <= 10, "done after hold_s of 3 s in tolerance: step %u", done_at);
	CHECK(r.screw[0] == 0, "nothing to turn: %s", r.screw);
	/* moved again: the hold starts over */
	adjust_sim_turn(&s, 2.0, 0);
	adjust_sim_feed(&s, &a, 1.0, &rng);
	ra_adjust_read(&a, s.t, &r);
	CHECK(r.status == RA_ADJUST_LIVE && isnan(a.in_tol_since), "out again: live, the hold reset");
	/* the reflector near the boresight: the curve is flat there */
	s.x[2] = -1.3 - 0.0 + 0.0;
	adjust_sim_turn(&s, -2.0, 0);
	adjust_sim_feed(&s, &a, 1.0, &rng);
	ra_adjust_read(&a, s.t, &r);
	CHECK(r.status == RA_ADJUST_TOO_FLAT, "reflector on the boresight: too flat (%d, elevation %.2f)", r.status,
	      r.elevation_deg);
	/* no radar pairs in the window */
	ra_adjust_read(&a, s.t + 5, &r);
	CHECK(r.status == RA_ADJUST_WAITING && r.pairs == 0 && isnan(r.pitch_deg), "no pairs: waiting");
}

/* A check whose step 2 kept the azimuth and quartic terms (a sinc²-like
 * pattern, a gain falling with azimuth): the pitch read through the whole
 * stored curve is the truth's within 3σ; through c0 + c2·ψ² alone (what the
 * adjustment read before) it is off by more than its σ. The reflector sits
 * 15° to the side, where c_φ·φ² is 0.45 dB. */
static void test_full_curve(void)
{
	struct adjust_sim s;
	struct ra_adjust_ref ref;
	struct ra_adjust_opts o;
	struct ra_adjust a, plain;
	struct ra_adjust_reading r, rp;
	struct ra_rng rng;
	ra_rng_seed(&rng, 21);
	ra_adjust_opts_default(&o);
	o.azimuth_step_rad = 0; /* a radar with a fine azimuth: the pitch is the question */
	unsigned within = 0, off = 0, runs = 0;
	double bias = 0;
	for (int k = 0; k < 20; k++) {
		double p0 = 1.5 + 2.0 * ra_rng_uniform(&rng);
		adjust_sim_setup(&s, p0, 0, 0);
		s.az_step = 0, s.c_phi = -0.002, s.c4 = -1.2;
		adjust_sim_ref(&s, 0.02, &ref);
		place(&s, &ref, &o, 4.0);
		s.x[1] = (s.x[0] - 2.2) * tan(15 * DEG);
		CHECK(ra_adjust_init(&a, &ref, &o) == 0, "init");
		adjust_sim_turn(&s, -0.5 * p0, 0);
		adjust_sim_feed(&s, &a, 2.0, &rng);
		plain = a;
		plain.ref.c_phi = plain.ref.c4 = 0;
		ra_adjust_read(&a, s.t, &r);
		ra_adjust_read(&plain, s.t, &rp);
		double tp = adjust_sim_pitch(&s);
		runs++;
		within += fabs(r.pitch_deg - tp) <= 3 * r.pitch_sigma_deg;
		off += fabs(rp.pitch_deg - tp) > rp.pitch_sigma_deg;
		bias += (rp.pitch_deg - tp) / 20;
	}
	printf("full curve: %u of %u within 3 sigma; c0 + c2 psi^2 alone: %u off by more than sigma, mean %+.3f deg\n",
	       within, runs, off, bias);
	CHECK(within >= runs - 1, "the whole curve: %u of %u readings within 3 sigma", within, runs);
	CHECK(off >= runs - 2, "c0 + c2 psi^2 alone: %u of %u readings off by more than their sigma (mean %+.2f deg)", off,
	      runs, bias);
}

int main(void)
{
	test_place();
	test_reads_the_turns();
	test_screws_and_done();
	test_full_curve();
	return t_finish();
}
