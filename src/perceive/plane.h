/* SPDX-License-Identifier: Apache-2.0 */
/* The perceive wing's shared C++ parts (private, C++ only): the region of
 * interest, the RANSAC plane fit the ground and the target's plane both use,
 * and the ground plane's fit on a region already selected, which the target
 * finder calls on its own buffers. Nothing here allocates: the caller's
 * clouds and index vectors are reserved for the largest revolution. */
#ifndef RADALIGN_PERCEIVE_PLANE_H
#define RADALIGN_PERCEIVE_PLANE_H

#ifndef __cplusplus
#error "perceive/plane.h is for the wing's C++ modules"
#endif

#include "radalign/ground_plane.h"
#include "radalign/lidar_target.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/types.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace ra_perceive {

typedef pcl::PointCloud<pcl::PointXYZ> Cloud;

/* Fewer points than this within range: no ground, no target (nothing to
 * tell a plane from noise with). */
const size_t MIN_ROI_POINTS = 30;

/* The points of pts[0..n) whose range is within [rmin, rmax] into roi (in
 * order), and, when src is given, each one's index in pts. roi must be
 * reserved for n points. Returns roi.size(). */
size_t roi_select(const ra_lidar_pt *pts, size_t n, double rmin, double rmax, Cloud &roi, uint32_t *src);

/* RANSAC of a plane through c (|distance| < thr an inlier), over all max_it
 * samples, then refitted to the best model's inliers by least squares. With
 * axis, samples whose normal is further than eps (rad) from it count nothing.
 * false when no plane was found (coeff untouched); else coeff = (unit normal,
 * d) and inl its inliers (inl reserved for c.size()). */
bool ransac_plane(const Cloud &c, double thr, int max_it, const Eigen::Vector3d *axis, double eps,
		  pcl::Indices &inl, double coeff[4]);

/* The ground in roi (the points within range, at least MIN_ROI_POINTS):
 * the dominant plane within 20° of the sensor's z, found by RANSAC on every
 * 8th point into sparse (reserved for roi.size() / 8 + 1) with inl as
 * scratch, then every roi point judged against it (on it within tol_m).
 * coeff gets the plane as found, its normal's sign as the fit left it (when
 * none is found it is z = 0, against which the points are still judged);
 * out the plane with its normal up. With rest, the roi indices off the
 * plane go there and their count to *nrest. */
void ground_fit(const Cloud &roi, double tol_m, Cloud &sparse, pcl::Indices &inl, double coeff[4],
		ra_ground_plane *out, int *rest, size_t *nrest);

} // namespace ra_perceive

#endif
