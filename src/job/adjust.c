/* SPDX-License-Identifier: Apache-2.0 */
/* The live adjustment (radalign/adjust.h): a ring of the last pairs, read
 * over a window of the data's clock. */
#include "radalign/adjust.h"
#include "radalign/model.h"
#include "radalign/register.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/units.h"

void ra_adjust_opts_default(struct ra_adjust_opts *o)
{
	memset(o, 0, sizeof *o);
	o->window_s = 1.0;
	o->min_pairs = 5;
	o->elevation_deg = 5.0;
	o->min_elevation_deg = 2.0;
	o->tolerance_deg = 1.0;
	o->k_sigma = 2.0;
	o->yaw_tolerance_deg = 1.0;
	o->hold_s = 3.0;
	o->rcs_sigma_db = 0.7;
	o->azimuth_sigma_rad = 0.5 * RA_DEG;
	o->deg_per_turn_vertical = o->deg_per_turn_horizontal = 0.5;
	o->vertical_clockwise_raises = o->horizontal_clockwise_left = true;
}

int ra_adjust_init(struct ra_adjust *a, const struct ra_adjust_ref *ref, const struct ra_adjust_opts *o)
{
	memset(a, 0, sizeof *a);
	double len = sqrt(ref->up[0] * ref->up[0] + ref->up[1] * ref->up[1] + ref->up[2] * ref->up[2]);
	if (!(ref->c2 < 0) || !isfinite(ref->c0) || !isfinite(ref->c_phi) || !isfinite(ref->c4) || !(len > 0.5) || !isfinite(ref->pitch_deg) ||
	    !(o->window_s > 0) || !(o->deg_per_turn_vertical > 0) || !(o->deg_per_turn_horizontal > 0))
		return -EINVAL;
	a->o = *o;
	a->ref = *ref;
	for (int k = 0; k < 3; k++)
		a->ref.up[k] = ref->up[k] / len;
	a->in_tol_since = NAN;
	return 0;
}

void ra_adjust_pair(struct ra_adjust *a, double t, const double *x, double azimuth_rad, double rcs_dbsm)
{
	struct ra_adjust_pair *p = &a->ring[a->head];
	p->t = t;
	memcpy(p->x, x, sizeof p->x);
	p->azimuth_rad = azimuth_rad, p->rcs_dbsm = rcs_dbsm;
	a->head = (a->head + 1) % RA_ADJUST_RING;
	if (a->n < RA_ADJUST_RING)
		a->n++;
}

/* The window's means: the azimuth against the checked prediction, the RCS,
 * and the predicted elevation. */
struct window {
	unsigned n;
	double dphi, dphi2, rcs, rcs2, psi_ref;
	double az; /* the reported azimuth's mean (rad), for the curve's c_φ·φ² */
};

static void window_of(const struct ra_adjust *a, double now, struct window *w)
{
	memset(w, 0, sizeof *w);
	for (unsigned k = 0; k < a->n; k++) {
		const struct ra_adjust_pair *p = &a->ring[(a->head + RA_ADJUST_RING - 1 - k) % RA_ADJUST_RING];
		if (p->t > now || p->t < now - a->o.window_s)
			continue;
		double xr[3];
		ra_transform_point(a->ref.calib, p->x, xr);
		double d = remainder(p->azimuth_rad - atan2(xr[1], xr[0]), 2 * M_PI);
		w->n++;
		w->dphi += d, w->dphi2 += d * d;
		w->rcs += p->rcs_dbsm, w->rcs2 += p->rcs_dbsm * p->rcs_dbsm;
		w->psi_ref += ra_elevation_deg(xr);
		w->az += p->azimuth_rad;
	}
	if (w->n) {
		w->dphi /= w->n, w->dphi2 /= w->n, w->rcs /= w->n, w->rcs2 /= w->n, w->psi_ref /= w->n;
		w->az /= w->n;
	}
}

/* The stored c4 per deg⁴: the curve's quartic term is c4·(ψ/RA_C4_REF_DEG)⁴. */
static double c4_per_deg4(const struct ra_adjust_ref *ref)
{
	return ref->c4 / (RA_C4_REF_DEG * RA_C4_REF_DEG * RA_C4_REF_DEG * RA_C4_REF_DEG);
}

/* ψ² from the window's mean RCS through the stored curve: (RCS − c0)/c2 for
 * the paper's curve; with the azimuth term the RCS less c_φ·φ², and with
 * the quartic term the root of (c4/10⁴)·u² + c2·u + c0 − RCS = 0 that goes
 * to the quadratic's as c4 → 0 (no real root: the peak's, u = −c2/(2a)). */
static double psi_squared(const struct ra_adjust_ref *ref, double rcs, double az_rad)
{
	double phi = az_rad / RA_DEG, y = rcs - ref->c_phi * phi * phi;
	if (ref->c4 == 0.0)
		return (y - ref->c0) / ref->c2;
	double a = c4_per_deg4(ref), b = ref->c2,
	       c = ref->c0 - y, disc = b * b - 4.0 * a * c;
	if (disc < 0)
		return -b / (2.0 * a);
	return -2.0 * c / (b - sqrt(disc)); /* b < 0: no cancellation */
}

/* What to turn, in the screws' words (a pitch > 0: the boresight is below
 * the horizon and must come up). */
static void screw_text(const struct ra_adjust_opts *o, struct ra_adjust_reading *r, bool pitch_ok, bool yaw_ok,
		       char *buf, size_t len)
{
	buf[0] = 0;
	r->vertical_turns = r->horizontal_turns = 0;
	if (!pitch_ok) {
		bool up = r->pitch_deg > 0, cw = up == o->vertical_clockwise_raises;
		r->vertical_turns = (cw ? 1 : -1) * fabs(r->pitch_deg) / o->deg_per_turn_vertical;
		snprintf(buf, len, "turn the vertical screw %s %.1f turns (boresight %s %.2f deg)",
			 cw ? "clockwise" : "counter-clockwise", fabs(r->pitch_deg) / o->deg_per_turn_vertical,
			 up ? "up" : "down", fabs(r->pitch_deg));
	} else if (!yaw_ok) {
		bool left = r->yaw_change_deg < 0, cw = left == o->horizontal_clockwise_left;
		r->horizontal_turns = (cw ? 1 : -1) * fabs(r->yaw_change_deg) / o->deg_per_turn_horizontal;
		snprintf(buf, len, "turn the horizontal screw %s %.1f turns (boresight %.2f deg to the %s, back to its "
			 "checked aim)", cw ? "clockwise" : "counter-clockwise",
			 fabs(r->yaw_change_deg) / o->deg_per_turn_horizontal, fabs(r->yaw_change_deg), left ? "left" : "right");
	}
}

void ra_adjust_read(struct ra_adjust *a, double now, struct ra_adjust_reading *r)
{
	struct window w;
	memset(r, 0, sizeof *r);
	r->pitch_deg = r->pitch_sigma_deg = r->yaw_change_deg = r->yaw_sigma_deg = NAN;
	r->pitch_change_deg = r->elevation_deg = NAN;
	window_of(a, now, &w);
	r->pairs = w.n;
	if (w.n < a->o.min_pairs || w.n < 2) {
		a->in_tol_since = NAN;
		return;
	}
	/* σ of a window's mean: the readings' spread over n, at least one
	 * cycle's stated noise over n, and the azimuth quantiser's common part */
	double n = w.n, sd_phi = sqrt(fmax(0, w.dphi2 - w.dphi * w.dphi) * n / (n - 1));
	double sd_rcs = sqrt(fmax(0, w.rcs2 - w.rcs * w.rcs) * n / (n - 1));
	double var_phi = ra_reg_mean_var(fmax(sd_phi, a->o.azimuth_sigma_rad), n, a->o.azimuth_step_rad, 0);
	double var_rcs = fmax(sd_rcs, a->o.rcs_sigma_db) * fmax(sd_rcs, a->o.rcs_sigma_db) / n;
	r->yaw_change_deg = -w.dphi / RA_DEG; /* the boresight turned left: the reflector appears further right */
	r->yaw_sigma_deg = sqrt(var_phi) / RA_DEG;
	double q = psi_squared(&a->ref, w.rcs, w.az), side = w.psi_ref >= 0 ? 1.0 : -1.0;
	double psi = side * sqrt(fmax(q, 0.0));
	r->elevation_deg = psi;
	if (fabs(psi) < a->o.min_elevation_deg || fabs(w.psi_ref) < a->o.min_elevation_deg) {
		r->status = RA_ADJUST_TOO_FLAT;
		a->in_tol_since = NAN;
		return;
	}
	/* dB a degree: the curve's slope at ψ */
	double c4 = c4_per_deg4(&a->ref);
	double slope = fabs(2.0 * a->ref.c2 * psi + 4.0 * c4 * psi * psi * psi);
	r->pitch_change_deg = psi - w.psi_ref;
	r->pitch_deg = a->ref.pitch_deg + r->pitch_change_deg;
	r->pitch_sigma_deg = sqrt(var_rcs / (slope * slope) + a->ref.pitch_sigma_deg * a->ref.pitch_sigma_deg);
	bool pitch_ok = fabs(r->pitch_deg) + a->o.k_sigma * r->pitch_sigma_deg <= a->o.tolerance_deg;
	/* the yaw only must not have moved off the checked aim: a point estimate
	 * (an SRR208's 2° azimuth steps leave a window's mean ±0.6° in σ; the
	 * re-check judges the mounting) */
	bool yaw_ok = fabs(r->yaw_change_deg) <= a->o.yaw_tolerance_deg;
	screw_text(&a->o, r, pitch_ok, yaw_ok, r->screw, sizeof r->screw);
	if (!(pitch_ok && yaw_ok)) {
		r->status = RA_ADJUST_LIVE;
		a->in_tol_since = NAN;
		return;
	}
	if (isnan(a->in_tol_since))
		a->in_tol_since = now;
	r->held_s = now - a->in_tol_since;
	r->status = r->held_s >= a->o.hold_s ? RA_ADJUST_DONE : RA_ADJUST_IN_TOLERANCE;
}

int ra_adjust_place(const struct ra_adjust_ref *ref, const struct ra_adjust_opts *o, double range_m, double *height_m)
{
	struct ra_rot rot;
	double up[3], len = 0, at[3] = {0};
	for (int k = 0; k < 3; k++)
		up[k] = ref->up[k], len += up[k] * up[k];
	len = sqrt(len);
	if (!(len > 0.5) || !(range_m > 0))
		return -EINVAL;
	ra_rot_build(ref->calib[RA_TZ], ref->calib[RA_TY], ref->calib[RA_TX], &rot);
	/* the radar in the LiDAR frame, −Rᵀp, and its height above the floor */
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			at[a] -= rot.r[b * 3 + a] * ref->calib[RA_PX + b];
	double h = ref->lidar_height_m;
	for (int k = 0; k < 3; k++)
		h += up[k] / len * at[k];
	/* above the corrected boresight when the boresight is down now (pitch > 0),
	 * below it when it is up: the reflector stays on one side of it */
	double side = ref->pitch_deg >= 0 ? 1.0 : -1.0;
	*height_m = h + range_m * tan(side * o->elevation_deg * RA_DEG);
	return *height_m > 0 ? 0 : -ERANGE;
}
