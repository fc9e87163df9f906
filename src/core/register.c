/* SPDX-License-Identifier: Apache-2.0 */
/* Registration: pairing, gating and rest groups (see register.h). */
#include "radalign/register.h"
#include "radalign/model.h"
#include "radalign/linalg.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/units.h"

static const char *const pair_names[RA_NPAIR_REJECT] = {"no_fix_in_window", "target_not_found", "none_in_gate",
							"two_in_gate", "outside_azimuth", "below_rcs_threshold"};

const char *ra_reg_pair_reject_name(enum ra_reg_pair_reject r)
{
	return (unsigned)r < RA_NPAIR_REJECT ? pair_names[r] : "?";
}

const char *ra_reg_group_status_name(enum ra_reg_group_status s)
{
	switch (s) {
	case RA_GROUP_ACCEPTED: return "accepted";
	case RA_GROUP_MOVING: return "moving";
	case RA_GROUP_TOO_FEW_PAIRS: return "too_few_pairs";
	case RA_GROUP_SPREAD: return "spread";
	}
	return "?";
}

void ra_reg_opts_default(struct ra_reg_opts *o)
{
	memset(o, 0, sizeof *o);
	o->gate_m = 0.5;
	o->window_s = 0.06;
	o->azimuth_max_rad = 45.0 * RA_DEG;
	o->rcs_min_dbsm = -INFINITY;
	o->still_m = 0.03;
	o->lost_s = 0.5;
	o->min_fixes = 5;
	o->min_pairs = 8;
	o->max_range_sd_m = 0.15;
	o->max_azimuth_sd_rad = 2.0 * RA_DEG;
	o->max_rcs_sd_db = 3.0;
	o->rcs_floor_mode = RA_RCS_FLOOR_AUTO;
	o->rcs_floor_dbsm = NAN;
}

int ra_reg_init(struct ra_registrar *r, const struct ra_reg_opts *o, struct ra_corr *out, size_t cap,
		struct ra_reg_group *groups, size_t gcap)
{
	if (!r || !o || (cap && !out) || (gcap && !groups))
		return -EINVAL;
	memset(r, 0, sizeof *r);
	r->o = *o;
	ra_rot_build(o->init[RA_TZ], o->init[RA_TY], o->init[RA_TX], &r->rot);
	r->out = out;
	r->cap_out = cap;
	r->groups = groups;
	r->cap_groups = gcap;
	r->rcs_min_seen = INFINITY;
	return 0;
}

void ra_reg_set_init(struct ra_registrar *r, const double *calib)
{
	memcpy(r->o.init, calib, sizeof r->o.init);
	ra_rot_build(calib[RA_TZ], calib[RA_TY], calib[RA_TX], &r->rot);
}

static double dist3(const double *a, const double *b)
{
	return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Covariance of the group's mean position. The fixes of one rest are not
 * independent: the target, the scan lines on it (LiDAR) and the rendered
 * pattern (camera) are the same each time, so part of the error is common to
 * every fix. Model each fix as x_i = x + b + w_i with b common (cov B) and w_i
 * independent (cov W); the finder's covariance claims B + W per fix (mean C),
 * the scatter of the fixes about their mean estimates W (S). Then
 * cov(mean) = B + W/n with B = (C − S)₊ (its negative part dropped) and W = S.
 * Measured on the simulated sessions (test_camera_register, seed 6): the
 * camera's per-frame covariance is ~3× the frames' scatter and the group means
 * are off by about the per-frame σ (8 mm RMS), so dividing by n would claim a
 * σ √n ≈ 2.6× too small; the LiDAR's scatter exceeds its per-revolution covariance,
 * which then gives S/n, the mean of independent fixes. One fix: C. */
static void mean_cov(const struct ra_registrar *r, struct ra_reg_group *g)
{
	double n = g->fixes, *out = g->position_cov;
	memset(out, 0, sizeof g->position_cov);
	if (!(n > 0))
		return;
	double S[9] = {0}, D[9], ev[3], V[9];
	for (int k = 0; k < 9; k++)
		if (n > 1)
			S[k] = (r->sum_xx[k] - n * g->position[k / 3] * g->position[k % 3]) / (n - 1);
	for (int k = 0; k < 9; k++)
		D[k] = r->sum_cov[k] / n - S[k];
	/* B = (C − S)₊: the eigen-decomposition with the negative eigenvalues at 0 */
	if (ra_la_sym_eigen(D, 3, ev, V) == 0) {
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++)
				for (int j = 0; j < 3; j++)
					out[a * 3 + b] += fmax(ev[j], 0.0) * V[a * 3 + j] * V[b * 3 + j];
	}
	/* (Jacobi does not converge: only the scatter's part, as for independent fixes) */
	for (int k = 0; k < 9; k++)
		out[k] += S[k] / n;
	/* exactly symmetric, as the estimator's whitening assumes */
	for (int a = 0; a < 3; a++)
		for (int b = a + 1; b < 3; b++)
			out[a * 3 + b] = out[b * 3 + a] = 0.5 * (out[a * 3 + b] + out[b * 3 + a]);
}

/* Mean square of what a quantiser of step q adds to the mean of many
 * readings with Gaussian noise σ: that error is a periodic function of where
 * the true value falls between two steps, the same for every reading of a
 * rest, so it does not average out. Over a uniform position its mean square
 * is (q²/2π²) Σ_k exp(−4π²k²σ²/q²)/k²: q²/12 at σ = 0, 2 % of that at
 * σ = q/2 (the Fourier series of the quantiser, as in Widrow and Kollár's
 * "Quantization Noise", ch. 5). */
static double quantised_mean_ms(double q, double sigma)
{
	if (!(q > 0))
		return 0.0;
	double a = 4.0 * M_PI * M_PI * sigma * sigma / (q * q), sum = 0.0;
	for (int k = 1; k <= 200; k++) {
		double t = exp(-a * k * k) / ((double)k * k);
		sum += t;
		if (t < 1e-9 * sum)
			break;
	}
	return q * q / (2.0 * M_PI * M_PI) * sum;
}

double ra_reg_mean_var_sigma(double sd, double n, double q, double floor_var, double sigma)
{
	return fmax(sd * sd, floor_var) / n + quantised_mean_ms(q, sigma);
}

/* (register.h) σ comes from the sd by Sheppard's correction (s² − q²/12),
 * which under-states it when the noise is small against the step and so
 * over-states the common part, the safe side. One rest cannot do better;
 * ra_reg_finish restates the registrar's rests with a σ pooled over them. */
double ra_reg_mean_var(double sd, double n, double q, double floor_var)
{
	double sigma2 = fmax(sd * sd - q * q / 12.0, 0.0);
	return ra_reg_mean_var_sigma(sd, n, q, floor_var, sqrt(sigma2));
}

/* The steps of a rest's range (q[0], m) and azimuth (q[1], rad): a
 * Cartesian layout's x/y step, seen at the rest's range, or the layout's. */
static void group_steps(const struct ra_reg_opts *o, const struct ra_reg_group *g, double q[2])
{
	q[0] = o->range_step_m, q[1] = o->azimuth_step_rad;
	if (o->xy_step_m > 0 && g->range_mean > 0) {
		q[0] = o->xy_step_m;
		q[1] = o->xy_step_m / g->range_mean;
	}
}

/* the least variance of one reading: range (m²), azimuth (rad²), RCS (dB²) */
static const double floor_vars[3] = {1e-4, 1e-5, 1e-2};

/* The variances of an accepted rest's radar means (rad² for the azimuth),
 * each rest by itself (ra_reg_mean_var): what a rest states until the
 * registrar is finished. */
static void mean_vars(const struct ra_reg_opts *o, const struct ra_reg_group *g, struct ra_corr *c)
{
	double n = g->pairs, q[2];
	group_steps(o, g, q);
	c->range_var = ra_reg_mean_var(g->range_sd, n, q[0], floor_vars[0]);
	c->azimuth_var = ra_reg_mean_var(g->azimuth_sd, n, q[1], floor_vars[1]);
	c->rcs_var = ra_reg_mean_var(g->rcs_sd, n, o->rcs_step_db, floor_vars[2]);
}

/* A rest the noise is pooled over: accepted, with a correspondence and a spread. */
static bool pools(const struct ra_registrar *r, const struct ra_reg_group *g)
{
	return g->status == RA_GROUP_ACCEPTED && g->corr_index >= 0 && (size_t)g->corr_index < r->n_out &&
	       g->pairs >= 2;
}

/* Σ (n−1)·(σ² + q²/12 − qms(q, σ) − s²) over the pooled rests, of range
 * (k 0) or azimuth (k 1): what the readings' variance should be with noise
 * σ, averaged over where the truth falls between two steps, less what it is. */
static double pool_gap(const struct ra_registrar *r, int k, double sigma)
{
	double gap = 0.0;
	for (size_t i = 0; i < r->n_groups; i++) {
		const struct ra_reg_group *g = &r->groups[i];
		if (!pools(r, g))
			continue;
		double q[2], sd = k ? g->azimuth_sd : g->range_sd;
		group_steps(&r->o, g, q);
		gap += (g->pairs - 1.0) * (sigma * sigma + q[k] * q[k] / 12.0 - quantised_mean_ms(q[k], sigma) - sd * sd);
	}
	return gap;
}

/* The noise σ of range (k 0) or azimuth (k 1), pooled over the rests.
 * A quantised reading's variance depends on where the truth falls between
 * two steps: at σ = q/4 it is 0.05·q² with the truth on a step and 0.25·q²
 * half-way, while its mean over that place is σ² + q²/12 − qms(q, σ) (the
 * quantiser's error is uncorrelated with the noise when the place is
 * uniform; its part common to a rest's readings, qms, is not in their
 * variance). So one rest's s² tells where its truth falls more than it
 * tells σ, and qms(q, σ) falls steeply with σ (by e^(−19.7·Δσ/q) at
 * q/4): from one rest's Sheppard σ it is q²/12 for a rest whose truth is
 * on a step, where its error is nil, and nearly 0 half-way, where it is
 * also nil, and over-states its mean over the rests 3- to 5-fold (the
 * SRR208: 0.05 m noise on 0.2 m steps, 0.5° on 2°). The rests share the radar's
 * noise; their s² averaged over them is that mean (weighted by n − 1, as
 * each s² is unbiased), which this solves for σ: the gap rises with σ
 * (qms falls), from ≤ 0 at 0 to ≥ 0 at the pooled sd. */
static double pooled_sigma(const struct ra_registrar *r, int k)
{
	double num = 0.0, den = 0.0;
	for (size_t i = 0; i < r->n_groups; i++) {
		const struct ra_reg_group *g = &r->groups[i];
		double sd = k ? g->azimuth_sd : g->range_sd;
		if (pools(r, g))
			num += (g->pairs - 1.0) * sd * sd, den += g->pairs - 1.0;
	}
	double lo = 0.0, hi = den > 0 ? sqrt(num / den) : 0.0;
	for (int it = 0; it < 60 && hi - lo > 1e-9 * hi; it++) {
		double mid = 0.5 * (lo + hi);
		if (pool_gap(r, k, mid) < 0)
			lo = mid;
		else
			hi = mid;
	}
	return 0.5 * (lo + hi);
}

/* With the session's rests all in: each rest's range and azimuth variance
 * again, its own readings' variance over n (the noise averages out) and the
 * quantiser's common part from the pooled σ, so that the variances stated
 * are the mean square errors of the rests about the truth (test_register,
 * σ = q/4: mean error² over mean variance 0.81 and 0.92; each rest by
 * itself 0.17 and 0.18, and 0.2–0.6 over σ/q 0.1–0.3 in a Monte Carlo).
 * Fewer than MIN_POOLED rests keep their own (the safe side). Bounded: two
 * bisections of ≤ 60 passes over the stored groups, a few terms of qms
 * each (~25 ms at RA_CORE_MAX_CORR rests), once, when sealed. */
#define MIN_POOLED 3
static void restate_vars(struct ra_registrar *r)
{
	unsigned n = 0;
	for (size_t i = 0; i < r->n_groups; i++)
		n += pools(r, &r->groups[i]);
	r->noise.pooled = n;
	r->noise.range_sigma_m = r->noise.azimuth_sigma_rad = NAN;
	/* A Cartesian layout quantises x and y, each dithered by a mix of the
	 * range and the azimuth noise that changes with the rest's place (at
	 * 2 m the azimuth's is a third of the range's): one σ for range and
	 * one for azimuth does not hold, and restated so the ARS408's range
	 * came out 1.7× under-stated (bench_rest_var.py, 2 sessions). Its rests
	 * keep their own variances (over-stated ~3×, the safe side). */
	if (n < MIN_POOLED || r->o.xy_step_m > 0)
		return;
	r->noise.range_sigma_m = pooled_sigma(r, 0);
	r->noise.azimuth_sigma_rad = pooled_sigma(r, 1);
	for (size_t i = 0; i < r->n_groups; i++) {
		const struct ra_reg_group *g = &r->groups[i];
		if (!pools(r, g))
			continue;
		double q[2];
		group_steps(&r->o, g, q);
		struct ra_corr *c = &r->out[g->corr_index];
		c->range_var = ra_reg_mean_var_sigma(g->range_sd, g->pairs, q[0], floor_vars[0], r->noise.range_sigma_m);
		c->azimuth_var =
			ra_reg_mean_var_sigma(g->azimuth_sd, g->pairs, q[1], floor_vars[1], r->noise.azimuth_sigma_rad);
	}
}

static void close_group(struct ra_registrar *r)
{
	if (!r->open)
		return;
	r->open = false;
	struct ra_reg_group *g = &r->g;
	double n = g->pairs;
	for (int k = 0; k < 3; k++)
		g->position[k] = g->fixes ? r->sum_x[k] / g->fixes : NAN;
	mean_cov(r, g);
	g->corr_index = -1;
	if (n > 0) {
		g->range_mean = r->s_r / n;
		g->azimuth_mean = r->s_a / n;
		g->rcs_mean = r->s_c / n;
		g->range_sd = n > 1 ? sqrt(fmax(0, (r->s_r2 - n * g->range_mean * g->range_mean) / (n - 1))) : 0;
		g->azimuth_sd = n > 1 ? sqrt(fmax(0, (r->s_a2 - n * g->azimuth_mean * g->azimuth_mean) / (n - 1))) : 0;
		g->rcs_sd = n > 1 ? sqrt(fmax(0, (r->s_c2 - n * g->rcs_mean * g->rcs_mean) / (n - 1))) : 0;
	}
	if (g->fixes < r->o.min_fixes) {
		g->status = RA_GROUP_MOVING;
		snprintf(g->reason, sizeof g->reason, "at rest for only %u %s: the target was moving", g->fixes,
			 r->o.sensor == RA_SENSOR_CAMERA ? "frames" : "revolutions");
	} else if (g->pairs < r->o.min_pairs) {
		g->status = RA_GROUP_TOO_FEW_PAIRS;
		unsigned worst = 0;
		for (unsigned k = 1; k < RA_NPAIR_REJECT; k++)
			if (g->rejects[k] > g->rejects[worst])
				worst = k;
		snprintf(g->reason, sizeof g->reason, "%u radar pairs (at least %u needed); most cycles: %s", g->pairs,
			 r->o.min_pairs, ra_reg_pair_reject_name(worst));
	} else if (g->range_sd > r->o.max_range_sd_m || g->azimuth_sd > r->o.max_azimuth_sd_rad ||
		   g->rcs_sd > r->o.max_rcs_sd_db) {
		g->status = RA_GROUP_SPREAD;
		snprintf(g->reason, sizeof g->reason,
			 "radar spread over the threshold (range %.3f m, azimuth %.2f deg, RCS %.2f dB): obstructed?",
			 g->range_sd, g->azimuth_sd / RA_DEG, g->rcs_sd);
	} else {
		g->status = RA_GROUP_ACCEPTED;
		g->reason[0] = 0;
		if (r->n_out < r->cap_out) {
			struct ra_corr *c = &r->out[r->n_out];
			memset(c, 0, sizeof *c);
			c->range_m = g->range_mean;
			c->azimuth_rad = g->azimuth_mean;
			c->rcs_dbsm = g->rcs_mean;
			mean_vars(&r->o, g, c);
			memcpy(c->x, g->position, sizeof c->x);
			memcpy(c->x_cov, g->position_cov, sizeof c->x_cov);
			c->sensor = r->o.sensor;
			g->corr_index = (int)r->n_out++;
		}
		r->stats.accepted++;
	}
	r->stats.groups++;
	if (r->n_groups < r->cap_groups)
		r->groups[r->n_groups++] = *g;
	r->just_accepted = g->status == RA_GROUP_ACCEPTED;
}

static void open_group(struct ra_registrar *r, double t, const struct ra_lidar_target_fix *f)
{
	memset(&r->g, 0, sizeof r->g);
	r->open = true;
	r->g.t_start = r->g.t_end = t;
	memcpy(r->anchor, f->reflector, sizeof r->anchor);
	memset(r->sum_x, 0, sizeof r->sum_x);
	memset(r->sum_cov, 0, sizeof r->sum_cov);
	memset(r->sum_xx, 0, sizeof r->sum_xx);
	r->s_r = r->s_r2 = r->s_a = r->s_a2 = r->s_c = r->s_c2 = 0;
}

/* A fix saw the target up to sighting_s before or after its time (a
 * LiDAR's at its azimuth in the revolution, stamped with the revolution's
 * middle), so a cycle just outside the rest's first and last fixes (or
 * just inside them) may see the target moving while its nearest fix shows
 * it at rest: one such cycle of ~80 moves a rest's mean by 1/80 of 0.1–0.3
 * m and 1–6° (simulated SRR208 sessions, 2026-12-22) and its readings'
 * variance by 15 %. A cycle is of the rest when a fix of the rest sighted
 * the target at least sighting_s before it (the group began that long
 * before) and one at least that long after it (the last fix, of the rest);
 * resolve waits for that one. */
static bool within_rest(const struct ra_registrar *r, double t)
{
	double h = r->o.sighting_s;
	if (!(h > 0))
		return true;
	return r->g.t_start <= t - h && r->have_last && r->t_last >= t + h && r->last.status == RA_LT_FOUND &&
	       dist3(r->last.reflector, r->anchor) <= r->o.still_m;
}

/* Pair one radar cycle with a fix (found) and add it to the open group. */
static void pair(struct ra_registrar *r, const struct ra_reg_pending *p, const struct ra_lidar_target_fix *f,
		 double dt)
{
	enum ra_reg_pair_reject why;
	struct ra_reg_group *g = r->open ? &r->g : NULL;
	/* a cycle nearest to a fix that has left the rest belongs to no group */
	if (g && f->status == RA_LT_FOUND && dist3(f->reflector, r->anchor) > r->o.still_m)
		g = NULL;
	if (g && !within_rest(r, p->t))
		g = NULL;
	if (g)
		g->cycles++;
	if (f->status != RA_LT_FOUND) {
		why = RA_PAIR_TARGET_NOT_FOUND;
		goto reject;
	}
	double xr[3];
	ra_transform_point_rot(&r->rot, r->o.init, f->reflector, xr);
	double rho = hypot(xr[0], xr[1]);
	if (!(rho > 0)) {
		why = RA_PAIR_NONE_IN_GATE;
		goto reject;
	}
	/* the reflector on the radar plane, along its range circle */
	double s = sqrt(rho * rho + xr[2] * xr[2]) / rho, qx = s * xr[0], qy = s * xr[1];
	int hit = -1, count = 0;
	for (unsigned i = 0; i < p->n; i++) {
		double mx = p->r[i] * cos(p->az[i]), my = p->r[i] * sin(p->az[i]);
		if (hypot(mx - qx, my - qy) <= r->o.gate_m) {
			count++;
			hit = (int)i;
		}
	}
	if (count == 0) {
		why = RA_PAIR_NONE_IN_GATE;
		goto reject;
	}
	if (count > 1) {
		why = RA_PAIR_TWO_IN_GATE;
		goto reject;
	}
	if (fabs(p->az[hit]) > r->o.azimuth_max_rad) {
		why = RA_PAIR_OUTSIDE_AZIMUTH;
		goto reject;
	}
	if (p->rcs[hit] < r->o.rcs_min_dbsm) {
		why = RA_PAIR_WEAK;
		goto reject;
	}
	r->stats.pairs++;
	if (r->on_pair)
		r->on_pair(r->pair_ctx, p->t, f->reflector, p->r[hit], p->az[hit], p->rcs[hit]);
	r->stats.sum_offset_s += fabs(dt);
	if (fabs(dt) > r->stats.max_offset_s)
		r->stats.max_offset_s = fabs(dt);
	if (g) {
		g->pairs++;
		r->s_r += p->r[hit], r->s_r2 += (double)p->r[hit] * p->r[hit];
		r->s_a += p->az[hit], r->s_a2 += (double)p->az[hit] * p->az[hit];
		r->s_c += p->rcs[hit], r->s_c2 += (double)p->rcs[hit] * p->rcs[hit];
	}
	return;
reject:
	r->stats.rejects[why]++;
	if (g)
		g->rejects[why]++;
}

/* Resolve the pending cycles that now have a fix on both sides (or all). */
static void resolve(struct ra_registrar *r, bool all)
{
	unsigned keep = 0;
	for (unsigned i = 0; i < r->n_pend; i++) {
		const struct ra_reg_pending *p = &r->pend[i];
		if (!all && (!r->have_last || r->t_last < p->t + fmax(r->o.sighting_s, 0.0))) {
			r->pend[keep++] = *p;
			continue;
		}
		/* nearest of the fixes around it */
		const struct ra_lidar_target_fix *f = NULL;
		double best = INFINITY;
		if (r->have_last && fabs(r->t_last - p->t) < best) {
			best = fabs(r->t_last - p->t);
			f = &r->last;
		}
		if (r->have_prev && fabs(r->t_prev - p->t) < best) {
			best = fabs(r->t_prev - p->t);
			f = &r->prev;
		}
		if (!f || best > r->o.window_s) {
			r->stats.rejects[RA_PAIR_NO_FIX]++;
			if (r->open)
				r->g.rejects[RA_PAIR_NO_FIX]++;
			continue;
		}
		pair(r, p, f, best);
	}
	r->n_pend = keep;
}

void ra_reg_cycle(struct ra_registrar *r, const struct ra_radar_cycle *c)
{
	r->stats.cycles++;
	if (r->n_pend == RA_REG_PENDING) /* fixes stopped: resolve what waits */
		resolve(r, true);
	struct ra_reg_pending *p = &r->pend[r->n_pend++];
	p->t = c->t_ns / 1e9;
	p->n = 0;
	for (uint32_t i = 0; i < c->n && p->n < RA_REG_MAX_DETS; i++) {
		const struct ra_detection *d = &c->det[i];
		if (!(d->has & (1u << RA_F_RANGE)) || !(d->has & (1u << RA_F_AZIMUTH)))
			continue;
		p->r[p->n] = (float)d->v[RA_F_RANGE];
		p->az[p->n] = (float)d->v[RA_F_AZIMUTH];
		p->rcs[p->n] = (d->has & (1u << RA_F_RCS)) ? (float)d->v[RA_F_RCS] : 0.0f;
		if ((d->has & (1u << RA_F_RCS)) && d->v[RA_F_RCS] < r->rcs_min_seen)
			r->rcs_min_seen = d->v[RA_F_RCS];
		p->n++;
	}
}

void ra_reg_fix(struct ra_registrar *r, double t, const struct ra_lidar_target_fix *f)
{
	r->stats.fixes++;
	r->prev = r->last;
	r->t_prev = r->t_last;
	r->have_prev = r->have_last;
	r->last = *f;
	r->t_last = t;
	r->have_last = true;
	/* the cycles before this fix are paired within the group they belong to */
	resolve(r, false);
	if (f->status == RA_LT_FOUND) {
		r->stats.fixes_found++;
		if (r->open && (dist3(f->reflector, r->anchor) > r->o.still_m || t - r->last_found_t > r->o.lost_s))
			close_group(r);
		if (!r->open)
			open_group(r, t, f);
		r->g.fixes++;
		r->g.t_end = t;
		for (int k = 0; k < 3; k++)
			r->sum_x[k] += f->reflector[k];
		for (int k = 0; k < 9; k++) {
			r->sum_cov[k] += f->cov[k];
			r->sum_xx[k] += f->reflector[k / 3] * f->reflector[k % 3];
		}
		r->last_found_t = t;
	} else if (r->open && t - r->last_found_t > r->o.lost_s) {
		close_group(r);
	}
}

void ra_reg_finish(struct ra_registrar *r)
{
	resolve(r, true);
	close_group(r);
	restate_vars(r);
	/* what the pairing never sees: below the radar's floor, or below the
	 * configured RCS threshold */
	double floor = NAN;
	if (r->o.rcs_floor_mode == RA_RCS_FLOOR_AUTO)
		floor = r->rcs_min_seen;
	else if (r->o.rcs_floor_mode == RA_RCS_FLOOR_FIXED)
		floor = r->o.rcs_floor_dbsm;
	if (r->o.rcs_floor_mode != RA_RCS_FLOOR_OFF && isfinite(r->o.rcs_min_dbsm) &&
	    !(floor >= r->o.rcs_min_dbsm))
		floor = r->o.rcs_min_dbsm;
	if (r->o.rcs_floor_mode == RA_RCS_FLOOR_OFF) {
		memset(&r->floor, 0, sizeof r->floor);
		r->floor.floor_dbsm = r->floor.sigma_db = NAN;
		snprintf(r->floor.note, sizeof r->floor.note, "off in the configuration");
		return;
	}
	ra_rcs_floor_correct(r->out, r->n_out, r->groups, r->n_groups, floor, &r->floor);
}

bool ra_reg_take_accepted(struct ra_registrar *r)
{
	bool a = r->just_accepted;
	r->just_accepted = false;
	return a;
}
