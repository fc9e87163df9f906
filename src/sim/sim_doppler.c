/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's Doppler during the drive (sim.h's ra_sim_doppler): the radial
 * velocity the vehicle's own motion gives every return, the static world
 * over the field of view (kerbs, posts, parked cars: returns the LiDAR's
 * world does not model), a few moving objects and multipath ghosts. A
 * static point xw has range rate −u·ṙ with u the unit vector from the
 * radar to it and ṙ the radar's velocity in the world (the vehicle's
 * rotation moves the radar too, through its lever arm, and is in ṙ). Its
 * draws come from the radar's own Doppler generator, so a session with the
 * Doppler off makes exactly the draws it always did. */
#include "sim/sim_sensors.h"

#include <math.h>
#include <string.h>

#include "util/units.h"

void ra_sim_doppler_init(struct ra_sim_radar *r)
{
	ra_rng_seed(&r->dop_rng, r->s->seed * 0x9E3779B97F4A7C15ull + 0xD0);
	r->dop_t = NAN;
}

static void radar_in_world(const struct ra_scenario *s, double t, double *p, enum ra_sim_phase *ph)
{
	struct ra_sim_state st;
	ra_sim_state_at(s, t, &st);
	ra_pose_apply(&st.vehicle, s->radar_mount.pos, p);
	*ph = st.phase;
}

/* The radar's velocity in the world at t: a central difference over 2 ms
 * (one-sided at the drive's ends), cached for the cycle. */
static const double *radar_velocity(struct ra_sim_radar *r, double t)
{
	if (r->dop_t == t)
		return r->dop_v;
	const double h = 1e-3;
	double a[3], b[3];
	enum ra_sim_phase pa, pb;
	radar_in_world(r->s, t - h, a, &pa);
	radar_in_world(r->s, t + h, b, &pb);
	double dt = 2 * h;
	if (pa != RA_SIM_DRIVE) {
		radar_in_world(r->s, t, a, &pa);
		dt = h;
	} else if (pb != RA_SIM_DRIVE) {
		radar_in_world(r->s, t, b, &pb);
		dt = h;
	}
	for (int k = 0; k < 3; k++)
		r->dop_v[k] = (b[k] - a[k]) / dt;
	r->dop_t = t;
	return r->dop_v;
}

/* Range rate of a point at xw moving with vw (NULL: static), seen from the
 * radar at t, with the radar's velocity noise. */
static double range_rate(struct ra_sim_radar *r, double t, const struct ra_sim_state *st, const double *xw,
			 const double *vw)
{
	const double *vr = radar_velocity(r, t);
	double o[3], u[3], l = 0, rr = 0;
	ra_pose_apply(&st->vehicle, r->s->radar_mount.pos, o);
	for (int k = 0; k < 3; k++) {
		u[k] = xw[k] - o[k];
		l += u[k] * u[k];
	}
	l = sqrt(l);
	for (int k = 0; k < 3; k++)
		rr += u[k] / (l > 0 ? l : 1) * ((vw ? vw[k] : 0.0) - vr[k]);
	return rr + r->s->doppler.range_rate_sigma_mps * ra_rng_normal(&r->dop_rng);
}

double ra_sim_doppler_ego(struct ra_sim_radar *r, double t, const struct ra_sim_state *st, const double *xw)
{
	if (!r->s->doppler.enabled || st->phase != RA_SIM_DRIVE)
		return 0.0;
	return range_rate(r, t, st, xw, NULL);
}

/* A static point of the world in the radar's view: by default 3–45 m
 * away, ±70° about the boresight, 0.1–1.5 m above the ground (the same
 * draws as before the extent was an option). */
static void static_point(struct ra_sim_radar *r, const struct ra_sim_state *st, double *xw, double *rcs)
{
	const struct ra_scenario *s = r->s;
	const struct ra_sim_doppler *d = &s->doppler;
	struct ra_rng *g = &r->dop_rng;
	double rng = d->static_range_m[0] + (d->static_range_m[1] - d->static_range_m[0]) * ra_rng_uniform(g);
	double az = s->radar_mount.yaw_deg * RA_DEG +
		    (ra_rng_uniform(g) - (1.0 - d->static_left_share)) * 140.0 * RA_DEG;
	double v[3] = {s->radar_mount.pos[0] + rng * cos(az), s->radar_mount.pos[1] + rng * sin(az), 0.0};
	ra_pose_apply(&st->vehicle, v, xw);
	xw[2] = ra_sim_ground_z(s, xw[0], xw[1]) + d->static_height_m[0] +
		(d->static_height_m[1] - d->static_height_m[0]) * ra_rng_uniform(g);
	*rcs = 5.0 + 15.0 * ra_rng_uniform(g);
}

/* Mover i: other traffic on lanes beside the path, alternately with the
 * vehicle and against it, from the drive's start on. Its own generator
 * (seed, i) so its path is the same at every cycle. */
static void mover_at(const struct ra_scenario *s, unsigned i, double td, double *xw, double *vw)
{
	struct ra_rng g;
	ra_rng_seed(&g, s->seed * 7001u + 31u * i + 5u);
	double h = s->drive_path != RA_SIM_PATH_CIRCLE ? s->drive_heading_deg * RA_DEG : 0.0;
	double dir[2] = {cos(h), sin(h)}, side[2] = {-sin(h), cos(h)};
	double ahead = 12.0 + 10.0 * i + 6.0 * ra_rng_uniform(&g);
	double lateral = (i % 2 ? 3.5 : -3.5) * (1.0 + 0.5 * ra_rng_uniform(&g));
	double speed = s->doppler.mover_speed_mps * (0.6 + 0.8 * ra_rng_uniform(&g)) * (i % 2 ? -1.0 : 1.0);
	for (int k = 0; k < 2; k++) {
		xw[k] = dir[k] * (ahead + speed * td) + side[k] * lateral;
		vw[k] = dir[k] * speed;
	}
	xw[2] = ra_sim_ground_z(s, xw[0], xw[1]) + 0.7;
	vw[2] = 0.0;
}

unsigned ra_sim_doppler_returns(struct ra_sim_radar *r, double t, const struct ra_sim_state *st,
				struct ra_sim_dop_return *out, unsigned max)
{
	const struct ra_scenario *s = r->s;
	const struct ra_sim_doppler *d = &s->doppler;
	if (!d->enabled || st->phase != RA_SIM_DRIVE)
		return 0;
	unsigned n = 0, k = ra_sim_poisson(&r->dop_rng, d->static_per_cycle);
	for (unsigned i = 0; i < k && n < max; i++) {
		double xw[3], rcs;
		static_point(r, st, xw, &rcs);
		struct ra_sim_dop_return *o = &out[n++];
		ra_sim_to_radar(r, st, xw, o->xr);
		o->rcs_own_dbsm = rcs;
		o->range_rate = range_rate(r, t, st, xw, NULL);
		/* a multipath ghost (radar – object – vehicle – object): twice the
		 * path, so twice the range and twice the range rate, weaker */
		if (n < max && ra_rng_uniform(&r->dop_rng) < d->ghost_probability) {
			struct ra_sim_dop_return *g = &out[n++];
			for (int c = 0; c < 3; c++)
				g->xr[c] = 2 * o->xr[c];
			g->rcs_own_dbsm = rcs - 6.0;
			g->range_rate = 2 * o->range_rate;
		}
	}
	double td = t - ra_sim_pose_count(s) * (s->move_s + s->rest_s);
	for (unsigned i = 0; i < d->movers && n < max; i++) {
		double xw[3], vw[3];
		mover_at(s, i, td, xw, vw);
		struct ra_sim_dop_return *o = &out[n++];
		ra_sim_to_radar(r, st, xw, o->xr);
		o->rcs_own_dbsm = 12.0;
		o->range_rate = range_rate(r, t, st, xw, vw);
	}
	return n;
}

void ra_sim_doppler_cartesian(struct ra_detection *d)
{
	double a = d->v[RA_F_AZIMUTH], rr = d->v[RA_F_RANGE_RATE];
	d->v[RA_F_VX] = rr * cos(a);
	d->v[RA_F_VY] = rr * sin(a);
	d->has |= (1u << RA_F_VX) | (1u << RA_F_VY);
}
