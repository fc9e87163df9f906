/* SPDX-License-Identifier: Apache-2.0 */
/* The live adjustment: after a check, with the target left at one pose,
 * the radar's pitch against the floor and its change of yaw as the
 * technician turns the adjustment screws, from the radar's own view of the
 * reflector over the last second.
 *
 * The yaw change is the reflector's azimuth against the azimuth the checked
 * calibration predicts for where the LiDAR sees it. The pitch comes from
 * the RCS through the curve the check fitted, c0 + c2·ψ² (with the terms
 * c_φ·φ² and c4·(ψ/10°)⁴ when its step 2 kept them): the reflector's
 * elevation off the boresight is ψ = sign(ψ_ref)·√((RCS − c0)/c2) (the root
 * of the quartic nearest it with c4), and the
 * pitch now is the checked pitch plus ψ − ψ_ref (a boresight turned down
 * raises the reflector in the radar's view). The calibration's own angle
 * errors enter the checked pitch and ψ_ref alike and cancel; the curve's
 * and the RCS noise do not. The slope of the curve, 2·c2·ψ, is what makes
 * the pitch visible: the reflector must sit a few degrees off the boresight,
 * on one side for the whole adjustment (ra_adjust_place says where). */
#ifndef RADALIGN_ADJUST_H
#define RADALIGN_ADJUST_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/corr.h"

#define RA_ADJUST_RING 256

struct ra_adjust_ref {
	double calib[RA_NCALIB];  /* the checked calibration (m, rad) */
	double c0, c2;            /* its fitted RCS curve (dBm², dBm²/deg²) */
	double c_phi, c4;         /* its azimuth and quartic terms when step 2 kept them, else 0:
				   * + c_φ·φ² (φ the reported azimuth, deg) + c4·(ψ/10°)⁴ */
	double up[3];             /* the floor's upward unit normal, LiDAR frame */
	double lidar_height_m;    /* the LiDAR above the floor */
	double pitch_deg, pitch_sigma_deg; /* the checked pitch against the floor */
};

struct ra_adjust_opts {
	double window_s;          /* the pairs averaged (1 s) */
	unsigned min_pairs;       /* in the window for a reading (5) */
	double elevation_deg;     /* the reflector's place off the corrected boresight (5°) */
	double min_elevation_deg; /* below this the curve is too flat to read the pitch (2°) */
	double tolerance_deg;     /* |pitch| + k·σ within it (1°) */
	double k_sigma;           /* (2) */
	double yaw_tolerance_deg; /* |yaw change| within it (1°: keep the horizontal aim) */
	double hold_s;            /* in tolerance this long: done (3 s) */
	double rcs_sigma_db;      /* one cycle's RCS noise (0.7) */
	double azimuth_step_rad;  /* the layout's azimuth step (0: continuous) */
	double azimuth_sigma_rad; /* one cycle's azimuth noise (0.5°) */
	double deg_per_turn_vertical, deg_per_turn_horizontal; /* the screws (0.5° a turn) */
	bool vertical_clockwise_raises;   /* true */
	bool horizontal_clockwise_left;   /* true */
};

void ra_adjust_opts_default(struct ra_adjust_opts *o);

struct ra_adjust_pair {
	double t;
	double x[3];              /* the reflector, LiDAR frame */
	double azimuth_rad, rcs_dbsm;
};

struct ra_adjust {
	struct ra_adjust_opts o;
	struct ra_adjust_ref ref;
	struct ra_adjust_pair ring[RA_ADJUST_RING];
	unsigned head, n;
	double in_tol_since;      /* NAN: not in tolerance */
};

enum ra_adjust_status {
	RA_ADJUST_WAITING = 0,    /* too few pairs in the window */
	RA_ADJUST_LIVE,           /* a reading */
	RA_ADJUST_TOO_FLAT,       /* the reflector too near the boresight: move it */
	RA_ADJUST_IN_TOLERANCE,   /* both within, not yet for hold_s */
	RA_ADJUST_DONE,           /* within for hold_s */
};

struct ra_adjust_reading {
	enum ra_adjust_status status;
	unsigned pairs;
	double pitch_deg, pitch_sigma_deg;       /* against the floor, now */
	double pitch_change_deg;                 /* since the check */
	double yaw_change_deg, yaw_sigma_deg;    /* since the check, positive: the boresight turned left */
	double elevation_deg;                    /* the reflector off the boresight, from the RCS */
	double held_s;                           /* in tolerance so far */
	/* what to turn, one screw at a time (the pitch first): turns, > 0
	 * clockwise, 0 for the other or for none; and in words, or "" */
	double vertical_turns, horizontal_turns;
	char screw[160];
};

/* 0, or -EINVAL when the reference cannot be used (no curve, no floor). */
int ra_adjust_init(struct ra_adjust *a, const struct ra_adjust_ref *ref, const struct ra_adjust_opts *o);
/* A radar detection paired with a LiDAR fix of the reflector. */
void ra_adjust_pair(struct ra_adjust *a, double t, const double *x, double azimuth_rad, double rcs_dbsm);
/* The reading at time now (the data's clock) from the pairs of the window. */
void ra_adjust_read(struct ra_adjust *a, double now, struct ra_adjust_reading *out);

/* Where the target goes: straight ahead at range_m, the reflector at the
 * height above the floor that puts it o->elevation_deg above the boresight
 * once the pitch is corrected (and the pitch error further off before). */
int ra_adjust_place(const struct ra_adjust_ref *ref, const struct ra_adjust_opts *o, double range_m,
		    double *height_m);

#endif
