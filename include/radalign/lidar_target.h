/* SPDX-License-Identifier: Apache-2.0 */
/* Finding the calibration target in one LiDAR revolution (C++ behind a C
 * API): the ground found and removed (the ground plane module,
 * ground_plane.h, on the finder's own buffers), the rest clustered, each
 * cluster of the right size tested for a plane, the triangle's edge points
 * taken on each scan line and the known triangle fitted to them; the
 * reflector origin follows from the target description (target.h). All the
 * working memory is in a context made once (ra_lidar_target_ctx_new): a
 * revolution allocates nothing. */
#ifndef RADALIGN_LIDAR_TARGET_H
#define RADALIGN_LIDAR_TARGET_H

#ifdef __cplusplus
extern "C" {
#endif

#include <stddef.h>
#include <stdint.h>

#include "radalign/target.h"

struct ra_lidar_pt {
	float x, y, z;
	float azimuth_deg; /* the laser's azimuth, for the scan-line edges */
	uint8_t ring;
	uint8_t intensity;
};

struct ra_lidar_target_opts {
	double range_min_m, range_max_m;  /* where to look (default 1–8 m) */
	double ground_tolerance_m;        /* points this close to the ground plane are ground (0.08) */
	double cluster_tolerance_m;       /* neighbour distance within a cluster (0.3) */
	double plane_tolerance_m;         /* plane inlier distance (0.05) */
	double azimuth_step_deg;          /* the sensor's horizontal step, for the edge correction (0.166) */
	int ground_only;                  /* the ground plane only, no target search (what
					   * ra_ground_plane_fit does alone, with the same plane) */
};

void ra_lidar_target_opts_default(struct ra_lidar_target_opts *o);

enum ra_lidar_target_status {
	RA_LT_FOUND = 0,
	RA_LT_NOTHING,       /* no cluster left after the ground */
	RA_LT_WRONG_SIZE,    /* clusters, none the target's size */
	RA_LT_NOT_PLANAR,
	RA_LT_TOO_FEW_LINES, /* fewer than 2 scan lines on the target */
	RA_LT_OCCLUDED,      /* the edges do not fit the triangle */
	RA_LT_ERROR,         /* an internal failure (see the message) */
};

const char *ra_lidar_target_status_name(enum ra_lidar_target_status s);

struct ra_lidar_target_fix {
	enum ra_lidar_target_status status;
	double reflector[3];   /* the reflector origin, LiDAR frame, m */
	double cov[9];         /* its covariance, m² */
	double normal[3];      /* the triangle's normal, towards the sensor */
	unsigned lines;        /* scan lines on the target */
	unsigned points;       /* points on its plane */
	double edge_rms_m;     /* residual of the edge fit */
	char reason[96];       /* for anything but RA_LT_FOUND */
	/* the ground plane found on the way (also when the target is not):
	 * n·x + d = 0 with n up, and the share of the points within range on it;
	 * bit for bit what ra_ground_plane_fit gives with the same range and
	 * tolerance */
	int ground_valid;
	double ground_normal[3], ground_d, ground_share;
};

/* The finder's buffers for revolutions of up to max_points points, taken
 * here once and reused by every ra_lidar_target_find (their pages are
 * touched as revolutions need them). 0, -EINVAL or -ENOMEM. */
struct ra_lidar_target_ctx;
int ra_lidar_target_ctx_new(size_t max_points, struct ra_lidar_target_ctx **out);
void ra_lidar_target_ctx_free(struct ra_lidar_target_ctx *ctx);

/* Look for the target among pts[0..n), n <= the context's max_points.
 * Returns 0 (see fix->status), -EINVAL for bad arguments, -E2BIG for too
 * many points. Allocates nothing; catches every exception. One context
 * serves one thread at a time. */
int ra_lidar_target_find(struct ra_lidar_target_ctx *ctx, const struct ra_lidar_pt *pts, size_t n,
			 const struct ra_target *t, const struct ra_lidar_target_opts *o,
			 struct ra_lidar_target_fix *fix);

#ifdef __cplusplus
}
#endif

#endif
