/* SPDX-License-Identifier: Apache-2.0 */
/* The camera through the streaming core on a short simulated session: the
 * rest poses the camera and the radar both see give accepted camera groups,
 * none pairs the wrong radar detection, the camera's reflector is within
 * 1 cm RMS of the truth up to 5 m, and the two-step estimator on the camera
 * correspondences recovers radar_from_camera within 3σ of its CRLB (the
 * camera's position covariance included), on two sessions (seeds 5 and 6).
 * Bad camera input gives clear errors or counted, skipped frames. */
#include "harness.h"
#include "truth_check.h"

#include "radalign/calib.h"
#include "radalign/core.h"
#include "radalign/fim.h"
#include "sim/sim.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (M_PI / 180.0)
#define DIR T_TMP "camreg"

/* 5 Hz frames (half the simulator's default) and 640 x 360 pixels (a
 * quarter of its default) keep the test short (detection time goes with the
 * pixels); the core scales its camera timing from the frame period. */
static const char scen[] =
	"{\"seed\": %d, \"people\": [{\"from_m\": [8, -5], \"to_m\": [8, 5]}],"
	" \"session\": {\"heights\": 5, \"positions_per_height\": 3, \"height_min_m\": 0.3, \"height_max_m\": 1.1,"
	" \"range_min_m\": 2.5, \"range_max_m\": 6, \"azimuth_max_deg\": 20, \"rest_s\": 1.2, \"move_s\": 0.6},"
	" \"drive\": {\"duration_s\": 1}, \"camera\": {\"rate_hz\": 5, \"width\": 640, \"height\": 360}}";

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	static char buf[1 << 23];
	size_t n = fread(buf, 1, sizeof buf - 1, f);
	fclose(f);
	buf[n] = 0;
	return buf;
}

static int run(struct ra_core *core, const struct ra_config *cfg, const char *lidar, const char *camera, char *err,
	       size_t len)
{
	static struct ra_radar_layout lay;
	CHECK(ra_layout_load(cfg->radar_layout, &lay, err, len) == 0, "%s", err);
	CHECK(ra_core_init(core, cfg, &lay, err, len) == 0, "%s", err);
	return ra_core_run_session(core, DIR "/radar.log", lidar, camera, err, len);
}

static void sh(const char *cmd)
{
	if (system(cmd))
		fprintf(stderr, "'%s' failed\n", cmd);
}

static double num(const cJSON *o, const char *k)
{
	const cJSON *v = cJSON_GetObjectItem(o, k);
	return v ? v->valuedouble : NAN;
}

/* One simulated session: registration checks, then the estimator on the
 * camera's correspondences within 3σ of its CRLB. Returns the number of
 * camera correspondences (the session's files stay in DIR). */
static size_t session(int seed, struct ra_config *cfgp)
{
	char sj[sizeof scen + 16];
	snprintf(sj, sizeof sj, scen, seed);
	printf("seed %d\n", seed);
	struct ra_scenario s;
	static struct ra_config cfg;
	static struct ra_core core;
	char err[512];
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(sj, &s, err, sizeof err) == 0, "%s", err);
	sh("rm -rf " DIR);
	mkdir(DIR, 0777);
	CHECK(ra_simulate(&s, DIR, NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	ra_config_default(&cfg);
	CHECK(ra_config_read_file("systemd/radalign.json", &cfg, err, sizeof err) == 0, "default config: %s", err);
	CHECK(cfg.camera.have_initial, "the shipped config has calibration.initial_camera");
	cfg.target = s.target;
	CHECK(run(&core, &cfg, DIR "/lidar.pcap", DIR, err, sizeof err) == 0, "run: %s", err);
	CHECK(core.camera, "camera on");
	/* the timing scaled from the 0.2 s frame period */
	CHECK_NEAR(core.cam_stats.frame_dt_s, 0.2, 1e-6, "frame period");
	CHECK_NEAR(core.cam_reg.o.window_s, 0.12, 1e-6, "camera window");
	CHECK(core.cam_reg.o.min_fixes == 3, "camera min_fixes %u", core.cam_reg.o.min_fixes);
	CHECK(core.reg.o.min_fixes == cfg.reg.min_fixes && core.reg.o.window_s == cfg.reg.window_s, "LiDAR timing kept");

	cJSON *truth = cJSON_Parse(slurp(DIR "/truth.json"));
	CHECK(truth != NULL, "truth");
	if (!truth)
		return 0;
	const cJSON *poses = cJSON_GetObjectItem(truth, "target_poses"), *dets = cJSON_GetObjectItem(truth, "target_detections");
	int np = cJSON_GetArraySize(poses);
	unsigned visible = 0, yielded = 0, wrong = 0, accepted = 0, near = 0;
	double se = 0, worst = 0;
	for (int k = 0; k < np; k++) {
		const cJSON *p = cJSON_GetArrayItem(poses, k);
		double t0 = num(p, "rest_start"), t1 = num(p, "rest_end");
		int radar = 0;
		for (int i = 0; i < cJSON_GetArraySize(dets); i++) {
			const cJSON *d = cJSON_GetArrayItem(dets, i);
			double t = num(d, "t");
			radar += t >= t0 && t < t1 && fabs(num(d, "azimuth_deg")) < 44;
		}
		bool vis = radar >= 0.6 * (t1 - t0) * s.radar_rate_hz &&
			   cJSON_IsTrue(cJSON_GetObjectItem(p, "camera_pattern_in_frame"));
		visible += vis;
		const cJSON *rc = cJSON_GetObjectItem(p, "reflector_camera_m");
		double xc[3];
		for (int i = 0; i < 3; i++)
			xc[i] = cJSON_GetArrayItem(rc, i)->valuedouble;
		for (size_t g = 0; g < core.cam_reg.n_groups; g++) {
			const struct ra_reg_group *gr = &core.cam_groups[g];
			if (gr->status != RA_GROUP_ACCEPTED || gr->t_end < t0 || gr->t_start > t1)
				continue;
			accepted++;
			yielded += vis;
			if (fabs(gr->range_mean - num(p, "range_m")) > 0.3 || fabs(gr->azimuth_mean / DEG - num(p, "azimuth_deg")) > 3.0)
				wrong++;
			double e = sqrt(pow(gr->position[0] - xc[0], 2) + pow(gr->position[1] - xc[1], 2) +
					pow(gr->position[2] - xc[2], 2));
			if (sqrt(xc[0] * xc[0] + xc[1] * xc[1] + xc[2] * xc[2]) <= 5.0) {
				near++;
				se += e * e;
				worst = fmax(worst, e);
			}
			break;
		}
	}
	double rms = near ? sqrt(se / near) : NAN;
	const struct ra_core_camera_stats *cs = &core.cam_stats;
	printf("camera registration: %d poses, %u seen by camera and radar, %u of them accepted; %u accepted in all, %u "
	       "wrongly paired; %zu camera correspondences; %lu frames, %lu found, %.1f ms mean, %.1f ms max to detect; "
	       "reflector error up to 5 m: %.2f mm RMS over %u poses (worst %.2f mm); time offsets mean %.3f s, max %.3f s\n",
	       np, visible, yielded, accepted, wrong, core.cam_reg.n_out, cs->frames, cs->found,
	       cs->detect_ms_sum / (cs->frames ? cs->frames : 1), cs->detect_ms_max, 1e3 * rms, near, 1e3 * worst,
	       core.cam_reg.stats.pairs ? core.cam_reg.stats.sum_offset_s / core.cam_reg.stats.pairs : 0,
	       core.cam_reg.stats.max_offset_s);
	CHECK(visible >= 7, "poses seen by camera and radar: %u", visible);
	CHECK(yielded >= 0.95 * visible, "%u of %u visible rest poses accepted", yielded, visible);
	CHECK(wrong <= 0.01 * accepted, "%u of %u groups paired the wrong detection", wrong, accepted);
	CHECK(near >= 3 && rms <= 0.01, "camera reflector error %.4f m RMS over %u poses up to 5 m", rms, near);
	unsigned cam_rows = 0;
	for (size_t i = 0; i < core.cam_reg.n_out; i++)
		cam_rows += core.cam_corr[i].sensor == RA_SENSOR_CAMERA;
	CHECK(cam_rows == core.cam_reg.n_out && core.cam_reg.n_out > 0, "camera rows carry the camera: %u", cam_rows);
	CHECK(core.reg.n_out > 0 && core.corr[0].sensor == RA_SENSOR_LIDAR, "the LiDAR's still there: %zu", core.reg.n_out);

	/* the estimator on the camera's correspondences: within 3σ of its CRLB */
	size_t n = core.cam_reg.n_out;
	const cJSON *tc = cJSON_GetObjectItem(truth, "radar_from_camera");
	const char *names[6] = {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"};
	double tv[6];
	for (int k = 0; k < 6; k++)
		tv[k] = num(tc, names[k]) * (k >= 3 ? DEG : 1.0);
	struct t_truth_run run;
	t_check_against_truth("camera", core.cam_corr, n, cfg.camera.initial, tv, 3.0, &run);
	const struct ra_fim f1 = run.f1, f2 = run.f2;
	struct ra_fim_options fo;
	ra_fim_options_default(&fo);
	fo.weighted = true;
	struct ra_calib_options o;
	ra_calib_options_default(&o);
	o.weighted = true;
	/* the camera's points carry their covariance, and it widens the bound:
	 * printed against the bound that takes them as exact */
	unsigned with_cov = 0;
	for (size_t i = 0; i < n; i++)
		with_cov += core.cam_corr[i].x_cov[0] > 0 && core.cam_corr[i].x_cov[4] > 0 && core.cam_corr[i].x_cov[8] > 0;
	CHECK(with_cov == n, "%u of %zu camera correspondences carry a position covariance", with_cov, n);
	{
		static struct ra_corr bare[4096];
		struct ra_fim b1, b2;
		size_t nb = n < 4096 ? n : 4096;
		memcpy(bare, core.cam_corr, nb * sizeof bare[0]);
		for (size_t i = 0; i < nb; i++)
			memset(bare[i].x_cov, 0, sizeof bare[i].x_cov);
		fo.step = 1;
		int r1 = ra_fim_compute(bare, nb, NULL, run.full1, &fo, &b1);
		fo.step = 2;
		int r2 = ra_fim_compute(bare, nb, NULL, run.full2, &fo, &b2);
		CHECK(r1 == 0 && r2 == 0, "bare FIMs");
		printf("  CRLB sigma with / without the camera's position covariance: p_x %.4f / %.4f m, p_y %.4f / %.4f m, "
		       "theta_z %.3f / %.3f deg (step 1); p_z %.4f / %.4f m, theta_y %.3f / %.3f deg, theta_x %.3f / %.3f "
		       "deg (step 2)\n",
		       f1.crlb_sigma[0], b1.crlb_sigma[0], f1.crlb_sigma[1], b1.crlb_sigma[1], f1.crlb_sigma[3] / DEG,
		       b1.crlb_sigma[3] / DEG, f2.crlb_sigma[0], b2.crlb_sigma[0], f2.crlb_sigma[1] / DEG,
		       b2.crlb_sigma[1] / DEG, f2.crlb_sigma[2] / DEG, b2.crlb_sigma[2] / DEG);
		for (unsigned k = 0; k < 3; k++)
			CHECK(f2.crlb_sigma[k] >= b2.crlb_sigma[k], "step 2 %s: a position covariance cannot narrow the bound",
			      ra_fim_param_name(&f2, k));
	}
	/* for comparison (not checked here: test_register does): the LiDAR on the same session */
	struct ra_step_result l1, l2;
	if (ra_step1_solve(core.corr, core.reg.n_out, NULL, &o, cfg.reg.init, &l1) == 0 &&
	    ra_step2_solve(core.corr, core.reg.n_out, NULL, &o, &l1, &l2) == 0) {
		const cJSON *tl = cJSON_GetObjectItem(truth, "radar_from_lidar");
		printf("  (LiDAR, %zu correspondences: theta_y error %+.3f deg, theta_x %+.3f deg)\n", core.reg.n_out,
		       l2.calib[RA_TY] / DEG - num(tl, "theta_y"), l2.calib[RA_TX] / DEG - num(tl, "theta_x"));
	}
	cJSON_Delete(truth);
	ra_core_free(&core);
	*cfgp = cfg;
	return n;
}

int main(int argc, char **argv)
{
	static struct ra_config cfg;
	char err[512];
	size_t n;
	if (argc > 1) { /* another seed by hand: test_camera_register SEED */
		n = session(atoi(argv[1]), &cfg);
	} else {
		/* two draws of the camera's error for the 3σ checks (seed 5's θx was
		 * reported 3.6σ off when the bound took the camera's points as exact) */
		session(5, &cfg);
		n = session(6, &cfg);
	}

	/* the camera alone (no LiDAR) gives the same camera groups */
	static struct ra_core c2;
	CHECK(run(&c2, &cfg, NULL, DIR "/camera", err, sizeof err) == 0, "camera only: %s", err);
	CHECK(c2.cam_reg.n_out == n && c2.reg.n_out == 0, "camera only: %zu camera, %zu lidar", c2.cam_reg.n_out,
	      c2.reg.n_out);
	ra_core_free(&c2);

	/* bad input on a copy of the first frames */
	sh("mkdir -p " DIR "/bad && cp " DIR "/camera/intrinsics.json " DIR "/camera/frame_00000[0-5].png " DIR "/bad/ && "
	   "head -7 " DIR "/camera/frames.csv >" DIR "/bad/frames.csv && "
	   "head -c 3000 " DIR "/camera/frame_000001.png >" DIR "/bad/frame_000001.png && "
	   "echo 'not a png' >" DIR "/bad/frame_000003.png");
	CHECK(run(&c2, &cfg, NULL, DIR "/bad", err, sizeof err) == 0, "corrupt frames: %s", err);
	CHECK(c2.cam_stats.frames == 6 && c2.cam_stats.status[RA_CAM_UNREADABLE] == 2, "6 frames, 2 unreadable: %lu, %lu",
	      c2.cam_stats.frames, c2.cam_stats.status[RA_CAM_UNREADABLE]);
	CHECK(strstr(c2.cam_stats.last_reason, "frame_00000") != NULL, "the reason names the file: %s",
	      c2.cam_stats.last_reason);
	ra_core_free(&c2);
	/* a target description whose pattern is not the one printed: never seen */
	struct ra_config other = cfg;
	other.target.pattern_rows = 6;
	other.target.pattern_cols = 7;
	other.target.square_m = 0.04;
	CHECK(run(&c2, &other, NULL, DIR "/bad", err, sizeof err) == 0, "wrong pattern: %s", err);
	CHECK(c2.cam_stats.found == 0 && c2.cam_reg.n_out == 0 && c2.cam_stats.status[RA_CAM_NOT_FOUND] == 4,
	      "no target seen, counted: found %lu, not found %lu", c2.cam_stats.found, c2.cam_stats.status[RA_CAM_NOT_FOUND]);
	ra_core_free(&c2);
	/* a broken frames.csv line, a missing intrinsics.json, no rough calibration */
	sh("printf 't,file\\n1765000000.0,frame_000000.png\\n1765000000.2;frame_000002.png\\n' >" DIR "/bad/frames.csv");
	err[0] = 0;
	CHECK(run(&c2, &cfg, NULL, DIR "/bad", err, sizeof err) == -EINVAL && strstr(err, "frames.csv:3:"),
	      "broken line: %s", err);
	ra_core_free(&c2);
	sh("rm " DIR "/bad/intrinsics.json");
	err[0] = 0;
	CHECK(run(&c2, &cfg, NULL, DIR "/bad", err, sizeof err) == -ENOENT && strstr(err, "intrinsics.json"),
	      "missing intrinsics: %s", err);
	ra_core_free(&c2);
	other = cfg;
	other.camera.have_initial = false;
	err[0] = 0;
	CHECK(run(&c2, &other, NULL, DIR "/camera", err, sizeof err) == -EINVAL && strstr(err, "calibration.initial_camera"),
	      "no initial_camera: %s", err);
	ra_core_free(&c2);

	/* the config keys */
	struct {
		const char *json, *want;
	} cases[] = {{"{\"calibration\": {\"initial_camera\": {\"theta_x\": -200}}}",
		      "calibration.initial_camera.theta_x: -200 is out of range"},
		     {"{\"calibration\": {\"initial_camera\": {\"p_q\": 1}}}", "calibration.initial_camera.p_q: unknown key"},
		     {"{\"registration\": {\"camera\": {\"window_s\": \"x\"}}}", "registration.camera.window_s: expected a number"},
		     {"{\"registration\": {\"camera\": {\"min_fixes\": 2.5}}}", "registration.camera.min_fixes"},
		     {"{\"camera_target\": {\"max_rms_px\": 0}}", "camera_target.max_rms_px: 0 is out of range"}};
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		struct ra_config c;
		ra_config_default(&c);
		err[0] = 0;
		CHECK(ra_config_parse(cases[i].json, &c, err, sizeof err) == -EINVAL, "config case %zu refused", i);
		CHECK(strstr(err, cases[i].want) != NULL, "config case %zu: '%s' lacks '%s'", i, err, cases[i].want);
	}
	struct ra_config c;
	ra_config_default(&c);
	CHECK(ra_config_parse("{\"registration\": {\"camera\": {\"window_s\": 0.04, \"lost_s\": 1, \"min_fixes\": 7}}}", &c,
			      err, sizeof err) == 0 && c.camera.window_s == 0.04 && c.camera.lost_s == 1 &&
		      c.camera.min_fixes == 7 && !c.camera.have_initial, "camera keys read: %s", err);
	sh("rm -rf " DIR);
	return t_finish();
}
