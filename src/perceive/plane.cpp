/* SPDX-License-Identifier: Apache-2.0 */
// The region of interest and the RANSAC plane fit shared by the ground plane
// and the LiDAR target finder (perceive/plane.h).
//
// PCL's SACSegmentation was used here before; it allocates on every call (a
// new model and sampler each time, index vectors grown point by point), so
// the RANSAC is our own, over the caller's preallocated buffers. PCL still
// holds the clouds and does the refit (computeMeanAndCovarianceMatrix,
// eigen33: a loop over a cloud and a closed-form 3x3 eigensolver, no
// allocation).
#include "perceive/plane.h"

#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>

#include <cmath>
#include <cstring>

namespace ra_perceive {

namespace {

// A small, fixed-seed generator: each RANSAC run starts from the same seed,
// so a revolution's result depends on its points only (not on what came
// before it, which differs between a paced and a fast replay).
struct Rng {
	uint64_t s;
	uint64_t next()
	{
		uint64_t z = (s += 0x9E3779B97F4A7C15ull);
		z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
		z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
		return z ^ (z >> 31);
	}
	size_t below(size_t n) { return (size_t)(next() % n); }
};

// The sampling: three distinct random points a model, its inliers counted,
// the best kept (as float coefficients) over max_it samples. Returns the
// best model's inlier count, 0 when no model was found.
size_t best_sample(const Cloud &c, float fthr, int max_it, const Eigen::Vector3d *axis, double eps, float bm[4])
{
	const size_t n = c.size();
	Rng rng{12345};
	const double cos_eps = std::cos(eps);
	int it = 0, skipped = 0;
	size_t best = 0;
	while (it < max_it && skipped < 10 * max_it) {
		size_t a = rng.below(n), b = rng.below(n), d = rng.below(n);
		if (a == b || a == d || b == d) {
			skipped++;
			continue;
		}
		Eigen::Vector3d p0(c[a].x, c[a].y, c[a].z), p1(c[b].x, c[b].y, c[b].z), p2(c[d].x, c[d].y, c[d].z);
		Eigen::Vector3d nr = (p1 - p0).cross(p2 - p0);
		double len = nr.norm();
		if (!(len > 1e-12)) { // collinear: no plane
			skipped++;
			continue;
		}
		nr /= len;
		size_t cnt = 0;
		if (!axis || std::fabs(nr.dot(*axis)) >= cos_eps) {
			const float m0 = (float)nr.x(), m1 = (float)nr.y(), m2 = (float)nr.z(), m3 = (float)-nr.dot(p0);
			for (size_t i = 0; i < n; i++)
				cnt += std::fabs(m0 * c[i].x + m1 * c[i].y + m2 * c[i].z + m3) < fthr;
			if (cnt > best) {
				best = cnt;
				bm[0] = m0, bm[1] = m1, bm[2] = m2, bm[3] = m3;
			}
		}
		it++;
	}
	return best;
}

// The points of c within fthr of the plane m (float arithmetic, as counted).
void select_inliers(const Cloud &c, const float m[4], float fthr, pcl::Indices &inl)
{
	inl.clear();
	for (size_t i = 0; i < c.size(); i++)
		if (std::fabs(m[0] * c[i].x + m[1] * c[i].y + m[2] * c[i].z + m[3]) < fthr)
			inl.push_back((int)i);
}

} // namespace

size_t roi_select(const ra_lidar_pt *pts, size_t n, double rmin, double rmax, Cloud &roi, uint32_t *src)
{
	roi.clear();
	for (size_t i = 0; i < n; i++) {
		double r = std::sqrt(pts[i].x * pts[i].x + pts[i].y * pts[i].y + pts[i].z * pts[i].z);
		if (r < rmin || r > rmax)
			continue;
		if (src)
			src[roi.size()] = (uint32_t)i;
		roi.push_back(pcl::PointXYZ(pts[i].x, pts[i].y, pts[i].z));
	}
	return roi.size();
}

// The refit is least squares (the smallest eigenvector of the inliers'
// covariance, as PCL's optimizeModelCoefficients does), the inliers then
// re-selected against it. With axis, this is PCL's
// SACMODEL_PERPENDICULAR_PLANE. All max_it samples are drawn: PCL's adaptive
// stop (99% confidence of one outlier-free sample) ends after 3-5 samples
// when most points are inliers, and which of those few won moved the
// reflector by millimetres from one seed to the next; the whole budget costs
// ~0.3 ms a revolution and keeps the best-supported plane (bench: RMS 0.5-1 mm
// lower in every range band, the same with any seed).
bool ransac_plane(const Cloud &c, double thr, int max_it, const Eigen::Vector3d *axis, double eps,
		  pcl::Indices &inl, double coeff[4])
{
	inl.clear();
	if (c.size() < 3)
		return false;
	const float fthr = (float)thr;
	float bm[4] = {0, 0, 0, 0};
	if (!best_sample(c, fthr, max_it, axis, eps, bm))
		return false;
	select_inliers(c, bm, fthr, inl);
	double m[4] = {bm[0], bm[1], bm[2], bm[3]};
	if (inl.size() > 3) {
		Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
		Eigen::Vector4d centroid = Eigen::Vector4d::Zero();
		pcl::computeMeanAndCovarianceMatrix(c, inl, cov, centroid);
		double ev;
		Eigen::Vector3d nv;
		pcl::eigen33(cov, ev, nv);
		if (std::isfinite(nv.x()) && nv.norm() > 0.5) {
			nv.normalize();
			m[0] = nv.x(), m[1] = nv.y(), m[2] = nv.z();
			m[3] = -nv.dot(centroid.head<3>());
		}
		const float r[4] = {(float)m[0], (float)m[1], (float)m[2], (float)m[3]};
		select_inliers(c, r, fthr, inl);
	}
	std::memcpy(coeff, m, sizeof m);
	return true;
}

} // namespace ra_perceive
