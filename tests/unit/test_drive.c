/* SPDX-License-Identifier: Apache-2.0 */
/* The drive found from the data (drive.h) and its motion evidence
 * (scene_change.h): a standing vehicle gives no drive, a drive's window is
 * its moving stretch, the finder fed as the data comes (the daemon) settles
 * on the window it finds on the whole recording (radalign check), and the
 * job stops with RA_CHECK_NO_DRIVE and the numbers. */
#include "harness.h"
#include "radalign/check.h"
#include "radalign/drive.h"
#include "radalign/scene_change.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "util/clock.h"
#include "util/rng.h"
#include "util/units.h"

#define RATE 10.0
#define MAXG 4000

/* A session's revolutions after t=0: standing until t_go, driving (scene
 * change 0.25, the normal rocking 0.3°) until t_stop, standing after, up to
 * t_end; `gap` seconds of standing in the middle of the drive (0: none). */
static size_t session(struct ra_ground_obs *g, double t_go, double t_stop, double t_end, double gap, uint64_t seed)
{
	struct ra_rng rng;
	ra_rng_seed(&rng, seed);
	size_t n = 0;
	double mid = 0.5 * (t_go + t_stop);
	for (double t = 0; t < t_end && n < MAXG; t += 1 / RATE, n++) {
		bool moving = t >= t_go && t < t_stop && !(gap > 0 && t >= mid && t < mid + gap);
		double a = moving ? 0.3 * RA_DEG * sin(2 * M_PI * t / 2.7) : 0.0;
		double b = moving ? 0.3 * RA_DEG * sin(2 * M_PI * t / 3.7) : 0.0;
		double e = 0.01 * RA_DEG;
		double nv[3] = {a + e * (ra_rng_uniform(&rng) - 0.5), b + e * (ra_rng_uniform(&rng) - 0.5), 1};
		double l = sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
		memset(&g[n], 0, sizeof g[n]);
		g[n].t = 1000 + t;
		for (int k = 0; k < 3; k++)
			g[n].n[k] = (float)(nv[k] / l);
		g[n].share = 0.6f;
		g[n].height = 1.5f;
		g[n].change = (float)(moving ? 0.2 + 0.1 * ra_rng_uniform(&rng) : 0.03 * ra_rng_uniform(&rng));
		if (n < RA_SCENE_LAG)
			g[n].change = NAN;
	}
	return n;
}

static void find(const struct ra_ground_obs *g, size_t n, double after, double drive_s, struct ra_drive *d)
{
	struct ra_drive_opts o;
	ra_drive_opts_default(&o);
	ra_drive_init(d, &o, after, drive_s);
	for (size_t i = 0; i < n; i++)
		ra_drive_feed(d, &g[i]);
}

static struct ra_ground_obs G[MAXG];

static void test_window(void)
{
	struct ra_drive d;
	size_t n = session(G, 20, 50, 60, 0, 1);
	find(G, n, 1000 + 5, 120, &d);
	CHECK(d.found, "a 30 s drive found");
	CHECK(fabs(d.from - 1020) < 0.11 && fabs(d.to - 1049.9) < 0.11, "window %.2f to %.2f", d.from - 1000, d.to - 1000);
	CHECK(d.moving == 300 && d.revs == 550, "%u moving of %u after the poses", d.moving, d.revs);
	double sp = ra_drive_spread_deg(G, n, d.from, d.to), st = ra_drive_spread_deg(G, n, 1005, 1019.9);
	CHECK(sp > 0.15 && sp < 0.4 && st < 0.01, "spread driving %.3f, standing %.4f deg", sp, st);
	/* standing only: nothing */
	n = session(G, 100, 100, 60, 0, 2);
	find(G, n, 1005, 120, &d);
	CHECK(!d.found && d.moving == 0 && d.revs == 550, "standing: no drive (%u moving)", d.moving);
	/* 5 s of motion is too short; a later 20 s is the drive */
	n = session(G, 10, 15, 60, 0, 3);
	for (size_t i = 300; i < 500; i++)
		G[i].change = 0.25f;
	find(G, n, 1005, 120, &d);
	CHECK(d.found && fabs(d.from - 1030) < 0.11 && fabs(d.to - 1049.9) < 0.11, "the short stretch is skipped: %.2f",
	      d.from - 1000);
	/* the window is drive_s at most */
	n = session(G, 10, 200, 220, 0, 4);
	find(G, n, 1005, 60, &d);
	CHECK(d.found && fabs(d.from - 1010) < 0.11 && d.to < d.from + 60 && d.to > d.from + 59.8, "capped: %.2f to %.2f",
	      d.from - 1000, d.to - 1000);
	/* a drive starting after the wait (120 s) is none */
	n = session(G, 130, 180, 190, 0, 5);
	find(G, n, 1005, 60, &d);
	CHECK(!d.found && d.revs >= 1199 && d.revs <= 1201, "too late: not found (%u revolutions looked at)", d.revs);
}

static void test_gaps(void)
{
	struct ra_drive d;
	size_t n = session(G, 20, 50, 60, 1.0, 6);
	find(G, n, 1005, 120, &d);
	CHECK(d.found && fabs(d.from - 1020) < 0.11 && fabs(d.to - 1049.9) < 0.11, "a 1 s stop bridged: to %.2f",
	      d.to - 1000);
	n = session(G, 20, 50, 60, 4.0, 7);
	find(G, n, 1005, 120, &d);
	CHECK(d.found && fabs(d.from - 1020) < 0.11 && fabs(d.to - 1034.9) < 0.11, "a 4 s stop ends it: to %.2f",
	      d.to - 1000);
}

/* Fed as the data comes, stopped when ra_drive_over says so, the finder has
 * the window it finds on the whole recording. */
static void test_streaming(void)
{
	const double cases[][5] = {{20, 50, 90, 0, 40}, {20, 50, 90, 4, 40}, {100, 100, 130, 0, 40}, {10, 200, 220, 0, 60},
				   {42, 60, 130, 0, 40}, {130, 180, 190, 0, 40}};
	for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
		const double *k = cases[c];
		size_t n = session(G, k[0], k[1], k[2], k[3], 10 + c);
		struct ra_drive all, live;
		find(G, n, 1005, k[4], &all);
		struct ra_drive_opts o;
		ra_drive_opts_default(&o);
		ra_drive_init(&live, &o, 1005, k[4]);
		size_t i = 0;
		for (; i < n; i++) {
			ra_drive_feed(&live, &G[i]);
			if (ra_drive_over(&live, G[i].t))
				break;
		}
		bool same = live.found == all.found && (!all.found || (live.from == all.from && live.to == all.to));
		CHECK(same && i < n, "case %zu: live %d %.2f-%.2f after %zu, whole %d %.2f-%.2f", c, live.found,
		      live.from - 1000, live.to - 1000, i, all.found, all.from - 1000, all.to - 1000);
	}
}

/* A room of walls at 4-12 m as one revolution of 32 rings, shifted by (dx, dy). */
static size_t room(struct ra_lidar_pt *p, double dx, double dy, double noise, struct ra_rng *rng)
{
	size_t n = 0;
	for (unsigned ring = 0; ring < 32; ring++) {
		double el = (-30.67 + 1.33 * ring) * RA_DEG;
		for (double az = 0; az < 360; az += 0.166) {
			double ca = cos(az * RA_DEG), sa = sin(az * RA_DEG);
			/* walls x = 12 - dx, x = -6 - dx, y = 4 - dy, y = -9 - dy; the floor 1.5 m below */
			double best = INFINITY;
			double wx[2] = {12 - dx, -6 - dx}, wy[2] = {4 - dy, -9 - dy};
			for (int w = 0; w < 2; w++) {
				double h = wx[w] / (ca * cos(el));
				if (h > 0 && h < best)
					best = h;
				h = wy[w] / (sa * cos(el));
				if (h > 0 && h < best)
					best = h;
			}
			if (el < 0 && -1.5 / sin(el) < best)
				best = -1.5 / sin(el);
			best += noise * (ra_rng_uniform(rng) - 0.5) * 3.46; /* uniform with σ = noise */
			p[n].x = (float)(best * cos(el) * ca), p[n].y = (float)(best * cos(el) * sa);
			p[n].z = (float)(best * sin(el));
			p[n].azimuth_deg = (float)az;
			p[n].ring = (uint8_t)ring;
			p[n].intensity = 50;
			n++;
		}
	}
	return n;
}

static void test_scene_change(void)
{
	enum { NP = 32 * 2200 };
	struct ra_lidar_pt *p = malloc(sizeof *p * NP);
	struct ra_scene_image *a = malloc(sizeof *a), *b = malloc(sizeof *b);
	struct ra_rng rng;
	ra_rng_seed(&rng, 42);
	if (!p || !a || !b) {
		CHECK(0, "no memory");
		return;
	}
	size_t n = room(p, 0, 0, 0.02, &rng);
	ra_scene_image_build(p, n, a);
	CHECK(a->occupied > 5000, "%u cells occupied", a->occupied);
	CHECK(ra_scene_change(a, a) == 0, "an image against itself: no change");
	room(p, 0, 0, 0.02, &rng);
	ra_scene_image_build(p, n, b);
	double still = ra_scene_change(a, b);
	room(p, 0.75, 0.2, 0.02, &rng); /* half a second at 1.5 m/s */
	ra_scene_image_build(p, n, b);
	double moved = ra_scene_change(a, b);
	room(p, 0.15, 0, 0.02, &rng); /* one revolution at 1.5 m/s */
	ra_scene_image_build(p, n, b);
	double crept = ra_scene_change(a, b);
	CHECK(still < 0.02 && moved > 0.3 && crept < moved, "standing %.4f, 0.75 m %.3f, 0.15 m %.3f", still, moved, crept);
	memset(b, 0, sizeof *b);
	CHECK(isnan(ra_scene_change(a, b)), "an empty image: no evidence");
	/* the cost per revolution: one image built and compared */
	double sum = 0, worst = 0;
	for (int i = 0; i < 50; i++) {
		int64_t t0 = ra_mono_ns();
		ra_scene_image_build(p, n, b);
		volatile double c = ra_scene_change(a, b);
		(void)c;
		double us = (double)(ra_mono_ns() - t0) / 1e3;
		sum += us, worst = fmax(worst, us);
	}
	printf("scene change on %zu points: %.0f us mean, %.0f us worst over 50 revolutions\n", n, sum / 50, worst);
	CHECK(sum / 50 < 20000, "bounded: %.0f us mean", sum / 50);
	free(p), free(a), free(b);
}

/* The job on a core whose vehicle never moved: RA_CHECK_NO_DRIVE, the
 * message with the numbers, no verdict; the same core with a drive: the
 * window found, and --drive-from's window as before. */
static void test_job(void)
{
	struct ra_core *core = calloc(1, sizeof *core);
	struct ra_check_result *r = calloc(1, sizeof *r);
	if (!core || !r) {
		CHECK(0, "no memory");
		return;
	}
	struct ra_check_opts o;
	ra_check_opts_default(&o);
	o.drive_after = 1005;
	o.drive_s = 120;
	core->ground = G;
	core->n_ground = session(G, 100, 100, 60, 0, 20);
	enum ra_check_fail why = RA_CHECK_OK;
	char err[400] = "";
	int rc = ra_check_ground(core, &o, r, &why, err, sizeof err);
	CHECK(rc == -ENODATA && why == RA_CHECK_NO_DRIVE && !strncmp(err, "no drive found: ", 16), "standing: %d %d %s",
	      rc, why, err);
	CHECK(strstr(err, "550 revolutions after the target poses, 0 moving") != NULL, "the numbers: %s", err);
	CHECK(r->verdict.status == RA_VERDICT_NONE && isnan(r->drive_from), "no verdict (%d)", r->verdict.status);
	CHECK(r->drive_pitch_roll && r->n_drive == core->n_ground, "what was seen, for the report: %zu revolutions",
	      r->n_drive);
	ra_check_result_free(r);
	memset(r, 0, sizeof *r);
	/* moving but flat: too little spread */
	for (size_t i = 200; i < core->n_ground; i++)
		G[i].change = 0.3f;
	rc = ra_check_ground(core, &o, r, &why, err, sizeof err);
	CHECK(rc == -ENODATA && why == RA_CHECK_NO_DRIVE && strstr(err, "normal spread") && strstr(err, "0.05 deg"),
	      "no spread: %s", err);
	ra_check_result_free(r);
	memset(r, 0, sizeof *r);
	core->n_ground = session(G, 20, 50, 60, 0, 21);
	rc = ra_check_ground(core, &o, r, &why, err, sizeof err);
	CHECK(rc == 0 && why == RA_CHECK_OK && fabs(r->drive_from - 1020) < 0.11 && fabs(r->drive_to - 1049.9) < 0.11,
	      "the drive: %d %.2f-%.2f %s", rc, r->drive_from - 1000, r->drive_to - 1000, err);
	CHECK(r->drive.from_data && r->drive.moving == 300 && r->ground.used == 300 && r->drive.change_moving > 0.2 &&
	      r->drive.change_standing < 0.03 && r->drive.spread_deg > 0.15, "the evidence: %u moving, %u used, %.3f / %.3f",
	      r->drive.moving, r->ground.used, r->drive.change_moving, r->drive.change_standing);
	ra_check_result_free(r);
	memset(r, 0, sizeof *r);
	o.drive_from = 1010;
	rc = ra_check_ground(core, &o, r, &why, err, sizeof err);
	CHECK(rc == 0 && r->drive_from == 1010 && !r->drive.from_data && r->ground.total == 500,
	      "--drive-from: from there to the end (%u revolutions)", r->ground.total);
	ra_check_result_free(r);
	free(r);
	free(core);
}

int main(void)
{
	test_window();
	test_gaps();
	test_streaming();
	test_scene_change();
	test_job();
	return t_finish();
}
