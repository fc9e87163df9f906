/* SPDX-License-Identifier: Apache-2.0 */
/* Registration end to end on a simulated session with clutter and a person
 * walking: the rest poses both sensors can see give accepted groups, none
 * pairs the wrong radar detection, and the estimator on the result recovers
 * the true extrinsics within 3σ of its own CRLB. Bad configurations and
 * sessions give reasons. */
#include "harness.h"
#include "truth_check.h"

#include "radalign/calib.h"
#include "radalign/can_drivers.h"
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

static const char scen[] =
	"{\"seed\": 11, \"people\": [{\"from_m\": [8, -5], \"to_m\": [8, 5]}],"
	" \"session\": {\"heights\": 5, \"positions_per_height\": 3, \"height_min_m\": 0.3, \"height_max_m\": 1.1,"
	" \"rest_s\": 2.0, \"move_s\": 1.0}, \"drive\": {\"duration_s\": 1}}";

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

/* ra_reg_mean_var against many synthetic rests: n readings of a true value
 * placed anywhere between two steps, Gaussian noise σ, read through a
 * quantiser of step q. The RMS of (mean − truth)/√var must be ~1 at every
 * σ/q; dividing the readings' variance by n alone gives 2.3 at σ = q/4
 * (the SRR208's range: 0.05 m noise, 0.2 m steps) and ∞ at σ = 0. */
static void test_mean_var(void)
{
	const double ratios[] = {0.0, 0.15, 0.25, 0.4, 0.7, 1.5}, q = 0.2;
	unsigned long long st = 88172645463325252ull;
	for (size_t k = 0; k < sizeof ratios / sizeof ratios[0]; k++) {
		double sigma = ratios[k] * q, z2 = 0, z2_old = 0;
		const int rests = 3000, n = 60;
		for (int i = 0; i < rests; i++) {
			st ^= st << 13, st ^= st >> 7, st ^= st << 17;
			double x = 10.0 * (double)(st >> 11) / 9007199254740992.0, s1 = 0, s2 = 0;
			for (int j = 0; j < n; j++) {
				double g = 0; /* Irwin–Hall(12) − 6: close enough to normal here */
				for (int u = 0; u < 12; u++) {
					st ^= st << 13, st ^= st >> 7, st ^= st << 17;
					g += (double)(st >> 11) / 9007199254740992.0;
				}
				double r = q * floor((x + sigma * (g - 6.0)) / q + 0.5);
				s1 += r, s2 += r * r;
			}
			double m = s1 / n, sd = sqrt(fmax(0, (s2 - n * m * m) / (n - 1)));
			double v = ra_reg_mean_var(sd, n, q, 1e-12), v_old = fmax(sd * sd, 1e-12) / n;
			z2 += (m - x) * (m - x) / v;
			z2_old += (m - x) * (m - x) / v_old;
		}
		double zr = sqrt(z2 / rests), zo = sqrt(z2_old / rests);
		printf("rest means, sigma/step %.2f: RMS error/sigma %.2f (readings' variance / n alone: %.2f)\n", ratios[k], zr,
		       zo);
		CHECK(zr > 0.8 && zr < 1.25, "sigma/step %.2f: RMS error/sigma %.2f", ratios[k], zr);
	}
	CHECK(ra_reg_mean_var(0.1, 50, 0, 0) == 0.1 * 0.1 / 50, "no step: the variance of a mean of independent readings");
}

static void run_core(struct ra_core *core, const struct ra_config *cfg, const char *dir)
{
	static struct ra_radar_layout lay;
	char err[256], can[256], lidar[256];
	CHECK(ra_layout_load(cfg->radar_layout, &lay, err, sizeof err) == 0, "%s", err);
	CHECK(ra_core_init(core, cfg, &lay, err, sizeof err) == 0, "%s", err);
	snprintf(can, sizeof can, "%s/radar.log", dir);
	snprintf(lidar, sizeof lidar, "%s/lidar.pcap", dir);
	CHECK(ra_core_run_files(core, can, lidar, err, sizeof err) == 0, "run: %s", err);
}

int main(void)
{
	struct ra_scenario s;
	static struct ra_config cfg;
	static struct ra_core core;
	char err[512];
	test_mean_var();
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(scen, &s, err, sizeof err) == 0, "%s", err);
	mkdir("build-test-reg", 0777);
	CHECK(ra_simulate(&s, "build-test-reg", NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	ra_config_default(&cfg);
	CHECK(ra_config_read_file("systemd/radalign.json", &cfg, err, sizeof err) == 0, "default config: %s", err);
	cfg.target = s.target;
	run_core(&core, &cfg, "build-test-reg");
	/* the steps of the layout reach the registrar: SRR208 0.2 m, 2 deg, 0.5 dB */
	CHECK(fabs(core.reg.o.range_step_m - 0.2) < 1e-12 && fabs(core.reg.o.azimuth_step_rad - 2 * DEG) < 1e-12 &&
		      fabs(core.reg.o.rcs_step_db - 0.5) < 1e-12 && core.reg.o.xy_step_m == 0,
	      "steps %g m, %g deg, %g dB", core.reg.o.range_step_m, core.reg.o.azimuth_step_rad / DEG,
	      core.reg.o.rcs_step_db);

	cJSON *truth = cJSON_Parse(slurp("build-test-reg/truth.json"));
	CHECK(truth != NULL, "truth");
	if (!truth)
		return t_finish();
	const cJSON *poses = cJSON_GetObjectItem(truth, "target_poses"), *dets = cJSON_GetObjectItem(truth, "target_detections");
	int np = cJSON_GetArraySize(poses);
	unsigned visible = 0, yielded = 0, wrong = 0, accepted = 0, nz = 0;
	double z2 = 0;
	for (int k = 0; k < np; k++) {
		const cJSON *p = cJSON_GetArrayItem(poses, k);
		double t0 = cJSON_GetObjectItem(p, "rest_start")->valuedouble, t1 = cJSON_GetObjectItem(p, "rest_end")->valuedouble;
		/* both sensors see it: the radar in most rest cycles, the LiDAR on 3+ lines */
		int radar = 0;
		for (int i = 0; i < cJSON_GetArraySize(dets); i++) {
			const cJSON *d = cJSON_GetArrayItem(dets, i);
			double t = cJSON_GetObjectItem(d, "t")->valuedouble;
			radar += t >= t0 && t < t1 && fabs(cJSON_GetObjectItem(d, "azimuth_deg")->valuedouble) < 44;
		}
		const cJSON *rl = cJSON_GetObjectItem(p, "reflector_lidar_m");
		double x = cJSON_GetArrayItem(rl, 0)->valuedouble, y = cJSON_GetArrayItem(rl, 1)->valuedouble,
		       z = cJSON_GetArrayItem(rl, 2)->valuedouble, dd = hypot(x, y);
		double tip = atan2(z + 2 * s.target.height_m / 3 - 0.07, dd) / DEG, bot = atan2(z - s.target.height_m / 3, dd) / DEG;
		int lines = 0;
		for (unsigned l = 0; l < 32; l++) {
			double e = ra_velo_elevation_deg(RA_VELO_HDL32E, l);
			lines += e > bot && e < tip;
		}
		bool vis = radar >= 0.6 * (t1 - t0) * s.radar_rate_hz && lines >= 3;
		visible += vis;
		/* the accepted group of this rest, if any */
		for (size_t g = 0; g < core.reg.n_groups; g++) {
			const struct ra_reg_group *gr = &core.groups[g];
			if (gr->status != RA_GROUP_ACCEPTED || gr->t_end < t0 || gr->t_start > t1)
				continue;
			accepted++;
			yielded += vis;
			double dr = gr->range_mean - cJSON_GetObjectItem(p, "range_m")->valuedouble;
			double da = gr->azimuth_mean / DEG - cJSON_GetObjectItem(p, "azimuth_deg")->valuedouble;
			if (fabs(dr) > 0.3 || fabs(da) > 3.0)
				wrong++;
			else if (gr->corr_index >= 0) { /* the stated variances of the means against their errors */
				const struct ra_corr *c = &core.corr[gr->corr_index];
				z2 += dr * dr / c->range_var + da * da * DEG * DEG / c->azimuth_var;
				nz += 2;
			}
			break;
		}
	}
	printf("registration: %d poses, %u seen by both sensors, %u of them accepted; %u accepted in all, %u wrongly paired; "
	       "%zu correspondences; %.1f ms mean, %.1f ms max to find the target\n", np, visible, yielded, accepted, wrong,
	       core.reg.n_out, core.stats.find_ms_sum / (core.stats.revolutions ? core.stats.revolutions : 1),
	       core.stats.find_ms_max);
	/* the detection floor: the weakest return the radar reported, the
	 * simulated radar's threshold (to its 0.5 dB quantisation) */
	printf("detection floor %.2f dBsm (simulated %.2f), RCS sigma %.3f dB pooled from %u rests, %u rests corrected\n",
	       core.reg.floor.floor_dbsm, s.detect_threshold_dbsm, core.reg.floor.sigma_db, core.reg.floor.pooled,
	       core.reg.floor.corrected);
	CHECK(core.reg.floor.floor_dbsm >= s.detect_threshold_dbsm - 0.25 &&
		      core.reg.floor.floor_dbsm <= s.detect_threshold_dbsm + 0.5,
	      "floor %.2f", core.reg.floor.floor_dbsm);
	CHECK(fabs(core.reg.floor.sigma_db - s.rcs_sigma_db) < 0.15, "pooled RCS sigma %.3f", core.reg.floor.sigma_db);
	CHECK(visible >= 8, "poses seen by both: %u", visible);
	/* ~1 with the quantiser's common error in the variance, 2.1 without (seen) */
	printf("range and azimuth means: RMS error/sigma %.2f over %u\n", nz ? sqrt(z2 / nz) : NAN, nz);
	CHECK(nz >= 16 && sqrt(z2 / nz) < 1.5 && sqrt(z2 / nz) > 0.5, "range and azimuth RMS error/sigma %.2f over %u",
	      nz ? sqrt(z2 / nz) : NAN, nz);
	CHECK(yielded >= 0.95 * visible, "%u of %u visible rest poses accepted", yielded, visible);
	CHECK(wrong <= 0.01 * accepted, "%u of %u groups paired the wrong detection", wrong, accepted);

	/* the estimator on the result: within 3σ of its own CRLB */
	const cJSON *tc = cJSON_GetObjectItem(truth, "radar_from_lidar");
	const char *names[6] = {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"};
	double tv[6];
	for (int k = 0; k < 6; k++)
		tv[k] = cJSON_GetObjectItem(tc, names[k])->valuedouble * (k >= 3 ? DEG : 1.0);
	struct t_truth_run run;
	t_check_against_truth("lidar", core.corr, core.reg.n_out, cfg.reg.init, tv, 3.0, &run);

	/* bad input: a target the detector cannot match, a gate that takes in clutter */
	static struct ra_core c2;
	struct ra_config bad = cfg;
	bad.target.height_m = 1.6;
	bad.target.base_m = 1.8;
	run_core(&c2, &bad, "build-test-reg");
	CHECK(c2.reg.n_out == 0 && c2.stats.targets_found == 0, "a wrong target description finds nothing: %zu",
	      c2.reg.n_out);
	CHECK(c2.stats.lt_status[RA_LT_WRONG_SIZE] + c2.stats.lt_status[RA_LT_OCCLUDED] > 0, "with reasons");
	ra_core_free(&c2);
	bad = cfg;
	bad.reg.gate_m = 4.0;
	run_core(&c2, &bad, "build-test-reg");
	CHECK(c2.reg.stats.rejects[RA_PAIR_TWO_IN_GATE] > 0, "two candidates in a wide gate: %llu",
	      (unsigned long long)c2.reg.stats.rejects[RA_PAIR_TWO_IN_GATE]);
	ra_core_free(&c2);
	struct {
		const char *json, *want;
	} cases[] = {{"{\"radar\": {\"layuot\": \"srr208\"}}", "radar.layuot: unknown key"},
		     {"{\"calibration\": {\"initial\": {\"theta_z\": 400}}}", "calibration.initial.theta_z: 400 is out of range"},
		     {"{\"registration\": {\"gate_m\": \"wide\"}}", "registration.gate_m: expected a number"},
		     {"{\"target\": {\"pattern_cols\": 30}}", "does not fit"},
		     {"{\"lidar\": {\"model\": \"hdl64\"}}", "lidar.model: expected"},
		     {"{\"radar\": {\"detection_floor_dbsm\": \"low\"}}", "radar.detection_floor_dbsm: expected"},
		     {"{\"radar\": {\"detection_floor_dbsm\": 90}}", "radar.detection_floor_dbsm: expected"}};
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		struct ra_config c;
		ra_config_default(&c);
		err[0] = 0;
		CHECK(ra_config_parse(cases[i].json, &c, err, sizeof err) == -EINVAL, "config case %zu refused", i);
		CHECK(strstr(err, cases[i].want) != NULL, "config case %zu: '%s' lacks '%s'", i, err, cases[i].want);
	}
	{
		struct ra_config c;
		ra_config_default(&c);
		CHECK(c.reg.rcs_floor_mode == RA_RCS_FLOOR_AUTO, "the floor is automatic by default");
		CHECK(ra_config_parse("{\"radar\": {\"detection_floor_dbsm\": -3.5}}", &c, err, sizeof err) == 0 &&
			      c.reg.rcs_floor_mode == RA_RCS_FLOOR_FIXED && c.reg.rcs_floor_dbsm == -3.5,
		      "a fixed floor: %s", err);
		CHECK(ra_config_parse("{\"radar\": {\"detection_floor_dbsm\": \"off\"}}", &c, err, sizeof err) == 0 &&
			      c.reg.rcs_floor_mode == RA_RCS_FLOOR_OFF,
		      "the floor off: %s", err);
	}
	ra_core_free(&core);
	cJSON_Delete(truth);
	if (system("rm -rf build-test-reg"))
		fprintf(stderr, "cleanup failed\n");
	return t_finish();
}
