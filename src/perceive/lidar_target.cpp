// LiDAR target localisation. The ground plane (RANSAC), the clustering
// and each cluster's plane (RANSAC), then the triangle fit on the
// scan-line edges, a small linear least squares.
//
// Memory: everything a revolution needs lives in ra_lidar_target_ctx, sized
// at creation for the largest revolution. PCL's SACSegmentation and
// EuclideanClusterExtraction were used here before; they allocate on every
// call (a new model, sampler and kd-tree each time, index vectors grown
// point by point: some 26,700 allocations and 48 MB per revolution, 44 MB
// of it in the clustering), so the RANSAC and the clustering are our own,
// over preallocated buffers. PCL still holds the clouds and does the plane
// refit (computeMeanAndCovarianceMatrix, eigen33: loops over a cloud and a
// closed-form 3x3 eigensolver, no allocation).
//
// Triangle fit: in the target plane, with u horizontal and v up, an upright
// triangle of base b and height h with centroid (cu, cv) has its side edges
// at u = cu ∓ (b/2h)·(cv + 2h/3 − v). On each scan line the leftmost and
// rightmost points give the line's middle (= cu) and its width
// (= (b/h)·(cv + 2h/3 − v)); both are linear in (cu, cv). The last point on
// the target lies half a step inside the true edge on average, so each
// width gets one azimuth step (at that range) back.
#include "radalign/lidar_target.h"
#include "util/units.h"

#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <vector>

namespace {


typedef pcl::PointCloud<pcl::PointXYZ> Cloud;

void set_reason(ra_lidar_target_fix *f, ra_lidar_target_status s, const char *msg)
{
	f->status = s;
	std::snprintf(f->reason, sizeof f->reason, "%s", msg);
}

struct Line {
	double umin, umax, v, range;
	unsigned n;
};

// A fixed array whose pages the kernel maps only when first written (new[]
// of a trivial type does not touch it): the worst case is reserved, the
// resident memory is what revolutions have needed so far.
template <typename T> struct Buf {
	std::unique_ptr<T[]> p;
	void init(size_t n) { p.reset(new T[n]); }
	T &operator[](size_t i) { return p[i]; }
	const T &operator[](size_t i) const { return p[i]; }
};

// A point in the clustering, sorted by its grid cell.
struct CellPt {
	uint64_t key;
	float x, y, z;
	int roi; // index into the region of interest
};

// An occupied grid cell: its points are sorted[start, end); those before
// free are in a cluster already, so a search scans [free, end) only.
struct Cell {
	uint64_t key;
	uint32_t start, end, free;
	int32_t nb[9]; // per (dx, dy): the first cell at or after (x+dx, y+dy, z−1), −1 before computed
};

struct QPt {
	float x, y, z;
	uint32_t cell;
};

struct Cluster {
	uint32_t start, size; // in clustered[]
};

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

} // namespace

struct ra_lidar_target_ctx {
	size_t cap;
	Cloud roi;             // the points within the search range
	Buf<uint32_t> roi_src; // their index in the revolution
	Cloud sparse;          // every 8th of them, for the ground's RANSAC
	Buf<int> rest;         // roi points off the ground
	Buf<CellPt> sorted;
	Buf<Cell> cells;
	Buf<QPt> queue;        // the clustering's breadth-first queue
	Buf<int> clustered;    // roi indices, cluster after cluster
	Buf<Cluster> clusters;
	Cloud cpts;            // one cluster's points
	Buf<uint32_t> csrc;    // their index in the revolution
	pcl::Indices inliers;  // of a plane (reserved: push_back does not allocate)
	Line lines[256];       // per laser (ring)
	Line all[256], use[256];
};

namespace {

// RANSAC of a plane through cloud: three distinct random points a model,
// its inliers counted (|distance| < thr), the best kept over max_it samples;
// then the plane refitted to the best model's inliers (least squares: the
// smallest eigenvector of their covariance, as PCL's optimizeModelCoefficients
// does) and the inliers re-selected against it. With axis, a sample plane
// whose normal is further than eps from it counts no inliers (PCL's
// SACMODEL_PERPENDICULAR_PLANE). All max_it samples are drawn: PCL's adaptive
// stop (99% confidence of one outlier-free sample) ends after 3-5 samples
// when most points are inliers, and which of those few won moved the
// reflector by millimetres from one seed to the next; the whole budget costs
// ~0.3 ms a revolution and keeps the best-supported plane (bench: RMS 0.5-1 mm
// lower in every range band, the same with any seed). Returns false when no
// model was found; else coeff = (unit normal, d) and inl its inliers.
bool ransac_plane(const Cloud &c, double thr, int max_it, const Eigen::Vector3d *axis, double eps,
		  pcl::Indices &inl, double coeff[4])
{
	const size_t n = c.size();
	inl.clear();
	if (n < 3)
		return false;
	Rng rng{12345};
	const float fthr = (float)thr;
	const double cos_eps = std::cos(eps);
	int it = 0, skipped = 0;
	size_t best = 0;
	float bm[4] = {0, 0, 0, 0};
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
	if (!best)
		return false;
	for (size_t i = 0; i < n; i++)
		if (std::fabs(bm[0] * c[i].x + bm[1] * c[i].y + bm[2] * c[i].z + bm[3]) < fthr)
			inl.push_back((int)i);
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
		inl.clear();
		const float r0 = (float)m[0], r1 = (float)m[1], r2 = (float)m[2], r3 = (float)m[3];
		for (size_t i = 0; i < n; i++)
			if (std::fabs(r0 * c[i].x + r1 * c[i].y + r2 * c[i].z + r3) < fthr)
				inl.push_back((int)i);
	}
	std::memcpy(coeff, m, sizeof m);
	return true;
}

const int CELL_OFF = 1 << 20; // cell coordinates in 21 bits each

uint64_t cell_key(int ix, int iy, int iz)
{
	return ((uint64_t)(ix + CELL_OFF) << 42) | ((uint64_t)(iy + CELL_OFF) << 21) | (uint64_t)(iz + CELL_OFF);
}

// Euclidean clustering of the rest points, as PCL's EuclideanClusterExtraction
// defines it: the connected components of "closer than tol", kept when their
// size is in [min_size, max_size], largest first. On a grid of cells tol on a
// side, a point's neighbours lie in the 3x3x3 cells around its own; with the
// key's z lowest, each (dx, dy) column of three is one run of sorted cells.
// Returns the number of clusters.
size_t cluster(ra_lidar_target_ctx &x, size_t m, double tol, uint32_t min_size, uint32_t max_size)
{
	const double inv = 1.0 / tol;
	const float tol2 = (float)(tol * tol);
	for (size_t i = 0; i < m; i++) {
		const pcl::PointXYZ &p = x.roi[x.rest[i]];
		CellPt &q = x.sorted[i];
		q.key = cell_key((int)std::floor(p.x * inv), (int)std::floor(p.y * inv), (int)std::floor(p.z * inv));
		q.x = p.x, q.y = p.y, q.z = p.z;
		q.roi = x.rest[i];
	}
	// std::sort sorts in place (std::stable_sort would allocate)
	std::sort(&x.sorted[0], &x.sorted[0] + m, [](const CellPt &a, const CellPt &b) { return a.key < b.key; });
	size_t nc = 0;
	for (size_t i = 0; i < m; i++) {
		if (nc == 0 || x.cells[nc - 1].key != x.sorted[i].key) {
			Cell &c = x.cells[nc++];
			c.key = x.sorted[i].key;
			c.start = c.free = (uint32_t)i;
			c.nb[0] = -1;
		}
		x.cells[nc - 1].end = (uint32_t)i + 1;
	}
	size_t nq = 0, ncl = 0;
	for (size_t c0 = 0; c0 < nc; c0++) {
		while (x.cells[c0].free < x.cells[c0].end) {
			// a new cluster from the first free point of this cell
			Cell &s = x.cells[c0];
			const CellPt &q = x.sorted[s.free++];
			const size_t first = nq;
			x.queue[nq] = QPt{q.x, q.y, q.z, (uint32_t)c0};
			x.clustered[nq++] = q.roi;
			for (size_t h = first; h < nq; h++) {
				const QPt p = x.queue[h];
				Cell &pc = x.cells[p.cell];
				if (pc.nb[0] < 0) {
					for (int dx = -1, j = 0; dx <= 1; dx++)
						for (int dy = -1; dy <= 1; dy++, j++) {
							uint64_t k = pc.key + (uint64_t)((int64_t)dx * (1ll << 42) + (int64_t)dy * (1ll << 21) - 1);
							const Cell *e = std::lower_bound(&x.cells[0], &x.cells[0] + nc, k,
									[](const Cell &c, uint64_t v) { return c.key < v; });
							pc.nb[j] = (int32_t)(e - &x.cells[0]);
						}
				}
				for (int j = 0; j < 9; j++) {
					const uint64_t last =
					    pc.key + (uint64_t)((int64_t)(j / 3 - 1) * (1ll << 42) + (int64_t)(j % 3 - 1) * (1ll << 21) + 1);
					for (size_t ci = (size_t)pc.nb[j]; ci < nc && x.cells[ci].key <= last; ci++) {
						Cell &nb = x.cells[ci];
						for (uint32_t i = nb.free; i < nb.end; i++) {
							CellPt &r = x.sorted[i];
							float dx = r.x - p.x, dy = r.y - p.y, dz = r.z - p.z;
							if (dx * dx + dy * dy + dz * dz > tol2)
								continue;
							x.queue[nq] = QPt{r.x, r.y, r.z, (uint32_t)ci};
							x.clustered[nq++] = r.roi;
							std::swap(r, x.sorted[nb.free++]);
						}
					}
				}
			}
			uint32_t size = (uint32_t)(nq - first);
			if (size >= min_size && size <= max_size)
				x.clusters[ncl++] = Cluster{(uint32_t)first, size};
		}
	}
	std::sort(&x.clusters[0], &x.clusters[0] + ncl,
		  [](const Cluster &a, const Cluster &b) { return a.size > b.size || (a.size == b.size && a.start < b.start); });
	return ncl;
}

} // namespace

extern "C" {

const char *ra_lidar_target_status_name(enum ra_lidar_target_status s)
{
	switch (s) {
	case RA_LT_FOUND: return "found";
	case RA_LT_NOTHING: return "nothing";
	case RA_LT_WRONG_SIZE: return "wrong_size";
	case RA_LT_NOT_PLANAR: return "not_planar";
	case RA_LT_TOO_FEW_LINES: return "too_few_lines";
	case RA_LT_OCCLUDED: return "occluded";
	case RA_LT_ERROR: return "error";
	}
	return "?";
}

void ra_lidar_target_opts_default(struct ra_lidar_target_opts *o)
{
	o->range_min_m = 1.0;
	o->range_max_m = 8.0;
	o->ground_tolerance_m = 0.08;
	o->ground_only = 0;
	o->cluster_tolerance_m = 0.3;
	o->plane_tolerance_m = 0.05;
	o->azimuth_step_deg = 0.166;
}

int ra_lidar_target_ctx_new(size_t max_points, struct ra_lidar_target_ctx **out)
{
	if (!out || max_points == 0 || max_points > (size_t)INT32_MAX)
		return -EINVAL;
	*out = nullptr;
	try {
		std::unique_ptr<ra_lidar_target_ctx> x(new ra_lidar_target_ctx);
		x->cap = max_points;
		x->roi.reserve(max_points);
		x->roi_src.init(max_points);
		x->sparse.reserve(max_points / 8 + 1);
		x->rest.init(max_points);
		x->sorted.init(max_points);
		x->cells.init(max_points);
		x->queue.init(max_points);
		x->clustered.init(max_points);
		x->clusters.init(max_points);
		x->cpts.reserve(max_points);
		x->csrc.init(max_points);
		x->inliers.reserve(max_points);
		*out = x.release();
		return 0;
	} catch (...) {
		return -ENOMEM;
	}
}

void ra_lidar_target_ctx_free(struct ra_lidar_target_ctx *ctx)
{
	delete ctx;
}

int ra_lidar_target_find(struct ra_lidar_target_ctx *ctx, const struct ra_lidar_pt *pts, size_t n,
			 const struct ra_target *t, const struct ra_lidar_target_opts *opt,
			 struct ra_lidar_target_fix *fix)
{
	if (!ctx || !pts || !t || !fix)
		return -EINVAL;
	std::memset(fix, 0, sizeof *fix);
	if (n > ctx->cap) {
		set_reason(fix, RA_LT_ERROR, "more points than the finder was made for");
		return -E2BIG;
	}
	ra_lidar_target_opts def;
	if (!opt) {
		ra_lidar_target_opts_default(&def);
		opt = &def;
	}
	// the grid's cell coordinates must fit their 21 bits (the config allows far less)
	if (!(opt->cluster_tolerance_m > 0) || !(opt->range_max_m / opt->cluster_tolerance_m < CELL_OFF / 2)) {
		set_reason(fix, RA_LT_ERROR, "cluster tolerance too small for the search range");
		return 0;
	}
	ra_lidar_target_ctx &x = *ctx;
	try {
		// 1. the region of interest
		x.roi.clear();
		for (size_t i = 0; i < n; i++) {
			double r = std::sqrt(pts[i].x * pts[i].x + pts[i].y * pts[i].y + pts[i].z * pts[i].z);
			if (r < opt->range_min_m || r > opt->range_max_m)
				continue;
			x.roi_src[x.roi.size()] = (uint32_t)i;
			x.roi.push_back(pcl::PointXYZ(pts[i].x, pts[i].y, pts[i].z));
		}
		const size_t nroi = x.roi.size();
		if (nroi < 30) {
			set_reason(fix, RA_LT_NOTHING, "no returns within the search range");
			return 0;
		}
		// 2. the ground: the dominant plane roughly perpendicular to the
		// sensor's z, found on every 8th point (it has thousands), then every
		// point judged against it
		x.sparse.clear();
		for (size_t i = 0; i < nroi; i += 8)
			x.sparse.push_back(x.roi[i]);
		const Eigen::Vector3d zaxis(0, 0, 1);
		double gn[4] = {0, 0, 1, 0};
		const bool ground = ransac_plane(x.sparse, opt->ground_tolerance_m / 2, 60, &zaxis, 20.0 * RA_DEG, x.inliers, gn);
		size_t on_ground = 0, nrest = 0;
		for (size_t i = 0; i < nroi; i++) {
			const auto &p = x.roi[i];
			double d = gn[0] * p.x + gn[1] * p.y + gn[2] * p.z + gn[3];
			if (std::fabs(d) <= opt->ground_tolerance_m)
				on_ground++;
			else
				x.rest[nrest++] = (int)i;
		}
		if (ground) {
			// the ground's normal pointing up (towards the sensor above it)
			double sgn = gn[3] >= 0 ? 1.0 : -1.0;
			fix->ground_valid = 1;
			for (int k = 0; k < 3; k++)
				fix->ground_normal[k] = sgn * gn[k];
			fix->ground_d = sgn * gn[3];
			fix->ground_share = (double)on_ground / (double)nroi;
		}
		if (opt->ground_only) {
			set_reason(fix, RA_LT_NOTHING, "the ground only (no target search)");
			return 0;
		}
		if (nrest < 10) {
			set_reason(fix, RA_LT_NOTHING, "nothing above the ground within the search range");
			return 0;
		}
		// 3. clusters
		const size_t nclusters = cluster(x, nrest, opt->cluster_tolerance_m, 8, 20000);
		if (nclusters == 0) {
			set_reason(fix, RA_LT_NOTHING, "no cluster above the ground");
			return 0;
		}
		const double diag = std::sqrt(t->base_m * t->base_m + t->height_m * t->height_m);
		ra_lidar_target_status best_status = RA_LT_WRONG_SIZE;
		const char *best_reason = "no cluster of the target's size";
		bool found = false;
		ra_lidar_target_fix best{};
		for (size_t ci = 0; ci < nclusters; ci++) {
			const Cluster cl = x.clusters[ci];
			const int *members = &x.clustered[cl.start];
			// 4. size: the target fits in a sphere of its diagonal (plus the stand below)
			Eigen::Vector3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
			for (uint32_t k = 0; k < cl.size; k++) {
				const auto &p = x.roi[members[k]];
				lo = lo.cwiseMin(Eigen::Vector3d(p.x, p.y, p.z));
				hi = hi.cwiseMax(Eigen::Vector3d(p.x, p.y, p.z));
			}
			Eigen::Vector3d ext = hi - lo;
			double horiz = std::sqrt(ext.x() * ext.x() + ext.y() * ext.y());
			if (horiz > diag * 1.3 || horiz < t->base_m * 0.3)
				continue;
			// 5. the plane of the triangle
			x.cpts.clear();
			for (uint32_t k = 0; k < cl.size; k++) {
				x.csrc[k] = x.roi_src[members[k]];
				x.cpts.push_back(x.roi[members[k]]);
			}
			double pc[4];
			const bool planar = ransac_plane(x.cpts, opt->plane_tolerance_m, 100, nullptr, 0, x.inliers, pc);
			if (!planar || x.inliers.size() < 0.6 * x.cpts.size()) {
				if (best_status == RA_LT_WRONG_SIZE) {
					best_status = RA_LT_NOT_PLANAR;
					best_reason = "a cluster of the target's size is not planar";
				}
				continue;
			}
			Eigen::Vector3d nrm(pc[0], pc[1], pc[2]); // unit
			double d0 = pc[3];
			if (d0 < 0) { // orient the normal towards the sensor (origin)
				nrm = -nrm;
				d0 = -d0;
			}
			// a target stands upright: its normal is nearly horizontal
			Eigen::Vector3d up(gn[0], gn[1], gn[2]);
			if (std::fabs(nrm.dot(up)) > std::sin(30.0 * RA_DEG)) {
				if (best_status == RA_LT_WRONG_SIZE) {
					best_status = RA_LT_NOT_PLANAR;
					best_reason = "the plane found is not upright";
				}
				continue;
			}
			Eigen::Vector3d ev = (up - nrm * nrm.dot(up)).normalized(); // v: up in the plane
			Eigen::Vector3d eu = ev.cross(nrm).normalized();             // u: horizontal in the plane
			// 6. edges per scan line (laser ring), in ring order
			bool seen[256] = {false};
			double res2 = 0;
			for (int idx : x.inliers) {
				const ra_lidar_pt &q = pts[x.csrc[idx]];
				Eigen::Vector3d p(q.x, q.y, q.z);
				double dist = nrm.dot(p) + d0;
				res2 += dist * dist;
				double u = eu.dot(p), v = ev.dot(p);
				Line &l = x.lines[q.ring];
				if (!seen[q.ring]) {
					seen[q.ring] = true;
					l = Line{u, u, v, p.norm(), 1};
				} else {
					l.umin = std::min(l.umin, u);
					l.umax = std::max(l.umax, u);
					l.v += v;
					l.range += p.norm();
					l.n++;
				}
			}
			size_t nall = 0, nuse = 0;
			for (int r = 0; r < 256; r++) {
				if (!seen[r])
					continue;
				Line l = x.lines[r];
				l.v /= l.n;
				l.range /= l.n;
				if (l.n >= 3)
					x.all[nall++] = l;
			}
			// the stand's post sits in the plane too: below the widest line
			// (the base) only the post is left, much narrower; drop those lines
			double wmax = 0, vbase = 0;
			for (size_t k = 0; k < nall; k++) {
				const Line &l = x.all[k];
				if (l.umax - l.umin > wmax) {
					wmax = l.umax - l.umin;
					vbase = l.v;
				}
			}
			for (size_t k = 0; k < nall; k++) {
				const Line &l = x.all[k];
				double w = l.umax - l.umin;
				/* narrower than this is the post, or the very tip */
				bool wide = w >= std::max(0.08, 3 * opt->azimuth_step_deg * RA_DEG * l.range);
				if (wide && (l.v >= vbase - 1e-6 || w >= 0.8 * wmax))
					x.use[nuse++] = l;
			}
			const Line *use = x.use;
			// a triangle of the described size shows a line at least half its base wide
			if (wmax < 0.5 * t->base_m && nuse >= 2) {
				if (best_status == RA_LT_WRONG_SIZE || best_status == RA_LT_NOT_PLANAR) {
					best_status = RA_LT_WRONG_SIZE;
					best_reason = "a planar cluster, but narrower than half the target's base";
				}
				continue;
			}
			if (nuse < 2) {
				if (best_status < RA_LT_TOO_FEW_LINES || best_status == RA_LT_WRONG_SIZE ||
				    best_status == RA_LT_NOT_PLANAR) {
					best_status = RA_LT_TOO_FEW_LINES;
					best_reason = "fewer than 2 scan lines cross the triangle (out of view, too far, or only the stand seen)";
				}
				continue;
			}
			// 7. the triangle: cu from the middles, cv from the widths
			const double b = t->base_m, h = t->height_m;
			double su = 0, sv = 0;
			for (const Line *l_ = use; l_ < use + nuse; l_++) {
				const Line &l = *l_;
				double w = (l.umax - l.umin) + opt->azimuth_step_deg * RA_DEG * l.range;
				su += 0.5 * (l.umin + l.umax);
				sv += w * h / b + l.v;
			}
			double cu = su / nuse, cv = sv / nuse - 2.0 * h / 3.0;
			double ru = 0, rw = 0;
			bool bad_width = false;
			for (const Line *l_ = use; l_ < use + nuse; l_++) {
				const Line &l = *l_;
				double w = (l.umax - l.umin) + opt->azimuth_step_deg * RA_DEG * l.range;
				double wpred = (b / h) * (cv + 2.0 * h / 3.0 - l.v);
				ru += std::pow(0.5 * (l.umin + l.umax) - cu, 2);
				rw += std::pow(w - wpred, 2);
				if (w > b * 1.15)
					bad_width = true;
			}
			double m = (double)nuse;
			double edge_rms = std::sqrt((ru + rw) / (2 * m));
			if (bad_width || edge_rms > 0.06) {
				if (best_status != RA_LT_OCCLUDED) {
					best_status = RA_LT_OCCLUDED;
					best_reason = bad_width ? "a scan line is wider than the triangle" :
								  "the edges do not fit the triangle (partly hidden?)";
				}
				continue;
			}
			// 8. the reflector: behind the triangle's centroid by the target's offsets
			Eigen::Vector3d on_plane = -d0 * nrm; // the plane point nearest the origin
			Eigen::Vector3d centroid = on_plane + eu * (cu - eu.dot(on_plane)) + ev * (cv - ev.dot(on_plane));
			Eigen::Vector3d refl = centroid - nrm * t->triangle_offset_x - ev * t->triangle_center_z;
			// covariance: plane depth from its residual, u and v from the edge residuals
			double n_in = (double)x.inliers.size();
			double var_n = std::max(res2 / n_in, 1e-6) / n_in;
			double su2 = std::max(ru / std::max(m - 1, 1.0), 1e-6) / m;
			double sv2 = std::max(rw / std::max(m - 1, 1.0), 1e-6) * (h / b) * (h / b) / m;
			Eigen::Matrix3d B;
			B.col(0) = nrm;
			B.col(1) = eu;
			B.col(2) = ev;
			Eigen::Matrix3d C = B * Eigen::Vector3d(var_n, su2, sv2).asDiagonal() * B.transpose();
			ra_lidar_target_fix f{};
			f.status = RA_LT_FOUND;
			for (int k = 0; k < 3; k++) {
				f.reflector[k] = refl[k];
				f.normal[k] = nrm[k];
				for (int j = 0; j < 3; j++)
					f.cov[k * 3 + j] = C(k, j);
			}
			f.lines = (unsigned)nuse;
			f.points = (unsigned)x.inliers.size();
			f.edge_rms_m = edge_rms;
			// two candidates: keep the one with more lines (then fewer residuals)
			if (!found || f.lines > best.lines || (f.lines == best.lines && f.edge_rms_m < best.edge_rms_m))
				best = f;
			found = true;
		}
		if (found) {
			double g[3] = {fix->ground_normal[0], fix->ground_normal[1], fix->ground_normal[2]};
			double gd = fix->ground_d, gs = fix->ground_share;
			int gv = fix->ground_valid;
			*fix = best;
			fix->ground_valid = gv;
			std::memcpy(fix->ground_normal, g, sizeof g);
			fix->ground_d = gd;
			fix->ground_share = gs;
			return 0;
		}
		set_reason(fix, best_status, best_reason);
		return 0;
	} catch (const std::exception &e) {
		set_reason(fix, RA_LT_ERROR, e.what());
		return 0;
	} catch (...) {
		set_reason(fix, RA_LT_ERROR, "unknown exception");
		return 0;
	}
}

} // extern "C"
