/* SPDX-License-Identifier: Apache-2.0 */
/* The ground plane: what one revolution shows of it (the LiDAR finder
 * fills it), and its average over the drive (the job's ground, paper
 * section 5.4). */
#ifndef RADALIGN_GROUND_H
#define RADALIGN_GROUND_H

#include <stddef.h>
#include <stdint.h>

/* The ground plane seen in one revolution (LiDAR frame). */
struct ra_ground_obs {
	double t;
	float n[3];     /* unit normal, up */
	float share;    /* of the points within range on the plane */
	float height;   /* the sensor above the plane, m */
	float change;   /* the motion evidence: the share of the static scene changed
			 * since the previous revolution (scene_change.h); NAN unknown */
	float turn;     /* the sensor's turn since the revolution RA_SCENE_LAG before, deg
			 * (ra_scene_turn; positive counter-clockwise); NAN unknown */
	uint8_t target; /* the target was found in this revolution */
};

struct ra_ground_opts {
	double min_share;     /* a revolution's plane must hold this share of the points (0.3) */
	double outlier_deg;   /* normals further than this from the median are left out (0.5°, or 3 MADs) */
};

void ra_ground_opts_default(struct ra_ground_opts *o);

struct ra_ground_result {
	unsigned total, used, low_share, outliers;
	double n[3];          /* averaged unit normal, LiDAR frame */
	double cov[9];        /* covariance of that mean */
	double spread_deg;    /* RMS angle of the normals used about their mean */
};

/* Average the normals of the revolutions from t_from on (the drive) that
 * did not show the target. -ENODATA when none is usable. */
int ra_ground_average(const struct ra_ground_obs *o, size_t n, double t_from, const struct ra_ground_opts *opt,
		      struct ra_ground_result *out);

#endif
