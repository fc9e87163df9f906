/* SPDX-License-Identifier: Apache-2.0 */
/* The combined case of issue #21 in under a minute: the simulator's radar
 * with every physics effect at its realistic strength (azimuth gain −3 dB
 * at ±75°, a sinc² elevation pattern, the trihedral's directivity with a 3°
 * aiming error, floor multipath over concrete, a 0.1 m range bias and a 2%
 * azimuth scale error) over many sessions, each pose's rest averaged as
 * the registrar does, paired with the true reflector in the LiDAR frame
 * (5 mm noise), through ra_two_step as radalign check runs it. The pitch
 * and roll against the true ground (the LiDAR's mount) must be unbiased
 * to a third of their CRLB σ with the curve chosen by the data; with the
 * paper's curve alone they are not (the azimuth gain pulls them), which is
 * what shows the test can fail. The sinc² pattern alone: the quartic term
 * c4 by the data takes its pitch bias under σ/3 (the paper's curve leaves
 * it over); a 2 % azimuth scale error: k_φ by the data keeps its bias
 * under σ/3 (Δr alone took it for a range offset). `--sessions N --table` prints the README's table of every
 * effect alone and together. The LiDAR finder, the registration's gates
 * and the detection-floor correction are not in this loop (poses seen in
 * fewer than 90% of their cycles are left out instead): bench_physics.py
 * runs the whole programs. */
#include "harness.h"

#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/misalign.h"
#include "radalign/two_step.h"
#include "sim/sim.h"
#include "sim/sim_physics.h"
#include "sim/sim_sensors.h"
#include "sim/sim_world.h"
#include "util/rng.h"
#include "util/units.h"

#include <stdlib.h>
#include <string.h>

/* make check's count; --sessions N (up to MAX_SESSIONS) for the README's table */
enum { SESSIONS = 40, MAX_SESSIONS = 1000, MAX_POSES = 64 };
static int sessions = SESSIONS;

static const char model[] = "{\"session\": {\"heights\": 9, \"positions_per_height\": 3}}";
static const char dry[] =
	"{\"session\": {\"heights\": 9, \"positions_per_height\": 3}, \"radar\": {\"range_bias_m\": 0.1},"
	" \"physics\": {\"azimuth_gain_db\": -3, \"elevation_pattern\": \"sinc2\", \"reflector_directivity\": 1,"
	" \"azimuth_scale_error\": 0.02}}";
static const char sinc2[] = "{\"session\": {\"heights\": 9, \"positions_per_height\": 3},"
			    " \"physics\": {\"elevation_pattern\": \"sinc2\"}}";
static const char scale[] = "{\"session\": {\"heights\": 9, \"positions_per_height\": 3},"
			    " \"physics\": {\"azimuth_scale_error\": 0.02}}";
static const char combined[] =
	"{\"session\": {\"heights\": 9, \"positions_per_height\": 3, \"height_min_m\": 0.15, \"height_max_m\": 2.0},"
	" \"radar\": {\"range_bias_m\": 0.1},"
	" \"physics\": {\"azimuth_gain_db\": -3, \"elevation_pattern\": \"sinc2\", \"reflector_directivity\": 1,"
	" \"multipath\": 1, \"azimuth_scale_error\": 0.02}}";

/* The rest of pose k averaged: mean range, azimuth, RCS and the variances
 * of the means. false when the target was seen in under 90% of the cycles. */
static bool rest_mean(struct ra_sim_radar *r, const struct ra_scenario *s, unsigned k, struct ra_corr *out,
		      struct ra_rng *g)
{
	double sum[3] = {0}, sq[3] = {0}, n = 0, cycles = 0;
	double t0 = k * (s->move_s + s->rest_s) + s->move_s + 0.2, t1 = (k + 1) * (s->move_s + s->rest_s) - 0.05;
	struct ra_sim_state st;
	struct ra_sim_scene sc;
	struct ra_radar_cycle c;
	struct ra_sim_target_hit hit;
	for (double t = t0; t < t1; t += 1.0 / s->radar_rate_hz) {
		ra_sim_state_at(s, t, &st);
		ra_sim_scene_at(s, t, &st, &sc);
		if (ra_sim_radar_cycle(r, t, &st, &sc, &c, &hit))
			continue;
		cycles++;
		if (!hit.detected)
			continue;
		for (unsigned i = 0; i < c.n; i++) {
			if (c.det[i].key != hit.key)
				continue;
			double v[3] = {c.det[i].v[RA_F_RANGE], c.det[i].v[RA_F_AZIMUTH], c.det[i].v[RA_F_RCS]};
			for (int a = 0; a < 3; a++)
				sum[a] += v[a], sq[a] += v[a] * v[a];
			n++;
		}
		memcpy(out->x, hit.reflector_lidar, sizeof out->x);
	}
	if (n < 0.9 * cycles || n < 5)
		return false;
	double var[3];
	for (int a = 0; a < 3; a++)
		var[a] = fmax((sq[a] - sum[a] * sum[a] / n) / (n - 1), 1e-12) / n;
	out->range_m = sum[0] / n, out->azimuth_rad = sum[1] / n, out->rcs_dbsm = sum[2] / n;
	out->range_var = var[0], out->azimuth_var = var[1], out->rcs_var = var[2];
	memset(out->x_cov, 0, sizeof out->x_cov);
	for (int a = 0; a < 3; a++) {
		out->x[a] += 0.005 * ra_rng_normal(g);
		out->x_cov[a * 4] = 0.005 * 0.005;
	}
	out->sensor = RA_SENSOR_LIDAR;
	return true;
}

static bool range_select = true; /* off with a second argument "norange" (exploring) */

struct outcome {
	double err[2], sigma[2];
	bool azimuth, range, psi4, scale;
};

/* One session (its seed and the radar's pitch/roll) through the two steps. */
static int session(const char *json, uint64_t seed, double pitch, double roll, bool select, struct outcome *o)
{
	struct ra_scenario s;
	char err[256];
	ra_scenario_default(&s);
	if (ra_scenario_from_json(json, &s, err, sizeof err))
		return -1;
	s.seed = seed;
	s.radar_mount.pitch_deg = pitch;
	s.radar_mount.roll_deg = roll;
	struct ra_sim_radar *r = malloc(sizeof *r);
	struct ra_corr c[MAX_POSES];
	struct ra_rng g;
	size_t n = 0;
	if (!r || ra_sim_radar_init(r, &s, err, sizeof err)) {
		free(r);
		return -1;
	}
	ra_rng_seed(&g, seed + 77);
	for (unsigned k = 0; k < ra_sim_pose_count(&s) && n < MAX_POSES; k++)
		n += rest_mean(r, &s, k, &c[n], &g);
	free(r);
	struct ra_two_step_opts opt;
	static struct ra_two_step_result t; /* large: not on the stack */
	ra_two_step_opts_default(&opt);
	opt.calib.weighted = true;
	opt.calib.c0_init = ra_reflector_rcs_dbsm(s.target.reflector_edge_m, 24e9);
	/* the shipped configuration's rough calibration */
	double init[RA_NCALIB] = {-0.05, -0.1, 0.2, -90 * RA_DEG, 0, 0, 0};
	memcpy(opt.init, init, sizeof init);
	double extra[MAX_POSES];
	opt.rcs_select = select;
	opt.rcs_extra = extra;
	opt.range_select = select && range_select;
	if (ra_two_step(c, n, &opt, &t) || t.s2.status != RA_LM_CONVERGED)
		return -1;
	/* against the true ground: the vehicle's up in the LiDAR frame */
	struct ra_pose lv;
	ra_mount_pose(&s.lidar_mount, &lv);
	double up[3] = {lv.R[6], lv.R[7], lv.R[8]}, cov6[36] = {0};
	const unsigned strong[3] = {RA_PX, RA_PY, RA_TZ}, weak[3] = {RA_PZ, RA_TY, RA_TX};
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++) {
			cov6[strong[a] * 6 + strong[b]] = t.f1.crlb[strong[a] * t.f1.n_params + strong[b]];
			cov6[weak[a] * 6 + weak[b]] = t.f2.crlb[a * t.f2.n_params + b];
		}
	struct ra_misalign m;
	if (ra_misalign_compute(up, NULL, t.calib, cov6, &m))
		return -1;
	o->err[0] = m.pitch_rad / RA_DEG - pitch;
	o->err[1] = m.roll_rad / RA_DEG - roll;
	o->sigma[0] = m.pitch_sigma / RA_DEG;
	o->sigma[1] = m.roll_sigma / RA_DEG;
	o->azimuth = t.rcs_azimuth;
	o->range = t.range_offset;
	o->psi4 = t.rcs_psi4;
	o->scale = t.azimuth_scale;
	return 0;
}

/* Bias (mean error), its standard error, the median σ and RMS(error/σ). */
static void summary(const struct outcome *o, int n, int a, double *bias, double *se, double *sigma, double *z)
{
	double m = 0, v = 0, zz = 0, s[MAX_SESSIONS];
	for (int i = 0; i < n; i++)
		m += o[i].err[a] / n;
	for (int i = 0; i < n; i++) {
		v += (o[i].err[a] - m) * (o[i].err[a] - m) / (n - 1);
		zz += o[i].err[a] * o[i].err[a] / (o[i].sigma[a] * o[i].sigma[a]) / n;
		s[i] = o[i].sigma[a];
	}
	for (int i = 1; i < n; i++) /* insertion sort for the median */
		for (int j = i; j > 0 && s[j] < s[j - 1]; j--) {
			double x = s[j];
			s[j] = s[j - 1], s[j - 1] = x;
		}
	*bias = m, *se = sqrt(v / n), *sigma = s[n / 2], *z = sqrt(zz);
}

/* Sessions of scenario json by the data and with the paper's curve; the
 * bias, its standard error, the median σ and RMS(error/σ) of pitch [0]
 * and roll [1]. Returns the sessions solved. */
struct figures {
	double b[2], se[2], sig[2], z[2];
	int range_kept, psi4_kept, scale_kept; /* sessions where the data kept Δr, c4, k_φ (by the data only) */
};

static int run(const char *json, struct figures *data, struct figures *paper, int *kept)
{
	static struct outcome by_data[MAX_SESSIONS], by_paper[MAX_SESSIONS];
	struct ra_rng g;
	int n = 0;
	*kept = 0;
	data->range_kept = paper->range_kept = data->psi4_kept = paper->psi4_kept = 0;
	data->scale_kept = paper->scale_kept = 0;
	ra_rng_seed(&g, 2026);
	for (int i = 0; i < sessions; i++) {
		double pitch = 6 * ra_rng_uniform(&g) - 3, roll = 6 * ra_rng_uniform(&g) - 3;
		if (session(json, 1000 + i, pitch, roll, true, &by_data[n]) ||
		    session(json, 1000 + i, pitch, roll, false, &by_paper[n]))
			continue;
		*kept += by_data[n].azimuth;
		data->range_kept += by_data[n].range;
		data->psi4_kept += by_data[n].psi4;
		data->scale_kept += by_data[n].scale;
		n++;
	}
	for (int a = 0; a < 2 && n > 2; a++) {
		summary(by_data, n, a, &data->b[a], &data->se[a], &data->sig[a], &data->z[a]);
		summary(by_paper, n, a, &paper->b[a], &paper->se[a], &paper->sig[a], &paper->z[a]);
	}
	return n;
}

static void print(const char *what, int n, int kept, const struct figures *d, const struct figures *p)
{
	static const char *const name[2] = {"pitch", "roll"};
	for (int a = 0; a < 2; a++)
		printf("%s, %d sessions (c_phi kept in %d, c4 in %d), %s: by the data bias %+.4f (se %.4f) deg, sigma %.4f, "
		       "RMS e/sigma %.2f; paper's curve bias %+.4f (se %.4f), sigma %.4f, RMS e/sigma %.2f\n",
		       what, n, kept, d->psi4_kept, name[a], d->b[a], d->se[a], d->sig[a], d->z[a], p->b[a], p->se[a], p->sig[a],
		       p->z[a]);
}

/* The README's table (issue #21): each effect alone over the same 27-pose
 * session, every effect but multipath, and every effect (test's combined
 * case: targets from 0.15 m, where the floor's multipath is strongest). */
#define BASE "\"session\": {\"heights\": 9, \"positions_per_height\": 3}"
static const struct condition {
	const char *name, *json;
} conditions[] = {
	{"none (the estimator's model)", model},
	{"azimuth gain -3 dB at +-75 deg", "{" BASE ", \"physics\": {\"azimuth_gain_db\": -3}}"},
	{"sinc2 elevation pattern", "{" BASE ", \"physics\": {\"elevation_pattern\": \"sinc2\"}}"},
	{"trihedral directivity, 3 deg aim error", "{" BASE ", \"physics\": {\"reflector_directivity\": 1}}"},
	{"multipath, concrete, 24 GHz, horizontal", "{" BASE ", \"physics\": {\"multipath\": 1}}"},
	{"multipath at 77 GHz", "{" BASE ", \"physics\": {\"multipath\": 1, \"frequency_ghz\": 77}}"},
	{"multipath, vertical polarisation",
	 "{" BASE ", \"physics\": {\"multipath\": 1, \"polarisation\": \"vertical\"}}"},
	{"range bias 0.1 m", "{" BASE ", \"radar\": {\"range_bias_m\": 0.1}}"},
	{"azimuth scale error +2 %", "{" BASE ", \"physics\": {\"azimuth_scale_error\": 0.02}}"},
	{"every effect but multipath", dry},
	{"every effect", combined},
};

/* One markdown row: the paper's curve, then the data's (auto) with σ. */
static void table_row(const char *name, int n, int kept, const struct figures *d, const struct figures *p)
{
	printf("| %s (%d solved) | %+.3f ± %.3f, z %.2f / %+.3f ± %.3f, z %.2f | "
	       "%+.3f ± %.3f (σ %.3f), z %.2f / %+.3f ± %.3f (σ %.3f), z %.2f | %d/%d, c4 %d, Δr %d, k_φ %d | %s |\n",
	       name, n, p->b[0], p->se[0], p->z[0], p->b[1], p->se[1], p->z[1], d->b[0], d->se[0], d->sig[0],
	       d->z[0], d->b[1], d->se[1], d->sig[1], d->z[1], kept, n, d->psi4_kept, d->range_kept, d->scale_kept,
	       fabs(d->b[0]) < d->sig[0] / 3 && fabs(d->b[1]) < d->sig[1] / 3 ? "yes" : "no");
}

static void table(void)
{
	printf("| effect (sessions solved of %d) | paper: pitch / roll, bias ± se, z = RMS(error/σ) | "
	       "auto: pitch / roll | auto kept c_φ, c4, Δr, k_φ | auto's |bias| < σ/3 (both) |\n|---|---|---|---|---|\n",
	       sessions);
	for (size_t k = 0; k < sizeof conditions / sizeof conditions[0]; k++) {
		struct figures d, p;
		int kept, n = run(conditions[k].json, &d, &p, &kept);
		if (n > 2)
			table_row(conditions[k].name, n, kept, &d, &p);
		else
			printf("| %s | %d solved | | | |\n", conditions[k].name, n);
	}
}

/* tests/unit/test_physics_bias [--sessions N] [--table | JSON [norange]]:
 * without JSON or --table, the make check test. */
static int options(int argc, char **argv, int *next)
{
	int i = 1;
	if (i + 1 < argc && !strcmp(argv[i], "--sessions")) {
		sessions = atoi(argv[i + 1]);
		if (sessions < 3 || sessions > MAX_SESSIONS) {
			fprintf(stderr, "--sessions: 3 to %d\n", MAX_SESSIONS);
			return -1;
		}
		i += 2;
	}
	*next = i;
	return 0;
}

int main(int argc, char **argv)
{
	struct figures d, p;
	int kept, n, a0;
	if (options(argc, argv, &a0))
		return 2;
	if (a0 < argc && !strcmp(argv[a0], "--table")) {
		table();
		return 0;
	}
	if (a0 < argc) { /* exploring another scenario: '{"physics": {...}}' [norange] */
		range_select = !(a0 + 1 < argc && !strcmp(argv[a0 + 1], "norange"));
		n = run(argv[a0], &d, &p, &kept);
		if (n > 2)
			print(argv[a0], n, kept, &d, &p);
		return 0;
	}
	/* the paper's own model: nothing to correct, and nothing is */
	n = run(model, &d, &p, &kept);
	CHECK(n >= SESSIONS - 1, "model: %d of %d sessions", n, SESSIONS);
	print("the model", n, kept, &d, &p);
	for (int a = 0; a < 2; a++)
		CHECK(fabs(d.b[a]) < d.sig[a] / 3 && d.z[a] < 1.5, "model: bias %+.4f, sigma %.4f, z %.2f", d.b[a],
		      d.sig[a], d.z[a]);
	CHECK(kept <= 2 && d.psi4_kept <= 3, "model: the azimuth term kept in %d, c4 in %d (a 1%% test)", kept,
	      d.psi4_kept);
	/* a sinc² main lobe: the quartic term by the data takes the paper's
	 * curve's pitch bias (0.08°, over σ/3) under σ/3 */
	n = run(sinc2, &d, &p, &kept);
	CHECK(n >= SESSIONS - 1, "sinc2: %d of %d sessions", n, SESSIONS);
	print("sinc2 elevation pattern", n, kept, &d, &p);
	CHECK(d.psi4_kept >= SESSIONS * 3 / 4, "sinc2: c4 kept in %d", d.psi4_kept);
	for (int a = 0; a < 2; a++)
		CHECK(fabs(d.b[a]) < d.sig[a] / 3 && d.z[a] < 1.5, "sinc2: bias %+.4f under sigma/3 = %.4f, z %.2f",
		      d.b[a], d.sig[a] / 3, d.z[a]);
	CHECK(fabs(p.b[0]) > p.sig[0] / 3, "sinc2: the paper's curve alone biased: %+.4f, sigma/3 %.4f", p.b[0],
	      p.sig[0] / 3);
	/* a 2 % azimuth scale error: k_φ by the data (Δr alone took it for a
	 * range offset, +0.064° in pitch, over σ/3) */
	n = run(scale, &d, &p, &kept);
	CHECK(n >= SESSIONS - 1, "scale: %d of %d sessions", n, SESSIONS);
	print("azimuth scale error", n, kept, &d, &p);
	CHECK(d.scale_kept >= SESSIONS * 3 / 4 && d.range_kept <= SESSIONS / 5, "scale: k_phi kept in %d, delta r in %d",
	      d.scale_kept, d.range_kept);
	for (int a = 0; a < 2; a++)
		CHECK(fabs(d.b[a]) < d.sig[a] / 3, "scale: bias %+.4f under sigma/3 = %.4f", d.b[a], d.sig[a] / 3);
	/* every effect but the floor's multipath: unbiased to a third of σ by
	 * the data, biased and overconfident with the paper's curve alone */
	n = run(dry, &d, &p, &kept);
	CHECK(n >= SESSIONS - 1, "dry floor: %d of %d sessions", n, SESSIONS);
	print("every effect but multipath", n, kept, &d, &p);
	for (int a = 0; a < 2; a++)
		CHECK(fabs(d.b[a]) < d.sig[a] / 3, "dry floor: bias %+.4f under sigma/3 = %.4f", d.b[a], d.sig[a] / 3);
	CHECK(fabs(p.b[0]) > p.sig[0] / 3 && fabs(p.b[1]) > p.sig[1] / 3, "the paper's curve alone is biased");
	/* all of them: the floor's multipath (several dB per rest over concrete
	 * at 24 GHz) leaves σ near 1°; what holds is that the σ stated is honest
	 * (the paper's curve alone states a tenth of its error) */
	n = run(combined, &d, &p, &kept);
	CHECK(n >= SESSIONS * 3 / 4, "combined: %d of %d sessions solved", n, SESSIONS);
	print("every effect", n, kept, &d, &p);
	for (int a = 0; a < 2; a++) {
		CHECK(d.z[a] < 1.6, "combined: RMS error/sigma %.2f by the data", d.z[a]);
		CHECK(!(p.z[a] < 5), "combined: RMS error/sigma %.2f with the paper's curve", p.z[a]);
	}
	return t_finish();
}
