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

static unsigned long long xs_state = 0x9E3779B97F4A7C15ull;

static double uni(void)
{
	xs_state ^= xs_state << 13, xs_state ^= xs_state >> 7, xs_state ^= xs_state << 17;
	return (double)(xs_state >> 11) / 9007199254740992.0;
}

static double gauss(void)
{
	double g = 0; /* Irwin–Hall(12) − 6 */
	for (int u = 0; u < 12; u++)
		g += uni();
	return g - 6.0;
}

/* One synthetic session through the registrar itself: `rests` rests of 4 s
 * at known points on the radar plane (identity calibration), LiDAR fixes
 * at 10 Hz exactly there, radar cycles at 20 Hz with Gaussian noise read
 * through the SRR208's steps (0.2 m, 2°) and noise (0.05 m, 0.5°): σ = q/4.
 * Adds each accepted rest's squared errors and stated variances. */
static void synthetic_session(double sums[2][2], unsigned *rests_out)
{
	static struct ra_corr out[64];
	static struct ra_reg_group groups[128];
	struct ra_reg_opts o;
	ra_reg_opts_default(&o);
	o.range_step_m = 0.2, o.azimuth_step_rad = 2 * DEG;
	static struct ra_registrar r;
	CHECK(ra_reg_init(&r, &o, out, 64, groups, 128) == 0, "registrar");
	static struct ra_radar_cycle c;
	const int rests = 24;
	double truth[24][2];
	for (int k = 0; k < rests; k++) {
		double R = 2 + 5 * uni(), phi = (-35 + 70 * uni()) * DEG, t0 = 10.0 * k;
		truth[k][0] = R, truth[k][1] = phi;
		struct ra_lidar_target_fix f;
		memset(&f, 0, sizeof f);
		f.status = RA_LT_FOUND;
		f.reflector[0] = R * cos(phi), f.reflector[1] = R * sin(phi);
		for (int a = 0; a < 3; a++)
			f.cov[a * 4] = 1e-8;
		for (int i = 0; i < 80; i++) {
			double t = t0 + 0.05 * i;
			memset(&c, 0, sizeof c);
			c.t_ns = (int64_t)llround(t * 1e9);
			c.n = 1;
			c.det[0].has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RCS);
			c.det[0].v[RA_F_RANGE] = 0.2 * floor((R + 0.05 * gauss()) / 0.2 + 0.5);
			c.det[0].v[RA_F_AZIMUTH] = 2 * DEG * floor((phi + 0.5 * DEG * gauss()) / (2 * DEG) + 0.5);
			c.det[0].v[RA_F_RCS] = 10.0;
			ra_reg_cycle(&r, &c);
			if (i % 2 == 0)
				ra_reg_fix(&r, t + 0.001, &f);
		}
		f.status = RA_LT_NOTHING; /* carried away: the rest ends */
		ra_reg_fix(&r, t0 + 5.0, &f);
	}
	ra_reg_finish(&r);
	for (size_t g = 0; g < r.n_groups; g++) {
		const struct ra_reg_group *gr = &groups[g];
		if (gr->status != RA_GROUP_ACCEPTED || gr->corr_index < 0)
			continue;
		int k = (int)llround(gr->t_start / 10.0);
		const struct ra_corr *cc = &out[gr->corr_index];
		double e[2] = {cc->range_m - truth[k][0], cc->azimuth_rad - truth[k][1]}, v[2] = {cc->range_var, cc->azimuth_var};
		for (int j = 0; j < 2; j++)
			sums[j][0] += e[j] * e[j], sums[j][1] += v[j];
		(*rests_out)++;
	}
}

/* The registrar's stated range and azimuth variances against the errors of
 * its rest means over many synthetic sessions: mean error² over mean
 * variance ~1 for each. Each rest by itself (the Sheppard-corrected σ in
 * the quantiser's part) gives 0.17 and 0.18, with the weights of a fit
 * wrong by up to 5 times from rest to rest (step 1's χ²/dof ~0.5 in whole
 * sessions); the σ pooled over the rests 0.81 and 0.92 (the pooled σ's own
 * scatter from session to session, ~10 %, leaves the mean quantiser's
 * part a little over: qms is convex in σ). */
static void test_pooled_vars(void)
{
	double sums[2][2] = {{0}};
	unsigned rests = 0;
	for (int s = 0; s < 60; s++)
		synthetic_session(sums, &rests);
	double rr = sums[0][0] / sums[0][1], ra = sums[1][0] / sums[1][1];
	printf("synthetic sessions (sigma = step/4): %u rests, mean err^2 / mean stated variance: range %.2f, azimuth %.2f\n",
	       rests, rr, ra);
	CHECK(rests >= 60 * 23, "rests accepted: %u", rests);
	CHECK(rr > 0.75 && rr < 1.25, "range: mean err^2 / mean variance %.2f", rr);
	CHECK(ra > 0.75 && ra < 1.25, "azimuth: mean err^2 / mean variance %.2f", ra);
}

/* A LiDAR fix is stamped with its revolution's middle and sees the target
 * earlier or later: here 0.04 s before its stamp. Each rest ends with the
 * target carried away at 2 m/s; the radar reads it without noise, so a
 * rest's mean is exact unless a cycle of the move joined it. With
 * sighting_s, half the revolution, none does; without, one per rest does
 * and moves its mean by ~1 mm. */
static double moving_rest_error(double sighting_s)
{
	static struct ra_corr out[16];
	static struct ra_reg_group groups[256]; /* each revolution of a move is a group too */
	static struct ra_registrar r;
	static struct ra_radar_cycle c;
	struct ra_reg_opts o;
	ra_reg_opts_default(&o);
	o.sighting_s = sighting_s;
	CHECK(ra_reg_init(&r, &o, out, 16, groups, 256) == 0, "registrar");
	double worst = 0, R0[8];
	for (int k = 0; k < 8; k++) {
		double t0 = 10.0 * k, t_end = t0 + 4.0;
		R0[k] = 3.0 + 0.37 * k;
		for (int i = 0; i < 120; i++) { /* 4 s at rest, then 2 s carried away */
			double t = t0 + 0.05 * i, seen = t - 0.04;
			double Rc = R0[k] + (t > t_end ? 2.0 * (t - t_end) : 0), Rf = R0[k] + (seen > t_end ? 2.0 * (seen - t_end) : 0);
			memset(&c, 0, sizeof c);
			c.t_ns = (int64_t)llround(t * 1e9);
			c.n = 1;
			c.det[0].has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RCS);
			c.det[0].v[RA_F_RANGE] = Rc, c.det[0].v[RA_F_RCS] = 10.0;
			ra_reg_cycle(&r, &c);
			if (i % 2 == 1) {
				struct ra_lidar_target_fix f;
				memset(&f, 0, sizeof f);
				f.reflector[0] = Rf;
				for (int a = 0; a < 3; a++)
					f.cov[a * 4] = 1e-8;
				ra_reg_fix(&r, t, &f);
			}
		}
	}
	ra_reg_finish(&r);
	unsigned n = 0;
	for (size_t g = 0; g < r.n_groups; g++) {
		const struct ra_reg_group *gr = &groups[g];
		if (gr->status != RA_GROUP_ACCEPTED || gr->corr_index < 0)
			continue;
		int k = (int)floor(gr->t_start / 10.0 + 1e-9);
		worst = fmax(worst, fabs(out[gr->corr_index].range_m - R0[k]));
		n++;
	}
	CHECK(n == 8, "rests accepted: %u of 8", n);
	return worst;
}

static void test_moving_cycles(void)
{
	double with = moving_rest_error(0.05), without = moving_rest_error(0);
	printf("rests whose fixes see the target 0.04 s off their time: worst range error of a mean %.2g m "
	       "(a cycle joins only half a revolution inside the fixes), %.2g m (by the nearest fix alone)\n",
	       with, without);
	CHECK(with < 1e-5, "no cycle of the move in a rest: %.3g m", with);
	CHECK(without > 5e-4, "by the nearest fix, a cycle of the move joins: %.3g m", without);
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
	test_pooled_vars();
	test_moving_cycles();
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(scen, &s, err, sizeof err) == 0, "%s", err);
	mkdir(T_TMP "reg", 0777);
	CHECK(ra_simulate(&s, T_TMP "reg", NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	ra_config_default(&cfg);
	CHECK(ra_config_read_file("systemd/radalign.json", &cfg, err, sizeof err) == 0, "default config: %s", err);
	cfg.target = s.target;
	run_core(&core, &cfg, T_TMP "reg");
	/* the steps of the layout reach the registrar: SRR208 0.2 m, 2 deg, 0.5 dB */
	CHECK(fabs(core.reg.o.range_step_m - 0.2) < 1e-12 && fabs(core.reg.o.azimuth_step_rad - 2 * DEG) < 1e-12 &&
		      fabs(core.reg.o.rcs_step_db - 0.5) < 1e-12 && core.reg.o.xy_step_m == 0,
	      "steps %g m, %g deg, %g dB", core.reg.o.range_step_m, core.reg.o.azimuth_step_rad / DEG,
	      core.reg.o.rcs_step_db);

	cJSON *truth = cJSON_Parse(slurp(T_TMP "reg/truth.json"));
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
	run_core(&c2, &bad, T_TMP "reg");
	CHECK(c2.reg.n_out == 0 && c2.stats.targets_found == 0, "a wrong target description finds nothing: %zu",
	      c2.reg.n_out);
	CHECK(c2.stats.lt_status[RA_LT_WRONG_SIZE] + c2.stats.lt_status[RA_LT_OCCLUDED] > 0, "with reasons");
	ra_core_free(&c2);
	bad = cfg;
	bad.reg.gate_m = 4.0;
	run_core(&c2, &bad, T_TMP "reg");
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
	if (system("rm -rf " T_TMP "reg"))
		fprintf(stderr, "cleanup failed\n");
	return t_finish();
}
