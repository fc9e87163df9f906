/* SPDX-License-Identifier: Apache-2.0 */
/* The simulator: scenario errors, determinism, and that what it writes
 * decodes through radalign's own decoders into what the truth says: the
 * target detections listed in the truth are in the radar stream where the
 * truth puts them, their RCS against the true elevation follows the curve,
 * and the LiDAR sees the target's triangle where the reflector is. */
#include "harness.h"

#include "radalign/can_drivers.h"
#include "radalign/lidar_source.h"
#include "radalign/radar.h"
#include "sim/sim.h"
#include "sim/sim_sensors.h"
#include "radalign/velodyne.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <stdbool.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (M_PI / 180.0)

static const char small[] = "{\"seed\": 5, \"session\": {\"heights\": 4, \"positions_per_height\": 2, \"height_min_m\": 0.3,"
			    " \"height_max_m\": 1.0, \"rest_s\": 1.5, \"move_s\": 0.5}, \"drive\": {\"duration_s\": 3}}";

static char *slurp(const char *path, size_t *len)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	fseek(f, 0, SEEK_END);
	long n = ftell(f);
	fseek(f, 0, SEEK_SET);
	char *b = malloc((size_t)n + 1);
	if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
		free(b);
		b = NULL;
	}
	fclose(f);
	if (b)
		b[n] = 0;
	if (len)
		*len = (size_t)n;
	return b;
}

static void test_errors(void)
{
	struct {
		const char *json, *want;
	} bad[] = {
		{"{", "not valid JSON"},
		{"{\"sesion\": {}}", "scenario.sesion: unknown key"},
		{"{\"session\": {\"heights\": \"17\"}}", "session.heights: expected a number"},
		{"{\"session\": {\"heights\": 0}}", "session.heights: 0 is out of range [1, 64]"},
		{"{\"radar\": {\"mount\": {\"position_m\": [1, 2]}}}", "radar.mount.position_m: expected a list of 3 numbers"},
		{"{\"radar\": {\"layout\": \"srr209\"}}", "radar.layout: expected a shipped layout"},
		{"{\"objects\": [{\"center_m\": [1, 2, 3], \"size_m\": [1, 0, 1]}]}", "objects[0].size_m: sizes must be positive"},
		{"{\"target\": {\"pattern_cols\": 12}}", "target: a 4x12 pattern"},
		{"{\"lidar\": {\"model\": \"vlp16\"}}", "lidar.model: only \"hdl32e\" is simulated"},
		{"{\"drive\": {\"path\": \"zigzag\"}}", "drive.path: expected \"circle\", \"straight\" or \"arc\""},
		{"{\"drive\": {\"path\": \"arc\"}}", "drive.radius_m: an arc needs a radius of at least 1 m"},
		{"{\"drive\": {\"path\": \"straight\", \"radius_m\": 300}}", "drive.radius_m: only the \"arc\" path"},
		{"{\"drive\": {\"thrust_angle_deg\": 9}}", "drive.thrust_angle_deg: 9 is out of range [-5, 5]"},
		{"{\"doppler\": {\"movers\": 2.5}}", "doppler.movers: expected an integer, not 2.5"},
		{"{\"doppler\": {\"speed\": 2}}", "doppler.speed: unknown key"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		struct ra_scenario s;
		char err[256] = "";
		ra_scenario_default(&s);
		CHECK(ra_scenario_from_json(bad[i].json, &s, err, sizeof err) == -EINVAL, "case %zu refused", i);
		CHECK(strstr(err, bad[i].want) != NULL, "case %zu: '%s' lacks '%s'", i, err, bad[i].want);
	}
}

static int run(const char *dir, uint64_t seed, struct ra_scenario *s)
{
	char err[256];
	ra_scenario_default(s);
	CHECK(ra_scenario_from_json(small, s, err, sizeof err) == 0, "small scenario: %s", err);
	s->seed = seed;
	mkdir(dir, 0777);
	int rc = ra_simulate(s, dir, NULL, NULL, err, sizeof err);
	CHECK(rc == 0, "simulate: %s", err);
	return rc;
}

static void test_determinism(void)
{
	struct ra_scenario s;
	run(T_TMP "sim-a", 5, &s);
	run(T_TMP "sim-b", 5, &s);
	run(T_TMP "sim-c", 6, &s);
	const char *files[] = {"radar.log", "lidar.pcap", "truth.json"};
	for (int i = 0; i < 3; i++) {
		char pa[512], pb[512], pc[512];
		size_t la, lb, lc;
		snprintf(pa, sizeof pa, T_TMP "sim-a/%s", files[i]);
		snprintf(pb, sizeof pb, T_TMP "sim-b/%s", files[i]);
		snprintf(pc, sizeof pc, T_TMP "sim-c/%s", files[i]);
		char *a = slurp(pa, &la), *b = slurp(pb, &lb), *c = slurp(pc, &lc);
		CHECK(a && b && c, "%s written", files[i]);
		if (a && b && c) {
			CHECK(la == lb && memcmp(a, b, la) == 0, "%s: same seed, same bytes", files[i]);
			CHECK(la != lc || memcmp(a, c, la) != 0, "%s: another seed, other bytes", files[i]);
		}
		free(a), free(b), free(c);
	}
}

/* ra_simulate is reentrant (its radar state is per run, not a
 * function-local static): two sessions made at once, by two threads started
 * together, are each byte for byte the session made alone. A race shows
 * only when the radar passes overlap (about one round in two before
 * the fix), so five rounds. */
struct concurrent_run {
	const char *dir;
	pthread_barrier_t *go;
	int rc;
};

static void *concurrent_sim(void *arg)
{
	struct concurrent_run *c = arg;
	struct ra_scenario s;
	char err[256];
	ra_scenario_default(&s);
	c->rc = ra_scenario_from_json(small, &s, err, sizeof err);
	s.seed = 5;
	mkdir(c->dir, 0777);
	pthread_barrier_wait(c->go);
	if (!c->rc)
		c->rc = ra_simulate(&s, c->dir, NULL, NULL, err, sizeof err);
	return NULL;
}

/* dir/name has the bytes of T_TMP "sim-a"/name (test_determinism's, seed 5 alone). */
static bool same_as_alone(const char *dir, const char *name)
{
	char pa[512], pd[512];
	size_t la, ld;
	snprintf(pa, sizeof pa, T_TMP "sim-a/%s", name);
	snprintf(pd, sizeof pd, "%s/%s", dir, name);
	char *a = slurp(pa, &la), *d = slurp(pd, &ld);
	bool same = a && d && la == ld && memcmp(a, d, la) == 0;
	free(a), free(d);
	return same;
}

static void test_reentrant(void)
{
	const char *files[] = {"radar.log", "lidar.pcap", "truth.json"};
	bool same[3] = {true, true, true}, made = true;
	for (int round = 0; round < 5; round++) {
		pthread_barrier_t go;
		pthread_barrier_init(&go, NULL, 2);
		struct concurrent_run c[2] = {{T_TMP "sim-d", &go, 0}, {T_TMP "sim-e", &go, 0}};
		pthread_t th;
		if (pthread_create(&th, NULL, concurrent_sim, &c[0])) {
			pthread_barrier_destroy(&go);
			made = false;
			break;
		}
		concurrent_sim(&c[1]);
		pthread_join(th, NULL);
		pthread_barrier_destroy(&go);
		made &= c[0].rc == 0 && c[1].rc == 0;
		for (int i = 0; i < 3; i++)
			same[i] &= same_as_alone(c[0].dir, files[i]) && same_as_alone(c[1].dir, files[i]);
	}
	CHECK(made, "two sessions made at once, five times");
	for (int i = 0; i < 3; i++)
		CHECK(same[i], "%s: made alongside another, the same bytes as alone", files[i]);
}

/* The truth's target detections against the decoded radar stream. */
static void test_radar_truth(void)
{
	size_t len;
	char *text = slurp(T_TMP "sim-a/truth.json", &len);
	cJSON *truth = text ? cJSON_Parse(text) : NULL;
	free(text);
	CHECK(truth != NULL, "truth.json parses");
	if (!truth)
		return;
	const cJSON *dets = cJSON_GetObjectItem(truth, "target_detections");
	int ndet = cJSON_GetArraySize(dets);
	CHECK(ndet > 100, "%d target detections in the truth", ndet);

	static struct ra_radar_decoder dec;
	static struct ra_radar_cycle cyc;
	struct ra_can_source src;
	struct ra_candump_opts o = {0};
	struct ra_can_frame f;
	char err[128];
	CHECK(ra_candump_open(&src, T_TMP "sim-a/radar.log", &o) == 0, "open radar.log");
	CHECK(ra_radar_decoder_init(&dec, ra_radar_layout_builtin("srr208"), 0, err, sizeof err) == 0, "%s", err);
	int i = 0, found = 0, cycles = 0, incomplete = 0;
	double worst_r = 0, worst_a = 0;
	/* least squares of RCS = c2·ψ² + c0 over the detections well inside the beam */
	double s00 = 0, s01 = 0, s11 = 0, b0 = 0, b1 = 0;
	int nfit = 0;
	for (int more = 1; more;) {
		int got;
		if (src.ops->read(&src, &f) == 0) {
			got = ra_radar_decode(&dec, &f, &cyc);
		} else {
			got = ra_radar_flush(&dec, &cyc);
			more = 0;
		}
		if (got != 1)
			continue;
		cycles++;
		incomplete += !cyc.complete;
		double t = cyc.t_ns / 1e9;
		while (i < ndet && cJSON_GetObjectItem(cJSON_GetArrayItem(dets, i), "t")->valuedouble < t - 1e-6)
			i++;
		if (i >= ndet)
			continue;
		const cJSON *d = cJSON_GetArrayItem(dets, i);
		if (fabs(cJSON_GetObjectItem(d, "t")->valuedouble - t) > 1e-6)
			continue;
		unsigned key = (unsigned)cJSON_GetObjectItem(d, "key")->valuedouble;
		for (unsigned k = 0; k < cyc.n; k++) {
			if (cyc.det[k].key != key)
				continue;
			found++;
			double dr = fabs(cyc.det[k].v[RA_F_RANGE] - cJSON_GetObjectItem(d, "range_m")->valuedouble);
			double da = fabs(cyc.det[k].v[RA_F_AZIMUTH] / DEG - cJSON_GetObjectItem(d, "azimuth_deg")->valuedouble);
			worst_r = fmax(worst_r, dr);
			worst_a = fmax(worst_a, da);
			double el = cJSON_GetObjectItem(d, "elevation_deg")->valuedouble;
			if (fabs(el) < 8) {
				double x = el * el, y = cyc.det[k].v[RA_F_RCS];
				s00 += 1, s01 += x, s11 += x * x, b0 += y, b1 += x * y;
				nfit++;
			}
		}
		i++;
	}
	src.ops->close(&src);
	printf("radar: %d cycles (%d incomplete), %d of %d truth detections found, worst range error %.3f m, "
	       "azimuth %.2f deg\n", cycles, incomplete, found, ndet, worst_r, worst_a);
	CHECK(incomplete == 0, "incomplete cycles %d", incomplete);
	CHECK(found == ndet, "every target detection of the truth is in the stream: %d of %d", found, ndet);
	/* noise 0.05 m / 0.5° (5 σ) plus the SRR208's 0.2 m and 2° steps */
	CHECK(worst_r < 5 * 0.05 + 0.1, "range error %.3f m", worst_r);
	CHECK(worst_a < 5 * 0.5 + 1.0, "azimuth error %.2f deg", worst_a);
	double det = s00 * s11 - s01 * s01;
	double c0 = (b0 * s11 - b1 * s01) / det, c2 = (s00 * b1 - s01 * b0) / det;
	double t0 = cJSON_GetObjectItem(cJSON_GetObjectItem(truth, "rcs_curve"), "c0_dbsm")->valuedouble;
	double t2 = cJSON_GetObjectItem(cJSON_GetObjectItem(truth, "rcs_curve"), "c2_dbsm_per_deg2")->valuedouble;
	printf("RCS curve from %d detections: c0 %.2f (truth %.2f) dBsm, c2 %.4f (truth %.4f)\n", nfit, c0, t0, c2, t2);
	CHECK(nfit > 50, "detections for the fit: %d", nfit);
	CHECK(fabs(c0 - t0) < 0.4, "c0 %.2f vs %.2f", c0, t0);
	CHECK(fabs(c2 - t2) < 0.02, "c2 %.4f vs %.4f", c2, t2);
	cJSON_Delete(truth);
}

/* The LiDAR sees the triangle around the reflector during a rest. */
static void test_lidar_truth(void)
{
	size_t len;
	char *text = slurp(T_TMP "sim-a/truth.json", &len), err[256];
	cJSON *truth = text ? cJSON_Parse(text) : NULL;
	free(text);
	if (!truth)
		return;
	const cJSON *pose = cJSON_GetArrayItem(cJSON_GetObjectItem(truth, "target_poses"), 2);
	double t0 = cJSON_GetObjectItem(pose, "rest_start")->valuedouble + 0.2;
	double t1 = t0 + 0.1; /* one revolution at 10 Hz */
	double refl[3];
	for (int k = 0; k < 3; k++)
		refl[k] = cJSON_GetArrayItem(cJSON_GetObjectItem(pose, "reflector_lidar_m"), k)->valuedouble;
	double packets_truth = cJSON_GetObjectItem(cJSON_GetObjectItem(truth, "counts"), "lidar_packets")->valuedouble;
	double duration = cJSON_GetObjectItem(truth, "duration_s")->valuedouble;

	struct ra_lidar_source src;
	struct ra_pcap_opts po = {.dst_port = 2368};
	static struct ra_velo_decoder dec;
	static struct ra_velo_point pts[RA_VELO_MAX_POINTS];
	static struct ra_lidar_packet p;
	struct ra_velo_packet_info info;
	CHECK(ra_pcap_open(&src, T_TMP "sim-a/lidar.pcap", &po, err, sizeof err) == 0, "open pcap: %s", err);
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	unsigned long packets = 0, near = 0, revs = 0, bad = 0;
	double sum_off = 0;
	while (src.ops->read(&src, &p) == 0) {
		int n = ra_velo_decode(&dec, p.data, p.len, pts, RA_VELO_MAX_POINTS, &info);
		if (n < 0) {
			bad++;
			continue;
		}
		packets++;
		revs += (unsigned)__builtin_popcount(info.new_revolution);
		double t = p.t_ns / 1e9;
		if (t < t0 || t > t1)
			continue;
		for (int i = 0; i < n; i++) {
			double dx = pts[i].x - refl[0], dy = pts[i].y - refl[1], dz = pts[i].z - refl[2];
			double d = sqrt(dx * dx + dy * dy + dz * dz);
			if (d < 0.5) {
				near++;
				sum_off += d;
			}
		}
	}
	src.ops->close(&src);
	printf("lidar: %lu packets (truth %.0f), %lu revolutions in %.1f s, %lu points within 0.5 m of the reflector\n",
	       packets, packets_truth, revs, duration, near);
	CHECK(bad == 0, "%lu packets refused", bad);
	CHECK(packets == (unsigned long)packets_truth, "packet count");
	CHECK(fabs(packets / duration - 1808.4) < 2, "%.1f packets/s (HDL-32E: 1808)", packets / duration);
	CHECK(labs((long)revs - (long)(duration * 10)) <= 2, "%lu revolutions at 10 Hz", revs);
	CHECK(near >= 15, "the triangle is seen: %lu points", near);
	cJSON_Delete(truth);
}

/* Driving on a slope the vehicle lies on the plane at every heading: its z
 * axis is the plane's normal (the rocking switched off), so the ground the
 * LiDAR sees is level in the vehicle frame. */
static void test_slope_drive(void)
{
	struct ra_scenario s;
	ra_scenario_default(&s);
	s.slope_deg = 8.0;
	s.drive_pitch_deg = s.drive_roll_deg = 0.0;
	double sl = s.slope_deg * DEG, n[3] = {-sin(sl), 0.0, cos(sl)};
	double t0 = ra_sim_duration(&s) - s.drive_s, worst = 0.0, worst_t = t0;
	unsigned drive = 0;
	for (double t = t0 + 0.05; t < ra_sim_duration(&s); t += 0.1) {
		struct ra_sim_state st;
		ra_sim_state_at(&s, t, &st);
		if (st.phase != RA_SIM_DRIVE)
			continue;
		drive++;
		const double *R = st.vehicle.R;
		double c = R[2] * n[0] + R[5] * n[1] + R[8] * n[2];
		double a = acos(fmin(1.0, c)) / DEG;
		if (a > worst)
			worst = a, worst_t = t;
	}
	CHECK(drive > 100, "%u drive states", drive);
	/* the old roll sign tilted the vehicle by up to twice the slope (16 deg) */
	CHECK(worst < 1e-6, "on an 8 deg slope the vehicle tilts %.3g deg from the ground at t = %.1f", worst, worst_t);
}

/* The bundled scenario is the built-in default written out. */
static void test_bundled(void)
{
	struct ra_scenario a, b;
	char err[256];
	char *json = slurp("tests/data/scenarios/workshop.json", NULL);
	CHECK(json != NULL, "bundled scenario present");
	if (!json)
		return;
	ra_scenario_default(&a);
	ra_scenario_default(&b);
	CHECK(ra_scenario_from_json(json, &b, err, sizeof err) == 0, "bundled scenario loads: %s", err);
	CHECK(memcmp(&a, &b, sizeof a) == 0, "bundled scenario = defaults");
	CHECK(fabs(ra_sim_duration(&a) - 460.0) < 1e-9, "default session lasts %.1f s", ra_sim_duration(&a));
	free(json);
}

/* radar.layout takes a layout JSON file as the configuration does: the
 * SRR208 written as JSON (the README's example) simulates the same bytes as
 * the shipped name; a broken file is refused naming the file and the path. */
static void test_json_layout(void)
{
	FILE *f = fopen(T_TMP "sim-badlayout.json", "w");
	CHECK(f && fputs("{\"name\": \"x\", \"colour\": 1}", f) >= 0 && fclose(f) == 0, "bad layout file written");

	struct ra_scenario s;
	char err[512] = "";
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(small, &s, err, sizeof err) == 0, "small: %s", err);
	CHECK(ra_scenario_from_json("{\"radar\": {\"layout\": \"tests/data/layouts/srr208.json\"}}", &s, err, sizeof err) == 0,
	      "a layout file: %s", err);
	CHECK(!strcmp(s.radar_layout, "tests/data/layouts/srr208.json"), "kept as given: %s", s.radar_layout);
	s.seed = 5;
	mkdir(T_TMP "sim-j", 0777);
	/* links planted at the names the temporaries once had: never followed */
	f = fopen(T_TMP "sim-victim", "w");
	CHECK(f && fputs("victim", f) >= 0 && fclose(f) == 0, "victim written");
	static const char *const planted[] = {T_TMP "sim-j/.radar.log.tmp", T_TMP "sim-j/.lidar.pcap.tmp",
					      T_TMP "sim-j/.truth.json.tmp"};
	for (int k = 0; k < 3; k++)
		CHECK(symlink("../" T_TMP_NAME "sim-victim", planted[k]) == 0, "%s planted", planted[k]);
	CHECK(ra_simulate(&s, T_TMP "sim-j", NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	size_t lv;
	char *v = slurp(T_TMP "sim-victim", &lv);
	CHECK(v && lv == 6 && !memcmp(v, "victim", 6), "the planted links were not written through (%zu bytes)", lv);
	free(v);
	struct stat st;
	CHECK(stat(T_TMP "sim-j/truth.json", &st) == 0 && (st.st_mode & 0777) == 0644, "truth.json's mode %o",
	      (unsigned)(st.st_mode & 0777));
	for (int k = 0; k < 3; k++)
		unlink(planted[k]);
	remove(T_TMP "sim-victim");
	size_t la, lj;
	char *a = slurp(T_TMP "sim-a/radar.log", &la), *j = slurp(T_TMP "sim-j/radar.log", &lj);
	CHECK(a && j && la > 1000 && la == lj && !memcmp(a, j, la), "the JSON SRR208 writes the shipped one's radar.log");
	free(a), free(j);

	err[0] = 0;
	CHECK(ra_scenario_from_json("{\"radar\": {\"layout\": \"" T_TMP "sim-badlayout.json\"}}", &s, err, sizeof err) ==
		      -EINVAL, "a broken layout file refused");
	CHECK(strstr(err, "radar.layout: " T_TMP "sim-badlayout.json: colour: unknown key") != NULL, "%s", err);
	err[0] = 0;
	CHECK(ra_scenario_from_json("{\"radar\": {\"layout\": 3}}", &s, err, sizeof err) == -EINVAL, "a number refused");
	CHECK(strstr(err, "radar.layout: expected a shipped layout (srr208, ") != NULL, "%s", err);
	remove(T_TMP "sim-badlayout.json");
}

/* The Doppler's physics: on a straight drive a static point straight along
 * the thrust line closes at the speed, one abeam of it not at all; the body
 * is turned from the direction of travel by the thrust angle; with the
 * Doppler off nothing changes. */
static void test_doppler(void)
{
	struct ra_scenario s;
	ra_scenario_default(&s);
	s.n_people = 0;
	s.drive_path = RA_SIM_PATH_STRAIGHT;
	s.drive_heading_deg = 30;
	s.drive_speed_mps = 2.5;
	s.drive_pitch_deg = s.drive_roll_deg = 0;
	s.thrust_angle_deg = 0.3;
	s.doppler.enabled = true;
	s.doppler.range_rate_sigma_mps = 0;
	struct ra_sim_radar r;
	char err[256];
	CHECK(ra_sim_radar_init(&r, &s, err, sizeof err) == 0, "radar: %s", err);
	double t = ra_sim_pose_count(&s) * (s.move_s + s.rest_s) + 5.0, o[3];
	struct ra_sim_state st;
	ra_sim_state_at(&s, t, &st);
	CHECK(st.phase == RA_SIM_DRIVE, "driving at %.1f s", t);
	double body = atan2(st.vehicle.R[3], st.vehicle.R[0]) * 180 / M_PI;
	CHECK_NEAR(body, 30 - 0.3, 1e-9, "the body's heading: travel minus the thrust angle");
	ra_pose_apply(&st.vehicle, s.radar_mount.pos, o);
	double h = 30 * M_PI / 180, ahead[3] = {o[0] + 20 * cos(h), o[1] + 20 * sin(h), o[2]};
	double abeam[3] = {o[0] - 20 * sin(h), o[1] + 20 * cos(h), o[2]};
	CHECK_NEAR(ra_sim_doppler_ego(&r, t, &st, ahead), -2.5, 1e-6, "ahead along the thrust line");
	CHECK_NEAR(ra_sim_doppler_ego(&r, t, &st, abeam), 0.0, 1e-6, "abeam");
	struct ra_sim_dop_return d[RA_SIM_DOP_MAX];
	unsigned n = ra_sim_doppler_returns(&r, t, &st, d, RA_SIM_DOP_MAX);
	CHECK(n > 5 && n <= RA_SIM_DOP_MAX, "static world and movers: %u", n);
	s.doppler.enabled = false;
	CHECK(ra_sim_doppler_ego(&r, t, &st, ahead) == 0.0 && ra_sim_doppler_returns(&r, t, &st, d, RA_SIM_DOP_MAX) == 0,
	      "off: nothing");
}

/* The arc: after s metres the heading has turned by s/R (left for R > 0)
 * and the vehicle's origin is on the circle; the radar, L ahead of it,
 * moves with v + ω × r, atan(L/R) left of the thrust line, at v·√(1 + (L/R)²). */
static void test_arc(void)
{
	struct ra_scenario s;
	ra_scenario_default(&s);
	char err[256] = "";
	CHECK(ra_scenario_from_json("{\"drive\": {\"path\": \"arc\", \"radius_m\": 50, \"heading_deg\": 30, "
				    "\"speed_mps\": 2.5, \"pitch_deg\": 0, \"roll_deg\": 0}, "
				    "\"doppler\": {\"enabled\": 1, \"range_rate_sigma_mps\": 0}}",
				    &s, err, sizeof err) == 0, "the arc's scenario: %s", err);
	s.n_people = 0;
	struct ra_sim_radar r;
	CHECK(ra_sim_radar_init(&r, &s, err, sizeof err) == 0, "radar: %s", err);
	double t0 = ra_sim_pose_count(&s) * (s.move_s + s.rest_s), t = t0 + 8.0, R = 50, L = s.radar_mount.pos[0];
	struct ra_sim_state st;
	ra_sim_state_at(&s, t, &st);
	double h = 30 * M_PI / 180 + 2.5 * 8.0 / R, o[3];
	CHECK_NEAR(atan2(st.vehicle.R[3], st.vehicle.R[0]), h, 1e-9, "the heading turned by s/R");
	CHECK_NEAR(hypot(st.vehicle.t[0] - (-R * sin(30 * M_PI / 180)), st.vehicle.t[1] - R * cos(30 * M_PI / 180)), R, 1e-9,
		   "the origin on the circle about its centre, R to the left of the start");
	ra_pose_apply(&st.vehicle, s.radar_mount.pos, o);
	double a = h + atan(L / R), along[3] = {o[0] + 20 * cos(a), o[1] + 20 * sin(a), o[2]};
	double across[3] = {o[0] - 20 * sin(a), o[1] + 20 * cos(a), o[2]};
	CHECK_NEAR(ra_sim_doppler_ego(&r, t, &st, along), -2.5 * hypot(1, L / R), 1e-5, "along the radar's velocity");
	CHECK_NEAR(ra_sim_doppler_ego(&r, t, &st, across), 0.0, 1e-5, "across it");
}

int main(void)
{
	test_errors();
	test_doppler();
	test_arc();
	test_bundled();
	test_slope_drive();
	test_determinism();
	test_reentrant();
	test_json_layout();
	test_radar_truth();
	test_lidar_truth();
	static const char *const dirs[] = {T_TMP "sim-a", T_TMP "sim-b", T_TMP "sim-c", T_TMP "sim-d",
					   T_TMP "sim-e", T_TMP "sim-j", NULL};
	for (const char *const *d = dirs; *d; d++) {
		char cmd[600];
		snprintf(cmd, sizeof cmd, "rm -rf %s", *d);
		if (system(cmd))
			fprintf(stderr, "could not remove %s\n", *d);
	}
	return t_finish();
}
