/* SPDX-License-Identifier: Apache-2.0 */
/* The camera's target localisation on simulated sessions: the reflector
 * found in the frames where the truth puts it (RMS error by range), its
 * covariance in proportion to the error, the truth's radar_from_camera
 * consistent with the radar's view, the camera section of a scenario
 * checked like the rest, and every bad input refused with a reason. */
#include "harness.h"

#include "radalign/camera_files.h"
#include "radalign/camera_target.h"
#include "sim/sim.h"
#include "sim/sim_camera.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define DEG (M_PI / 180.0)
#define DIR T_TMP "camera"
#define MAX_FRAMES 512

/* 15 poses at 2–7 m in front of the camera, 4 frames a second */
static const char scenario[] =
	"{\"seed\": 3, \"session\": {\"heights\": 3, \"positions_per_height\": 5, \"height_min_m\": 0.5,"
	" \"height_max_m\": 1.3, \"range_min_m\": 2, \"range_max_m\": 7, \"azimuth_max_deg\": 20,"
	" \"rest_s\": 1.0, \"move_s\": 0.5}, \"drive\": {\"duration_s\": 0},"
	" \"camera\": {\"rate_hz\": 4}}";

static double now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static double num(const cJSON *o, const char *k)
{
	const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, k);
	return cJSON_IsNumber(x) ? x->valuedouble : NAN;
}

static void vec3(const cJSON *o, const char *k, double *v)
{
	const cJSON *a = cJSON_GetObjectItemCaseSensitive(o, k);
	for (int i = 0; i < 3; i++)
		v[i] = cJSON_IsNumber(cJSON_GetArrayItem(a, i)) ? cJSON_GetArrayItem(a, i)->valuedouble : NAN;
}

static cJSON *load_json(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	static char buf[1 << 22];
	size_t n = fread(buf, 1, sizeof buf - 1, f);
	fclose(f);
	buf[n] = 0;
	return cJSON_Parse(buf);
}

static void test_scenario_errors(void)
{
	struct {
		const char *json, *want;
	} bad[] = {
		{"{\"camera\": {\"fov_deg\": 60}}", "camera.fov_deg: unknown key"},
		{"{\"camera\": {\"width\": \"1280\"}}", "camera.width: expected a number"},
		{"{\"camera\": {\"width\": 10}}", "camera.width: 10 is out of range [64, 8192]"},
		{"{\"camera\": {\"width\": 640.5}}", "camera.width: width and height are whole numbers"},
		{"{\"camera\": {\"k1\": -0.9, \"k2\": 0}}", "camera.k1: the radial distortion folds back"},
		{"{\"camera\": {\"cx\": 2000}}", "camera.cx: the principal point is outside the image"},
		{"{\"camera\": {\"mount\": {\"position_m\": [1, 2]}}}", "camera.mount.position_m: expected a list of 3"},
		{"{\"camera\": {\"mount\": {\"pitch_deg\": 100}}}", "camera.mount.pitch_deg: 100 is out of range"},
		{"{\"camera\": 3}", "camera: expected an object"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		struct ra_scenario s;
		char err[256] = "";
		ra_scenario_default(&s);
		CHECK(ra_scenario_from_json(bad[i].json, &s, err, sizeof err) == -EINVAL, "case %zu refused", i);
		CHECK(strstr(err, bad[i].want) != NULL, "case %zu: '%s' lacks '%s'", i, err, bad[i].want);
	}
	struct ra_scenario s;
	char err[256] = "";
	ra_scenario_default(&s);
	CHECK(!s.camera.enabled, "no camera by default");
	CHECK(ra_scenario_from_json("{\"camera\": {\"width\": 640, \"height\": 480}}", &s, err, sizeof err) == 0, "%s",
	      err);
	CHECK(s.camera.enabled, "a camera section enables the camera");
	CHECK_NEAR(s.camera.cx, 319.5, 1e-12, "cx follows the width");
	CHECK_NEAR(s.camera.fx, 320.0 / tan(30 * DEG), 1e-9, "fx: 60 degrees across");
}

/* Per range band: squared errors and counts. */
struct band {
	double lo, hi, se;
	int frames, found, in_frame;
	double worst;
};

static void test_session(void)
{
	struct ra_scenario s;
	char err[512] = "";
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(scenario, &s, err, sizeof err) == 0, "scenario: %s", err);
	mkdir(DIR, 0777);
	double t0 = now();
	int rc = ra_simulate(&s, DIR, NULL, NULL, err, sizeof err);
	double t_sim = now() - t0;
	CHECK(rc == 0, "simulate: %s", err);
	if (rc)
		return;
	cJSON *truth = load_json(DIR "/truth.json");
	CHECK(truth != NULL, "truth.json parses");
	if (!truth)
		return;

	/* the truth's calibration maps the camera's reflector onto the radar's */
	const cJSON *cal = cJSON_GetObjectItemCaseSensitive(truth, "radar_from_camera");
	double p[3] = {num(cal, "p_x"), num(cal, "p_y"), num(cal, "p_z")};
	double z = num(cal, "theta_z") * DEG, y = num(cal, "theta_y") * DEG, x = num(cal, "theta_x") * DEG;
	double cz = cos(z), sz = sin(z), cy = cos(y), sy = sin(y), cx = cos(x), sx = sin(x);
	double R[9] = {cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx, sz * cy, sz * sy * sx + cz * cx,
		       sz * sy * cx - cz * sx, -sy, cy * sx, cy * cx};
	const cJSON *poses = cJSON_GetObjectItemCaseSensitive(truth, "target_poses");
	int np = cJSON_GetArraySize(poses);
	double worst_map = 0;
	for (int k = 0; k < np; k++) {
		const cJSON *po = cJSON_GetArrayItem(poses, k);
		double c[3], r[3];
		vec3(po, "reflector_camera_m", c);
		vec3(po, "reflector_radar_m", r);
		for (int i = 0; i < 3; i++) {
			double m = R[i * 3] * c[0] + R[i * 3 + 1] * c[1] + R[i * 3 + 2] * c[2] + p[i];
			worst_map = fmax(worst_map, isnan(m - r[i]) ? INFINITY : fabs(m - r[i]));
		}
	}
	CHECK(np == 15, "%d poses in the truth", np);
	CHECK(worst_map < 1e-9, "radar_from_camera maps reflector_camera_m onto reflector_radar_m (worst %.3g m)",
	      worst_map);

	/* the camera's files */
	struct ra_camera_intrinsics K;
	CHECK(ra_camera_intrinsics_read(DIR "/camera/intrinsics.json", &K, err, sizeof err) == 0, "intrinsics: %s", err);
	CHECK(K.width == 1280 && K.height == 720 && fabs(K.k1 - s.camera.k1) < 1e-12, "intrinsics as the scenario's");
	static struct ra_camera_frame fr[MAX_FRAMES];
	size_t nf = 0;
	CHECK(ra_camera_frames_read(DIR "/camera/frames.csv", fr, MAX_FRAMES, &nf, err, sizeof err) == 0, "frames: %s",
	      err);
	double session = np * (s.move_s + s.rest_s);
	CHECK(nf == (size_t)ceil(session * s.camera.rate_hz - 1e-9), "%zu frames in %.1f s at %.0f Hz", nf, session,
	      s.camera.rate_hz);
	CHECK(num(cJSON_GetObjectItemCaseSensitive(truth, "counts"), "camera_frames") == (double)nf, "counts.camera_frames");

	/* every frame at rest: detect, compare with the truth */
	static uint8_t img[1280 * 720];
	struct band bands[2] = {{0, 5.0, 0, 0, 0, 0, 0}, {5.0, 8.0, 0, 0, 0, 0, 0}};
	double chi2 = 0, t_det = 0, sum_rms = 0;
	int n_chi = 0, n_det = 0, k = 0;
	for (size_t f = 0; f < nf; f++) {
		while (k < np && fr[f].t >= num(cJSON_GetArrayItem(poses, k), "rest_end") - 1e-9)
			k++;
		if (k >= np)
			break;
		const cJSON *po = cJSON_GetArrayItem(poses, k);
		if (fr[f].t < num(po, "rest_start") - 1e-9)
			continue; /* moving */
		double truth_c[3];
		vec3(po, "reflector_camera_m", truth_c);
		double range = sqrt(truth_c[0] * truth_c[0] + truth_c[1] * truth_c[1] + truth_c[2] * truth_c[2]);
		struct band *b = range < 5.0 ? &bands[0] : &bands[1];
		const cJSON *inf = cJSON_GetObjectItemCaseSensitive(po, "camera_pattern_in_frame");
		b->frames++;
		if (!cJSON_IsTrue(inf))
			continue;
		b->in_frame++;
		char path[600];
		unsigned w, h;
		snprintf(path, sizeof path, DIR "/camera/%s", fr[f].file);
		if (ra_camera_image_read(path, img, sizeof img, &w, &h, err, sizeof err)) {
			CHECK(0, "read %s: %s", path, err);
			continue;
		}
		struct ra_camera_target res;
		double a = now();
		rc = ra_camera_target_detect(img, w, h, w, &K, &s.target, NULL, &res, err, sizeof err);
		t_det += now() - a;
		n_det++;
		if (rc) {
			printf("frame %s (pose %d, %.2f m): %s\n", fr[f].file, k, range, err);
			continue;
		}
		b->found++;
		double e[3], e2 = 0;
		for (int i = 0; i < 3; i++) {
			e[i] = res.reflector_m[i] - truth_c[i];
			e2 += e[i] * e[i];
		}
		b->se += e2;
		b->worst = fmax(b->worst, sqrt(e2));
		sum_rms += res.rms_px;
		/* eᵀ C⁻¹ e by Cholesky of the 3 × 3 covariance */
		const double *C = res.cov_m2;
		double l00 = sqrt(C[0]), l10 = C[3] / l00, l20 = C[6] / l00;
		double l11 = sqrt(C[4] - l10 * l10), l21 = (C[7] - l20 * l10) / l11, l22 = sqrt(C[8] - l20 * l20 - l21 * l21);
		double y0 = e[0] / l00, y1 = (e[1] - l10 * y0) / l11, y2 = (e[2] - l20 * y0 - l21 * y1) / l22;
		if (isfinite(y0 + y1 + y2)) {
			chi2 += y0 * y0 + y1 * y1 + y2 * y2;
			n_chi++;
		}
	}
	int found = bands[0].found + bands[1].found;
	for (int i = 0; i < 2; i++) {
		struct band *b = &bands[i];
		printf("camera: %.0f-%.0f m: %d frames at rest, %d with the pattern in frame, %d found, reflector error "
		       "RMS %.1f mm, worst %.1f mm\n",
		       i ? 5.0 : 2.0, i ? 7.0 : 5.0, b->frames, b->in_frame, b->found,
		       b->found ? 1e3 * sqrt(b->se / b->found) : NAN, 1e3 * b->worst);
	}
	printf("camera: simulate %.1f s (%zu frames), detect %.0f ms a frame, corner RMS %.3f px, mean e'C^-1 e %.2f "
	       "(3 if the covariance is right)\n",
	       t_sim, nf, n_det ? 1e3 * t_det / n_det : NAN, found ? sum_rms / found : NAN, n_chi ? chi2 / n_chi : NAN);
	CHECK(bands[0].in_frame >= 15 && bands[1].in_frame >= 5, "frames in view: %d up to 5 m, %d beyond",
	      bands[0].in_frame, bands[1].in_frame);
	CHECK(bands[0].found == bands[0].in_frame, "found in every frame up to 5 m: %d of %d", bands[0].found,
	      bands[0].in_frame);
	CHECK(bands[1].found >= 0.8 * bands[1].in_frame, "found beyond 5 m: %d of %d", bands[1].found,
	      bands[1].in_frame);
	CHECK(bands[0].found && sqrt(bands[0].se / bands[0].found) <= 0.010, "RMS error up to 5 m %.1f mm (want <= 10)",
	      bands[0].found ? 1e3 * sqrt(bands[0].se / bands[0].found) : NAN);
	CHECK(bands[1].found && sqrt(bands[1].se / bands[1].found) <= 0.025, "RMS error 5-7 m %.1f mm (want <= 25)",
	      bands[1].found ? 1e3 * sqrt(bands[1].se / bands[1].found) : NAN);
	CHECK(n_chi > 0 && chi2 / n_chi > 0.2 && chi2 / n_chi < 15, "covariance in proportion: mean e'C^-1 e %.2f",
	      n_chi ? chi2 / n_chi : NAN);
	cJSON_Delete(truth);
}

/* Bad inputs: each refused with its reason, none crashes. */
static void test_bad_inputs(void)
{
	struct ra_scenario s;
	char err[512] = "";
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(scenario, &s, err, sizeof err) == 0, "scenario: %s", err);
	struct ra_camera_intrinsics K = {.width = s.camera.width, .height = s.camera.height, .fx = s.camera.fx,
					 .fy = s.camera.fy,       .cx = s.camera.cx,         .cy = s.camera.cy,
					 .k1 = s.camera.k1,       .k2 = s.camera.k2};
	static uint8_t img[1280 * 720], frame[1280 * 720];
	struct ra_camera_target res;
	int rc;

	memset(img, 128, sizeof img);
	rc = ra_camera_target_detect(img, 1280, 720, 1280, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -ENOENT && strstr(err, "pattern not found"), "blank image: %d %s", rc, err);

	/* a frame with the target (pose 1 at rest), and one of the world without it */
	struct ra_sim_camera_renderer *r;
	CHECK(ra_sim_camera_open(&s, &r, err, sizeof err) == 0, "renderer: %s", err);
	if (!r)
		return;
	double t_rest = 1 * (s.move_s + s.rest_s) + s.move_s + 0.2;
	CHECK(ra_sim_camera_render(r, t_rest, 7, frame, 1280, err, sizeof err) == 0, "render: %s", err);
	CHECK(ra_sim_camera_render(r, ra_sim_duration(&s) + 1.0, 8, img, 1280, err, sizeof err) == 0, "render: %s",
	      err);
	rc = ra_camera_target_detect(img, 1280, 720, 1280, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -ENOENT && strstr(err, "pattern not found"), "no target in the image: %d %s", rc, err);
	/* the same frame twice: the same pixels */
	ra_sim_camera_render(r, t_rest, 7, img, 1280, err, sizeof err);
	CHECK(memcmp(img, frame, sizeof img) == 0, "a frame renders to the same pixels again");
	ra_sim_camera_close(r);
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == 0, "the good frame is found: %s", err);
	/* OpenCV's full model: each of p1, p2, k3 moves the pose found in the
	 * same frame (#19: they were read nowhere and the model stopped at k2) */
	for (int k = 0; k < 3; k++) {
		struct ra_camera_intrinsics Kd = K;
		double *c = k == 0 ? &Kd.p1 : k == 1 ? &Kd.p2 : &Kd.k3;
		/* the target is near the image centre (r about 0.1): k3·r⁶ needs a large k3 */
		*c = k == 2 ? 20.0 : 0.004;
		struct ra_camera_target rd;
		rc = ra_camera_target_detect(frame, 1280, 720, 1280, &Kd, &s.target, NULL, &rd, err, sizeof err);
		double moved = 0;
		for (int i = 0; i < 3; i++)
			moved = fmax(moved, fabs(rd.reflector_m[i] - res.reflector_m[i]));
		CHECK(rc == 0 && moved > 1e-4, "%s = %g: the reflector moved %.3g m (rc %d %s)", k == 0 ? "p1" : k == 1 ? "p2" : "k3",
		      *c, moved, rc, rc ? err : "");
	}

	/* sizes */
	rc = ra_camera_target_detect(frame, 640, 360, 1280, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "intrinsics are for 1280x720"), "size against the intrinsics: %s", err);
	rc = ra_camera_target_detect(frame, 1280, 720, 1000, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "stride"), "stride below the width: %s", err);
	rc = ra_camera_target_detect(frame, 0, 0, 0, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "not a usable size"), "empty image: %s", err);
	rc = ra_camera_target_detect(NULL, 1280, 720, 1280, &K, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL, "no image: %s", err);
	struct ra_camera_intrinsics Kb = K;
	Kb.fx = -1;
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &Kb, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "intrinsics"), "negative focal length: %s", err);
	Kb = K;
	Kb.p2 = NAN;
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &Kb, &s.target, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "p2"), "a NaN p2: %s", err);

	/* inconsistent target descriptions */
	struct ra_target t = s.target;
	t.pattern_rows = 3;
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &K, &t, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "too few inner corners"), "3 rows of squares: %s", err);
	t = s.target;
	t.square_m = 0.2;
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &K, &t, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "does not fit"), "a pattern larger than the triangle: %s", err);
	t = s.target;
	t.square_m = 0;
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &K, &t, NULL, &res, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "positive"), "zero square size: %s", err);
	t = s.target;
	t.pattern_rows = 5, t.pattern_cols = 6, t.square_m = 0.05; /* fits, but is not the board in the image */
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &K, &t, NULL, &res, err, sizeof err);
	CHECK(rc == -ENOENT || rc == -ERANGE, "another board than the one in the image: %d %s", rc, err);
	t = s.target;
	t.square_m = 0.0065; /* a tenth of the real size: the pose comes out ten times too close */
	struct ra_camera_target_opts o;
	ra_camera_target_opts_default(&o);
	o.min_range_m = 1.0;
	rc = ra_camera_target_detect(frame, 1280, 720, 1280, &K, &t, &o, &res, err, sizeof err);
	CHECK(rc == -ERANGE && strstr(err, "believable"), "square size off by 10: %d %s", rc, err);

	/* files */
	unsigned w, h;
	rc = ra_camera_image_read(DIR "/no-such.png", img, sizeof img, &w, &h, err, sizeof err);
	CHECK(rc == -ENOENT, "missing image file: %s", err);
	FILE *f = fopen(DIR "/broken.png", "wb");
	if (f) {
		fputs("\x89PNG\r\n\x1a\n this is not a PNG", f);
		fclose(f);
	}
	rc = ra_camera_image_read(DIR "/broken.png", img, sizeof img, &w, &h, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "not an image"), "broken image file: %d %s", rc, err);
	rc = ra_camera_image_read(DIR "/camera/frame_000000.png", img, 1000, &w, &h, err, sizeof err);
	CHECK(rc == -ENOSPC && w == 1280 && h == 720, "buffer too small: %s", err);
	f = fopen(DIR "/bad-frames.csv", "w");
	if (f) {
		fputs("t,file\n1765000000.5,frame_000000.png\n1765000000.25,frame_000001.png\n", f);
		fclose(f);
	}
	static struct ra_camera_frame fr[4];
	size_t nf;
	rc = ra_camera_frames_read(DIR "/bad-frames.csv", fr, 4, &nf, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "bad-frames.csv:3: time"), "frames.csv out of order: %s", err);
	f = fopen(DIR "/bad-intrinsics.json", "w");
	if (f) {
		fputs("{\"width\": 1280, \"height\": 720, \"fx\": \"big\", \"fy\": 1000, \"cx\": 640, \"cy\": 360}", f);
		fclose(f);
	}
	rc = ra_camera_intrinsics_read(DIR "/bad-intrinsics.json", &K, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "fx: expected a number"), "intrinsics with a bad fx: %s", err);
	/* p1, p2, k3 (OpenCV's names) are read, not ignored; absent they are 0 */
	f = fopen(DIR "/full-intrinsics.json", "w");
	if (f) {
		fputs("{\"width\": 1280, \"height\": 720, \"fx\": 1000, \"fy\": 1000, \"cx\": 640, \"cy\": 360, "
		      "\"k1\": -0.1, \"k2\": 0.02, \"p1\": 0.001, \"p2\": -0.002, \"k3\": 0.005}",
		      f);
		fclose(f);
	}
	rc = ra_camera_intrinsics_read(DIR "/full-intrinsics.json", &K, err, sizeof err);
	CHECK(rc == 0 && K.k1 == -0.1 && K.k2 == 0.02 && K.p1 == 0.001 && K.p2 == -0.002 && K.k3 == 0.005,
	      "p1, p2, k3 read: %d %s", rc, err);
	f = fopen(DIR "/bad-intrinsics.json", "w");
	if (f) {
		fputs("{\"width\": 1280, \"height\": 720, \"fx\": 1000, \"fy\": 1000, \"cx\": 640, \"cy\": 360, \"k3\": \"x\"}", f);
		fclose(f);
	}
	rc = ra_camera_intrinsics_read(DIR "/bad-intrinsics.json", &K, err, sizeof err);
	CHECK(rc == -EINVAL && strstr(err, "k3: expected a number"), "intrinsics with a bad k3: %s", err);
}

int main(void)
{
	test_scenario_errors();
	test_session();
	test_bad_inputs();
	if (system("rm -rf " DIR))
		fprintf(stderr, "could not remove " DIR "\n");
	return t_finish();
}
