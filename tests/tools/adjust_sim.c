/* SPDX-License-Identifier: Apache-2.0 */
#include "adjust_sim.h"

#include <math.h>
#include <string.h>

#include "radalign/misalign.h"
#include "radalign/model.h"
#include "radalign/rotation.h"

#define DEG (M_PI / 180.0)

/* θz, θy, θx of R = Rz·Ry·Rx */
static void euler_of(const double *r, double *t)
{
	t[1] = -asin(fmax(-1.0, fmin(1.0, r[6])));
	t[0] = atan2(r[3], r[0]);
	t[2] = atan2(r[7], r[8]);
}

static void mat3_mul(const double *a, const double *b, double *c)
{
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			c[i * 3 + j] = 0;
			for (int k = 0; k < 3; k++)
				c[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
		}
}

void adjust_sim_setup(struct adjust_sim *s, double pitch_deg, double roll_deg, double yaw_deg)
{
	memset(s, 0, sizeof *s);
	s->up[2] = 1.0, s->lidar_height_m = 1.8;
	/* the radar's frame from a level LiDAR's: yaw, then pitch (boresight down:
	 * a rotation of the sensor about +y by +pitch), then roll; the points
	 * transform with its transpose */
	struct ra_rot m;
	ra_rot_build(yaw_deg * DEG, pitch_deg * DEG, roll_deg * DEG, &m);
	double rt[9];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			rt[i * 3 + j] = m.r[j * 3 + i];
	double t[3], at[3] = {2.2, 0.0, -1.3}, p[3];
	euler_of(rt, t);
	s->checked[RA_TZ] = t[0], s->checked[RA_TY] = t[1], s->checked[RA_TX] = t[2];
	ra_mat3_apply(rt, at, p);
	for (int k = 0; k < 3; k++)
		s->checked[RA_PX + k] = -p[k];
	memcpy(s->now, s->checked, sizeof s->now);
	s->c0 = 18.5, s->c2 = -3.0 / 36.0, s->c_phi = s->c4 = 0;
	s->rcs_sd = 0.7, s->az_sd = 0.5 * DEG, s->az_step = 2.0 * DEG;
	s->rate_hz = 15.0;
}

void adjust_sim_ref(const struct adjust_sim *s, double pitch_sigma_deg, struct ra_adjust_ref *ref)
{
	memset(ref, 0, sizeof *ref);
	memcpy(ref->calib, s->checked, sizeof ref->calib);
	ref->c0 = s->c0, ref->c2 = s->c2, ref->c_phi = s->c_phi, ref->c4 = s->c4;
	memcpy(ref->up, s->up, sizeof ref->up);
	ref->lidar_height_m = s->lidar_height_m;
	struct ra_misalign mm;
	ra_misalign_compute(s->up, NULL, s->checked, NULL, &mm);
	ref->pitch_deg = mm.pitch_rad / DEG;
	ref->pitch_sigma_deg = pitch_sigma_deg;
}

void adjust_sim_turn(struct adjust_sim *s, double dpitch_deg, double dyaw_deg)
{
	/* the sensor turned in its own frame: x_new = Dᵀ·x_old with D the
	 * sensor's rotation (about its z by dyaw, then its y by dpitch) */
	struct ra_rot d, r;
	ra_rot_build(dyaw_deg * DEG, dpitch_deg * DEG, 0, &d);
	ra_rot_build(s->now[RA_TZ], s->now[RA_TY], s->now[RA_TX], &r);
	double dt[9], rn[9], p[3], t[3];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			dt[i * 3 + j] = d.r[j * 3 + i];
	mat3_mul(dt, r.r, rn);
	ra_mat3_apply(dt, s->now + RA_PX, p);
	euler_of(rn, t);
	s->now[RA_TZ] = t[0], s->now[RA_TY] = t[1], s->now[RA_TX] = t[2];
	memcpy(s->now + RA_PX, p, sizeof p);
}

double adjust_sim_pitch(const struct adjust_sim *s)
{
	struct ra_misalign mm;
	ra_misalign_compute(s->up, NULL, s->now, NULL, &mm);
	return mm.pitch_rad / DEG;
}

static double boresight_azimuth(const double *calib)
{
	struct ra_rot r;
	ra_rot_build(calib[RA_TZ], calib[RA_TY], calib[RA_TX], &r);
	/* the radar's x axis in the LiDAR frame: the first row of R */
	return atan2(r.r[1], r.r[0]);
}

double adjust_sim_yaw_change(const struct adjust_sim *s)
{
	return remainder(boresight_azimuth(s->now) - boresight_azimuth(s->checked), 2 * M_PI) / DEG;
}

void adjust_sim_feed(struct adjust_sim *s, struct ra_adjust *a, double seconds, struct ra_rng *rng)
{
	for (double end = s->t + seconds; s->t < end; s->t += 1.0 / s->rate_hz) {
		double xr[3];
		ra_transform_point(s->now, s->x, xr);
		double az = atan2(xr[1], xr[0]) + s->az_sd * ra_rng_normal(rng);
		if (s->az_step > 0)
			az = s->az_step * round(az / s->az_step);
		double el = ra_elevation_deg(xr);
		double q = el / 10.0, phi = az / DEG;
		double rcs = s->c0 + s->c2 * el * el + s->c4 * q * q * q * q + s->c_phi * phi * phi +
			     s->rcs_sd * ra_rng_normal(rng);
		double lx[3];
		for (int k = 0; k < 3; k++)
			lx[k] = s->x[k] + 0.002 * ra_rng_normal(rng); /* the LiDAR's fix */
		ra_adjust_pair(a, s->t, lx, az, rcs);
	}
}
