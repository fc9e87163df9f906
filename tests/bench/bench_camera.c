/* SPDX-License-Identifier: Apache-2.0 */
/* Camera target localisation (make bench): a simulated session of 48 poses
 * at 2–7 m, every frame at rest through the detector; the reflector's error
 * against the truth by range band (per frame, and per pose averaged over
 * its rest), the detection rate, and the time to render and to detect a
 * frame. */
#include "radalign/camera_files.h"
#include "radalign/camera_target.h"
#include "sim/sim.h"
#include "sim/sim_camera.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define DIR "build-bench-camera"
#define MAX_FRAMES 2048
#define BANDS 5

static const char scenario[] =
	"{\"seed\": 11, \"session\": {\"heights\": 6, \"positions_per_height\": 8, \"height_min_m\": 0.4,"
	" \"height_max_m\": 1.4, \"range_min_m\": 2, \"range_max_m\": 7, \"azimuth_max_deg\": 20,"
	" \"rest_s\": 1.0, \"move_s\": 0.5}, \"drive\": {\"duration_s\": 0}, \"camera\": {\"rate_hz\": 4}}";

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

struct band {
	int in_frame, found, poses;
	double se, worst, se_pose;
};

int main(void)
{
	struct ra_scenario s;
	char err[512];
	ra_scenario_default(&s);
	if (ra_scenario_from_json(scenario, &s, err, sizeof err)) {
		fprintf(stderr, "bench_camera: %s\n", err);
		return 1;
	}
	mkdir(DIR, 0777);
	double t0 = now();
	if (ra_simulate(&s, DIR, NULL, NULL, err, sizeof err)) {
		fprintf(stderr, "bench_camera: simulate: %s\n", err);
		return 1;
	}
	double t_sim = now() - t0;

	/* rendering alone, a few frames at rest */
	static uint8_t img[1280 * 720];
	struct ra_sim_camera_renderer *r;
	double t_render = 0;
	if (ra_sim_camera_open(&s, &r, err, sizeof err) == 0) {
		double a = now();
		for (int k = 0; k < 20; k++)
			ra_sim_camera_render(r, k * (s.move_s + s.rest_s) + s.move_s + 0.3, (uint64_t)k, img, 1280, err,
					     sizeof err);
		t_render = (now() - a) / 20;
		ra_sim_camera_close(r);
	}

	FILE *f = fopen(DIR "/truth.json", "rb");
	static char text[1 << 23];
	size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
	if (f)
		fclose(f);
	text[n] = 0;
	cJSON *truth = cJSON_Parse(text);
	struct ra_camera_intrinsics K;
	static struct ra_camera_frame fr[MAX_FRAMES];
	size_t nf = 0;
	if (!truth || ra_camera_intrinsics_read(DIR "/camera/intrinsics.json", &K, err, sizeof err) ||
	    ra_camera_frames_read(DIR "/camera/frames.csv", fr, MAX_FRAMES, &nf, err, sizeof err)) {
		fprintf(stderr, "bench_camera: reading the session: %s\n", truth ? err : "truth.json");
		return 1;
	}
	const cJSON *poses = cJSON_GetObjectItemCaseSensitive(truth, "target_poses");
	int np = cJSON_GetArraySize(poses), k = 0, n_det = 0;
	struct band b[BANDS];
	memset(b, 0, sizeof b);
	double t_det = 0, t_det_max = 0, sum[3] = {0, 0, 0}, truth_c[3] = {0, 0, 0};
	int in_pose = 0, band_of_pose = 0;
	for (size_t i = 0; i <= nf; i++) {
		int kk = k;
		while (i < nf && kk < np && fr[i].t >= num(cJSON_GetArrayItem(poses, kk), "rest_end") - 1e-9)
			kk++;
		if (kk != k || i == nf) {
			/* a pose is over: its frames' mean */
			if (in_pose) {
				double e2 = 0;
				for (int c = 0; c < 3; c++)
					e2 += pow(sum[c] / in_pose - truth_c[c], 2);
				b[band_of_pose].se_pose += e2;
				b[band_of_pose].poses++;
			}
			in_pose = 0;
			sum[0] = sum[1] = sum[2] = 0;
			k = kk;
		}
		if (i == nf || k >= np)
			break;
		const cJSON *po = cJSON_GetArrayItem(poses, k);
		if (fr[i].t < num(po, "rest_start") - 1e-9 ||
		    !cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(po, "camera_pattern_in_frame")))
			continue;
		const cJSON *a = cJSON_GetObjectItemCaseSensitive(po, "reflector_camera_m");
		for (int c = 0; c < 3; c++)
			truth_c[c] = cJSON_GetArrayItem(a, c)->valuedouble;
		double range = sqrt(truth_c[0] * truth_c[0] + truth_c[1] * truth_c[1] + truth_c[2] * truth_c[2]);
		int bi = (int)floor(range - 2.0);
		bi = bi < 0 ? 0 : bi >= BANDS ? BANDS - 1 : bi;
		band_of_pose = bi;
		b[bi].in_frame++;
		char path[160];
		unsigned w, h;
		snprintf(path, sizeof path, DIR "/camera/%s", fr[i].file);
		if (ra_camera_image_read(path, img, sizeof img, &w, &h, err, sizeof err)) {
			fprintf(stderr, "bench_camera: %s\n", err);
			continue;
		}
		struct ra_camera_target res;
		double t1 = now();
		int rc = ra_camera_target_detect(img, w, h, w, &K, &s.target, NULL, &res, err, sizeof err);
		double dt = now() - t1;
		t_det += dt;
		t_det_max = fmax(t_det_max, dt);
		n_det++;
		if (rc) {
			printf("  %s (pose %d, %.2f m): %s\n", fr[i].file, k, range, err);
			continue;
		}
		b[bi].found++;
		double e2 = 0;
		for (int c = 0; c < 3; c++) {
			e2 += pow(res.reflector_m[c] - truth_c[c], 2);
			sum[c] += res.reflector_m[c];
		}
		in_pose++;
		b[bi].se += e2;
		b[bi].worst = fmax(b[bi].worst, sqrt(e2));
	}
	printf("bench_camera: %d poses, %zu frames (%ux%u, k1 %g, k2 %g, blur %g px, noise %g)\n", np, nf, K.width,
	       K.height, K.k1, K.k2, s.camera.blur_px, s.camera.noise_sigma);
	printf("  range    in frame  found   RMS/frame   worst   RMS of pose means\n");
	for (int i = 0; i < BANDS; i++)
		printf("  %d-%d m   %5d    %5d   %6.1f mm  %6.1f mm  %6.1f mm (%d poses)\n", i + 2, i + 3, b[i].in_frame,
		       b[i].found, b[i].found ? 1e3 * sqrt(b[i].se / b[i].found) : NAN, 1e3 * b[i].worst,
		       b[i].poses ? 1e3 * sqrt(b[i].se_pose / b[i].poses) : NAN, b[i].poses);
	printf("  simulate (radar, LiDAR, camera): %.1f s; render %.0f ms a frame; detect %.0f ms a frame (worst %.0f)\n",
	       t_sim, 1e3 * t_render, n_det ? 1e3 * t_det / n_det : NAN, 1e3 * t_det_max);
	cJSON_Delete(truth);
	if (system("rm -rf " DIR))
		fprintf(stderr, "could not remove " DIR "\n");
	return 0;
}
