/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw against the thrust line (issue 17, job/yaw.c), by two
 * independent paths over the drive's window:
 * - the radar's: its stationary world's Doppler gives the yaw against the
 *   direction of travel (doppler_yaw.h), which on a straight drive is the
 *   thrust line; the drive is held to being straight (the LiDAR's turn
 *   between revolutions, ground.h's turn), fast and long enough;
 * - the LiDAR's: its own motion between keyframes (lidar_yaw.h) gives the
 *   direction of travel in the LiDAR frame, the calibration carries it
 *   into the radar's; held to the same drive tests by its own motion.
 * Both are taken to the ground plane (the radar's azimuth plane is tilted
 * by its pitch and roll). When both are measured and agree within
 * check.yaw_paths_k_sigma σ of their difference, their inverse-variance
 * mean is judged; a larger difference is a fault (INCONCLUSIVE,
 * "paths_disagree"), not averaged away; one path alone is judged alone.
 * Otherwise the yaw is INCONCLUSIVE with the reason. The same code behind
 * radalign check and the daemon (ra_check_ground calls it). */
#ifndef RADALIGN_YAW_H
#define RADALIGN_YAW_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/config.h"
#include "radalign/doppler_yaw.h"
#include "radalign/verdict.h"

#define RA_YAW_FIG_MAX 1500
#define RA_YAW_SEGMENTS 4 /* the v_r-against-azimuth figure's points */

struct ra_core;

/* One path's outcome. */
struct ra_yaw_path {
	bool attempted;             /* the radar's: the layout has a velocity; the LiDAR's: check.yaw_lidar with a calibration */
	bool measured;              /* a fit on a drive fit for it */
	const char *reason_code;    /* "" measured; else why not (the result's codes, and the LiDAR's "off",
				     * "no_calibration", "no_scan_match") */
	char reason[240];
	char advice[240];
	double yaw_deg, sigma_deg;  /* on the ground plane against the thrust line (NAN: not measured) */
};

/* The LiDAR path's numbers (lidar_yaw.h's fit). */
struct ra_yaw_lidar {
	size_t keyframes, pairs, used, rejected, failed;
	double direction_deg;       /* the travel's direction in the LiDAR's ground-plane basis */
	double direction_sigma_deg; /* from the pairs' scatter ⊕ check.yaw_lidar_sigma_floor_deg */
	double scatter_sigma_deg;   /* the scatter's alone */
	double calib_sigma_deg;     /* the calibration's angles' share of σ */
	double speed_mps, distance_m, duration_s, lateral_rms_m;
	double heading_change_deg, turn_deg_per_m, segment_shift_deg;
	unsigned turn_stretches;
	double segment_yaw_deg[RA_YAW_SEGMENTS]; /* each quarter's direction as a yaw (NAN: too few pairs) */
};

/* What the LiDAR path and the radar's ground-plane correction need of the
 * calibration (ra_check_ground gives its own): the LiDAR → radar transform
 * [p, θz, θy, θx] (rad), its 6 × 6 covariance (may be NULL) and the
 * drive's ground normal in the LiDAR frame. */
struct ra_yaw_calib {
	const double *calib, *cov6, *ground_n;
};

struct ra_yaw_result {
	bool layout_has_velocity;   /* false: the radar path cannot run ("layout has no radial velocity") */
	bool lidar_on;              /* the LiDAR path can run (check.yaw_lidar, the core keeps the motions) */
	bool measured;              /* the judged yaw: a path (or both, agreeing) measured; status is the k-σ rule's */
	enum ra_verdict_status status; /* NONE when no path could run, INCONCLUSIVE when none measured or they disagree */
	const char *reason_code;    /* "" measured; "no_radial_velocity" (and no LiDAR path), "paths_disagree", or
				     * the radar's (else the LiDAR's) reason: "no_drive", "too_few_detections",
				     * "no_fit", "too_slow", "too_short", "turn", "backwards", "no_straightness",
				     * "no_scan_match" */
	char reason[240];           /* in words, with the numbers */
	double yaw_deg, sigma_deg;  /* judged, against the thrust line, positive: boresight left of it */
	const char *judged;         /* "combined", "radar", "lidar" or "" */
	struct ra_yaw_path radar, lidar;
	struct ra_yaw_lidar lid;
	double radar_azimuth_yaw_deg; /* the Doppler's own ψ, on the radar's azimuth plane */
	double radar_projected_yaw_deg; /* that ψ's direction projected on the ground plane (before issue 17's tilt term) */
	double radar_tilt_correction_deg; /* radar.yaw_deg − the projection: the unmeasured elevations of a tilted
					   * radar's detections (a world at its height); 0 without a calibration */
	double radar_tilt_sigma_deg;  /* in radar.sigma_deg: its change for the world's height ± its σ */
	double radar_world_height_m, radar_world_height_sigma_m; /* the static world over the radar: the prior
					   * 0 ± 0.5 m with, for a pitched radar, the range rates' constant */
	double difference_deg, difference_sigma_deg; /* LiDAR − radar, when both measured (NAN otherwise) */
	double combined_yaw_deg, combined_sigma_deg; /* their inverse-variance mean (NAN: not both) */
	/* the radar path's own numbers follow (the report's fit and drive) */
	double crlb_sigma_deg;      /* the radar fit's CRLB (radar.sigma_deg: it scaled by the fit's χ² when above 1, ⊕ the floor) */
	double speed_mps, speed_sigma_mps;
	double from, to, duration_s, distance_m;
	double turn_deg_per_m;      /* RMS over 2-s stretches of the LiDAR's heading rate over the speed */
	double heading_change_deg;  /* the net turn over the window */
	unsigned turn_stretches;    /* 2-s stretches with a turn measured */
	/* whose the three above are: "lidar_scan_match" (the LiDAR path's fit,
	 * fine enough for a gentle curve) or "range_images" (ground.h's turn,
	 * ~0.5 deg/m on a straight drive: only a sharp turn shows) */
	const char *straightness_source;
	double curve_bias_deg;      /* scan-matched: the yaw a curve that sharp could give (NAN: range images) */
	double max_curve_bias_deg;  /* the most allowed: check.yaw_max_curve_bias_share of the tolerance */
	double segment_yaw_deg[RA_YAW_SEGMENTS]; /* each quarter of the drive fitted alone (NAN: no fit) */
	double segment_shift_deg;   /* the largest quarter's departure beyond its 3 σ */
	size_t detections, used, rejected;
	double rms_mps, chi2;
	double rr_sigma_mps, az_sigma_deg; /* the noise model (layout quantisation ⊕ the config's noise) */
	unsigned long dropped;      /* detections beyond the core's store */
	double tolerance_deg, k_sigma;
	char correction[200];
	char advice[240];
	/* the figure: v_r against azimuth (deg, m/s), thinned, inlier flags */
	float fig_az[RA_YAW_FIG_MAX], fig_rr[RA_YAW_FIG_MAX];
	unsigned char fig_in[RA_YAW_FIG_MAX];
	size_t n_fig;
};

/* The yaw over the drive [from, to] (epoch s) of core's stored detections,
 * revolutions and LiDAR motions, judged with cfg's tolerance and k_sigma;
 * cal NULL: no LiDAR path and the radar's on its azimuth plane. -ENOMEM
 * only (y says the rest). */
int ra_check_yaw(const struct ra_core *core, double from, double to, double k_sigma, const struct ra_yaw_config *cfg,
		 const struct ra_yaw_calib *cal, struct ra_yaw_result *y);

/* The verdict with the yaw's: when the yaw was measured (or is required and
 * was not, or its paths disagree), FAIL if either is, PASS if both are,
 * INCONCLUSIVE otherwise.
 * A yaw not measured for the layout leaves the verdict as it was. */
void ra_yaw_join(struct ra_verdict *v, const struct ra_yaw_result *y, bool required);

#endif
