/* SPDX-License-Identifier: Apache-2.0 */
/* The ground plane module alone (radalign/ground_plane.h): a synthetic
 * revolution over a tilted ground with clutter on it gives the tilt's normal
 * and the sensor's height; clouds without a level plane give none; on a
 * simulated session the plane is the one the target finder reports, bit for
 * bit, in both its modes; bad arguments are refused. */
#include "harness.h"
#include "lidar_revs.h"

#include "radalign/ground_plane.h"
#include "radalign/lidar_target.h"
#include "sim/sim.h"
#include "util/units.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { MAXP = 40000 };
static struct ra_lidar_pt cloud[MAXP];

/* a fixed LCG: the same clouds on every run */
static uint64_t seed = 7;
static double uni(void)
{
	seed = seed * 6364136223846793005ull + 1442695040888963407ull;
	return (double)(seed >> 11) / 9007199254740992.0;
}

static size_t add(size_t n, double x, double y, double z)
{
	if (n < MAXP) {
		cloud[n].x = (float)x, cloud[n].y = (float)y, cloud[n].z = (float)z;
		cloud[n].azimuth_deg = (float)(atan2(y, x) * RA_RAD2DEG);
		cloud[n].ring = 0, cloud[n].intensity = 0;
		n++;
	}
	return n;
}

/* The ground n·x + h = 0 (n up, the sensor h above it) on a 0.1 m grid
 * with ±noise in height, and (with box) a box 0.5 × 2 × 1 m standing on it
 * at 4 m. */
static size_t tilted_ground(const double n[3], double h, double noise, int box)
{
	size_t k = 0;
	for (double u = -8; u <= 8; u += 0.1)
		for (double v = -8; v <= 8; v += 0.1) {
			double z = -(h + n[0] * u + n[1] * v) / n[2];
			k = add(k, u, v, z + noise * (2 * uni() - 1));
		}
	for (int i = 0; i < 3000 * box; i++) {
		double y = -1 + 2 * uni(), z = -h + 0.1 + uni();
		k = add(k, i % 2 ? 4.0 : 4.5, y, z);
	}
	return k;
}

static void tilt_checks(struct ra_ground_plane_ctx *ctx)
{
	/* pitch 3° and roll −1.5°: the up vector turned about y, then x */
	const double p = 3.0 * RA_DEG, r = -1.5 * RA_DEG, h = 1.7;
	const double n[3] = {sin(p) * cos(r), -sin(r), cos(p) * cos(r)};
	size_t np = tilted_ground(n, h, 0.01, 1);
	struct ra_ground_plane g;
	CHECK(ra_ground_plane_fit(ctx, cloud, np, NULL, &g) == 0 && g.valid, "a plane in a tilted ground");
	double dot = g.n[0] * n[0] + g.n[1] * n[1] + g.n[2] * n[2];
	double err_deg = acos(dot > 1 ? 1 : dot) * RA_RAD2DEG;
	printf("ground plane: %zu points, %u in range, %u on the plane (share %.3f); normal %.3f° from the truth, "
	       "height %.4f m (truth %.2f)\n", np, g.in_range, g.on_plane, g.share, err_deg, g.d, h);
	/* 1 cm of noise over thousands of points: the least-squares refit
	 * lands within a few hundredths of a degree */
	CHECK(err_deg < 0.05, "normal %.4f° from the tilt's", err_deg);
	CHECK(g.n[2] > 0.99 && fabs(sqrt(g.n[0] * g.n[0] + g.n[1] * g.n[1] + g.n[2] * g.n[2]) - 1) < 1e-9,
	      "a unit normal pointing up");
	CHECK_NEAR(g.d, h, 0.005, "the sensor's height above the ground");
	CHECK(g.share > 0.8 && g.share < 1 && g.on_plane < g.in_range, "the box is off the ground: share %.3f", g.share);

	struct ra_ground_obs o;
	CHECK(ra_ground_plane_obs(&g, 12.5, 1, &o) == 0 && o.t == 12.5 && o.target == 1 && o.n[0] == (float)g.n[0] &&
		      o.n[2] == (float)g.n[2] && o.height == (float)g.d && o.share == (float)g.share,
	      "the observation for the drive's average");

	/* a plane steeper than the 20° a ground may lean: none (every sample
	 * of three of its points leans 25°) */
	const double q = 25.0 * RA_DEG, steep[3] = {sin(q), 0, cos(q)};
	np = tilted_ground(steep, h, 0, 0);
	CHECK(ra_ground_plane_fit(ctx, cloud, np, NULL, &g) == 0 && !g.valid, "a 25° slope is no ground");
	CHECK(ra_ground_plane_obs(&g, 0, 0, &o) == -ENODATA, "no observation without a plane");
}

static void no_plane_checks(struct ra_ground_plane_ctx *ctx)
{
	struct ra_ground_plane g;
	/* walls only (two vertical planes): nothing near level */
	size_t k = 0;
	for (int i = 0; i < 8000; i++)
		k = add(k, i % 2 ? 5.0 : -3.0 + 6 * uni(), i % 2 ? -3 + 6 * uni() : 4.0, -1.5 + 3 * uni());
	CHECK(ra_ground_plane_fit(ctx, cloud, k, NULL, &g) == 0 && !g.valid && g.in_range > 1000,
	      "walls only: no ground (valid %d, %u in range)", g.valid, g.in_range);
	/* a few points in range, the rest too near or too far */
	k = 0;
	for (int i = 0; i < 29; i++)
		k = add(k, 2 + 0.1 * i, 0.1 * (i % 5), -1.5);
	for (int i = 0; i < 500; i++)
		k = add(k, 0.1 + 0.001 * i, 0, -0.2);
	for (int i = 0; i < 500; i++)
		k = add(k, 20 + 0.01 * i, 0, -1.5);
	CHECK(ra_ground_plane_fit(ctx, cloud, k, NULL, &g) == 0 && !g.valid && g.in_range == 29,
	      "29 points in range: no ground (%u)", g.in_range);
	/* points scattered through the volume: whatever RANSAC settles on holds
	 * a small share, which the drive's average leaves out (min_share 0.3) */
	k = 0;
	while (k < 20000)
		k = add(k, -8 + 16 * uni(), -8 + 16 * uni(), -3 + 6 * uni());
	CHECK(ra_ground_plane_fit(ctx, cloud, k, NULL, &g) == 0 && (!g.valid || g.share < 0.1),
	      "a scattered volume: no ground to use (valid %d, share %.3f)", g.valid, g.share);
	struct ra_ground_opts go;
	ra_ground_opts_default(&go);
	CHECK(!g.valid || g.share < go.min_share, "below the drive's min_share");
}

/* On a simulated session: the module's plane equals the finder's ground in
 * both modes, bit for bit. */
static const char scen[] = "{\"seed\": 4, \"session\": {\"heights\": 1, \"positions_per_height\": 2,"
			   " \"height_min_m\": 0.8, \"height_max_m\": 0.8, \"range_min_m\": 3, \"range_max_m\": 5,"
			   " \"rest_s\": 0.6, \"move_s\": 0.4}, \"drive\": {\"duration_s\": 1}}";

struct same {
	struct ra_ground_plane_ctx *gp;
	struct ra_lidar_target_ctx *finder;
	struct ra_target target;
	unsigned revs, valid, differ, found;
};

static void on_rev(const struct ra_lidar_pt *pts, size_t n, double t0, void *arg)
{
	(void)t0;
	struct same *s = arg;
	struct ra_ground_plane g;
	struct ra_lidar_target_opts o;
	ra_lidar_target_opts_default(&o);
	int rc = ra_ground_plane_fit(s->gp, pts, n, NULL, &g);
	for (int m = 0; m < 2; m++) {
		struct ra_lidar_target_fix fix;
		o.ground_only = m;
		ra_lidar_target_find(s->finder, pts, n, &s->target, &o, &fix);
		s->found += fix.status == RA_LT_FOUND;
		s->differ += rc != 0 || g.valid != fix.ground_valid ||
			     (g.valid && (memcmp(g.n, fix.ground_normal, sizeof g.n) || memcmp(&g.d, &fix.ground_d, sizeof g.d) ||
					  memcmp(&g.share, &fix.ground_share, sizeof g.share)));
	}
	s->revs++;
	s->valid += g.valid;
}

static void finder_checks(void)
{
	static struct ra_scenario sc;
	static struct same s;
	char err[256], dir[] = "/tmp/radalign-test-ground.XXXXXX", path[300];
	ra_scenario_default(&sc);
	CHECK(ra_scenario_from_json(scen, &sc, err, sizeof err) == 0, "%s", err);
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	CHECK(ra_simulate(&sc, dir, NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	CHECK(ra_ground_plane_ctx_new(LIDAR_REV_MAX, &s.gp) == 0 && ra_lidar_target_ctx_new(LIDAR_REV_MAX, &s.finder) == 0,
	      "the contexts");
	s.target = sc.target;
	snprintf(path, sizeof path, "%s/lidar.pcap", dir);
	int revs = lidar_revs_from_pcap(path, on_rev, &s);
	printf("ground plane: %d simulated revolutions, a plane in %u, the target in %u; %u differ from the finder's\n",
	       revs, s.valid, s.found, s.differ);
	CHECK(revs >= 20 && s.valid >= (unsigned)revs - 1 && s.found >= 3, "the session: %d revolutions, %u planes, %u fixes",
	      revs, s.valid, s.found);
	CHECK(s.differ == 0, "%u of %d revolutions' planes differ from the finder's", s.differ, 2 * revs);
	ra_ground_plane_ctx_free(s.gp);
	ra_lidar_target_ctx_free(s.finder);
	snprintf(path, sizeof path, "rm -rf %s", dir);
	if (system(path))
		fprintf(stderr, "could not remove %s\n", dir);
}

int main(void)
{
	struct ra_ground_plane_ctx *ctx = NULL, *bad = (struct ra_ground_plane_ctx *)1;
	CHECK(ra_ground_plane_ctx_new(MAXP, &ctx) == 0 && ctx, "a context");
	tilt_checks(ctx);
	no_plane_checks(ctx);

	struct ra_ground_plane g;
	CHECK(ra_ground_plane_fit(ctx, cloud, MAXP + 1, NULL, &g) == -E2BIG && !g.valid, "more points than the context holds");
	CHECK(ra_ground_plane_fit(NULL, cloud, 10, NULL, &g) == -EINVAL, "no context");
	CHECK(ra_ground_plane_fit(ctx, NULL, 10, NULL, &g) == -EINVAL, "no points");
	CHECK(ra_ground_plane_fit(ctx, cloud, 10, NULL, NULL) == -EINVAL, "no result");
	CHECK(ra_ground_plane_fit(ctx, cloud, 0, NULL, &g) == 0 && !g.valid && g.in_range == 0, "an empty revolution");
	CHECK(ra_ground_plane_ctx_new(0, &bad) == -EINVAL && bad == NULL, "a context for no points");
	CHECK(ra_ground_plane_ctx_new(10, NULL) == -EINVAL, "nowhere to put the context");
	ra_ground_plane_ctx_free(ctx);
	ra_ground_plane_ctx_free(NULL);

	finder_checks();
	return t_finish();
}
