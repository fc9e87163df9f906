/* SPDX-License-Identifier: Apache-2.0 */
/* The ground plane in one LiDAR revolution (C++ behind a C API): the
 * dominant plane within 20° of the sensor's z among the points within range,
 * found by RANSAC. The drive calls it alone, once a revolution; the target
 * finder (lidar_target.h) calls the same fit before its search and reports
 * the same plane in its fix. All the working memory is in a context made
 * once (ra_ground_plane_ctx_new): a revolution allocates nothing. */
#ifndef RADALIGN_GROUND_PLANE_H
#define RADALIGN_GROUND_PLANE_H

#include "radalign/ground.h"
#include "radalign/lidar_target.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

struct ra_ground_plane_opts {
	double range_min_m, range_max_m; /* the points used (default 1–8 m, as the finder's) */
	double tolerance_m;              /* points this close to the plane are on it (0.08) */
};

void ra_ground_plane_opts_default(struct ra_ground_plane_opts *o);

/* n·x + d = 0 in the LiDAR frame, n a unit normal pointing up (towards the
 * sensor above the plane), so d is the sensor's height above it. */
struct ra_ground_plane {
	int valid;            /* 0: fewer than 30 points in range, or no plane near level */
	double n[3], d;
	double share;         /* of the points within range, those on the plane */
	unsigned in_range;    /* points within range */
	unsigned on_plane;    /* of them within the tolerance of the plane */
};

/* A context for revolutions of up to max_points points into *out (NULL on
 * failure). 0, -EINVAL or -ENOMEM. */
struct ra_ground_plane_ctx;
int ra_ground_plane_ctx_new(size_t max_points, struct ra_ground_plane_ctx **out);
void ra_ground_plane_ctx_free(struct ra_ground_plane_ctx *ctx);

/* The ground plane among pts[0..n), n <= the context's max_points; opts may
 * be NULL (defaults). Returns 0 (out->valid says whether a plane was found),
 * -EINVAL for bad arguments, -E2BIG for too many points, -EIO for an internal
 * failure (out->valid 0 then too). Allocates nothing; catches every
 * exception. One context serves one thread at a time. */
int ra_ground_plane_fit(struct ra_ground_plane_ctx *ctx, const struct ra_lidar_pt *pts, size_t n,
			const struct ra_ground_plane_opts *opts, struct ra_ground_plane *out);

/* The revolution's observation for the drive's average (ground.h), taken at
 * time t; target says whether the target was found in that revolution.
 * -ENODATA (obs untouched) when g is not valid. */
int ra_ground_plane_obs(const struct ra_ground_plane *g, double t, int target, struct ra_ground_obs *obs);

#ifdef __cplusplus
}
#endif

#endif
