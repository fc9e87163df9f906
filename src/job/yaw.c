/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw against the thrust line over the drive (radalign/yaw.h). */
#include "radalign/yaw.h"
#include "radalign/core.h"
#include "radalign/lidar_yaw.h"
#include "radalign/rotation.h"
#include "radalign/corr.h"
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

/* A curve of turn rate κ (deg/m) turns the radar's velocity off the
 * thrust line by atan(L·κ), L its distance ahead of the rear axle (whose
 * centre moves along the thrust line): the most a measured curve could
 * bias the yaw by, with the config's long L (deg). */
static double curve_bias_deg(const struct ra_yaw_config *c, double turn_deg_per_m)
{
	return atan(c->axle_distance_m * turn_deg_per_m * RA_DEG) / RA_DEG;
}

/* The drive's straightness from the range images' turns: each revolution's
 * turn over RA_SCENE_LAG revolutions as a rate, averaged over 2-s
 * stretches; the RMS of the stretches' rate over the speed (deg/m) and the
 * net turn. */
static void range_image_straightness(const struct ra_core *core, double from, double to, double v,
				     struct ra_yaw_result *y)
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

/* The drive's straightness: the LiDAR path's scan matching when it matched
 * (0.001 deg/m on a straight drive, so a gentle curve shows), else the
 * range images' (~0.5 deg/m on a straight drive: only a sharp turn shows). */
static void straightness(const struct ra_core *core, double from, double to, double v, const struct ra_yaw_config *c,
			 struct ra_yaw_result *y)
{
	y->curve_bias_deg = NAN;
	y->max_curve_bias_deg = c->max_curve_bias_share * c->tolerance_deg;
	if (y->lid.turn_stretches) {
		y->straightness_source = "lidar_scan_match";
		y->turn_deg_per_m = y->lid.turn_deg_per_m;
		y->heading_change_deg = y->lid.heading_change_deg;
		y->turn_stretches = y->lid.turn_stretches;
		y->curve_bias_deg = curve_bias_deg(c, y->turn_deg_per_m);
		return;
	}
	y->straightness_source = "range_images";
	range_image_straightness(core, from, to, v, y);
}

static void inconclusive(struct ra_yaw_path *p, const char *code, const char *advice)
{
	p->measured = false;
	p->reason_code = code;
	snprintf(p->advice, sizeof p->advice, "%s", advice);
}

/* The drive's tests, in the order a technician fixes them, on one path's
 * own measure of the drive (yaw, speed, distance, turn; shift the
 * largest quarter's departure, stretches how many 2-s stretches had a turn). */
struct drive_seen {
	double yaw_deg, speed_mps, distance_m, turn_deg_per_m, heading_change_deg, segment_shift_deg;
	unsigned turn_stretches;
	const char *straightness; /* what the path's straightness is: "the LiDAR saw nothing to turn against" */
	bool scan_matched;        /* the turn is the scan matching's, fine enough to test a curve's bias */
};

static bool drive_fit(const struct ra_yaw_config *c, const struct drive_seen *d, struct ra_yaw_path *p)
{
	if (fabs(d->yaw_deg) > 90) {
		snprintf(p->reason, sizeof p->reason, "the vehicle drove backwards");
		inconclusive(p, "backwards", "Drive forwards, straight ahead.");
	} else if (!(d->speed_mps >= c->min_speed_mps)) {
		snprintf(p->reason, sizeof p->reason, "too slow: %.2f m/s (at least %.1f m/s)", d->speed_mps, c->min_speed_mps);
		inconclusive(p, "too_slow", "Drive faster, straight ahead.");
	} else if (d->distance_m < c->min_distance_m) {
		snprintf(p->reason, sizeof p->reason, "too short: %.1f m driven (at least %.0f m)", d->distance_m,
			 c->min_distance_m);
		inconclusive(p, "too_short", "Drive further, straight ahead.");
	} else if (!d->turn_stretches) {
		snprintf(p->reason, sizeof p->reason, "the drive's straightness was not measured (%s)", d->straightness);
		inconclusive(p, "no_straightness", "Drive straight where the LiDAR sees walls or parked objects.");
	} else if (d->segment_shift_deg > c->max_segment_shift_deg) {
		snprintf(p->reason, sizeof p->reason, "a turn: the direction of travel moved by %.2f deg beyond 3 sigma in a "
			 "part of the drive (at most %.2f deg)", d->segment_shift_deg, c->max_segment_shift_deg);
		inconclusive(p, "turn", "Drive straight ahead, without steering, for the whole drive.");
	} else if (d->turn_deg_per_m > c->max_turn_deg_per_m) {
		snprintf(p->reason, sizeof p->reason, "a turn: the heading changed %.2f deg/m (at most %.2f deg/m; net %+.1f deg "
			 "over %.0f m)", d->turn_deg_per_m, c->max_turn_deg_per_m, d->heading_change_deg, d->distance_m);
		inconclusive(p, "turn", "Drive straight ahead, without steering, for the whole drive.");
	} else if (d->scan_matched && curve_bias_deg(c, d->turn_deg_per_m) > c->max_curve_bias_share * c->tolerance_deg) {
		snprintf(p->reason, sizeof p->reason, "a curve: the heading turned %.3f deg/m (radius %.0f m, net %+.1f deg over "
			 "%.0f m), which could bias the yaw by %.2f deg, the radar %.1f m ahead of the rear axle (at most %.2f deg)",
			 d->turn_deg_per_m, 1 / (d->turn_deg_per_m * RA_DEG), d->heading_change_deg, d->distance_m,
			 curve_bias_deg(c, d->turn_deg_per_m), c->axle_distance_m, c->max_curve_bias_share * c->tolerance_deg);
		inconclusive(p, "turn", "Drive straight ahead, without steering, for the whole drive.");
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

/* The tilted radar (issue 17). Its Doppler's ψ is on its own azimuth
 * plane; the truth is the boresight's heading on the ground plane. To
 * second order in the radar's pitch θ and roll ρ (radar frame: x forward,
 * y left, z up; positive θ the nose down), with φ and e a detection's
 * azimuth and elevation in the radar's frame, ε its elevation over the
 * ground plane through the radar and the travel along the vehicle's x:
 *   the travel in the radar's frame      d ≈ (1, θρ, θ)  (azimuth θρ)
 *   a 2D radar's range rate              v_r = −v·[cos e (cos φ + θρ sin φ) + θ sin e]
 *   the point's elevation                sin e ≈ sin ε + θ cos φ − ρ sin φ
 * so θ·sin e brings −θρ sin φ, cancelling the travel's own θρ sin φ: a
 * world at the radar's height (ε = 0) gives the fit ψ ≈ 0 − θρ·k with
 *   k = ⟨sin²φ cos²φ⟩ / ⟨sin²φ⟩  (the fit's weights; ≈ 0.41 over ±70°)
 * from cos e ≈ 1 − (θ cos φ − ρ sin φ)²/2, while the projection of the
 * azimuth θρ onto the ground adds θρ: the ground-plane yaw is off by
 * (1 − k)·θρ, the azimuth plane's by −k·θρ. A world above or below the
 * radar (ε ≠ 0) adds, first order in roll alone,
 *   cos e ≈ cos ε + ρ sin ε sin φ  →  ψ off by ≈ −ρ·⟨sin ε⟩·⟨sin²φ cos φ⟩/⟨sin²φ⟩ (≈ −0.6 ρ⟨sin ε⟩)
 * and with azimuths more on one side, θ·⟨sin ε⟩ through the asymmetry:
 * these the radar does not measure (it has no e). One handle on ⟨sin ε⟩
 * is left: a constant in v_r, which the fit's model has no term for: θ·sin e
 * gives −v·θ·sin ε, cos e ≈ cos ε − θ sin ε cos φ gives v·θ·sin ε·cos²φ
 * (on (1, cos φ) over ±70°: constant −0.47), together ≈ −1.5·v·θ·⟨sin ε⟩
 * beside θ²'s own (on (1, cos φ, sin φ) told apart from the speed by the
 * spread of cos φ; test_doppler_yaw). So: the world's height dh over the radar is the prior
 * 0 ± TILT_WORLD_M (a world at the radar's height; ε from the detections'
 * ranges) with, for a radar pitched 1° or more, that constant's reading of it
 * (world_height); the ground's yaw is the one whose exact range rates for
 * that world the fit would take to the measured ψ (ra_dop_tilted_psi, at
 * the fit's own azimuths and weights: no k assumed); σ gains the change
 * for dh ± its σ. An upright radar gets neither (both vanish with θ, ρ);
 * a radar whose range rate has an offset of its own reads it as height. */
#define TILT_WORLD_M 0.5
#define TILT_ITER 4
#define TILT_MIN_PITCH_DEG 1.0 /* the world's height read from the constant from this pitch on */

/* What the tilt's terms need: the detections, the fit, the ground's
 * normal in the radar's frame, n doubles of scratch. */
struct tilt {
	const struct ra_dop_det *d;
	size_t n;
	const unsigned char *in;
	const struct ra_dop_opts *o;
	const struct ra_dop_fit *f;
	double nr[3], *scratch;
};

static double tilted_psi(const struct tilt *t, const double dir[3], double dh, double *offset)
{
	return ra_dop_tilted_psi(t->d, t->n, t->in, t->o, t->f->v, dir, t->nr, dh, offset ? t->scratch : NULL, offset);
}

/* The ground direction (azimuth *az on the azimuth plane, dir) that a world
 * dh above the radar takes to the fit's ψ. The fit's ψ is ≈ −az plus a
 * bias that barely moves with az: unit-slope steps. */
static bool solve_dir(const struct tilt *t, double dh, double *az, double dir[3])
{
	for (int it = 0; it < TILT_ITER; it++) {
		double p = tilted_psi(t, dir, dh, NULL);
		if (!isfinite(p))
			return false;
		*az += atan2(sin(p - t->f->psi), cos(p - t->f->psi));
		ra_lyaw_ground_dir(*az, t->nr, dir);
	}
	return true;
}

/* The static world's height over the radar: the prior 0 ± TILT_WORLD_M
 * and, for a radar pitched TILT_MIN_PITCH_DEG or more, what the range rates' constant says of it
 * (≈ −1.5·v·θ·sin ε; its σ from the fit's, scaled by its χ²): their
 * inverse-variance mean, into *dh ± *sdh. */
static void world_height(const struct tilt *t, const double dir[3], double *dh, double *sdh)
{
	double c0, cp, cm, c, sc;
	*dh = 0, *sdh = TILT_WORLD_M;
	/* pitched less: the constant's slope is roll's with azimuths more on one
	 * side, which the antenna's elevation pattern shares (sessions: read 3 σ
	 * off); the prior alone, before the three passes over the detections */
	if (fabs(t->nr[0]) < sin(TILT_MIN_PITCH_DEG * RA_DEG))
		return;
	tilted_psi(t, dir, 0, &c0);
	tilted_psi(t, dir, TILT_WORLD_M, &cp);
	tilted_psi(t, dir, -TILT_WORLD_M, &cm);
	double g = (cp - cm) / (2 * TILT_WORLD_M);
	if (ra_dop_offset(t->d, t->n, t->in, t->o, t->f->psi, t->f->v, t->scratch, &c, &sc) || !isfinite(g) ||
	    !(fabs(g) > 0) || !isfinite(c0))
		return;
	double dof = t->f->used > 3 ? (double)(t->f->used - 3) : 1.0;
	sc *= sqrt(fmax(1.0, t->f->chi2 / dof));
	double w0 = 1 / (TILT_WORLD_M * TILT_WORLD_M), w1 = g * g / (sc * sc);
	*dh = w1 * (c - c0) / g / (w0 + w1);
	*sdh = 1 / sqrt(w0 + w1);
}

/* The radar path's ground-plane yaw from the fit f, into y (radar.yaw_deg,
 * the projection's and the tilt's terms); without a calibration, the
 * azimuth plane's. -ENOMEM only. */
static int radar_ground_yaw(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
			    const struct ra_dop_fit *f, const struct ra_yaw_calib *cal, struct ra_yaw_result *y)
{
	y->radar.yaw_deg = y->radar_projected_yaw_deg = f->psi / RA_DEG;
	y->radar_tilt_correction_deg = y->radar_tilt_sigma_deg = 0;
	if (!cal || !cal->calib || !cal->ground_n)
		return 0;
	struct tilt t = {d, n, in, o, f, {0}, malloc(sizeof(double) * (n ? n : 1))};
	if (!t.scratch)
		return -ENOMEM;
	struct ra_rot R;
	ra_rot_build(cal->calib[RA_TZ], cal->calib[RA_TY], cal->calib[RA_TX], &R);
	ra_mat3_apply(R.r, cal->ground_n, t.nr);
	double dir[3], az = -f->psi, dh, sdh;
	ra_lyaw_ground_dir(az, t.nr, dir);
	double proj = ra_lyaw_ground_yaw(dir, t.nr);
	y->radar_projected_yaw_deg = proj / RA_DEG;
	if (solve_dir(&t, 0, &az, dir)) {
		world_height(&t, dir, &dh, &sdh);
		if (dh != 0)
			solve_dir(&t, dh, &az, dir);
		double yaw = ra_lyaw_ground_yaw(dir, t.nr), p0 = tilted_psi(&t, dir, dh, NULL);
		double up = tilted_psi(&t, dir, dh + sdh, NULL), down = tilted_psi(&t, dir, dh - sdh, NULL);
		y->radar.yaw_deg = yaw / RA_DEG;
		y->radar_tilt_correction_deg = atan2(sin(yaw - proj), cos(yaw - proj)) / RA_DEG;
		if (isfinite(up) && isfinite(down))
			y->radar_tilt_sigma_deg = fmax(fabs(up - p0), fabs(down - p0)) / RA_DEG;
		y->radar_world_height_m = dh, y->radar_world_height_sigma_m = sdh;
	}
	free(t.scratch);
	return 0;
}

/* The fit over the window's detections into y (the radar path). 1: no fit. */
static int fit(const struct ra_core *core, const struct ra_dop_det *d, size_t n, const struct ra_yaw_config *c,
	       const struct ra_yaw_calib *cal, struct ra_yaw_result *y)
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
	int mem = 0;
	if (!rc) {
		segments(d, n, &o, in, y);
		mem = radar_ground_yaw(d, n, in, &o, &f, cal, y);
	}
	figure(d, n, rc ? NULL : in, y);
	free(in);
	if (mem)
		return mem;
	if (rc) {
		snprintf(y->radar.reason, sizeof y->radar.reason, "no fit of the radar's stationary world (%zu detections%s)", n,
			 rc == -EDOM ? ": they span too little azimuth" : ": no consistent speed");
		inconclusive(&y->radar, "no_fit", "Drive straight where the radar sees the roadside on both sides.");
		return 1;
	}
	y->radar_azimuth_yaw_deg = f.psi / RA_DEG;
	y->crlb_sigma_deg = f.sigma_psi / RA_DEG;
	double dof = f.used > 2 ? (double)(f.used - 2) : 1.0;
	/* a fit noisier than the model says widens σ by its own scatter; the
	 * floor is what no detection's noise holds: the vehicle's rocking (its
	 * roll rate moves the radar sideways), the static world's elevation */
	double s2 = y->crlb_sigma_deg * sqrt(fmax(1.0, f.chi2 / dof));
	double st = y->radar_tilt_sigma_deg;
	y->radar.sigma_deg = sqrt(s2 * s2 + c->sigma_floor_deg * c->sigma_floor_deg + st * st);
	y->speed_mps = f.v;
	y->speed_sigma_mps = f.sigma_v;
	y->used = f.used;
	y->rejected = f.rejected;
	y->rms_mps = f.rms_mps;
	y->chi2 = f.chi2;
	return 0;
}

/* The window's detections, out of the core's ring (in time order), into a
 * fresh array (*out, the caller frees); their count. */
static size_t window_detections(const struct ra_core *core, double from, double to, struct ra_dop_det **out,
				size_t *still)
{
	const struct ra_dop_det *ring = core->dop;
	size_t n = 0, m = 0;
	for (size_t i = 0; i < core->n_dop; i++) {
		double t = ring[(core->dop_first + i) % RA_CORE_MAX_DOP].t;
		n += t >= from && t <= to;
	}
	*out = malloc(sizeof **out * (n ? n : 1));
	*still = 0;
	if (!*out)
		return 0;
	for (size_t i = 0; i < core->n_dop; i++) {
		const struct ra_dop_det *e = &ring[(core->dop_first + i) % RA_CORE_MAX_DOP];
		if (e->t >= from && e->t <= to) {
			(*out)[m++] = *e;
			/* a radar that saw no motion at all: too slow, not a failed fit */
			*still += fabs(e->range_rate) < 0.1;
		}
	}
	return n;
}

/* The radar path: its Doppler over the window, then the drive's tests. */
static int radar_path(const struct ra_core *core, double from, double to, const struct ra_yaw_config *c,
		      const struct ra_yaw_calib *cal, struct ra_yaw_result *y)
{
	struct ra_yaw_path *p = &y->radar;
	p->attempted = true;
	struct ra_dop_det *d;
	size_t still, n = window_detections(core, from, to, &d, &still);
	if (!d)
		return -ENOMEM;
	y->detections = n;
	/* overwritten detections matter only when the window reaches before the oldest kept */
	y->dropped = core->n_dop && core->dop[core->dop_first].t > from ? core->dop_dropped : 0;
	int rc = 0;
	if (n < MIN_DETECTIONS) {
		snprintf(p->reason, sizeof p->reason, "too few radar detections with a radial velocity during the drive "
			 "(%zu, at least %d)", n, MIN_DETECTIONS);
		inconclusive(p, "too_few_detections", "Drive straight where the radar sees the roadside.");
	} else if (still > n * 8 / 10) {
		snprintf(p->reason, sizeof p->reason, "too slow: the radar saw no motion (%zu of %zu radial velocities below "
			 "0.1 m/s)", still, n);
		inconclusive(p, "too_slow", "Drive faster, straight ahead.");
	} else if ((rc = fit(core, d, n, c, cal, y)) == 0) {
		y->distance_m = y->speed_mps * y->duration_s;
		straightness(core, from, to, y->speed_mps, c, y);
		struct drive_seen ds = {y->radar.yaw_deg, y->speed_mps, y->distance_m, y->turn_deg_per_m,
					y->heading_change_deg, y->segment_shift_deg, y->turn_stretches,
					"the LiDAR saw nothing to turn against", y->lid.turn_stretches > 0};
		p->measured = drive_fit(c, &ds, p);
	}
	free(d);
	if (!p->measured)
		p->yaw_deg = p->sigma_deg = NAN;
	return rc < 0 ? rc : 0;
}

/* The LiDAR path's fit into y->lid; false (p says why) when there is none. */
static bool lidar_fit(const struct ra_core *core, double from, double to, const struct ra_yaw_config *c,
		      const struct ra_yaw_calib *cal, struct ra_yaw_result *y, double *scratch)
{
	struct ra_yaw_path *p = &y->lidar;
	struct ra_yaw_lidar *l = &y->lid;
	struct ra_lyaw_fit f;
	int rc = ra_lyaw_fit(core->lyaw, core->n_lyaw, from, to, scratch, &f);
	l->pairs = f.pairs, l->used = f.used, l->rejected = f.rejected, l->failed = f.failed;
	l->keyframes = f.pairs ? f.pairs + 1 : 0;
	if (rc) {
		snprintf(p->reason, sizeof p->reason, "the LiDAR's revolutions did not match: %zu of %zu keyframe pairs "
			 "matched (at least 6)", f.pairs - f.failed, f.pairs);
		inconclusive(p, "no_scan_match", "Drive straight where the LiDAR sees walls, posts or parked objects "
			     "on both sides.");
		return false;
	}
	double floor = c->lidar_sigma_floor_deg * RA_DEG;
	l->direction_deg = f.beta / RA_DEG;
	l->scatter_sigma_deg = f.sigma_beta / RA_DEG;
	l->direction_sigma_deg = sqrt(f.sigma_beta * f.sigma_beta + floor * floor) / RA_DEG;
	l->speed_mps = f.speed_mps, l->distance_m = f.distance_m, l->duration_s = f.duration_s;
	l->lateral_rms_m = f.lateral_rms_m;
	l->heading_change_deg = f.heading_change_deg, l->turn_deg_per_m = f.turn_deg_per_m;
	l->turn_stretches = f.turn_stretches, l->segment_shift_deg = f.segment_shift_deg;
	double sc;
	p->yaw_deg = ra_lyaw_radar_yaw(f.beta, cal->ground_n, cal->calib, cal->cov6, &sc) / RA_DEG;
	l->calib_sigma_deg = sc / RA_DEG;
	p->sigma_deg = hypot(l->direction_sigma_deg, l->calib_sigma_deg);
	for (unsigned k = 0; k < RA_YAW_SEGMENTS; k++)
		l->segment_yaw_deg[k] = isfinite(f.segment_beta[k])
					? ra_lyaw_radar_yaw(f.segment_beta[k], cal->ground_n, cal->calib, NULL, NULL) / RA_DEG
					: NAN;
	return true;
}

/* The LiDAR path: the motions between the drive's keyframes, then the
 * drive's tests on the LiDAR's own measure of it. */
static int lidar_path(const struct ra_core *core, double from, double to, const struct ra_yaw_config *c,
		      const struct ra_yaw_calib *cal, struct ra_yaw_result *y)
{
	struct ra_yaw_path *p = &y->lidar;
	p->yaw_deg = p->sigma_deg = NAN;
	if (!c->lidar || !core->lyaw) {
		p->reason_code = "off";
		snprintf(p->reason, sizeof p->reason, "the LiDAR path is off (check.yaw_lidar)");
		return 0;
	}
	if (!cal || !cal->calib || !cal->ground_n) {
		p->reason_code = "no_calibration";
		snprintf(p->reason, sizeof p->reason, "no LiDAR-radar calibration to carry the LiDAR's motion");
		return 0;
	}
	p->attempted = true;
	double *scratch = malloc(sizeof *scratch * (core->n_lyaw ? core->n_lyaw : 1));
	if (!scratch)
		return -ENOMEM;
	bool ok = lidar_fit(core, from, to, c, cal, y, scratch);
	free(scratch);
	if (!ok)
		return 0;
	const struct ra_yaw_lidar *l = &y->lid;
	struct drive_seen ds = {p->yaw_deg, l->speed_mps, l->distance_m, l->turn_deg_per_m, l->heading_change_deg,
				l->segment_shift_deg, l->turn_stretches, "too few matched revolutions in any 2-s stretch", true};
	p->measured = drive_fit(c, &ds, p);
	if (!p->measured)
		p->yaw_deg = p->sigma_deg = NAN;
	return 0;
}

/* The judged yaw from the paths: both agreeing, their inverse-variance
 * mean; both disagreeing, a fault; one, that one; none, why not. */
static void combine(const struct ra_yaw_config *c, struct ra_yaw_result *y)
{
	const struct ra_yaw_path *r = &y->radar, *l = &y->lidar;
	y->difference_deg = y->difference_sigma_deg = y->combined_yaw_deg = y->combined_sigma_deg = NAN;
	y->judged = "";
	if (r->measured && l->measured) {
		y->difference_deg = l->yaw_deg - r->yaw_deg;
		y->difference_sigma_deg = hypot(l->sigma_deg, r->sigma_deg);
		double wr = 1 / (r->sigma_deg * r->sigma_deg), wl = 1 / (l->sigma_deg * l->sigma_deg);
		y->combined_yaw_deg = (wr * r->yaw_deg + wl * l->yaw_deg) / (wr + wl);
		y->combined_sigma_deg = sqrt(1 / (wr + wl));
		if (fabs(y->difference_deg) > c->paths_k_sigma * y->difference_sigma_deg) {
			y->status = RA_VERDICT_INCONCLUSIVE;
			y->reason_code = "paths_disagree";
			snprintf(y->reason, sizeof y->reason, "the radar's Doppler (%+.2f +- %.2f deg) and the LiDAR's motion "
				 "(%+.2f +- %.2f deg) disagree by %+.2f deg, beyond %.0f sigma (%.2f deg)", r->yaw_deg,
				 r->sigma_deg, l->yaw_deg, l->sigma_deg, y->difference_deg, c->paths_k_sigma,
				 c->paths_k_sigma * y->difference_sigma_deg);
			snprintf(y->advice, sizeof y->advice, "Check the LiDAR-radar calibration (its theta_z turns the LiDAR's "
				 "path) and the radar's Doppler, then check again.");
			return;
		}
		y->judged = "combined";
		y->yaw_deg = y->combined_yaw_deg, y->sigma_deg = y->combined_sigma_deg;
	} else if (r->measured || l->measured) {
		y->judged = r->measured ? "radar" : "lidar";
		y->yaw_deg = r->measured ? r->yaw_deg : l->yaw_deg;
		y->sigma_deg = r->measured ? r->sigma_deg : l->sigma_deg;
	} else {
		const struct ra_yaw_path *w = r->attempted || !l->attempted ? r : l;
		y->status = r->attempted || l->attempted ? RA_VERDICT_INCONCLUSIVE : RA_VERDICT_NONE;
		y->reason_code = w->reason_code;
		snprintf(y->reason, sizeof y->reason, "%s", w->reason);
		snprintf(y->advice, sizeof y->advice, "%s", w->advice);
		return;
	}
	judge(y);
}

int ra_check_yaw(const struct ra_core *core, double from, double to, double k_sigma, const struct ra_yaw_config *c,
		 const struct ra_yaw_calib *cal, struct ra_yaw_result *y)
{
	memset(y, 0, sizeof *y);
	y->tolerance_deg = c->tolerance_deg;
	y->k_sigma = k_sigma;
	y->from = from, y->to = to;
	y->yaw_deg = y->sigma_deg = y->speed_mps = y->turn_deg_per_m = y->radar_azimuth_yaw_deg = NAN;
	y->curve_bias_deg = y->max_curve_bias_deg = NAN;
	y->radar_projected_yaw_deg = y->radar_tilt_correction_deg = y->radar_tilt_sigma_deg = NAN;
	y->radar_world_height_m = y->radar_world_height_sigma_m = NAN;
	y->radar.yaw_deg = y->radar.sigma_deg = y->lidar.yaw_deg = y->lidar.sigma_deg = NAN;
	y->status = RA_VERDICT_NONE;
	y->layout_has_velocity = core->dop_layout;
	y->lidar_on = c->lidar && core->lyaw;
	y->duration_s = to - from;
	if (!(to > from)) {
		y->status = RA_VERDICT_INCONCLUSIVE;
		y->reason_code = y->radar.reason_code = y->lidar.reason_code = "no_drive";
		snprintf(y->reason, sizeof y->reason, "no drive to measure the yaw on");
		snprintf(y->advice, sizeof y->advice, "Drive straight ahead after the target poses.");
		y->judged = "";
		return 0;
	}
	/* the LiDAR path first: its scan matching is the radar path's measure of
	 * the drive's straightness when it matched */
	int rc = lidar_path(core, from, to, c, cal, y);
	if (!rc && core->dop_layout)
		rc = radar_path(core, from, to, c, cal, y);
	else if (!rc) {
		y->radar.reason_code = "no_radial_velocity";
		snprintf(y->radar.reason, sizeof y->radar.reason, "yaw not measured (layout has no radial velocity)");
	}
	if (rc)
		return rc;
	combine(c, y);
	return 0;
}

void ra_yaw_join(struct ra_verdict *v, const struct ra_yaw_result *y, bool required)
{
	/* two paths that disagree are a fault of the calibration or the radar,
	 * which pitch and roll stand on too: it joins whether or not required */
	bool fault = y->reason_code && !strcmp(y->reason_code, "paths_disagree");
	if (!y->measured && !fault && !(required && (y->radar.attempted || y->lidar.attempted)))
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
