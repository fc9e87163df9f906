/* SPDX-License-Identifier: Apache-2.0 */
// LiDAR target localisation. The ground plane (perceive/ground_plane.cpp),
// the clustering and each cluster's plane (RANSAC, perceive/plane.cpp), then
// the triangle fit on the scan-line edges, a small linear least squares.
//
// Memory: everything a revolution needs lives in ra_lidar_target_ctx, sized
// at creation for the largest revolution. PCL's EuclideanClusterExtraction
// was used here before; it allocates on every call (a new kd-tree each time,
// index vectors grown point by point: with PCL's RANSAC some 26,700
// allocations and 48 MB per revolution, 44 MB of it in the clustering), so
// the clustering is our own, over preallocated buffers. PCL still holds the
// clouds and does the plane refits.
//
// Triangle fit: in the target plane, with u horizontal and v up, an upright
// triangle of base b and height h with centroid (cu, cv) has its side edges
// at u = cu ∓ (b/2h)·(cv + 2h/3 − v). On each scan line the leftmost and
// rightmost points give the line's middle (= cu) and its width
// (= (b/h)·(cv + 2h/3 − v)); both are linear in (cu, cv). The last point on
// the target lies half a step inside the true edge on average, so each
// width gets one azimuth step (at that range) back.
#include "radalign/lidar_target.h"
#include "perceive/plane.h"
#include "util/units.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <new>

using ra_perceive::Cloud;

namespace {

void set_reason(ra_lidar_target_fix *f, ra_lidar_target_status s, const char *msg)
{
	f->status = s;
	std::snprintf(f->reason, sizeof f->reason, "%s", msg);
}

struct Line {
	double umin, umax, v, range;
	unsigned n;
	double su, suu, suv; // sums of u, u², u·v: the line's slope in the plane
	double slope;        // dv/du: a ring is a cone about the sensor's axis, so it
	                     // crosses an upright plane on a slant unless the sensor
	                     // is level and faces the plane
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

// A point of the clustering by its grid cell; sorted by cell, then by its
// place in the rest (so each cell's points are in the revolution's order).
struct CellKey {
	uint64_t key;
	uint32_t i; // index into the rest points
};

// An occupied grid cell: its points are [start, end) of the sorted arrays;
// those before free are in a cluster already, so a search scans [free, end)
// only.
struct Cell {
	uint64_t key;
	uint32_t start, end, free;
	uint32_t nl; // its occupied neighbours (itself included) are x.nblist[nl, nl + nn)
	int32_t nn;  // −1 before they are looked up
	float lo[3], hi[3]; // the box around its points
};

// The squared distance from (x, y, z) to a cell's box, in the arithmetic of
// the clustering's point test and never above that test's value for any
// point in the box (each term is at most the point's |dx|, and float
// rounding is monotonic), so a cell whose box is out of reach holds no
// neighbour.
float box_dist2(const Cell &c, float x, float y, float z)
{
	const float ex = std::max(std::max(c.lo[0] - x, x - c.hi[0]), 0.0f);
	const float ey = std::max(std::max(c.lo[1] - y, y - c.hi[1]), 0.0f);
	const float ez = std::max(std::max(c.lo[2] - z, z - c.hi[2]), 0.0f);
	return ex * ex + ey * ey + ez * ez;
}

struct QPt {
	float x, y, z;
	uint32_t cell;
};

struct Cluster {
	uint32_t start, size; // in clustered[]
};

} // namespace

struct ra_lidar_target_ctx {
	size_t cap;
	Cloud roi;             // the points within the search range
	Buf<uint32_t> roi_src; // their index in the revolution
	Cloud sparse;          // every 8th of them, for the ground's RANSAC
	Buf<int> rest;         // roi points off the ground
	Buf<CellKey> sorted, unsorted;
	Buf<uint32_t> hist;    // the counting sort's, HIST_CELLS
	Buf<float> sx, sy, sz; // the rest points by cell, as sorted
	Buf<int> sroi;         // and their roi indices
	Buf<Cell> cells;
	Buf<uint32_t> nblist;  // the cells' neighbour lists, 27 at most each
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

const int CELL_OFF = 1 << 20; // cell coordinates in 21 bits each
// The counting sort's cells: the box around the rest points, in cells, when
// it has at most this many (1-8 m at 0.3 m, 4 m high, is 54 x 54 x 14 =
// 41k); a larger box (a larger range or a finer tolerance) is sorted by
// comparison, to the same order.
const size_t HIST_CELLS = 1u << 17;

uint64_t cell_key(int ix, int iy, int iz)
{
	return ((uint64_t)(ix + CELL_OFF) << 42) | ((uint64_t)(iy + CELL_OFF) << 21) | (uint64_t)(iz + CELL_OFF);
}

bool key_less(const CellKey &a, const CellKey &b)
{
	return a.key < b.key || (a.key == b.key && a.i < b.i);
}

// x.unsorted[0..m) into x.sorted by (key, i). A stable counting sort on the
// cell's index within the points' box: linear, without the comparison
// sort's data-decided branches (std::sort by key alone took a fifth of the
// clustering in the slowest revolutions, falling back to its heap sort on
// the scan's order, and left each cell's points in an order of its own,
// which the RANSAC's samples then depended on).
void sort_cells(ra_lidar_target_ctx &x, size_t m)
{
	const uint64_t F = (1ull << 21) - 1;
	uint64_t lo[3] = {F, F, F}, hi[3] = {0, 0, 0};
	for (size_t i = 0; i < m; i++)
		for (int d = 0; d < 3; d++) {
			const uint64_t c = x.unsorted[i].key >> (42 - 21 * d) & F;
			lo[d] = std::min(lo[d], c), hi[d] = std::max(hi[d], c);
		}
	const uint64_t n1 = hi[1] - lo[1] + 1, n2 = hi[2] - lo[2] + 1;
	if (m == 0 || (hi[0] - lo[0] + 1) * n1 * n2 > HIST_CELLS) {
		std::copy(&x.unsorted[0], &x.unsorted[0] + m, &x.sorted[0]);
		std::sort(&x.sorted[0], &x.sorted[0] + m, key_less); // in place (std::stable_sort would allocate)
		return;
	}
	const size_t cells = (size_t)((hi[0] - lo[0] + 1) * n1 * n2);
	auto dense = [&](uint64_t k) {
		return (size_t)((((k >> 42 & F) - lo[0]) * n1 + ((k >> 21 & F) - lo[1])) * n2 + ((k & F) - lo[2]));
	};
	uint32_t *h = &x.hist[0];
	std::fill(h, h + cells, 0u);
	for (size_t i = 0; i < m; i++)
		h[dense(x.unsorted[i].key)]++;
	uint32_t at = 0;
	for (size_t c = 0; c < cells; c++) {
		const uint32_t k = h[c];
		h[c] = at;
		at += k;
	}
	for (size_t i = 0; i < m; i++)
		x.sorted[h[dense(x.unsorted[i].key)]++] = x.unsorted[i];
}

// The rest points sorted by grid cell into x.sx/sy/sz/sroi and the occupied
// cells into x.cells, each with the box around its points. Returns the cells.
size_t grid(ra_lidar_target_ctx &x, size_t m, double tol)
{
	const double inv = 1.0 / tol;
	for (size_t i = 0; i < m; i++) {
		const pcl::PointXYZ &p = x.roi[x.rest[i]];
		x.unsorted[i] = CellKey{cell_key((int)std::floor(p.x * inv), (int)std::floor(p.y * inv), (int)std::floor(p.z * inv)),
					(uint32_t)i};
	}
	sort_cells(x, m);
	size_t nc = 0;
	for (size_t i = 0; i < m; i++) {
		const int r = x.rest[x.sorted[i].i];
		const pcl::PointXYZ &q = x.roi[r];
		x.sx[i] = q.x, x.sy[i] = q.y, x.sz[i] = q.z, x.sroi[i] = r;
		if (nc == 0 || x.cells[nc - 1].key != x.sorted[i].key) {
			Cell &c = x.cells[nc++];
			c.key = x.sorted[i].key;
			c.start = c.free = (uint32_t)i;
			c.nn = -1;
			c.lo[0] = c.hi[0] = q.x, c.lo[1] = c.hi[1] = q.y, c.lo[2] = c.hi[2] = q.z;
		}
		Cell &c = x.cells[nc - 1];
		c.end = (uint32_t)i + 1;
		c.lo[0] = std::min(c.lo[0], q.x), c.hi[0] = std::max(c.hi[0], q.x);
		c.lo[1] = std::min(c.lo[1], q.y), c.hi[1] = std::max(c.hi[1], q.y);
		c.lo[2] = std::min(c.lo[2], q.z), c.hi[2] = std::max(c.hi[2], q.z);
	}
	return nc;
}

// The occupied cells of the 3x3x3 around cell c into its list (Cell.nl),
// once: column by column ((dx, dy) from (−1, −1)), each a run of sorted
// cells (z lowest in the key). nl is the list's end so far.
void neighbours(ra_lidar_target_ctx &x, Cell &c, size_t nc, uint32_t &nl)
{
	if (c.nn >= 0)
		return;
	c.nl = nl;
	for (int dx = -1; dx <= 1; dx++)
		for (int dy = -1; dy <= 1; dy++) {
			const uint64_t col = c.key + (uint64_t)((int64_t)dx * (1ll << 42) + (int64_t)dy * (1ll << 21));
			const Cell *e = std::lower_bound(&x.cells[0], &x.cells[0] + nc, col - 1,
							 [](const Cell &a, uint64_t v) { return a.key < v; });
			for (size_t ci = (size_t)(e - &x.cells[0]); ci < nc && x.cells[ci].key <= col + 1; ci++)
				x.nblist[nl++] = (uint32_t)ci;
		}
	c.nn = (int32_t)(nl - c.nl);
}

// The free points of cell ci within tol of p join the cluster: onto the
// queue, and swapped to the cell's front. Returns the queue's new length.
size_t claim(ra_lidar_target_ctx &x, Cell &nb, uint32_t ci, const QPt &p, float tol2, size_t nq)
{
	float *sx = &x.sx[0], *sy = &x.sy[0], *sz = &x.sz[0];
	int *sroi = &x.sroi[0];
	for (uint32_t i = nb.free; i < nb.end; i++) {
		const float dx = sx[i] - p.x, dy = sy[i] - p.y, dz = sz[i] - p.z;
		if (dx * dx + dy * dy + dz * dz > tol2)
			continue;
		x.queue[nq] = QPt{sx[i], sy[i], sz[i], ci};
		x.clustered[nq++] = sroi[i];
		const uint32_t f = nb.free++;
		std::swap(sx[i], sx[f]), std::swap(sy[i], sy[f]), std::swap(sz[i], sz[f]), std::swap(sroi[i], sroi[f]);
	}
	return nq;
}

// Euclidean clustering of the rest points, as PCL's EuclideanClusterExtraction
// defines it: the connected components of "closer than tol", kept when their
// size is in [min_size, max_size], largest first. On a grid of cells tol on a
// side, a point's neighbours lie in the 3x3x3 cells around its own (each
// cell's occupied ones listed once, neighbours()); a cell whose box is out
// of reach is passed by. Returns the number of clusters.
size_t cluster(ra_lidar_target_ctx &x, size_t m, double tol, uint32_t min_size, uint32_t max_size)
{
	const float tol2 = (float)(tol * tol);
	// a box further than this is out of reach: a hair beyond tol², so a few
	// ulps of rounding (or a fused multiply-add) cannot drop a neighbour
	const float reach2 = tol2 * 1.0001f;
	const size_t nc = grid(x, m, tol);
	size_t nq = 0, ncl = 0;
	uint32_t nl = 0;
	for (size_t c0 = 0; c0 < nc; c0++) {
		while (x.cells[c0].free < x.cells[c0].end) {
			// a new cluster from the first free point of this cell
			const uint32_t s = x.cells[c0].free++;
			const size_t first = nq;
			x.queue[nq] = QPt{x.sx[s], x.sy[s], x.sz[s], (uint32_t)c0};
			x.clustered[nq++] = x.sroi[s];
			for (size_t h = first; h < nq; h++) {
				const QPt p = x.queue[h];
				Cell &pc = x.cells[p.cell];
				neighbours(x, pc, nc, nl);
				for (const uint32_t *ci = &x.nblist[pc.nl], *end = ci + pc.nn; ci < end; ci++) {
					Cell &nb = x.cells[*ci];
					if (nb.free < nb.end && !(box_dist2(nb, p.x, p.y, p.z) > reach2))
						nq = claim(x, nb, *ci, p, tol2, nq);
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

// The best reason so far for not finding the target, over the clusters.
struct Outcome {
	ra_lidar_target_status status;
	const char *reason;
};

// The plane of a cluster, as the triangle's frame: unit normal towards the
// sensor (nrm·x + d0 = 0, d0 >= 0), v up in the plane, u horizontal in it.
struct Frame {
	Eigen::Vector3d nrm, eu, ev;
	double d0;
};

// The triangle fitted to the scan lines: its centroid (cu, cv) in the plane,
// the squared residuals of the middles (ru) and the widths (rw).
struct Tri {
	double cu, cv, ru, rw, edge_rms;
	bool bad_width;
};

// 1.–2. The region of interest and the ground in it (the fix gets the
// ground), the points off the ground into x.rest. false when the search
// ends here (the fix says why).
bool roi_and_ground(ra_lidar_target_ctx &x, const ra_lidar_pt *pts, size_t n, const ra_lidar_target_opts *opt,
		    ra_lidar_target_fix *fix, double gn[4], size_t &nrest)
{
	const size_t nroi = ra_perceive::roi_select(pts, n, opt->range_min_m, opt->range_max_m, x.roi, &x.roi_src[0]);
	if (nroi < ra_perceive::MIN_ROI_POINTS) {
		set_reason(fix, RA_LT_NOTHING, "no returns within the search range");
		return false;
	}
	ra_ground_plane g;
	ra_perceive::ground_fit(x.roi, opt->ground_tolerance_m, x.sparse, x.inliers, gn, &g, &x.rest[0], &nrest);
	if (g.valid) {
		fix->ground_valid = 1;
		for (int k = 0; k < 3; k++)
			fix->ground_normal[k] = g.n[k];
		fix->ground_d = g.d;
		fix->ground_share = g.share;
	}
	if (opt->ground_only) {
		set_reason(fix, RA_LT_NOTHING, "the ground only (no target search)");
		return false;
	}
	if (nrest < 10) {
		set_reason(fix, RA_LT_NOTHING, "nothing above the ground within the search range");
		return false;
	}
	return true;
}

// 4. Size: the target fits in a sphere of its diagonal (plus the stand below).
bool size_fits(const ra_lidar_target_ctx &x, const Cluster &cl, const ra_target *t)
{
	const double diag = std::sqrt(t->base_m * t->base_m + t->height_m * t->height_m);
	const int *members = &x.clustered[cl.start];
	Eigen::Vector3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
	for (uint32_t k = 0; k < cl.size; k++) {
		const auto &p = x.roi[members[k]];
		lo = lo.cwiseMin(Eigen::Vector3d(p.x, p.y, p.z));
		hi = hi.cwiseMax(Eigen::Vector3d(p.x, p.y, p.z));
	}
	Eigen::Vector3d ext = hi - lo;
	double horiz = std::sqrt(ext.x() * ext.x() + ext.y() * ext.y());
	return !(horiz > diag * 1.3 || horiz < t->base_m * 0.3);
}

// 5. The plane of the triangle: planar and upright (against the ground's
// normal gn, as fitted). Returns null and fills fr, or why not.
const char *cluster_plane(ra_lidar_target_ctx &x, const Cluster &cl, const ra_lidar_target_opts *opt,
			  const double gn[4], Frame &fr)
{
	const int *members = &x.clustered[cl.start];
	x.cpts.clear();
	for (uint32_t k = 0; k < cl.size; k++) {
		x.csrc[k] = x.roi_src[members[k]];
		x.cpts.push_back(x.roi[members[k]]);
	}
	double pc[4];
	const bool planar = ra_perceive::ransac_plane(x.cpts, opt->plane_tolerance_m, 100, nullptr, 0, x.inliers, pc);
	if (!planar || x.inliers.size() < 0.6 * x.cpts.size())
		return "a cluster of the target's size is not planar";
	fr.nrm = Eigen::Vector3d(pc[0], pc[1], pc[2]); // unit
	fr.d0 = pc[3];
	if (fr.d0 < 0) { // orient the normal towards the sensor (origin)
		fr.nrm = -fr.nrm;
		fr.d0 = -fr.d0;
	}
	// a target stands upright: its normal is nearly horizontal
	Eigen::Vector3d up(gn[0], gn[1], gn[2]);
	if (std::fabs(fr.nrm.dot(up)) > std::sin(30.0 * RA_DEG))
		return "the plane found is not upright";
	fr.ev = (up - fr.nrm * fr.nrm.dot(up)).normalized(); // v: up in the plane
	fr.eu = fr.ev.cross(fr.nrm).normalized();             // u: horizontal in the plane
	return nullptr;
}

// 6a. Each scan line's (laser ring's) extent in u and mean v and range over
// the plane's inliers, in ring order into x.all (lines of 3 points or more).
// Returns their count; res2 gets the inliers' squared distances to the plane.
size_t gather_lines(ra_lidar_target_ctx &x, const ra_lidar_pt *pts, const Frame &fr, double &res2)
{
	bool seen[256] = {false};
	res2 = 0;
	for (int idx : x.inliers) {
		const ra_lidar_pt &q = pts[x.csrc[idx]];
		Eigen::Vector3d p(q.x, q.y, q.z);
		double dist = fr.nrm.dot(p) + fr.d0;
		res2 += dist * dist;
		double u = fr.eu.dot(p), v = fr.ev.dot(p);
		Line &l = x.lines[q.ring];
		if (!seen[q.ring]) {
			seen[q.ring] = true;
			l = Line{u, u, v, p.norm(), 1, u, u * u, u * v, 0.0};
		} else {
			l.umin = std::min(l.umin, u);
			l.umax = std::max(l.umax, u);
			l.v += v;
			l.range += p.norm();
			l.n++;
			l.su += u;
			l.suu += u * u;
			l.suv += u * v;
		}
	}
	size_t nall = 0;
	for (int r = 0; r < 256; r++) {
		if (!seen[r])
			continue;
		Line l = x.lines[r];
		double den = l.n * l.suu - l.su * l.su;
		l.slope = den > 0 ? (l.n * l.suv - l.su * l.v) / den : 0.0;
		l.v /= l.n;
		l.range /= l.n;
		if (l.n >= 3)
			x.all[nall++] = l;
	}
	return nall;
}

// 6b. The lines on the triangle into x.use; wmax gets the widest's width.
// The stand's post sits in the plane too: below the widest line (the base)
// only the post is left, much narrower; those lines are dropped.
size_t pick_lines(ra_lidar_target_ctx &x, size_t nall, const ra_lidar_target_opts *opt, double &wmax)
{
	double vbase = 0;
	wmax = 0;
	for (size_t k = 0; k < nall; k++) {
		const Line &l = x.all[k];
		if (l.umax - l.umin > wmax) {
			wmax = l.umax - l.umin;
			vbase = l.v;
		}
	}
	size_t nuse = 0;
	for (size_t k = 0; k < nall; k++) {
		const Line &l = x.all[k];
		double w = l.umax - l.umin;
		/* narrower than this is the post, or the very tip */
		bool wide = w >= std::max(0.08, 3 * opt->azimuth_step_deg * RA_DEG * l.range);
		if (wide && (l.v >= vbase - 1e-6 || w >= 0.8 * wmax))
			x.use[nuse++] = l;
	}
	return nuse;
}

// The triangle's axis where a line of width w crosses it. A slanted line
// meets the two edges at different heights, v ∓ slope·w/2, so its middle is
// off the axis by half the edges' run over that height difference: the
// axis is at the middle + (b/2h)·slope·w/2. (Unslanted, that is 2-4 mm at
// a 2 deg sensor tilt, the same in every revolution of a rest.)
static double line_middle(const Line &l, double w, double b, double h)
{
	return 0.5 * (l.umin + l.umax) + 0.25 * (b / h) * l.slope * w;
}

// 7. The triangle: cu from the middles, cv from the widths, then the
// residuals of both against it.
Tri fit_triangle(const Line *use, size_t nuse, const ra_target *t, const ra_lidar_target_opts *opt)
{
	const double b = t->base_m, h = t->height_m;
	double su = 0, sv = 0;
	for (const Line *l_ = use; l_ < use + nuse; l_++) {
		const Line &l = *l_;
		double w = (l.umax - l.umin) + opt->azimuth_step_deg * RA_DEG * l.range;
		su += line_middle(l, w, b, h);
		sv += w * h / b + l.v;
	}
	Tri tr;
	tr.cu = su / nuse, tr.cv = sv / nuse - 2.0 * h / 3.0;
	tr.ru = 0, tr.rw = 0;
	tr.bad_width = false;
	for (const Line *l_ = use; l_ < use + nuse; l_++) {
		const Line &l = *l_;
		double w = (l.umax - l.umin) + opt->azimuth_step_deg * RA_DEG * l.range;
		double wpred = (b / h) * (tr.cv + 2.0 * h / 3.0 - l.v);
		tr.ru += std::pow(line_middle(l, w, b, h) - tr.cu, 2);
		tr.rw += std::pow(w - wpred, 2);
		if (w > b * 1.15)
			tr.bad_width = true;
	}
	double m = (double)nuse;
	tr.edge_rms = std::sqrt((tr.ru + tr.rw) / (2 * m));
	return tr;
}

// 8. The reflector: behind the triangle's centroid by the target's offsets;
// its covariance from the plane's depth residual (res2 over n_in inliers)
// and the edge residuals in u and v.
void reflector_fix(const Frame &fr, const Tri &tr, const ra_target *t, double res2, size_t n_inliers,
		   size_t nuse, ra_lidar_target_fix &f)
{
	const double b = t->base_m, h = t->height_m;
	Eigen::Vector3d on_plane = -fr.d0 * fr.nrm; // the plane point nearest the origin
	Eigen::Vector3d centroid = on_plane + fr.eu * (tr.cu - fr.eu.dot(on_plane)) + fr.ev * (tr.cv - fr.ev.dot(on_plane));
	Eigen::Vector3d refl = centroid - fr.nrm * t->triangle_offset_x - fr.ev * t->triangle_center_z;
	double m = (double)nuse;
	double n_in = (double)n_inliers;
	double var_n = std::max(res2 / n_in, 1e-6) / n_in;
	double su2 = std::max(tr.ru / std::max(m - 1, 1.0), 1e-6) / m;
	double sv2 = std::max(tr.rw / std::max(m - 1, 1.0), 1e-6) * (h / b) * (h / b) / m;
	Eigen::Matrix3d B;
	B.col(0) = fr.nrm;
	B.col(1) = fr.eu;
	B.col(2) = fr.ev;
	Eigen::Matrix3d C = B * Eigen::Vector3d(var_n, su2, sv2).asDiagonal() * B.transpose();
	f = ra_lidar_target_fix{};
	f.status = RA_LT_FOUND;
	for (int k = 0; k < 3; k++) {
		f.reflector[k] = refl[k];
		f.normal[k] = fr.nrm[k];
		for (int j = 0; j < 3; j++)
			f.cov[k * 3 + j] = C(k, j);
	}
	f.lines = (unsigned)nuse;
	f.points = (unsigned)n_inliers;
	f.edge_rms_m = tr.edge_rms;
}

// Steps 4–8 on one cluster: true with f the fix when it is the target; else
// o gains the reason when it says more than the one it holds.
bool try_cluster(ra_lidar_target_ctx &x, const ra_lidar_pt *pts, const Cluster &cl, const ra_target *t,
		 const ra_lidar_target_opts *opt, const double gn[4], Outcome &o, ra_lidar_target_fix &f)
{
	if (!size_fits(x, cl, t))
		return false;
	Frame fr;
	if (const char *why = cluster_plane(x, cl, opt, gn, fr)) {
		if (o.status == RA_LT_WRONG_SIZE)
			o = Outcome{RA_LT_NOT_PLANAR, why};
		return false;
	}
	double res2, wmax;
	const size_t nall = gather_lines(x, pts, fr, res2);
	const size_t nuse = pick_lines(x, nall, opt, wmax);
	// a triangle of the described size shows a line at least half its base wide
	if (wmax < 0.5 * t->base_m && nuse >= 2) {
		if (o.status == RA_LT_WRONG_SIZE || o.status == RA_LT_NOT_PLANAR)
			o = Outcome{RA_LT_WRONG_SIZE, "a planar cluster, but narrower than half the target's base"};
		return false;
	}
	if (nuse < 2) {
		if (o.status < RA_LT_TOO_FEW_LINES || o.status == RA_LT_WRONG_SIZE || o.status == RA_LT_NOT_PLANAR)
			o = Outcome{RA_LT_TOO_FEW_LINES,
				    "fewer than 2 scan lines cross the triangle (out of view, too far, or only the stand seen)"};
		return false;
	}
	const Tri tr = fit_triangle(x.use, nuse, t, opt);
	if (tr.bad_width || tr.edge_rms > 0.06) {
		if (o.status != RA_LT_OCCLUDED)
			o = Outcome{RA_LT_OCCLUDED, tr.bad_width ? "a scan line is wider than the triangle" :
								   "the edges do not fit the triangle (partly hidden?)"};
		return false;
	}
	reflector_fix(fr, tr, t, res2, x.inliers.size(), nuse, f);
	return true;
}

// 3.–8. The clusters off the ground, each tried; the fix the best target
// found, with the ground the fix holds already kept.
void search(ra_lidar_target_ctx &x, const ra_lidar_pt *pts, size_t nrest, const ra_target *t,
	    const ra_lidar_target_opts *opt, const double gn[4], ra_lidar_target_fix *fix)
{
	const size_t nclusters = cluster(x, nrest, opt->cluster_tolerance_m, 8, 20000);
	if (nclusters == 0) {
		set_reason(fix, RA_LT_NOTHING, "no cluster above the ground");
		return;
	}
	Outcome o{RA_LT_WRONG_SIZE, "no cluster of the target's size"};
	bool found = false;
	ra_lidar_target_fix best{};
	for (size_t ci = 0; ci < nclusters; ci++) {
		ra_lidar_target_fix f;
		if (!try_cluster(x, pts, x.clusters[ci], t, opt, gn, o, f))
			continue;
		// two candidates: keep the one with more lines (then fewer residuals)
		if (!found || f.lines > best.lines || (f.lines == best.lines && f.edge_rms_m < best.edge_rms_m))
			best = f;
		found = true;
	}
	if (!found) {
		set_reason(fix, o.status, o.reason);
		return;
	}
	best.ground_valid = fix->ground_valid;
	std::memcpy(best.ground_normal, fix->ground_normal, sizeof best.ground_normal);
	best.ground_d = fix->ground_d;
	best.ground_share = fix->ground_share;
	*fix = best;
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
		x->unsorted.init(max_points);
		x->hist.init(HIST_CELLS);
		x->sx.init(max_points);
		x->sy.init(max_points);
		x->sz.init(max_points);
		x->sroi.init(max_points);
		x->cells.init(max_points);
		x->nblist.init(27 * max_points);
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
	try {
		double gn[4]; // the ground as fitted: the target's "up"
		size_t nrest = 0;
		if (roi_and_ground(*ctx, pts, n, opt, fix, gn, nrest))
			search(*ctx, pts, nrest, t, opt, gn, fix);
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
