/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw against the thrust line over the drive (radalign/yaw.h). */
#include "radalign/yaw.h"
#include "radalign/core.h"
#include "radalign/radar_layout.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/units.h"

#define MIN_DETECTIONS 100
#define STRETCH_S 2.0

static double step_of(const struct ra_radar_layout *l, int f)
{
	const struct ra_can_signal *sg = ra_radar_layout_field(l, f);
	return sg->len ? fabs(sg->factor) : 0.0;
}

/* The noise model: each quantity's quantisation (a uniform error over one
 * step) and the configured noise beside it. A Cartesian layout's azimuth
 * step is its x/y step seen at 15 m, a typical static return's range. */
static void noise_model(const struct ra_radar_layout *l, const struct ra_yaw_config *c, struct ra_dop_opts *o)
{
	ra_dop_opts_default(o);
	double rr = step_of(l, RA_F_RANGE_RATE);
	if (!rr)
		rr = fmax(step_of(l, RA_F_VX), step_of(l, RA_F_VY));
	double range, az, rcs, xy;
	ra_radar_layout_steps(l, &range, &az, &rcs, &xy);
	if (l->cartesian)
		az = xy / 15.0;
	double an = c->azimuth_noise_deg * RA_DEG;
	o->rr_sigma = sqrt(rr * rr / 12 + c->range_rate_noise_mps * c->range_rate_noise_mps);
	o->az_sigma = sqrt(az * az / 12 + an * an);
}

/* The drive's straightness from the LiDAR's turns: each revolution's turn
 * over RA_SCENE_LAG revolutions as a rate, averaged over 2-s stretches;
 * the RMS of the stretches' rate over the speed (deg/m) and the net turn. */
static void straightness(const struct ra_core *core, double from, double to, double v, struct ra_yaw_result *y)
{
	double sum[64] = {0}, cnt[64] = {0}, tot = 0, t0 = NAN, t1 = NAN;
	size_t m = 0, nrev = 0;
	unsigned nb = (unsigned)fmin(64, ceil((to - from) / STRETCH_S));
	for (size_t i = 0; i < core->n_ground; i++) {
		const struct ra_ground_obs *g = &core->ground[i];
		if (g->t < from || g->t > to)
			continue;
		nrev++;
		t0 = isnan(t0) ? g->t : t0;
		t1 = g->t;
		if (!isfinite(g->turn))
			continue;
		unsigned b = (unsigned)((g->t - from) / STRETCH_S);
		if (b >= nb)
			b = nb ? nb - 1 : 0;
		sum[b] += g->turn, cnt[b]++, tot += g->turn, m++;
	}
	y->turn_stretches = 0;
	y->turn_deg_per_m = y->heading_change_deg = NAN;
	if (nrev < 2 || !m)
		return;
	/* one sample spans RA_SCENE_LAG revolution periods */
	double span = RA_SCENE_LAG * (t1 - t0) / (double)(nrev - 1), ss = 0;
	for (unsigned b = 0; b < nb; b++) {
		if (cnt[b] < 3)
			continue;
		double rate = sum[b] / cnt[b] / span;
		ss += rate * rate;
		y->turn_stretches++;
	}
	if (y->turn_stretches)
		y->turn_deg_per_m = sqrt(ss / y->turn_stretches) / fmax(v, 1e-3);
	y->heading_change_deg = tot / (double)m / span * (to - from);
}

static void inconclusive(struct ra_yaw_result *y, const char *code, const char *advice)
{
	y->status = RA_VERDICT_INCONCLUSIVE;
	y->reason_code = code;
	snprintf(y->advice, sizeof y->advice, "%s", advice);
}

/* The drive's tests, in the order a technician fixes them. */
static bool drive_fit(const struct ra_yaw_config *c, struct ra_yaw_result *y)
{
	if (fabs(y->yaw_deg) > 90) {
		snprintf(y->reason, sizeof y->reason, "the vehicle drove backwards");
		inconclusive(y, "backwards", "Drive forwards, straight ahead.");
	} else if (y->speed_mps < c->min_speed_mps) {
		snprintf(y->reason, sizeof y->reason, "too slow: %.2f m/s (at least %.1f m/s)", y->speed_mps, c->min_speed_mps);
		inconclusive(y, "too_slow", "Drive faster, straight ahead.");
	} else if (y->distance_m < c->min_distance_m) {
		snprintf(y->reason, sizeof y->reason, "too short: %.1f m driven (at least %.0f m)", y->distance_m,
			 c->min_distance_m);
		inconclusive(y, "too_short", "Drive further, straight ahead.");
	} else if (!y->turn_stretches) {
		snprintf(y->reason, sizeof y->reason, "the drive's straightness was not measured (the LiDAR saw nothing "
			 "to turn against)");
		inconclusive(y, "no_straightness", "Drive straight where the LiDAR sees walls or parked objects.");
	} else if (y->segment_shift_deg > c->max_segment_shift_deg) {
		snprintf(y->reason, sizeof y->reason, "a turn: the direction of travel at the radar moved by %.2f deg beyond "
			 "3 sigma in a part of the drive (at most %.2f deg)", y->segment_shift_deg, c->max_segment_shift_deg);
		inconclusive(y, "turn", "Drive straight ahead, without steering, for the whole drive.");
	} else if (y->turn_deg_per_m > c->max_turn_deg_per_m) {
		snprintf(y->reason, sizeof y->reason, "a turn: the heading changed %.2f deg/m (at most %.2f deg/m; net %+.1f deg "
			 "over %.0f m)", y->turn_deg_per_m, c->max_turn_deg_per_m, y->heading_change_deg, y->distance_m);
		inconclusive(y, "turn", "Drive straight ahead, without steering, for the whole drive.");
	} else
		return true;
	return false;
}

/* The k-σ rule, as pitch and roll's, and which way to turn the radar. */
static void judge(struct ra_yaw_result *y)
{
	double a = fabs(y->yaw_deg), s = y->k_sigma * y->sigma_deg, tol = y->tolerance_deg;
	y->measured = true;
	y->reason_code = "";
	y->status = a - s > tol ? RA_VERDICT_FAIL : a + s <= tol ? RA_VERDICT_PASS : RA_VERDICT_INCONCLUSIVE;
	/* ψ > 0: the boresight points left of the thrust line */
	snprintf(y->correction, sizeof y->correction,
		 "turn the radar %s by %.2f deg, seen from above (yaw %+.2f to 0 against the thrust line)",
		 y->yaw_deg > 0 ? "right (clockwise)" : "left (counter-clockwise)", a, y->yaw_deg);
	if (y->status == RA_VERDICT_INCONCLUSIVE)
		snprintf(y->advice, sizeof y->advice, "The yaw's uncertainty (%.2f deg at %.0f sigma) straddles the %.1f deg "
			 "tolerance: drive longer, straight ahead.", s, y->k_sigma, tol);
	else
		snprintf(y->advice, sizeof y->advice, "%s", y->status == RA_VERDICT_FAIL ? "Outside the yaw tolerance." :
			 "Within the yaw tolerance.");
}

/* The window's detections and the thinned figure. */
static void figure(const struct ra_dop_det *d, size_t n, const unsigned char *in, struct ra_yaw_result *y)
{
	size_t k = n / RA_YAW_FIG_MAX + 1;
	y->n_fig = 0;
	for (size_t i = 0; i < n && y->n_fig < RA_YAW_FIG_MAX; i += k) {
		y->fig_az[y->n_fig] = (float)(d[i].azimuth / RA_DEG);
		y->fig_rr[y->n_fig] = (float)d[i].range_rate;
		y->fig_in[y->n_fig++] = in ? in[i] : 0;
	}
}

/* The drive in RA_YAW_SEGMENTS stretches, each fitted alone: a steering
 * change moves the direction of travel at the radar (its lever arm turns
 * with the vehicle) in one of them. The largest departure from the whole
 * fit beyond its own 3 σ, in deg (0 when none). */
static void segments(const struct ra_dop_det *d, size_t n, const struct ra_dop_opts *o, unsigned char *in,
		     struct ra_yaw_result *y)
{
	struct ra_dop_fit whole, f;
	if (ra_dop_fit(d, n, o, in, &whole))
		return;
	y->segment_shift_deg = 0;
	for (unsigned k = 0; k < RA_YAW_SEGMENTS; k++) {
		size_t a = n * k / RA_YAW_SEGMENTS, b = n * (k + 1) / RA_YAW_SEGMENTS;
		y->segment_yaw_deg[k] = NAN;
		if (ra_dop_fit(d + a, b - a, o, in + a, &f))
			continue;
		y->segment_yaw_deg[k] = f.psi / RA_DEG;
		double dev = fabs(atan2(sin(f.psi - whole.psi), cos(f.psi - whole.psi))) - 3 * f.sigma_psi;
		if (dev / RA_DEG > y->segment_shift_deg)
			y->segment_shift_deg = dev / RA_DEG;
	}
	ra_dop_fit(d, n, o, in, &whole); /* the flags as the whole fit left them, for the figure */
}

/* The fit over the window's detections into y. */
static int fit(const struct ra_core *core, const struct ra_dop_det *d, size_t n, const struct ra_yaw_config *c,
	       struct ra_yaw_result *y)
{
	struct ra_dop_opts o;
	noise_model(&core->radar.codec.lay, c, &o);
	y->rr_sigma_mps = o.rr_sigma;
	y->az_sigma_deg = o.az_sigma / RA_DEG;
	unsigned char *in = malloc(n ? n : 1);
	if (!in)
		return -ENOMEM;
	struct ra_dop_fit f;
	int rc = ra_dop_fit(d, n, &o, in, &f);
	if (!rc)
		segments(d, n, &o, in, y);
	figure(d, n, rc ? NULL : in, y);
	free(in);
	if (rc) {
		snprintf(y->reason, sizeof y->reason, "no fit of the radar's stationary world (%zu detections%s)", n,
			 rc == -EDOM ? ": they span too little azimuth" : ": no consistent speed");
		inconclusive(y, "no_fit", "Drive straight where the radar sees the roadside on both sides.");
		return 1;
	}
	y->yaw_deg = f.psi / RA_DEG;
	y->crlb_sigma_deg = f.sigma_psi / RA_DEG;
	double dof = f.used > 2 ? (double)(f.used - 2) : 1.0;
	/* a fit noisier than the model says widens σ by its own scatter; the
	 * floor is what no detection's noise holds: the vehicle's rocking (its
	 * roll rate moves the radar sideways), the static world's elevation */
	double s2 = y->crlb_sigma_deg * sqrt(fmax(1.0, f.chi2 / dof));
	y->sigma_deg = sqrt(s2 * s2 + c->sigma_floor_deg * c->sigma_floor_deg);
	y->speed_mps = f.v;
	y->speed_sigma_mps = f.sigma_v;
	y->used = f.used;
	y->rejected = f.rejected;
	y->rms_mps = f.rms_mps;
	y->chi2 = f.chi2;
	return 0;
}

int ra_check_yaw(const struct ra_core *core, double from, double to, double k_sigma, const struct ra_yaw_config *c,
		 struct ra_yaw_result *y)
{
	memset(y, 0, sizeof *y);
	y->tolerance_deg = c->tolerance_deg;
	y->k_sigma = k_sigma;
	y->from = from, y->to = to;
	y->yaw_deg = y->sigma_deg = y->speed_mps = y->turn_deg_per_m = NAN;
	y->status = RA_VERDICT_NONE;
	y->layout_has_velocity = core->dop_layout;
	if (!core->dop_layout) {
		y->reason_code = "no_radial_velocity";
		snprintf(y->reason, sizeof y->reason, "yaw not measured (layout has no radial velocity)");
		return 0;
	}
	if (!(to > from)) {
		snprintf(y->reason, sizeof y->reason, "no drive to measure the yaw on");
		inconclusive(y, "no_drive", "Drive straight ahead after the target poses.");
		return 0;
	}
	/* the window's detections, out of the core's ring (in time order) */
	const struct ra_dop_det *ring = core->dop;
	size_t n = 0;
	for (size_t i = 0; i < core->n_dop; i++) {
		double t = ring[(core->dop_first + i) % RA_CORE_MAX_DOP].t;
		n += t >= from && t <= to;
	}
	y->detections = n;
	/* overwritten detections matter only when the window reaches before the oldest kept */
	y->dropped = core->n_dop && ring[core->dop_first].t > from ? core->dop_dropped : 0;
	y->duration_s = to - from;
	if (y->detections < MIN_DETECTIONS) {
		snprintf(y->reason, sizeof y->reason, "too few radar detections with a radial velocity during the drive "
			 "(%zu, at least %d)", y->detections, MIN_DETECTIONS);
		inconclusive(y, "too_few_detections", "Drive straight where the radar sees the roadside.");
		return 0;
	}
	struct ra_dop_det *d = malloc(sizeof *d * n);
	if (!d)
		return -ENOMEM;
	size_t m = 0, still = 0;
	for (size_t i = 0; i < core->n_dop; i++) {
		const struct ra_dop_det *e = &ring[(core->dop_first + i) % RA_CORE_MAX_DOP];
		if (e->t >= from && e->t <= to) {
			d[m++] = *e;
			/* a radar that saw no motion at all: too slow, not a failed fit */
			still += fabs(e->range_rate) < 0.1;
		}
	}
	if (still > y->detections * 8 / 10) {
		snprintf(y->reason, sizeof y->reason, "too slow: the radar saw no motion (%zu of %zu radial velocities below "
			 "0.1 m/s)", still, y->detections);
		inconclusive(y, "too_slow", "Drive faster, straight ahead.");
		free(d);
		return 0;
	}
	int rc = fit(core, d, n, c, y);
	free(d);
	if (rc)
		return rc < 0 ? rc : 0;
	y->distance_m = y->speed_mps * y->duration_s;
	straightness(core, from, to, y->speed_mps, y);
	if (drive_fit(c, y))
		judge(y);
	return 0;
}

void ra_yaw_join(struct ra_verdict *v, const struct ra_yaw_result *y, bool required)
{
	if (!y->measured && !(required && y->layout_has_velocity))
		return;
	enum ra_verdict_status a = v->status, b = y->status == RA_VERDICT_NONE ? RA_VERDICT_INCONCLUSIVE : y->status;
	if (a == RA_VERDICT_FAIL || b == RA_VERDICT_FAIL)
		v->status = RA_VERDICT_FAIL;
	else if (a == RA_VERDICT_PASS && b == RA_VERDICT_PASS)
		v->status = RA_VERDICT_PASS;
	else
		v->status = RA_VERDICT_INCONCLUSIVE;
	/* the yaw's word when it decided the verdict */
	if (v->status != a)
		snprintf(v->advice, sizeof v->advice, "Yaw: %.190s", y->measured ? y->advice : y->reason);
}
