/* SPDX-License-Identifier: Apache-2.0 */
/* The simulator's radar physics (issue #21, sim_physics.c): each effect off
 * leaves a session byte for byte as it was; the patterns' −3 dB points;
 * concrete's Fresnel coefficient at its limits; the reflector's off-axis
 * angle; the multipath's swing within its two-ray bounds; the scale error;
 * the section's refusals. */
#include "harness.h"

#include "sim/sim.h"
#include "sim/sim_physics.h"
#include "sim/sim_sensors.h"

#include <complex.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define DEG (M_PI / 180.0)

static const char small[] = "{\"seed\": 9, \"session\": {\"heights\": 3, \"positions_per_height\": 2, \"height_min_m\": 0.3,"
			    " \"height_max_m\": 1.0, \"rest_s\": 1.0, \"move_s\": 0.5}, \"drive\": {\"duration_s\": 2}%s}";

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
	*len = (size_t)n;
	return b;
}

static int scenario(const char *extra, struct ra_scenario *s)
{
	char json[1024], err[256] = "";
	snprintf(json, sizeof json, small, extra);
	ra_scenario_default(s);
	int rc = ra_scenario_from_json(json, s, err, sizeof err);
	CHECK(rc == 0, "scenario '%s': %s", extra, err);
	return rc;
}

static void simulate(const char *dir, const char *extra)
{
	struct ra_scenario s;
	char err[256];
	if (scenario(extra, &s))
		return;
	mkdir(dir, 0777);
	CHECK(ra_simulate(&s, dir, NULL, NULL, err, sizeof err) == 0, "simulate %s: %s", dir, err);
}

/* 0 same bytes, 1 different, -1 missing */
static int compare(const char *a_dir, const char *b_dir, const char *file)
{
	char pa[512], pb[512];
	size_t la = 0, lb = 0;
	snprintf(pa, sizeof pa, "%s/%s", a_dir, file);
	snprintf(pb, sizeof pb, "%s/%s", b_dir, file);
	char *a = slurp(pa, &la), *b = slurp(pb, &lb);
	int rc = !a || !b ? -1 : la != lb || memcmp(a, b, la) != 0;
	free(a), free(b);
	return rc;
}

/* Every effect written out as off is the session without the section, and
 * each one on changes the radar's log and nothing of the LiDAR's. */
static void test_off_is_identical(void)
{
	static const char *const files[] = {"radar.log", "lidar.pcap", "truth.json"};
	simulate(T_TMP "phys-none", "");
	simulate(T_TMP "phys-off",
		 ", \"physics\": {\"azimuth_gain_db\": 0, \"elevation_pattern\": \"quadratic\", \"reflector_directivity\": 0,"
		 " \"multipath\": 0, \"azimuth_scale_error\": 0, \"aim_sigma_deg\": 5, \"frequency_ghz\": 77}");
	for (int i = 0; i < 3; i++)
		CHECK(compare(T_TMP "phys-none", T_TMP "phys-off", files[i]) == 0, "%s: off is as before", files[i]);
	static const char *const on[] = {
		", \"physics\": {\"azimuth_gain_db\": -3}", ", \"physics\": {\"elevation_pattern\": \"sinc2\"}",
		", \"physics\": {\"reflector_directivity\": 1}", ", \"physics\": {\"multipath\": 1}",
		", \"physics\": {\"azimuth_scale_error\": 0.02}"};
	for (size_t k = 0; k < sizeof on / sizeof on[0]; k++) {
		simulate(T_TMP "phys-on", on[k]);
		CHECK(compare(T_TMP "phys-none", T_TMP "phys-on", "radar.log") == 1, "%s changes the radar", on[k]);
		CHECK(compare(T_TMP "phys-none", T_TMP "phys-on", "lidar.pcap") == 0, "%s: the LiDAR as before",
		      on[k]);
	}
}

static void test_patterns(void)
{
	struct ra_scenario s;
	if (scenario(", \"physics\": {\"azimuth_gain_db\": -3, \"elevation_pattern\": \"sinc2\"}", &s))
		return;
	double psi3 = sqrt(-3.0 / s.rcs_c2);
	CHECK_NEAR(ra_sim_antenna_db(&s, 0, 0), 0.0, 1e-12, "boresight");
	CHECK_NEAR(ra_sim_antenna_db(&s, 0, psi3), -3.0, 1e-9, "sinc2 at the quadratic's -3 dB elevation");
	CHECK_NEAR(ra_sim_antenna_db(&s, 0, -psi3), -3.0, 1e-9, "symmetric");
	CHECK_NEAR(ra_sim_antenna_db(&s, 75 * DEG, 0), -3.0, 1e-12, "-3 dB at the horizontal half-FoV");
	CHECK_NEAR(ra_sim_antenna_db(&s, -37.5 * DEG, 0), -0.75, 1e-12, "quadratic in dB in azimuth");
	/* steeper than the quadratic beyond the -3 dB point, with a null */
	double q2 = s.rcs_c2 * 4 * psi3 * psi3;
	CHECK(ra_sim_antenna_db(&s, 0, 2 * psi3) < q2 - 0.3, "sinc2 at 2 psi3: %.3f vs quadratic %.3f",
	      ra_sim_antenna_db(&s, 0, 2 * psi3), q2);
	CHECK(ra_sim_antenna_db(&s, 0, psi3 * M_PI / 1.0002518043451751) <= -59.9, "the first null");
	struct ra_scenario d;
	ra_scenario_default(&d);
	CHECK(ra_sim_antenna_db(&d, 0.3, 4.0) == d.rcs_c2 * 16.0, "off: the model's c2 psi^2 exactly");
	CHECK(ra_sim_azimuth_reported(&d, 0.5) == 0.5, "no scale error");
	d.phys.azimuth_scale_error = 0.02;
	CHECK_NEAR(ra_sim_azimuth_reported(&d, 0.5), 0.51, 1e-15, "2% scale error");
}

static void test_concrete(void)
{
	double eps_r = 5.31, n = sqrt(eps_r);
	double normal = (n - 1) / (n + 1); /* |Γ| at normal incidence, loss neglected */
	CHECK_NEAR(cabs(ra_sim_concrete_gamma(M_PI / 2, 24, false)), normal, 0.01, "normal incidence, h");
	CHECK_NEAR(cabs(ra_sim_concrete_gamma(M_PI / 2, 24, true)), normal, 0.01, "normal incidence, v");
	double complex g0 = ra_sim_concrete_gamma(1e-4, 77, false);
	CHECK(creal(g0) < -0.99, "grazing: -1 (%.4f%+.4fj)", creal(g0), cimag(g0));
	/* vertical polarisation: the Brewster angle, grazing atan(1/sqrt(eps')) = 23.5 deg */
	double b = atan(1.0 / n);
	CHECK(cabs(ra_sim_concrete_gamma(b, 24, true)) < 0.05, "Brewster: |Gamma_v| %.3f",
	      cabs(ra_sim_concrete_gamma(b, 24, true)));
	CHECK(cabs(ra_sim_concrete_gamma(b, 24, false)) > 0.5, "no Brewster angle for h");
}

/* A rest of pose k and the radar model over scenario s. */
static void at_rest(const struct ra_scenario *s, unsigned k, struct ra_sim_radar *r, struct ra_sim_state *st,
		    double *xr)
{
	char err[256];
	CHECK(ra_sim_radar_init(r, s, err, sizeof err) == 0, "radar: %s", err);
	ra_sim_state_at(s, k * (s->move_s + s->rest_s) + s->move_s + 0.1, st);
	struct ra_pose vr, wr, rw;
	ra_pose_inverse(&r->radar_from_vehicle, &vr);
	ra_pose_compose(&st->vehicle, &vr, &wr);
	ra_pose_inverse(&wr, &rw);
	ra_pose_apply(&rw, st->target_pos, xr);
}

static void test_reflector(void)
{
	struct ra_scenario s;
	struct ra_sim_radar r;
	struct ra_sim_state st;
	double xr[3];
	if (scenario(", \"physics\": {\"reflector_directivity\": 1, \"aim_sigma_deg\": 0, \"reflector_aim\": \"radar\"}",
		     &s))
		return;
	at_rest(&s, 4, &r, &st, xr);
	CHECK_NEAR(ra_sim_reflector_off_axis_deg(&r, &st), 0.0, 1e-6, "aimed at the radar, no error");
	CHECK_NEAR(ra_sim_target_db(&r, &st, xr), 0.0, 1e-9, "no loss on axis");
	s.phys.aim = RA_SIM_AIM_LEVEL;
	double R[3] = {0}, pr[3];
	struct ra_pose m;
	ra_mount_pose(&s.radar_mount, &m);
	ra_pose_apply(&st.vehicle, m.t, R);
	(void)pr;
	double d = sqrt(pow(R[0] - st.target_pos[0], 2) + pow(R[1] - st.target_pos[1], 2) + pow(R[2] - st.target_pos[2], 2));
	double el = fabs(asin((R[2] - st.target_pos[2]) / d)) / DEG;
	CHECK_NEAR(ra_sim_reflector_off_axis_deg(&r, &st), el, 1e-6, "level: off by the radar's elevation");
	CHECK_NEAR(ra_sim_target_db(&r, &st, xr), -3.0 * pow(el / 20.0, 2), 1e-9, "-3 dB at 20 deg, quadratic");
	s.phys.aim_sigma_deg = 3;
	double a1 = ra_sim_reflector_off_axis_deg(&r, &st);
	ra_sim_state_at(&s, 4 * (s.move_s + s.rest_s) + s.move_s + 0.7, &st);
	CHECK(a1 != el && ra_sim_reflector_off_axis_deg(&r, &st) == a1, "the aiming error: one per pose (%.3f, %.3f)",
	      a1, el);
}

static void test_multipath(void)
{
	struct ra_scenario s;
	struct ra_sim_radar r;
	struct ra_sim_state st;
	double xr[3], lo = INFINITY, hi = -INFINITY;
	if (scenario(", \"physics\": {\"multipath\": 1}", &s))
		return;
	at_rest(&s, 2, &r, &st, xr);
	/* the target lifted in 1 mm steps over 10 cm: the two paths beat */
	double z0 = st.target_pos[2];
	for (int i = 0; i < 100; i++) {
		st.target_pos[2] = z0 + 0.001 * i;
		xr[2] += 0.001 * (i > 0); /* nearly: the gains barely move over 10 cm */
		double db = ra_sim_multipath_db(&r, &st, xr);
		lo = fmin(lo, db), hi = fmax(hi, db);
	}
	CHECK(hi - lo > 0.1, "the RCS swings with height: %.3f .. %.3f dB", lo, hi);
	/* |F| <= (1 + |rho|)^2 with |rho| <= 1 */
	CHECK(hi <= 20 * log10(4.0) && lo > -60, "within the two-ray bounds: %.3f .. %.3f dB", lo, hi);
	s.phys.multipath = false;
	CHECK(ra_sim_target_db(&r, &st, xr) == 0.0, "off: nothing");
}

static void test_refusals(void)
{
	struct {
		const char *json, *want;
	} bad[] = {
		{"{\"physics\": {\"elevation_pattern\": \"gauss\"}}", "physics.elevation_pattern: expected \"quadratic\" or \"sinc2\""},
		{"{\"physics\": {\"azimuth_gain_db\": 3}}", "physics.azimuth_gain_db: 3 is out of range [-20, 0]"},
		{"{\"physics\": {\"polarization\": \"vertical\"}}", "physics.polarization: unknown key"},
		{"{\"physics\": {\"reflector_aim\": 1}}", "physics.reflector_aim: expected \"level\" or \"radar\""},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		struct ra_scenario s;
		char err[256] = "";
		ra_scenario_default(&s);
		CHECK(ra_scenario_from_json(bad[i].json, &s, err, sizeof err) == -EINVAL, "case %zu refused", i);
		CHECK(strstr(err, bad[i].want) != NULL, "case %zu: '%s' lacks '%s'", i, err, bad[i].want);
	}
}

int main(void)
{
	double u = 1.0002518043451751;
	CHECK_NEAR(40 * log10(sin(u) / u), -3.0, 1e-12, "the sinc2 constant");
	test_patterns();
	test_concrete();
	test_reflector();
	test_multipath();
	test_refusals();
	test_off_is_identical();
	if (system("rm -rf " T_TMP "phys-none " T_TMP "phys-off " T_TMP "phys-on"))
		fprintf(stderr, "could not remove the test's sessions\n");
	return t_finish();
}
