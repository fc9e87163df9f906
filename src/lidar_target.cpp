// LiDAR target localisation. PCL does the ground plane (RANSAC), the
// clustering and each cluster's plane; the triangle fit on the scan-line
// edges is our own, small linear least squares.
//
// Triangle fit: in the target plane, with u horizontal and v up, an upright
// triangle of base b and height h with centroid (cu, cv) has its side edges
// at u = cu ∓ (b/2h)·(cv + 2h/3 − v). On each scan line the leftmost and
// rightmost points give the line's middle (= cu) and its width
// (= (b/h)·(cv + 2h/3 − v)); both are linear in (cu, cv). The last point on
// the target lies half a step inside the true edge on average, so each
// width gets one azimuth step (at that range) back.
#include "radalign/lidar_target.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <vector>

namespace {

const double DEG = M_PI / 180.0;

void set_reason(ra_lidar_target_fix *f, ra_lidar_target_status s, const char *msg)
{
	f->status = s;
	std::snprintf(f->reason, sizeof f->reason, "%s", msg);
}

struct Line {
	double umin, umax, v, range;
	unsigned n;
};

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

int ra_lidar_target_find(const struct ra_lidar_pt *pts, size_t n, const struct ra_target *t,
			 const struct ra_lidar_target_opts *opt, struct ra_lidar_target_fix *fix)
{
	if (!pts || !t || !fix)
		return -EINVAL;
	std::memset(fix, 0, sizeof *fix);
	/* PCL prints its RANSAC complaints on stderr; the fix's reason says enough */
	static bool quiet = false;
	if (!quiet) {
		pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
		quiet = true;
	}
	ra_lidar_target_opts def;
	if (!opt) {
		ra_lidar_target_opts_default(&def);
		opt = &def;
	}
	try {
		// 1. the region of interest
		pcl::PointCloud<pcl::PointXYZ>::Ptr roi(new pcl::PointCloud<pcl::PointXYZ>);
		std::vector<size_t> src;
		roi->reserve(n / 2);
		for (size_t i = 0; i < n; i++) {
			double r = std::sqrt(pts[i].x * pts[i].x + pts[i].y * pts[i].y + pts[i].z * pts[i].z);
			if (r < opt->range_min_m || r > opt->range_max_m)
				continue;
			roi->push_back(pcl::PointXYZ(pts[i].x, pts[i].y, pts[i].z));
			src.push_back(i);
		}
		if (roi->size() < 30) {
			set_reason(fix, RA_LT_NOTHING, "no returns within the search range");
			return 0;
		}
		// 2. the ground: the dominant plane roughly perpendicular to the sensor's z
		pcl::SACSegmentation<pcl::PointXYZ> seg;
		pcl::PointIndices::Ptr ground(new pcl::PointIndices);
		pcl::ModelCoefficients::Ptr gc(new pcl::ModelCoefficients);
		seg.setOptimizeCoefficients(true);
		seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
		seg.setAxis(Eigen::Vector3f(0, 0, 1));
		seg.setEpsAngle(20.0 * DEG);
		seg.setMethodType(pcl::SAC_RANSAC);
		seg.setDistanceThreshold(opt->ground_tolerance_m / 2);
		seg.setMaxIterations(60);
		// the plane is found on every 8th point (it has thousands), then every
		// point is judged against it
		pcl::PointCloud<pcl::PointXYZ>::Ptr sparse(new pcl::PointCloud<pcl::PointXYZ>);
		for (size_t i = 0; i < roi->size(); i += 8)
			sparse->push_back((*roi)[i]);
		seg.setInputCloud(sparse);
		seg.segment(*ground, *gc);
		pcl::PointCloud<pcl::PointXYZ>::Ptr rest(new pcl::PointCloud<pcl::PointXYZ>);
		std::vector<size_t> rest_src;
		double gn[4] = {0, 0, 1, 0};
		if (gc->values.size() == 4) {
			for (int k = 0; k < 4; k++)
				gn[k] = gc->values[k];
			double len = std::sqrt(gn[0] * gn[0] + gn[1] * gn[1] + gn[2] * gn[2]);
			for (double &g : gn)
				g /= len;
		}
		size_t on_ground = 0;
		for (size_t i = 0; i < roi->size(); i++) {
			const auto &p = (*roi)[i];
			double d = gn[0] * p.x + gn[1] * p.y + gn[2] * p.z + gn[3];
			if (std::fabs(d) <= opt->ground_tolerance_m) {
				on_ground++;
				continue;
			}
			rest->push_back(p);
			rest_src.push_back(src[i]);
		}
		if (gc->values.size() == 4) {
			// the ground's normal pointing up (towards the sensor above it)
			double sgn = gn[3] >= 0 ? 1.0 : -1.0;
			fix->ground_valid = 1;
			for (int k = 0; k < 3; k++)
				fix->ground_normal[k] = sgn * gn[k];
			fix->ground_d = sgn * gn[3];
			fix->ground_share = (double)on_ground / (double)roi->size();
		}
		if (opt->ground_only) {
			set_reason(fix, RA_LT_NOTHING, "the ground only (no target search)");
			return 0;
		}
		if (rest->size() < 10) {
			set_reason(fix, RA_LT_NOTHING, "nothing above the ground within the search range");
			return 0;
		}
		// 3. clusters
		pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
		tree->setInputCloud(rest);
		std::vector<pcl::PointIndices> clusters;
		pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
		ec.setClusterTolerance(opt->cluster_tolerance_m);
		ec.setMinClusterSize(8);
		ec.setMaxClusterSize(20000);
		ec.setSearchMethod(tree);
		ec.setInputCloud(rest);
		ec.extract(clusters);
		if (clusters.empty()) {
			set_reason(fix, RA_LT_NOTHING, "no cluster above the ground");
			return 0;
		}
		const double diag = std::sqrt(t->base_m * t->base_m + t->height_m * t->height_m);
		ra_lidar_target_status best_status = RA_LT_WRONG_SIZE;
		const char *best_reason = "no cluster of the target's size";
		bool found = false;
		ra_lidar_target_fix best{};
		for (const auto &cl : clusters) {
			// 4. size: the target fits in a sphere of its diagonal (plus the stand below)
			Eigen::Vector3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
			for (int idx : cl.indices) {
				const auto &p = (*rest)[idx];
				lo = lo.cwiseMin(Eigen::Vector3d(p.x, p.y, p.z));
				hi = hi.cwiseMax(Eigen::Vector3d(p.x, p.y, p.z));
			}
			Eigen::Vector3d ext = hi - lo;
			double horiz = std::sqrt(ext.x() * ext.x() + ext.y() * ext.y());
			if (horiz > diag * 1.3 || horiz < t->base_m * 0.3)
				continue;
			// 5. the plane of the triangle
			pcl::PointCloud<pcl::PointXYZ>::Ptr cpts(new pcl::PointCloud<pcl::PointXYZ>);
			std::vector<size_t> csrc;
			for (int idx : cl.indices) {
				cpts->push_back((*rest)[idx]);
				csrc.push_back(rest_src[idx]);
			}
			pcl::SACSegmentation<pcl::PointXYZ> ps;
			pcl::PointIndices::Ptr in(new pcl::PointIndices);
			pcl::ModelCoefficients::Ptr pc(new pcl::ModelCoefficients);
			ps.setOptimizeCoefficients(true);
			ps.setModelType(pcl::SACMODEL_PLANE);
			ps.setMethodType(pcl::SAC_RANSAC);
			ps.setDistanceThreshold(opt->plane_tolerance_m);
			ps.setMaxIterations(100);
			ps.setInputCloud(cpts);
			ps.segment(*in, *pc);
			if (pc->values.size() != 4 || in->indices.size() < 0.6 * cpts->size()) {
				if (best_status == RA_LT_WRONG_SIZE) {
					best_status = RA_LT_NOT_PLANAR;
					best_reason = "a cluster of the target's size is not planar";
				}
				continue;
			}
			Eigen::Vector3d nrm(pc->values[0], pc->values[1], pc->values[2]);
			nrm.normalize();
			double d0 = pc->values[3] / Eigen::Vector3d(pc->values[0], pc->values[1], pc->values[2]).norm();
			if (d0 < 0) { // orient the normal towards the sensor (origin)
				nrm = -nrm;
				d0 = -d0;
			}
			// a target stands upright: its normal is nearly horizontal
			Eigen::Vector3d up(gn[0], gn[1], gn[2]);
			if (std::fabs(nrm.dot(up)) > std::sin(30.0 * DEG)) {
				if (best_status == RA_LT_WRONG_SIZE) {
					best_status = RA_LT_NOT_PLANAR;
					best_reason = "the plane found is not upright";
				}
				continue;
			}
			Eigen::Vector3d ev = (up - nrm * nrm.dot(up)).normalized(); // v: up in the plane
			Eigen::Vector3d eu = ev.cross(nrm).normalized();             // u: horizontal in the plane
			// 6. edges per scan line
			std::map<int, Line> lines;
			double res2 = 0;
			for (int idx : in->indices) {
				const ra_lidar_pt &q = pts[csrc[idx]];
				Eigen::Vector3d p(q.x, q.y, q.z);
				double dist = nrm.dot(p) + d0;
				res2 += dist * dist;
				double u = eu.dot(p), v = ev.dot(p);
				auto it = lines.find(q.ring);
				if (it == lines.end()) {
					lines[q.ring] = Line{u, u, v, p.norm(), 1};
				} else {
					Line &l = it->second;
					l.umin = std::min(l.umin, u);
					l.umax = std::max(l.umax, u);
					l.v += v;
					l.range += p.norm();
					l.n++;
				}
			}
			std::vector<Line> all, use;
			for (auto &kv : lines) {
				Line l = kv.second;
				l.v /= l.n;
				l.range /= l.n;
				if (l.n >= 3)
					all.push_back(l);
			}
			// the stand's post sits in the plane too: below the widest line
			// (the base) only the post is left, much narrower; drop those lines
			double wmax = 0, vbase = 0;
			for (const Line &l : all)
				if (l.umax - l.umin > wmax) {
					wmax = l.umax - l.umin;
					vbase = l.v;
				}
			for (const Line &l : all) {
				double w = l.umax - l.umin;
				/* narrower than this is the post, or the very tip */
				bool wide = w >= std::max(0.08, 3 * opt->azimuth_step_deg * DEG * l.range);
				if (wide && (l.v >= vbase - 1e-6 || w >= 0.8 * wmax))
					use.push_back(l);
			}
			// a triangle of the described size shows a line at least half its base wide
			if (wmax < 0.5 * t->base_m && use.size() >= 2) {
				if (best_status == RA_LT_WRONG_SIZE || best_status == RA_LT_NOT_PLANAR) {
					best_status = RA_LT_WRONG_SIZE;
					best_reason = "a planar cluster, but narrower than half the target's base";
				}
				continue;
			}
			if (use.size() < 2) {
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
			for (const Line &l : use) {
				double w = (l.umax - l.umin) + opt->azimuth_step_deg * DEG * l.range;
				su += 0.5 * (l.umin + l.umax);
				sv += w * h / b + l.v;
			}
			double cu = su / use.size(), cv = sv / use.size() - 2.0 * h / 3.0;
			double ru = 0, rw = 0;
			bool bad_width = false;
			for (const Line &l : use) {
				double w = (l.umax - l.umin) + opt->azimuth_step_deg * DEG * l.range;
				double wpred = (b / h) * (cv + 2.0 * h / 3.0 - l.v);
				ru += std::pow(0.5 * (l.umin + l.umax) - cu, 2);
				rw += std::pow(w - wpred, 2);
				if (w > b * 1.15)
					bad_width = true;
			}
			double m = (double)use.size();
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
			double n_in = (double)in->indices.size();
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
			f.lines = (unsigned)use.size();
			f.points = (unsigned)in->indices.size();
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
