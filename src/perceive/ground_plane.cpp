/* SPDX-License-Identifier: Apache-2.0 */
// The ground plane of one revolution (radalign/ground_plane.h): the fit on
// a region of interest, shared with the target finder, and the plane's own
// C API for the drive.
#include "radalign/ground_plane.h"
#include "perceive/plane.h"
#include "util/units.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <new>

namespace ra_perceive {

void ground_fit(const Cloud &roi, double tol_m, Cloud &sparse, pcl::Indices &inl, double coeff[4],
		ra_ground_plane *out, int *rest, size_t *nrest)
{
	// the ground has thousands of points: every 8th finds the plane as well
	const size_t nroi = roi.size();
	sparse.clear();
	for (size_t i = 0; i < nroi; i += 8)
		sparse.push_back(roi[i]);
	const Eigen::Vector3d zaxis(0, 0, 1);
	coeff[0] = 0, coeff[1] = 0, coeff[2] = 1, coeff[3] = 0;
	const bool ground = ransac_plane(sparse, tol_m / 2, 60, &zaxis, 20.0 * RA_DEG, inl, coeff);
	size_t on_ground = 0, off = 0;
	for (size_t i = 0; i < nroi; i++) {
		const auto &p = roi[i];
		double d = coeff[0] * p.x + coeff[1] * p.y + coeff[2] * p.z + coeff[3];
		if (std::fabs(d) <= tol_m)
			on_ground++;
		else if (rest)
			rest[off++] = (int)i;
	}
	if (nrest)
		*nrest = off;
	std::memset(out, 0, sizeof *out);
	out->in_range = (unsigned)nroi;
	out->on_plane = (unsigned)on_ground;
	if (!ground)
		return;
	// the normal pointing up (towards the sensor above the plane)
	const double sgn = coeff[3] >= 0 ? 1.0 : -1.0;
	out->valid = 1;
	for (int k = 0; k < 3; k++)
		out->n[k] = sgn * coeff[k];
	out->d = sgn * coeff[3];
	out->share = (double)on_ground / (double)nroi;
}

} // namespace ra_perceive

using ra_perceive::Cloud;

struct ra_ground_plane_ctx {
	size_t cap;
	Cloud roi;            // the points within range
	Cloud sparse;         // every 8th of them, for the RANSAC
	pcl::Indices inliers; // the RANSAC's (reserved: push_back does not allocate)
};

extern "C" {

void ra_ground_plane_opts_default(struct ra_ground_plane_opts *o)
{
	// the target finder's defaults (ra_lidar_target_opts_default), so the
	// drive's plane is the one the finder reports
	o->range_min_m = 1.0;
	o->range_max_m = 8.0;
	o->tolerance_m = 0.08;
}

int ra_ground_plane_ctx_new(size_t max_points, struct ra_ground_plane_ctx **out)
{
	if (!out)
		return -EINVAL;
	*out = nullptr;
	if (max_points == 0 || max_points > (size_t)INT32_MAX)
		return -EINVAL;
	try {
		std::unique_ptr<ra_ground_plane_ctx> x(new ra_ground_plane_ctx);
		x->cap = max_points;
		x->roi.reserve(max_points);
		x->sparse.reserve(max_points / 8 + 1);
		x->inliers.reserve(max_points / 8 + 1);
		*out = x.release();
		return 0;
	} catch (...) {
		return -ENOMEM;
	}
}

void ra_ground_plane_ctx_free(struct ra_ground_plane_ctx *ctx)
{
	delete ctx;
}

int ra_ground_plane_fit(struct ra_ground_plane_ctx *ctx, const struct ra_lidar_pt *pts, size_t n,
			const struct ra_ground_plane_opts *opts, struct ra_ground_plane *out)
{
	if (!ctx || !pts || !out)
		return -EINVAL;
	std::memset(out, 0, sizeof *out);
	if (n > ctx->cap)
		return -E2BIG;
	ra_ground_plane_opts def;
	if (!opts) {
		ra_ground_plane_opts_default(&def);
		opts = &def;
	}
	try {
		const size_t nroi = ra_perceive::roi_select(pts, n, opts->range_min_m, opts->range_max_m, ctx->roi, nullptr);
		if (nroi < ra_perceive::MIN_ROI_POINTS) {
			out->in_range = (unsigned)nroi;
			return 0;
		}
		double coeff[4];
		ra_perceive::ground_fit(ctx->roi, opts->tolerance_m, ctx->sparse, ctx->inliers, coeff, out, nullptr,
					nullptr);
		return 0;
	} catch (...) {
		std::memset(out, 0, sizeof *out);
		return -EIO;
	}
}

int ra_ground_plane_obs(const struct ra_ground_plane *g, double t, int target, struct ra_ground_obs *obs)
{
	if (!g || !obs || !g->valid)
		return -ENODATA;
	obs->t = t;
	for (int k = 0; k < 3; k++)
		obs->n[k] = (float)g->n[k];
	obs->share = (float)g->share;
	obs->height = (float)g->d;
	obs->change = NAN; // one revolution alone: no motion evidence
	obs->target = target != 0;
	return 0;
}

} // extern "C"
