/* SPDX-License-Identifier: Apache-2.0 */
/* Radar physics beyond the estimator's model (issue #21); see
 * sim_physics.h. Where each strength comes from is said at its default.
 * None of this draws from the radar's random stream: the aiming error is
 * drawn from a stream of its own per pose, so switching an effect on
 * changes the RCS alone, never the other draws of a session. */
#include "sim/sim_physics.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sim/sim_world.h"
#include "util/json_keys.h"
#include "util/units.h"

/* u where the two-way power of a uniform aperture, sinc⁴(u), is −3 dB:
 * 40·log10(sin u / u) = −3 (bisection to double precision; test_sim_physics) */
#define SINC2_U3 1.0002518043451751
/* a null of a pattern is not −∞ dB: the radar's own floor */
#define PATTERN_FLOOR_DB (-60.0)
#define C_LIGHT 299792458.0

void ra_sim_physics_default(struct ra_sim_physics *p)
{
	memset(p, 0, sizeof *p);
	/* the SRR208's horizontal field of view is 150° (the paper's Table 3,
	 * the SRR 20X data sheet): −3 dB two-way at ±75° when a gain is set */
	p->azimuth_edge_deg = 75.0;
	/* a triangular trihedral's −3 dB beam is about 40° wide (Knott,
	 * Radar Cross Section Measurements, 1993, the paper's [24]); the paper
	 * saw up to 18° off axis and calls that no significant loss */
	p->reflector_3db_deg = 20.0;
	/* a technician sets a stand by eye: a few degrees (issue #21) */
	p->aim_sigma_deg = 3.0;
	/* the SRR208 is a 24 GHz radar */
	p->frequency_ghz = 24.0;
	/* a trowelled workshop floor: about 1 mm RMS (an assumption) */
	p->floor_rms_m = 0.001;
}

/* A string key with two spellings: *flag = 1 for the second. */
static int choice(const cJSON *j, const char *key, const char *a, const char *b, int *flag, char *err, size_t len)
{
	const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
	char path[64], why[96];
	if (!v)
		return 0;
	snprintf(path, sizeof path, "physics.%s", key);
	snprintf(why, sizeof why, "expected \"%s\" or \"%s\"", a, b);
	if (!cJSON_IsString(v) || (strcmp(v->valuestring, a) && strcmp(v->valuestring, b)))
		return ra_json_bad(err, len, path, why);
	*flag = !strcmp(v->valuestring, b);
	return 0;
}

int ra_sim_physics_section(const cJSON *j, struct ra_scenario *s, char *err, size_t len)
{
	struct ra_sim_physics *p = &s->phys;
	double dir = p->directivity, mp = p->multipath;
	const struct ra_json_num k[] = {{"azimuth_gain_db", &p->azimuth_gain_db, -20, 0, 1},
					{"azimuth_edge_deg", &p->azimuth_edge_deg, 5, 90, 1},
					{"reflector_directivity", &dir, 0, 1, 1},
					{"reflector_3db_deg", &p->reflector_3db_deg, 1, 90, 1},
					{"aim_sigma_deg", &p->aim_sigma_deg, 0, 30, 1},
					{"multipath", &mp, 0, 1, 1},
					{"frequency_ghz", &p->frequency_ghz, 1, 100, 1},
					{"floor_rms_m", &p->floor_rms_m, 0, 0.05, 1},
					{"azimuth_scale_error", &p->azimuth_scale_error, -0.2, 0.2, 1}};
	static const char *const extra[] = {"elevation_pattern", "reflector_aim", "polarisation", NULL};
	int rc = ra_json_numbers(j, "physics", k, sizeof k / sizeof k[0], extra, err, len);
	int sinc = p->elevation == RA_SIM_ELEV_SINC2, radar = p->aim == RA_SIM_AIM_RADAR, vert = p->vertical_pol;
	if (rc || (rc = choice(j, "elevation_pattern", "quadratic", "sinc2", &sinc, err, len)) ||
	    (rc = choice(j, "reflector_aim", "level", "radar", &radar, err, len)) ||
	    (rc = choice(j, "polarisation", "horizontal", "vertical", &vert, err, len)))
		return rc;
	p->directivity = dir != 0;
	p->multipath = mp != 0;
	p->elevation = sinc ? RA_SIM_ELEV_SINC2 : RA_SIM_ELEV_QUADRATIC;
	p->aim = radar ? RA_SIM_AIM_RADAR : RA_SIM_AIM_LEVEL;
	p->vertical_pol = vert;
	return 0;
}

/* The elevation part of the two-way pattern, dB. The sinc² pattern (a
 * uniform aperture's, one way; sinc⁴ two way) has the quadratic's −3 dB
 * width ψ3 = √(−3/c2); it is steeper beyond and has nulls. */
static double elevation_db(const struct ra_scenario *s, double el_deg)
{
	if (s->phys.elevation == RA_SIM_ELEV_QUADRATIC || !(s->rcs_c2 < 0))
		return s->rcs_c2 * el_deg * el_deg;
	double u = SINC2_U3 * el_deg / sqrt(-3.0 / s->rcs_c2);
	double a = fabs(u) < 1e-9 ? 1.0 : fabs(sin(u) / u);
	double db = 40.0 * log10(a);
	return db > PATTERN_FLOOR_DB ? db : PATTERN_FLOOR_DB;
}

double ra_sim_antenna_db(const struct ra_scenario *s, double az_rad, double el_deg)
{
	const struct ra_sim_physics *p = &s->phys;
	if (p->azimuth_gain_db == 0.0 && p->elevation == RA_SIM_ELEV_QUADRATIC)
		return s->rcs_c2 * el_deg * el_deg; /* the model's own, bit for bit */
	double a = az_rad / RA_DEG / p->azimuth_edge_deg;
	return elevation_db(s, el_deg) + p->azimuth_gain_db * a * a;
}

double ra_sim_azimuth_reported(const struct ra_scenario *s, double az_rad)
{
	return az_rad * (1.0 + s->phys.azimuth_scale_error);
}

static void radar_in_world(const struct ra_sim_radar *r, const struct ra_sim_state *st, double *pos)
{
	struct ra_pose vr, wr;
	ra_pose_inverse(&r->radar_from_vehicle, &vr);
	ra_pose_compose(&st->vehicle, &vr, &wr);
	memcpy(pos, wr.t, sizeof wr.t);
}

/* The pose's aiming error (rad), azimuth and tilt: a stream of its own,
 * the same for every cycle of the pose. */
static void aim_error(const struct ra_scenario *s, int pose, double *e_az, double *e_el)
{
	struct ra_rng g;
	ra_rng_seed(&g, s->seed * 0x9E3779B97F4A7C15ull + (uint64_t)(pose + 1) * 0xBF58476D1CE4E5B9ull + 21);
	*e_az = s->phys.aim_sigma_deg * RA_DEG * ra_rng_normal(&g);
	*e_el = s->phys.aim_sigma_deg * RA_DEG * ra_rng_normal(&g);
}

double ra_sim_reflector_off_axis_deg(const struct ra_sim_radar *r, const struct ra_sim_state *st)
{
	const struct ra_scenario *s = r->s;
	double R[3], u[3], e_az, e_el;
	radar_in_world(r, st, R);
	for (int k = 0; k < 3; k++)
		u[k] = R[k] - st->target_pos[k];
	double d = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
	if (!(d > 0))
		return 0.0;
	aim_error(s, st->pose_index, &e_az, &e_el);
	/* the axis: level and turned to the radar in azimuth (how the target
	 * stands, sim_world.c), or aimed at the radar itself; then the error */
	double el0 = s->phys.aim == RA_SIM_AIM_RADAR ? asin(u[2] / d) : 0.0;
	double yaw = st->target_yaw + e_az, el = el0 + e_el;
	double a[3] = {cos(el) * cos(yaw), cos(el) * sin(yaw), sin(el)};
	double c = (a[0] * u[0] + a[1] * u[1] + a[2] * u[2]) / d;
	return acos(c > 1 ? 1 : c < -1 ? -1 : c) / RA_DEG;
}

/* Concrete's complex permittivity, ITU-R P.2040-1 Table 3 (1–100 GHz):
 * ε' = 5.31, σ = 0.0326·f^0.8095 S/m (f in GHz), ε'' = 17.98·σ/f. At 24
 * GHz ε = 5.31 − 0.32j, at 77 GHz 5.31 − 0.26j. */
double complex ra_sim_concrete_gamma(double alpha, double f_ghz, bool vertical_pol)
{
	double sigma = 0.0326 * pow(f_ghz, 0.8095);
	double complex eps = 5.31 - I * (17.98 * sigma / f_ghz);
	double sn = sin(alpha), cs = cos(alpha);
	double complex root = csqrt(eps - cs * cs);
	/* Fresnel at grazing angle α: horizontal (E parallel to the floor) and
	 * vertical polarisation */
	if (vertical_pol)
		return (eps * sn - root) / (eps * sn + root);
	return (sn - root) / (sn + root);
}

/* The trihedral's bistatic amplitude at angle beta between its incoming
 * and outgoing rays, relative to its monostatic return: the aperture
 * (edge l) as a uniform one, |sinc(π·l·sin β / λ)|. A retroreflector sends
 * back along the ray it came on, so the paths "out direct, back by the
 * floor" are much weaker than "direct both ways" and "floor both ways". */
static double bistatic_amplitude(double edge_m, double lambda, double beta)
{
	double u = M_PI * edge_m * sin(beta) / lambda;
	return fabs(u) < 1e-9 ? 1.0 : fabs(sin(u) / u);
}

/* Direction of world point w in the radar frame: azimuth (rad), elevation (deg). */
static void radar_direction(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *w, double *az,
			    double *el)
{
	struct ra_pose wv, rw;
	double x[3];
	ra_pose_inverse(&st->vehicle, &wv);
	ra_pose_compose(&r->radar_from_vehicle, &wv, &rw);
	ra_pose_apply(&rw, w, x);
	*az = atan2(x[1], x[0]);
	*el = atan2(x[2], hypot(x[0], x[1])) / RA_DEG;
}

/* The two-ray model: the floor (the horizontal plane under the target) as
 * a mirror, each path with the antenna's gain in its direction, the
 * Fresnel coefficient (times Ament's roughness loss) and its length. The
 * field back at the radar relative to the direct path both ways:
 * F = 1 + 2·ρ·b·e^(−jkΔ) + ρ²·e^(−2jkΔ), ρ = Γ·(g_i/g_d)·(d_d/d_i), b the
 * trihedral's bistatic amplitude; the RCS changes by 20·log10|F|. */
double ra_sim_multipath_db(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *xr)
{
	const struct ra_scenario *s = r->s;
	double R[3], img[3], azd, eld, azi, eli;
	radar_in_world(r, st, R);
	const double *T = st->target_pos;
	double g = ra_sim_ground_z(s, T[0], T[1]);
	img[0] = T[0], img[1] = T[1], img[2] = 2 * g - T[2];
	double dd = sqrt((T[0] - R[0]) * (T[0] - R[0]) + (T[1] - R[1]) * (T[1] - R[1]) + (T[2] - R[2]) * (T[2] - R[2]));
	double di = sqrt((img[0] - R[0]) * (img[0] - R[0]) + (img[1] - R[1]) * (img[1] - R[1]) +
			 (img[2] - R[2]) * (img[2] - R[2]));
	double hsum = (T[2] - g) + (R[2] - g);
	if (!(dd > 0) || !(hsum > 0))
		return 0.0;
	double alpha = asin(hsum / di), lambda = C_LIGHT / (s->phys.frequency_ghz * 1e9);
	double rough = 2 * M_PI * s->phys.floor_rms_m * sin(alpha) / lambda;
	double complex gam = ra_sim_concrete_gamma(alpha, s->phys.frequency_ghz, s->phys.vertical_pol) *
			     exp(-2.0 * rough * rough);
	azd = atan2(xr[1], xr[0]);
	eld = atan2(xr[2], hypot(xr[0], xr[1])) / RA_DEG;
	radar_direction(r, st, img, &azi, &eli);
	/* one way: half the two-way gain in dB, an amplitude is dB/20 */
	double gi = pow(10.0, (ra_sim_antenna_db(s, azi, eli) - ra_sim_antenna_db(s, azd, eld)) / 40.0);
	double complex rho = gam * gi * (dd / di);
	/* the angle at the target between the direct ray and the floor's */
	double cb = ((R[0] - T[0]) * (R[0] - img[0]) + (R[1] - T[1]) * (R[1] - img[1]) +
		     (R[2] - T[2]) * (R[2] - img[2])) / (dd * di);
	double beta = acos(cb > 1 ? 1 : cb < -1 ? -1 : cb);
	double b = bistatic_amplitude(s->target.reflector_edge_m, lambda, beta);
	double k = 2 * M_PI / lambda, delta = di - dd;
	double complex F = 1.0 + 2.0 * rho * b * cexp(-I * k * delta) + rho * rho * cexp(-2.0 * I * k * delta);
	double db = 20.0 * log10(cabs(F));
	return db > PATTERN_FLOOR_DB ? db : PATTERN_FLOOR_DB;
}

double ra_sim_target_db(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *xr)
{
	const struct ra_sim_physics *p = &r->s->phys;
	double db = 0.0;
	if (p->directivity && st->pose_index >= 0) {
		/* quadratic in dB, as radar engineers fit a main lobe */
		double a = ra_sim_reflector_off_axis_deg(r, st) / p->reflector_3db_deg;
		db += -3.0 * a * a;
	}
	if (p->multipath)
		db += ra_sim_multipath_db(r, st, xr);
	return db;
}
