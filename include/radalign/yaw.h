/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw against the thrust line, the radar path of issue 17
 * (job/yaw.c): over the drive's window the radar's stationary world gives
 * the yaw against the direction of travel (doppler_yaw.h), which on a
 * straight drive is the thrust line. The drive is held to being straight
 * (the LiDAR's turn between revolutions, ground.h's turn), fast and long
 * enough; otherwise the yaw is INCONCLUSIVE with the reason. The same code
 * behind radalign check and the daemon (ra_check_ground calls it). */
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

struct ra_yaw_result {
	bool layout_has_velocity;   /* false: "yaw not measured (layout has no radial velocity)" */
	bool measured;              /* a fit on a drive fit for it: status is the k-σ rule's */
	enum ra_verdict_status status; /* NONE when not measured for the layout, INCONCLUSIVE when not for the drive */
	const char *reason_code;    /* "" measured; "no_radial_velocity", "no_drive", "too_few_detections",
				     * "no_fit", "too_slow", "too_short", "turn", "backwards", "no_straightness" */
	char reason[240];           /* in words, with the numbers */
	double yaw_deg, sigma_deg;  /* against the thrust line, positive: boresight left of it */
	double crlb_sigma_deg;      /* the fit's CRLB (sigma_deg: it scaled by the fit's χ² when above 1, ⊕ the config's floor) */
	double speed_mps, speed_sigma_mps;
	double from, to, duration_s, distance_m;
	double turn_deg_per_m;      /* RMS over 2-s stretches of the LiDAR's heading rate over the speed */
	double heading_change_deg;  /* the net turn over the window */
	unsigned turn_stretches;    /* 2-s stretches with a turn measured */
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

/* The yaw over the drive [from, to] (epoch s) of core's stored detections
 * and revolutions, judged with cfg's tolerance and k_sigma. -ENOMEM only
 * (y says the rest). */
int ra_check_yaw(const struct ra_core *core, double from, double to, double k_sigma, const struct ra_yaw_config *cfg,
		 struct ra_yaw_result *y);

/* The verdict with the yaw's: when the yaw was measured (or is required and
 * was not), FAIL if either is, PASS if both are, INCONCLUSIVE otherwise.
 * A yaw not measured for the layout leaves the verdict as it was. */
void ra_yaw_join(struct ra_verdict *v, const struct ra_yaw_result *y, bool required);

#endif
