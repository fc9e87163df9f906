/* SPDX-License-Identifier: Apache-2.0 */
/* LiDAR target localisation on a simulated session across 2–7 m (make
 * bench): reflector position error by range band (target ≤ 1.5 cm RMS) and
 * the finder's time per revolution (target ≤ 10 ms); then the time on the
 * bundled workshop session with its drive (what `radalign register` reports
 * there), once as it comes and as the best of 3 runs per revolution, which
 * leaves out what other load on a shared machine adds; the best of 3 also
 * in the thread's CPU time, which leaves out the time other programs held
 * the core (on 2 cores shared by many, a revolution that is preempted in
 * all 3 runs is common, and a preemption is ~10 ms). */
#include "lidar_revs.h"

#include "radalign/lidar_target.h"
#include "util/clock.h"
#include "sim/sim.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

static double cpu_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
	return t.tv_sec + t.tv_nsec * 1e-9;
}

struct ctx {
	struct ra_lidar_target_ctx *finder;
	struct ra_target target;
	cJSON *poses;
	double se[5], worst[5];
	unsigned n[5], rest, found;
	double t_sum, t_max;
	unsigned revs;
};

static void on_rev(const struct ra_lidar_pt *pts, size_t n, double t0, void *arg)
{
	struct ctx *c = arg;
	struct ra_lidar_target_fix fix;
	double t = ra_mono_s();
	ra_lidar_target_find(c->finder, pts, n, &c->target, NULL, &fix);
	t = ra_mono_s() - t;
	c->t_sum += t;
	c->t_max = t > c->t_max ? t : c->t_max;
	c->revs++;
	for (int k = 0; k < cJSON_GetArraySize(c->poses); k++) {
		const cJSON *p = cJSON_GetArrayItem(c->poses, k);
		if (t0 < cJSON_GetObjectItem(p, "rest_start")->valuedouble + 0.02 ||
		    t0 + 0.1 > cJSON_GetObjectItem(p, "rest_end")->valuedouble)
			continue;
		c->rest++;
		if (fix.status != RA_LT_FOUND)
			return;
		const cJSON *r = cJSON_GetObjectItem(p, "reflector_lidar_m");
		double e2 = 0, d = 0;
		for (int i = 0; i < 3; i++) {
			double v = cJSON_GetArrayItem(r, i)->valuedouble;
			e2 += (fix.reflector[i] - v) * (fix.reflector[i] - v);
			d += v * v;
		}
		int band = (int)floor(sqrt(d)) - 2;
		band = band < 0 ? 0 : band > 4 ? 4 : band;
		c->found++;
		c->se[band] += e2;
		c->n[band]++;
		if (sqrt(e2) > c->worst[band])
			c->worst[band] = sqrt(e2);
		return;
	}
}

struct timing {
	struct ra_lidar_target_ctx *finder;
	struct ra_target target;
	double first_sum, first_max, best_sum, best_max, cpu_sum, cpu_max, cpu_max_t0, t_first;
	unsigned revs, found;
};

static void on_rev_timed(const struct ra_lidar_pt *pts, size_t n, double t0, void *arg)
{
	struct timing *c = arg;
	struct ra_lidar_target_fix fix;
	double best = 1e9, cbest = 1e9;
	for (int k = 0; k < 3; k++) {
		double t = ra_mono_s(), ct = cpu_s();
		ra_lidar_target_find(c->finder, pts, n, &c->target, NULL, &fix);
		t = ra_mono_s() - t;
		ct = cpu_s() - ct;
		cbest = ct < cbest ? ct : cbest;
		if (k == 0) {
			c->first_sum += t;
			c->first_max = t > c->first_max ? t : c->first_max;
		}
		best = t < best ? t : best;
	}
	c->best_sum += best;
	c->best_max = best > c->best_max ? best : c->best_max;
	if (!c->revs)
		c->t_first = t0;
	c->cpu_sum += cbest;
	if (cbest > c->cpu_max) {
		c->cpu_max = cbest;
		c->cpu_max_t0 = t0 - c->t_first;
	}
	c->found += fix.status == RA_LT_FOUND;
	c->revs++;
}

/* The bundled session (the built-in workshop: 17 x 4 poses, then the drive). */
static int bundled(struct ra_lidar_target_ctx *finder)
{
	static struct ra_scenario s;
	char err[256], dir[] = "/tmp/radalign-bench-lt-full.XXXXXX", path[300];
	ra_scenario_default(&s);
	if (!mkdtemp(dir) || ra_simulate(&s, dir, NULL, NULL, err, sizeof err)) {
		fprintf(stderr, "simulate: %s\n", err);
		return 1;
	}
	static struct timing c;
	c.finder = finder;
	c.target = s.target;
	snprintf(path, sizeof path, "%s/lidar.pcap", dir);
	lidar_revs_from_pcap(path, on_rev_timed, &c);
	printf("  the bundled session (%u revolutions with the drive, target found in %u): %.2f ms mean, %.2f ms worst "
	       "per revolution; best of 3 runs each: %.2f ms mean, %.2f ms worst\n",
	       c.revs, c.found, 1e3 * c.first_sum / (c.revs ? c.revs : 1), 1e3 * c.first_max,
	       1e3 * c.best_sum / (c.revs ? c.revs : 1), 1e3 * c.best_max);
	printf("  best of 3 in CPU time: %.2f ms mean, %.2f ms worst (%.1f s into the session; target <= 5 ms: %s)\n",
	       1e3 * c.cpu_sum / (c.revs ? c.revs : 1), 1e3 * c.cpu_max, c.cpu_max_t0, c.cpu_max <= 5e-3 ? "met" : "NOT met");
	snprintf(path, sizeof path, "rm -rf %s", dir);
	return system(path) ? 1 : 0;
}

int main(void)
{
	struct ra_scenario s;
	char err[256];
	ra_scenario_default(&s);
	const char *json = "{\"seed\": 4, \"session\": {\"heights\": 8, \"positions_per_height\": 6, \"height_min_m\": 0.3,"
			   " \"height_max_m\": 1.2, \"range_min_m\": 2.2, \"range_max_m\": 7.5, \"rest_s\": 1.0, \"move_s\": 0.5},"
			   " \"drive\": {\"duration_s\": 0}}";
	if (ra_scenario_from_json(json, &s, err, sizeof err)) {
		fprintf(stderr, "%s\n", err);
		return 1;
	}
	char dir[] = "/tmp/radalign-bench-lt.XXXXXX";
	if (!mkdtemp(dir) || ra_simulate(&s, dir, NULL, NULL, err, sizeof err)) {
		fprintf(stderr, "simulate: %s\n", err);
		return 1;
	}
	char path[256];
	snprintf(path, sizeof path, "%s/truth.json", dir);
	FILE *f = fopen(path, "rb");
	static char buf[1 << 23];
	size_t len = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
	if (f)
		fclose(f);
	buf[len] = 0;
	static struct ctx c;
	cJSON *truth = cJSON_Parse(buf);
	if (ra_lidar_target_ctx_new(LIDAR_REV_MAX, &c.finder)) {
		fprintf(stderr, "out of memory\n");
		return 1;
	}
	c.target = s.target;
	c.poses = cJSON_GetObjectItem(truth, "target_poses");
	snprintf(path, sizeof path, "%s/lidar.pcap", dir);
	lidar_revs_from_pcap(path, on_rev, &c);
	printf("radalign bench: LiDAR target localisation, %d poses, %u rest revolutions, %u found (out of view ones included)\n",
	       cJSON_GetArraySize(c.poses), c.rest, c.found);
	for (int b = 0; b < 5; b++)
		if (c.n[b])
			printf("  %d-%d m: %4u fixes, reflector error RMS %.2f mm, worst %.1f mm (target <= 15 mm RMS)\n", b + 2,
			       b + 3, c.n[b], 1e3 * sqrt(c.se[b] / c.n[b]), 1e3 * c.worst[b]);
	printf("  time per revolution: %.2f ms mean, %.2f ms worst over %u revolutions (target <= 10 ms)\n",
	       1e3 * c.t_sum / c.revs, 1e3 * c.t_max, c.revs);
	cJSON_Delete(truth);
	char cmd[300];
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	int rc = system(cmd) ? 1 : 0;
	rc |= bundled(c.finder);
	ra_lidar_target_ctx_free(c.finder);
	return rc;
}
