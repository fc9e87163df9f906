/* SPDX-License-Identifier: Apache-2.0 */
/* LiDAR target localisation on a simulated session with clutter and a
 * person walking: during every rest the reflector is found where the truth
 * puts it (RMS error bound, looser than the bench's 1.5 cm target), and bad
 * inputs get reasons. */
#include "harness.h"
#include "lidar_revs.h"

#include "radalign/lidar_target.h"
#include "util/clock.h"
#include "sim/sim.h"
#include "radalign/velodyne.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char scen[] = "{\"seed\": 3, \"people\": [{\"from_m\": [8, -5], \"to_m\": [8, 5]}],"
			   " \"session\": {\"heights\": 4, \"positions_per_height\": 3, \"height_min_m\": 0.4,"
			   " \"height_max_m\": 1.6, \"rest_s\": 1.0, \"move_s\": 0.5}, \"drive\": {\"duration_s\": 0}}";

struct ctx {
	struct ra_lidar_target_ctx *finder;
	struct ra_target target;
	cJSON *poses;
	unsigned rest_revs, found, wrong;
	double se, worst, time_max, time_sum;
	unsigned per_pose_found[64], rest_per_pose[64], rest_visible, found_visible;
	unsigned reasons[8];
	double esum[64][3]; /* each pose's summed error vector (LiDAR frame) */
	double tpos[64][3];
};

static void on_rev(const struct ra_lidar_pt *pts, size_t n, double t0, void *arg)
{
	struct ctx *c = arg;
	/* which pose is at rest during this revolution (0.1 s)? */
	int pose = -1;
	for (int k = 0; k < cJSON_GetArraySize(c->poses); k++) {
		const cJSON *p = cJSON_GetArrayItem(c->poses, k);
		if (t0 >= cJSON_GetObjectItem(p, "rest_start")->valuedouble + 0.02 &&
		    t0 + 0.1 <= cJSON_GetObjectItem(p, "rest_end")->valuedouble)
			pose = k;
	}
	struct ra_lidar_target_fix fix;
	double t = ra_mono_s();
	int rc = ra_lidar_target_find(c->finder, pts, n, &c->target, NULL, &fix);
	t = ra_mono_s() - t;
	c->time_sum += t;
	c->time_max = t > c->time_max ? t : c->time_max;
	CHECK(rc == 0, "find returns 0");
	if (pose < 0)
		return;
	c->rest_revs++;
	c->rest_per_pose[pose]++;
	if (fix.status != RA_LT_FOUND) {
		c->reasons[fix.status]++;
		if (getenv("LT_DEBUG"))
			fprintf(stderr, "pose %d t %.2f: %s\n", pose, t0, fix.reason);
		return;
	}
	const cJSON *p = cJSON_GetArrayItem(c->poses, pose);
	double e2 = 0;
	for (int k = 0; k < 3; k++) {
		double d = fix.reflector[k] - cJSON_GetArrayItem(cJSON_GetObjectItem(p, "reflector_lidar_m"), k)->valuedouble;
		e2 += d * d;
	}
	if (sqrt(e2) > 0.2) {
		c->wrong++;
		return;
	}
	c->found++;
	for (int k = 0; k < 3; k++) {
		double tk = cJSON_GetArrayItem(cJSON_GetObjectItem(p, "reflector_lidar_m"), k)->valuedouble;
		c->esum[pose][k] += fix.reflector[k] - tk;
		c->tpos[pose][k] = tk;
	}
	c->per_pose_found[pose]++;
	c->se += e2;
	c->worst = sqrt(e2) > c->worst ? sqrt(e2) : c->worst;
}

/* Simulate the scenario json into dir, run the finder over its revolutions
 * into c (a context of its own); the truth, or NULL. */
static cJSON *run_session(const char *json, const char *dir, struct ra_scenario *s, struct ctx *c, int *revs)
{
	char err[256], path[256];
	ra_scenario_default(s);
	CHECK(ra_scenario_from_json(json, s, err, sizeof err) == 0, "%s", err);
	mkdir(dir, 0777);
	CHECK(ra_simulate(s, dir, NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	snprintf(path, sizeof path, "%s/truth.json", dir);
	FILE *f = fopen(path, "rb");
	static char buf[1 << 22];
	size_t len = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
	if (f)
		fclose(f);
	buf[len] = 0;
	cJSON *truth = cJSON_Parse(buf);
	CHECK(truth != NULL, "truth");
	CHECK(ra_lidar_target_ctx_new(LIDAR_REV_MAX, &c->finder) == 0, "the finder's context");
	if (!truth)
		return NULL;
	c->target = s->target;
	c->poses = cJSON_GetObjectItem(truth, "target_poses");
	snprintf(path, sizeof path, "%s/lidar.pcap", dir);
	*revs = lidar_revs_from_pcap(path, on_rev, c);
	return truth;
}

/* RMS over the poses of each rest's mean error across the line of sight
 * (horizontal): what no number of revolutions averages away. */
static double lateral_bias(const struct ctx *c, int np)
{
	double s2 = 0;
	int n = 0;
	for (int k = 0; k < np && k < 64; k++) {
		if (!c->per_pose_found[k])
			continue;
		double x = c->tpos[k][0], y = c->tpos[k][1], d = hypot(x, y);
		double lat = (-y * c->esum[k][0] + x * c->esum[k][1]) / (d * c->per_pose_found[k]);
		s2 += lat * lat;
		n++;
	}
	return n ? sqrt(s2 / n) : NAN;
}

/* The LiDAR tilted on its mount: its rings cross the upright target on a
 * slant, and the middle of a slanted line is off the triangle's axis. The
 * rests' mean lateral error, which was 5.1 mm at 2 deg of pitch and roll
 * (0.8 mm level) before the slant was taken into account, must stay near the
 * level sensor's. */
static void test_tilted(double level_bias)
{
	static const char tilt[] = "{\"seed\": 5, \"lidar\": {\"mount\": {\"pitch_deg\": 2, \"roll_deg\": 2}},"
				   " \"session\": {\"heights\": 4, \"positions_per_height\": 3, \"height_min_m\": 0.4,"
				   " \"height_max_m\": 1.6, \"rest_s\": 1.0, \"move_s\": 0.5}, \"drive\": {\"duration_s\": 0}}";
	struct ra_scenario s;
	static struct ctx c;
	int revs;
	cJSON *truth = run_session(tilt, T_TMP "lt-tilt", &s, &c, &revs);
	if (!truth)
		return;
	double b = lateral_bias(&c, cJSON_GetArraySize(c.poses));
	printf("LiDAR tilted 2 deg: %u fixes, the rests' mean lateral error %.2f mm RMS (level: %.2f mm)\n", c.found,
	       1e3 * b, 1e3 * level_bias);
	CHECK(c.found > 40, "fixes with the LiDAR tilted: %u", c.found);
	CHECK(b < 1.2e-3 && b < level_bias + 0.6e-3, "the rests' mean lateral error %.2f mm", 1e3 * b);
	ra_lidar_target_ctx_free(c.finder);
	cJSON_Delete(truth);
	if (system("rm -rf " T_TMP "lt-tilt"))
		fprintf(stderr, "could not clean up\n");
}

int main(void)
{
	struct ra_scenario s;
	static struct ctx c;
	int revs;
	cJSON *truth = run_session(scen, T_TMP "lt", &s, &c, &revs);
	if (!truth)
		return t_finish();
	/* the poses the LiDAR can see: at least two of its lasers cross the
	 * triangle */
	unsigned npose = 0, poses_seen = 0;
	for (int k = 0; k < cJSON_GetArraySize(c.poses); k++) {
		const cJSON *r = cJSON_GetObjectItem(cJSON_GetArrayItem(c.poses, k), "reflector_lidar_m");
		double x = cJSON_GetArrayItem(r, 0)->valuedouble, y = cJSON_GetArrayItem(r, 1)->valuedouble;
		double z = cJSON_GetArrayItem(r, 2)->valuedouble, d = hypot(x, y);
		/* lasers crossing the triangle where it is wider than its tip */
		double tip = atan2(z + 2 * s.target.height_m / 3 - 0.07, d) * 180 / M_PI;
		double bottom = atan2(z - s.target.height_m / 3, d) * 180 / M_PI;
		int crossing = 0;
		for (unsigned l = 0; l < 32; l++) {
			double e = ra_velo_elevation_deg(RA_VELO_HDL32E, l);
			crossing += e > bottom && e < tip;
		}
		if (crossing < 2)
			continue;
		npose++;
		poses_seen += c.per_pose_found[k] > 0;
		c.rest_visible += c.rest_per_pose[k];
		c.found_visible += c.per_pose_found[k];
	}
	double rms = c.found ? sqrt(c.se / c.found) : 0;
	printf("lidar target: %d revolutions, %u at rest (%u with the target in view), %u found (%u wrong), %u of %u "
	       "poses in view; RMS error %.4f m, worst %.4f m; %.2f ms mean, %.2f ms max per revolution\n",
	       revs, c.rest_revs, c.rest_visible, c.found, c.wrong, poses_seen, npose, rms, c.worst,
	       1e3 * c.time_sum / (revs > 0 ? revs : 1), 1e3 * c.time_max);
	for (int r = 1; r < 8; r++)
		if (c.reasons[r])
			printf("  not found (%s): %u\n", ra_lidar_target_status_name(r), c.reasons[r]);
	CHECK(revs > 100, "revolutions %d", revs);
	CHECK(c.found_visible >= 0.95 * c.rest_visible, "found in %u of %u rest revolutions in view", c.found_visible,
	      c.rest_visible);
	CHECK(npose >= 9, "poses in view: %u", npose);
	CHECK(c.wrong == 0, "%u fixes far from the reflector", c.wrong);
	CHECK(poses_seen == npose, "every pose found: %u of %u", poses_seen, npose);
	CHECK(rms < 0.025, "RMS error %.4f m", rms);

	test_tilted(lateral_bias(&c, cJSON_GetArraySize(c.poses)));

	/* bad input: nothing there, and an empty cloud */
	struct ra_lidar_target_fix fix;
	struct ra_lidar_pt none[40];
	memset(none, 0, sizeof none);
	CHECK(ra_lidar_target_find(c.finder, none, 0, &s.target, NULL, &fix) == 0 && fix.status == RA_LT_NOTHING &&
		      fix.reason[0],
	      "empty cloud: %s", fix.reason);
	CHECK(ra_lidar_target_find(c.finder, NULL, 0, &s.target, NULL, &fix) == -EINVAL, "no points");
	CHECK(ra_lidar_target_find(NULL, none, 40, &s.target, NULL, &fix) == -EINVAL, "no context");
	CHECK(ra_lidar_target_find(c.finder, none, LIDAR_REV_MAX + 1, &s.target, NULL, &fix) == -E2BIG &&
		      fix.status == RA_LT_ERROR,
	      "more points than the context holds: %s", fix.reason);
	struct ra_lidar_target_ctx *bad = NULL;
	CHECK(ra_lidar_target_ctx_new(0, &bad) == -EINVAL && bad == NULL, "a context for no points");
	ra_lidar_target_ctx_free(c.finder);
	cJSON_Delete(truth);
	if (system("rm -rf " T_TMP "lt"))
		fprintf(stderr, "could not clean up\n");
	return t_finish();
}
