/* SPDX-License-Identifier: Apache-2.0 */
/* The radar model: the reflector with range/azimuth noise and the RCS
 * pattern c2·ψ² + c0 (so it fades out beyond the vertical field of view),
 * the stand at close range when configured, multipath ghosts, clutter from
 * walls, objects and people, range bias and dropped cycles. The antenna
 * pattern applies to every return alike; a return weaker than the
 * detection threshold is not reported. */
#include "sim/sim_sensors.h"
#include "sim/sim_physics.h"
#include "radalign/core.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/units.h"

int ra_sim_radar_init(struct ra_sim_radar *r, const struct ra_scenario *s, char *err, size_t len)
{
	memset(r, 0, sizeof *r);
	r->s = s;
	struct ra_radar_layout l; /* copied by the codec */
	char why[400];
	if (ra_layout_load(s->radar_layout, &l, why, sizeof why)) {
		snprintf(err, len, "radar.layout: %s", why);
		return -1;
	}
	if (ra_radar_codec_init(&r->codec, &l, 0, err, len))
		return -1;
	struct ra_pose m;
	ra_mount_pose(&s->radar_mount, &m);
	ra_pose_inverse(&m, &r->radar_from_vehicle);
	ra_mount_pose(&s->lidar_mount, &m);
	ra_pose_inverse(&m, &r->lidar_from_vehicle);
	ra_rng_seed(&r->rng, s->seed * 2654435761u + 17);
	ra_sim_doppler_init(r);
	return 0;
}

struct ret {
	double xr[3], rcs, rr;
	bool target;
};

/* A return from radar-frame point xr with its own RCS before the antenna
 * pattern; false when too weak or outside the horizontal field of view. */
static bool observe(struct ra_sim_radar *r, const double *xr, double rcs_own, double range_rate, struct ret *out)
{
	const struct ra_scenario *s = r->s;
	double rng = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]);
	double az = atan2(xr[1], xr[0]), el = atan2(xr[2], hypot(xr[0], xr[1])) / RA_DEG;
	if (rng < 0.3 || rng > 48.0 || fabs(az) > 75 * RA_DEG)
		return false;
	double rcs = rcs_own + ra_sim_antenna_db(s, az, el) + s->rcs_sigma_db * ra_rng_normal(&r->rng);
	if (rcs < s->detect_threshold_dbsm || ra_rng_uniform(&r->rng) > s->detect_probability)
		return false;
	memcpy(out->xr, xr, sizeof out->xr);
	out->rcs = rcs;
	out->rr = range_rate;
	out->target = false;
	return true;
}

void ra_sim_to_radar(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *xw, double *xr)
{
	struct ra_pose wv, rw;
	ra_pose_inverse(&st->vehicle, &wv);
	ra_pose_compose(&r->radar_from_vehicle, &wv, &rw);
	ra_pose_apply(&rw, xw, xr);
}

unsigned ra_sim_poisson(struct ra_rng *g, double mean)
{
	double l = exp(-mean), p = 1.0;
	unsigned k = 0;
	do {
		k++;
		p *= ra_rng_uniform(g);
	} while (p > l && k < 200);
	return k - 1;
}

/* Clamp a value into what its signal can carry (a radar saturates too). */
static double clamp_signal(const struct ra_radar_layout *l, int f, double v)
{
	const struct ra_can_signal *sg = ra_radar_layout_field(l, f);
	if (!sg->len)
		return v;
	double scale = f == RA_F_AZIMUTH ? l->azimuth_scale : 1.0;
	double lo = sg->is_signed ? -ldexp(1.0, sg->len - 1) : 0.0;
	double hi = sg->is_signed ? ldexp(1.0, sg->len - 1) - 1.0 : ldexp(1.0, sg->len) - 1.0;
	double a = (lo * sg->factor + sg->offset) * scale, b = (hi * sg->factor + sg->offset) * scale;
	if (a > b) {
		double t = a;
		a = b;
		b = t;
	}
	return v < a ? a : v > b ? b : v;
}

static int by_range(const void *a, const void *b)
{
	const struct ret *x = a, *y = b;
	double ra = x->xr[0] * x->xr[0] + x->xr[1] * x->xr[1] + x->xr[2] * x->xr[2];
	double rb = y->xr[0] * y->xr[0] + y->xr[1] * y->xr[1] + y->xr[2] * y->xr[2];
	return ra < rb ? -1 : ra > rb;
}

/* The target's return, its multipath ghost and the stand (where the radar
 * sees it), with the truth of the hit; the returns' count. */
static unsigned target_returns(struct ra_sim_radar *r, const struct ra_sim_state *st, const struct ra_sim_scene *sc,
			       struct ra_sim_target_hit *hit, struct ret *rets)
{
	const struct ra_scenario *s = r->s;
	unsigned n = 0;
	double xr[3];
	ra_sim_to_radar(r, st, st->target_pos, xr);
	hit->present = true;
	memcpy(hit->reflector_radar, xr, sizeof xr);
	struct ra_pose wv, lw;
	ra_pose_inverse(&st->vehicle, &wv);
	ra_pose_compose(&r->lidar_from_vehicle, &wv, &lw);
	ra_pose_apply(&lw, st->target_pos, hit->reflector_lidar);
	hit->range_m = sqrt(xr[0] * xr[0] + xr[1] * xr[1] + xr[2] * xr[2]);
	hit->azimuth_rad = atan2(xr[1], xr[0]);
	hit->elevation_deg = atan2(xr[2], hypot(xr[0], xr[1])) / RA_DEG;
	hit->rcs_expected_dbsm = s->rcs_c2 * hit->elevation_deg * hit->elevation_deg + s->rcs_c0_dbsm;
	if (observe(r, xr, s->rcs_c0_dbsm + ra_sim_target_db(r, st, xr), 0.0, &rets[n])) {
		rets[n].target = true;
		n++;
	}
	/* a multipath ghost: same direction, twice the range, much weaker */
	if (ra_rng_uniform(&r->rng) < s->ghost_probability) {
		double g[3] = {2 * xr[0], 2 * xr[1], 2 * xr[2]};
		if (observe(r, g, s->rcs_c0_dbsm - 12.0, 0.0, &rets[n]))
			n++;
	}
	/* the stand, where the radar can see it (Delphi) */
	if (s->stand_visible && hit->range_m < s->stand_visible_range_m) {
		double p[3] = {sc->stand_base[0], sc->stand_base[1], sc->stand_base[2] + 0.3}, pr[3];
		ra_sim_to_radar(r, st, p, pr);
		if (observe(r, pr, s->target.stand_rcs_dbsm + 12.0, 0.0, &rets[n]))
			n++;
	}
	return n;
}

/* Clutter on the walls and objects, the people walking, and the drive's
 * Doppler world after the n returns so far (at most 60): the new count. */
static unsigned world_returns(struct ra_sim_radar *r, double t, const struct ra_sim_state *st,
			      const struct ra_sim_scene *sc, struct ret *rets, unsigned n)
{
	const struct ra_scenario *s = r->s;
	unsigned k = s->n_boxes ? ra_sim_poisson(&r->rng, s->clutter_per_cycle) : 0;
	for (unsigned i = 0; i < k && n < 60; i++) {
		const struct ra_sim_box *b = &s->box[ra_rng_below(&r->rng, s->n_boxes)];
		double u[3], p[3], cz = cos(b->yaw_deg * RA_DEG), sz = sin(b->yaw_deg * RA_DEG), pr[3];
		for (int a = 0; a < 3; a++)
			u[a] = (ra_rng_uniform(&r->rng) - 0.5) * b->size[a];
		p[0] = b->center[0] + cz * u[0] - sz * u[1];
		p[1] = b->center[1] + sz * u[0] + cz * u[1];
		p[2] = b->center[2] + u[2];
		ra_sim_to_radar(r, st, p, pr);
		if (observe(r, pr, b->rcs_dbsm + 3.0 * ra_rng_normal(&r->rng), ra_sim_doppler_ego(r, t, st, p), &rets[n]))
			n++;
	}
	for (unsigned i = 0; i < s->n_people && n < 60; i++) {
		double p[3] = {sc->people[i][0], sc->people[i][1], ra_sim_ground_z(s, sc->people[i][0], sc->people[i][1]) + 1.0};
		double q[2], pr[3], qr[3];
		ra_sim_person_at(&s->person[i], t + 0.05, q);
		double p2[3] = {q[0], q[1], p[2]};
		ra_sim_to_radar(r, st, p, pr);
		ra_sim_to_radar(r, st, p2, qr);
		double r1 = sqrt(pr[0] * pr[0] + pr[1] * pr[1] + pr[2] * pr[2]);
		double r2 = sqrt(qr[0] * qr[0] + qr[1] * qr[1] + qr[2] * qr[2]);
		if (observe(r, pr, 2.0, (r2 - r1) / 0.05 + ra_sim_doppler_ego(r, t, st, p), &rets[n]))
			n++;
	}
	struct ra_sim_dop_return dop[RA_SIM_DOP_MAX]; /* the drive's Doppler world (sim_doppler.c) */
	unsigned nd = ra_sim_doppler_returns(r, t, st, dop, RA_SIM_DOP_MAX);
	for (unsigned i = 0; i < nd && n < 60; i++)
		if (observe(r, dop[i].xr, dop[i].rcs_own_dbsm, dop[i].range_rate, &rets[n]))
			n++;
	return n;
}

/* The returns, nearest first, as the radar reports them: noise, the
 * layout's slots and signal ranges. */
static void report_returns(struct ra_sim_radar *r, struct ret *rets, unsigned n, struct ra_radar_cycle *c,
			   struct ra_sim_target_hit *hit)
{
	const struct ra_scenario *s = r->s;
	qsort(rets, n, sizeof rets[0], by_range);
	const struct ra_radar_layout *l = &r->codec.lay;
	unsigned slots = l->count_mode == RA_COUNT_FIXED ? l->det.id_last - l->det.id_first + 1 : RA_RADAR_MAX_DET;
	for (unsigned i = 0; i < n && c->n < slots; i++) {
		struct ra_detection *d = &c->det[c->n];
		const double *x = rets[i].xr;
		double rng = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
		memset(d, 0, sizeof *d);
		d->key = c->n;
		d->v[RA_F_RANGE] = rng + s->range_bias_m + s->range_sigma_m * ra_rng_normal(&r->rng);
		d->v[RA_F_AZIMUTH] = ra_sim_azimuth_reported(s, atan2(x[1], x[0])) + s->azimuth_sigma_deg * RA_DEG * ra_rng_normal(&r->rng);
		d->v[RA_F_RCS] = rets[i].rcs;
		d->v[RA_F_RANGE_RATE] = rets[i].rr;
		d->v[RA_F_STATUS] = 1;
		d->v[RA_F_QUALITY] = 1;
		d->has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RCS) | (1u << RA_F_RANGE_RATE) |
			 (1u << RA_F_STATUS) | (1u << RA_F_QUALITY);
		if (s->doppler.enabled) /* a Cartesian layout's velocity (ARS408): the radial one */
			ra_sim_doppler_cartesian(d);
		for (int f = 0; f < RA_NFIELDS; f++)
			if (d->has & (1u << f))
				d->v[f] = clamp_signal(l, f, d->v[f]);
		if (rets[i].target) {
			hit->detected = true;
			hit->key = d->key;
			hit->rcs_dbsm = rets[i].rcs;
		}
		c->n++;
	}
}

int ra_sim_radar_cycle(struct ra_sim_radar *r, double t, const struct ra_sim_state *st,
		       const struct ra_sim_scene *sc, struct ra_radar_cycle *c, struct ra_sim_target_hit *hit)
{
	struct ret rets[64];
	unsigned n = 0;
	memset(hit, 0, sizeof *hit);
	memset(c, 0, offsetof(struct ra_radar_cycle, det));
	c->counter = r->counter++;
	/* the order of the random draws is the session's bytes: target, world,
	 * the cycle's drop, then the noise of what is reported */
	if (sc->target_present)
		n = target_returns(r, st, sc, hit, rets);
	n = world_returns(r, t, st, sc, rets, n);
	if (ra_rng_uniform(&r->rng) < r->s->cycle_drop_probability)
		return 1;
	report_returns(r, rets, n, c, hit);
	return 0;
}
