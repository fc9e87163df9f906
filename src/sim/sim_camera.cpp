/* SPDX-License-Identifier: Apache-2.0 */
/* The simulator's camera: the workshop drawn in flat grey tones, the target's
 * white triangle and its checkerboard exactly in perspective, then the lens's
 * radial distortion, blur and noise.
 *
 * How a frame is made: every surface is a convex polygon in the world
 * (ground, box faces, people and the stand as quads facing the camera, the
 * triangle and its black squares). Each is clipped to the view, projected
 * with the ideal pinhole and filled, far to near, into a canvas supersampled
 * S times; averaging S × S blocks gives each pixel its covered fraction, so
 * edges and corners land where the geometry puts them to a small fraction of
 * a pixel. The canvas covers what the distorted image sees; a map from every
 * image pixel to the canvas (the distortion inverted once, by Newton) then
 * bends it into the lens's picture. */
extern "C" {
#include "util/rng.h"
#include "sim/sim_world.h"
}
#include "sim/sim_camera.h"

#include <cjson/cJSON.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <fcntl.h>
#include <exception>
#include <new>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace {

constexpr int SUPER = 4;        /* supersampling of the canvas */
constexpr int SHIFT = 4;        /* fractional bits of the polygon vertices */
constexpr double NEAR_M = 0.02; /* nothing closer to the lens is drawn */
constexpr double DEG = M_PI / 180.0;

/* grey levels of the materials */
constexpr double SKY = 185, GROUND = 105, TRIANGLE = 235, BLACK = 22, STAND = 140, PERSON = 70;

struct Poly {
	std::vector<cv::Vec3d> p; /* world */
	double grey;
	double depth; /* for the painter's order */
	int group;    /* polygons of one object stay together, in order */
	int exact = 0; /* the target: 1 the triangle, 2 a black square */
};

void apply(const ra_pose &p, const double *x, double *y) { ra_pose_apply(&p, x, y); }

cv::Vec3d to_cam(const ra_pose &cw, const cv::Vec3d &w)
{
	double y[3];
	apply(cw, w.val, y);
	return cv::Vec3d(y[0], y[1], y[2]);
}

/* Sutherland–Hodgman against one plane through the camera, n·p + d >= 0. */
std::vector<cv::Vec3d> clip(const std::vector<cv::Vec3d> &in, const cv::Vec3d &n, double d)
{
	std::vector<cv::Vec3d> out;
	for (size_t i = 0; i < in.size(); i++) {
		const cv::Vec3d &a = in[i], &b = in[(i + 1) % in.size()];
		double fa = n.dot(a) + d, fb = n.dot(b) + d;
		if (fa >= 0)
			out.push_back(a);
		if ((fa >= 0) != (fb >= 0))
			out.push_back(a + (b - a) * (fa / (fa - fb)));
	}
	return out;
}

} // namespace

struct ra_sim_camera_renderer {
	const ra_scenario *s;
	cv::Mat mapx, mapy; /* image pixel → canvas pixel */
	double ox, oy;      /* ideal pixel coordinates of canvas pixel (0, 0) */
	cv::Size canvas;
	cv::Mat big, small, f32, out32;
	cv::Mat near_grey, near_mask; /* what stands in front of the target */
	cv::Mat cov_tri, cov_black;   /* the target's exact pixel coverage */
};

extern "C" void ra_sim_camera_from_world(const struct ra_scenario *s, const struct ra_sim_state *st, struct ra_pose *cw)
{
	ra_pose vc, wc;
	ra_mount_pose(&s->camera.mount, &vc);
	ra_pose_compose(&st->vehicle, &vc, &wc);
	ra_pose_inverse(&wc, cw);
}

/* Undistorted normalised radius for a distorted one (radial model, monotonic
 * over the image as the scenario loader checks). */
static double undistort_radius(double rd, double k1, double k2)
{
	double r = rd;
	for (int it = 0; it < 30; it++) {
		double r2 = r * r, f = r * (1 + k1 * r2 + k2 * r2 * r2) - rd, fp = 1 + 3 * k1 * r2 + 5 * k2 * r2 * r2;
		double step = f / fp;
		r -= step;
		if (std::fabs(step) < 1e-14)
			break;
	}
	return r;
}

extern "C" int ra_sim_camera_open(const struct ra_scenario *s, struct ra_sim_camera_renderer **out, char *err,
				  size_t len)
{
	*out = nullptr;
	try {
		const ra_sim_camera &c = s->camera;
		if (c.width < 16 || c.height < 16 || !(c.fx > 0) || !(c.fy > 0)) {
			snprintf(err, len, "camera: bad intrinsics (%ux%u, fx %g, fy %g)", c.width, c.height, c.fx, c.fy);
			return -EINVAL;
		}
		auto *r = new ra_sim_camera_renderer();
		r->s = s;
		int w = (int)c.width, h = (int)c.height;
		r->mapx.create(h, w, CV_32F);
		r->mapy.create(h, w, CV_32F);
		cv::Mat ux(h, w, CV_64F), uy(h, w, CV_64F);
		double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
		for (int v = 0; v < h; v++)
			for (int u = 0; u < w; u++) {
				double xd = (u - c.cx) / c.fx, yd = (v - c.cy) / c.fy, rd = std::hypot(xd, yd);
				double k = rd > 0 ? undistort_radius(rd, c.k1, c.k2) / rd : 1.0;
				double iu = c.cx + c.fx * xd * k, iv = c.cy + c.fy * yd * k;
				ux.at<double>(v, u) = iu;
				uy.at<double>(v, u) = iv;
				lo_x = std::min(lo_x, iu), hi_x = std::max(hi_x, iu);
				lo_y = std::min(lo_y, iv), hi_y = std::max(hi_y, iv);
			}
		/* a margin for the bilinear lookup and the blur */
		r->ox = std::floor(lo_x) - 4;
		r->oy = std::floor(lo_y) - 4;
		int cw = (int)std::ceil(hi_x - r->ox) + 5, ch = (int)std::ceil(hi_y - r->oy) + 5;
		if (cw > 4 * w || ch > 4 * h) {
			delete r;
			snprintf(err, len, "camera: the distortion (k1 %g, k2 %g) widens the view too much to render", c.k1, c.k2);
			return -EINVAL;
		}
		r->canvas = cv::Size(cw, ch);
		for (int v = 0; v < h; v++)
			for (int u = 0; u < w; u++) {
				r->mapx.at<float>(v, u) = (float)(ux.at<double>(v, u) - r->ox);
				r->mapy.at<float>(v, u) = (float)(uy.at<double>(v, u) - r->oy);
			}
		r->big.create(ch * SUPER, cw * SUPER, CV_8U);
		*out = r;
		return 0;
	} catch (const std::bad_alloc &) {
		snprintf(err, len, "camera: out of memory");
		return -ENOMEM;
	} catch (const std::exception &e) {
		snprintf(err, len, "camera: %s", e.what());
		return -EIO;
	} catch (...) {
		snprintf(err, len, "camera: unexpected failure");
		return -EIO;
	}
}

extern "C" void ra_sim_camera_close(struct ra_sim_camera_renderer *r)
{
	delete r;
}

/* Area of the convex polygon P (canvas pixel coordinates) inside pixel
 * (i, j), the unit square centred there. */
static double pixel_area(const cv::Point2d *P, int n, int i, int j)
{
	cv::Point2d a[16], b[16];
	int na = n;
	for (int k = 0; k < n; k++)
		a[k] = P[k];
	const double lim[4] = {i - 0.5, i + 0.5, j - 0.5, j + 0.5};
	for (int side = 0; side < 4 && na; side++) {
		int nb = 0;
		for (int k = 0; k < na; k++) {
			const cv::Point2d &p = a[k], &q = a[(k + 1) % na];
			double fp = side < 2 ? p.x : p.y, fq = side < 2 ? q.x : q.y, L = lim[side];
			bool in_p = side % 2 ? fp <= L : fp >= L, in_q = side % 2 ? fq <= L : fq >= L;
			if (in_p)
				b[nb++] = p;
			if (in_p != in_q)
				b[nb++] = p + (q - p) * ((L - fp) / (fq - fp));
		}
		na = nb;
		for (int k = 0; k < nb; k++)
			a[k] = b[k];
	}
	double area = 0;
	for (int k = 0; k < na; k++)
		area += a[k].x * a[(k + 1) % na].y - a[(k + 1) % na].x * a[k].y;
	return std::fabs(area) / 2;
}

/* v as a pixel index in [lo, hi], clamped while still a double: a vertex far
 * off the image (or none: the bounds' 1e300) does not fit an int, and that
 * conversion is undefined (cppcheck's floatConversionOverflow). */
static int clamp_px(double v, int lo, int hi)
{
	return (int)std::fmin(std::fmax(v, (double)lo), (double)hi); /* fmax takes lo for a NaN */
}

/* Add the convex polygon P's coverage of each pixel to cov: whole pixels
 * by the edge equations, the rest by clipping. */
static void add_coverage(cv::Mat &cov, const std::vector<cv::Point2d> &P, cv::Rect &touched)
{
	const int n = (int)P.size();
	double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300, area = 0;
	for (int k = 0; k < n; k++) {
		lo_x = std::min(lo_x, P[k].x), hi_x = std::max(hi_x, P[k].x);
		lo_y = std::min(lo_y, P[k].y), hi_y = std::max(hi_y, P[k].y);
		area += P[k].x * P[(k + 1) % n].y - P[(k + 1) % n].x * P[k].y;
	}
	/* edges as a·x + b·y + c >= 0 inside */
	double e[16][3];
	for (int k = 0; k < n && k < 16; k++) {
		const cv::Point2d &p = P[k], &q = P[(k + 1) % n];
		double a = -(q.y - p.y), b = q.x - p.x, sg = area > 0 ? 1 : -1;
		e[k][0] = sg * a, e[k][1] = sg * b, e[k][2] = -sg * (a * p.x + b * p.y);
	}
	int i0 = clamp_px(std::floor(lo_x + 0.5), 0, cov.cols), i1 = clamp_px(std::ceil(hi_x - 0.5), -1, cov.cols - 1);
	int j0 = clamp_px(std::floor(lo_y + 0.5), 0, cov.rows), j1 = clamp_px(std::ceil(hi_y - 0.5), -1, cov.rows - 1);
	if (i1 < i0 || j1 < j0)
		return;
	touched |= cv::Rect(i0, j0, i1 - i0 + 1, j1 - j0 + 1);
	for (int j = j0; j <= j1; j++) {
		float *row = cov.ptr<float>(j);
		for (int i = i0; i <= i1; i++) {
			bool inside = true, outside = false;
			for (int k = 0; k < n; k++) {
				double v = e[k][0] * i + e[k][1] * j + e[k][2], r = 0.5 * (std::fabs(e[k][0]) + std::fabs(e[k][1]));
				inside &= v >= r;
				outside |= v <= -r;
			}
			if (outside)
				continue;
			row[i] += inside ? 1.0f : (float)pixel_area(P.data(), n, i, j);
		}
	}
}

/* The scene's surfaces as world polygons. */
/* A box's faces turned to the camera, shaded by their direction. */
static void box_polys(const ra_sim_box &bx, const ra_pose &box_inv, const cv::Vec3d &cam, int &group,
		      std::vector<Poly> &out)
{
	ra_pose inv;
	ra_pose_inverse(&box_inv, &inv); /* box frame → world */
	const double *z = bx.size;
	double base = 30 + 0.9 * bx.intensity;
	static const int axis_sign[6][2] = {{0, 1}, {0, -1}, {1, 1}, {1, -1}, {2, 1}, {2, -1}};
	for (const auto &as : axis_sign) {
		int a = as[0], sg = as[1], u = (a + 1) % 3, v = (a + 2) % 3;
		double nl[3] = {0, 0, 0}, cl[3] = {0, 0, 0}, nw[3], cw[3], zero[3] = {0, 0, 0}, ow[3];
		nl[a] = sg;
		cl[a] = sg * z[a] / 2;
		apply(inv, nl, nw);
		apply(inv, zero, ow);
		apply(inv, cl, cw);
		cv::Vec3d n(nw[0] - ow[0], nw[1] - ow[1], nw[2] - ow[2]), c(cw[0], cw[1], cw[2]);
		if (n.dot(cam - c) <= 0)
			continue;
		Poly f{{}, base * (0.78 + 0.2 * n[2] + 0.08 * n[0] - 0.05 * n[1]), cv::norm(c - cam), group++};
		static const int su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
		for (int i = 0; i < 4; i++) {
			double pl[3];
			pl[a] = cl[a];
			pl[u] = su[i] * z[u] / 2;
			pl[v] = sv[i] * z[v] / 2;
			double pw[3];
			apply(inv, pl, pw);
			f.p.push_back(cv::Vec3d(pw[0], pw[1], pw[2]));
		}
		out.push_back(f);
	}
}

/* An upright post (person, stand) as a quad facing the camera. */
static void post_poly(const cv::Vec3d &cam, double x, double y, double r, double z0, double z1, double grey,
		      int &group, std::vector<Poly> &out)
{
	cv::Vec3d d(x - cam[0], y - cam[1], 0);
	double l = std::hypot(d[0], d[1]);
	if (l < 1e-6 || z1 <= z0)
		return;
	cv::Vec3d side(-d[1] / l * r, d[0] / l * r, 0);
	cv::Vec3d c(x, y, (z0 + z1) / 2);
	Poly q{{}, grey, cv::norm(c - cam), group++};
	q.p = {cv::Vec3d(x, y, z0) - side, cv::Vec3d(x, y, z0) + side, cv::Vec3d(x, y, z1) + side,
	       cv::Vec3d(x, y, z1) - side};
	out.push_back(q);
}

/* The triangle, then its black squares on it (the same group, in order);
 * its back is plain styrofoam. */
static void target_polys(const ra_target &t, const ra_sim_scene &sc, const cv::Vec3d &cam, int &group,
			 std::vector<Poly> &out)
{
	cv::Vec3d n(sc.tri_n[0], sc.tri_n[1], sc.tri_n[2]), c(sc.tri_center[0], sc.tri_center[1], sc.tri_center[2]);
	bool front = n.dot(cam - c) > 0;
	double depth = cv::norm(c - cam);
	int g = group++;
	Poly tri{{}, TRIANGLE, depth, g, 1};
	for (int i = 0; i < 3; i++)
		tri.p.push_back(cv::Vec3d(sc.tri[i][0], sc.tri[i][1], sc.tri[i][2]));
	out.push_back(tri);
	if (!front)
		return;
	/* the squares in the target frame, as the LiDAR sees them: square
	 * (i, j) from the centroid's lower right (−y, −z) is black when i + j
	 * is even */
	double hw = t.pattern_cols * t.square_m / 2, hh = t.pattern_rows * t.square_m / 2;
	for (unsigned j = 0; j < t.pattern_rows; j++)
		for (unsigned i = 0; i < t.pattern_cols; i++) {
			if ((i + j) % 2)
				continue;
			Poly q{{}, BLACK, depth, g, 2};
			static const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
			for (int k = 0; k < 4; k++) {
				double pt[3] = {t.triangle_offset_x, -hw + (i + di[k]) * t.square_m,
						t.triangle_center_z - hh + (j + dj[k]) * t.square_m}, pw[3];
				apply(sc.target, pt, pw);
				q.p.push_back(cv::Vec3d(pw[0], pw[1], pw[2]));
			}
			out.push_back(q);
		}
}

static void scene_polys(const ra_scenario *s, const ra_sim_scene &sc, const cv::Vec3d &cam, std::vector<Poly> &out)
{
	int group = 0;
	/* the ground: the sloped plane (its roughness is too small to see) */
	double k = sc.ground_k, R = 150;
	Poly g{{}, GROUND, 1e9, group++};
	for (int i = 0; i < 4; i++) {
		double x = cam[0] + (i == 1 || i == 2 ? R : -R), y = cam[1] + (i >= 2 ? R : -R);
		g.p.push_back(cv::Vec3d(x, y, k * x));
	}
	out.push_back(g);
	for (unsigned b = 0; b < s->n_boxes; b++)
		box_polys(s->box[b], sc.box_inv[b], cam, group, out);
	for (unsigned i = 0; i < s->n_people; i++) {
		double z0 = ra_sim_ground_z(s, sc.people[i][0], sc.people[i][1]);
		post_poly(cam, sc.people[i][0], sc.people[i][1], 0.22, z0, z0 + 1.75, PERSON, group, out);
	}
	if (!sc.target_present)
		return;
	post_poly(cam, sc.stand_base[0], sc.stand_base[1], s->target.stand_radius_m, sc.stand_base[2], sc.stand_top_z,
		  STAND, group, out);
	target_polys(s->target, sc, cam, group, out);
}

/* A frame's view: the camera's pose, and the view's bounds as planes
 * through the lens in the camera frame (n·p + d >= 0 inside), the near
 * plane first; the canvas reaches a pixel beyond them all round. */
namespace {
struct View {
	const ra_sim_camera_renderer *r;
	const ra_sim_camera *c;
	ra_pose cw;    /* camera ← world */
	cv::Vec3d cam; /* the lens in the world */
	cv::Vec3d pn[5];
	double pd[5];
};
} // namespace

static void view_at(const ra_sim_camera_renderer *r, const ra_sim_state &st, View &v)
{
	const ra_sim_camera &c = r->s->camera;
	v.r = r;
	v.c = &c;
	ra_pose wc;
	ra_sim_camera_from_world(r->s, &st, &v.cw);
	ra_pose_inverse(&v.cw, &wc);
	v.cam = cv::Vec3d(wc.t[0], wc.t[1], wc.t[2]);
	double u0 = r->ox - 1, u1 = r->ox + r->canvas.width + 1, v0 = r->oy - 1, v1 = r->oy + r->canvas.height + 1;
	v.pn[0] = cv::Vec3d(0, 0, 1);
	v.pn[1] = cv::Vec3d(c.fx, 0, c.cx - u0);
	v.pn[2] = cv::Vec3d(-c.fx, 0, u1 - c.cx);
	v.pn[3] = cv::Vec3d(0, c.fy, c.cy - v0);
	v.pn[4] = cv::Vec3d(0, -c.fy, v1 - c.cy);
	v.pd[0] = -NEAR_M;
	for (int k = 1; k < 5; k++)
		v.pd[k] = 0;
}

/* A polygon clipped to the view, in canvas pixel coordinates; false (and
 * out empty) when less than a triangle of it is in view. */
static bool to_canvas(const View &v, const Poly &p, std::vector<cv::Point2d> &out)
{
	std::vector<cv::Vec3d> q;
	for (const auto &w : p.p)
		q.push_back(to_cam(v.cw, w));
	for (int k = 0; k < 5 && q.size() >= 3; k++)
		q = clip(q, v.pn[k], v.pd[k]);
	out.clear();
	if (q.size() < 3)
		return false;
	const ra_sim_camera &c = *v.c;
	for (const auto &x : q)
		out.emplace_back(c.fx * x[0] / x[2] + c.cx - v.r->ox, c.fy * x[1] / x[2] + c.cy - v.r->oy);
	return true;
}

/* A canvas polygon filled into the supersampled img: big pixel centres sit
 * at (i + 0.5)·S − 0.5 for canvas pixel i. */
static void fill(cv::Mat &img, const std::vector<cv::Point2d> &q, double grey)
{
	std::vector<cv::Point> pts;
	for (const auto &x : q)
		pts.emplace_back((int)std::lround(((x.x + 0.5) * SUPER - 0.5) * (1 << SHIFT)),
				 (int)std::lround(((x.y + 0.5) * SUPER - 0.5) * (1 << SHIFT)));
	cv::fillConvexPoly(img, pts.data(), (int)pts.size(), cv::Scalar(grey), cv::LINE_8, SHIFT);
}

/* The sky and everything behind the target (all of it, without one),
 * supersampled and averaged into r->f32. Whether anything but the target
 * stands in front of it. */
static bool draw_behind(ra_sim_camera_renderer *r, const View &v, const std::vector<Poly> &polys,
			double target_depth)
{
	std::vector<cv::Point2d> q;
	bool any_near = false;
	r->big.setTo(cv::Scalar(SKY));
	for (const Poly &p : polys) {
		if (p.exact || p.depth < target_depth) {
			any_near |= !p.exact;
			continue;
		}
		if (to_canvas(v, p, q))
			fill(r->big, q, p.grey);
	}
	cv::resize(r->big, r->small, r->canvas, 0, 0, cv::INTER_AREA);
	r->small.convertTo(r->f32, CV_32F);
	return any_near;
}

/* The target's polygons in canvas coordinates, in order, into tq; whether
 * the target lies wholly in front of the lens (only then is it drawn). */
static bool target_outlines(const View &v, const std::vector<Poly> &polys,
			    std::vector<std::vector<cv::Point2d>> &tq)
{
	bool whole = true;
	for (const Poly &p : polys)
		if (p.exact) {
			std::vector<cv::Point2d> x;
			for (const auto &w : p.p)
				whole &= to_cam(v.cw, w)[2] > NEAR_M;
			to_canvas(v, p, x);
			tq.push_back(x);
		}
	return whole;
}

/* The triangle's and the squares' exact coverage of each canvas pixel into
 * r->cov_tri and r->cov_black (cleared under the triangle first); touched:
 * the pixels covered. */
static void target_coverage(ra_sim_camera_renderer *r, const std::vector<Poly> &polys,
			    const std::vector<std::vector<cv::Point2d>> &tq, cv::Rect &touched)
{
	size_t k = 0;
	for (const Poly &p : polys) {
		if (!p.exact)
			continue;
		const std::vector<cv::Point2d> &x = tq[k++];
		if (x.size() < 3)
			continue;
		double lx = 1e300, hx = -1e300, ly = 1e300, hy = -1e300;
		for (const auto &v : x)
			lx = std::min(lx, v.x), hx = std::max(hx, v.x), ly = std::min(ly, v.y), hy = std::max(hy, v.y);
		cv::Rect box((int)std::floor(lx) - 1, (int)std::floor(ly) - 1, (int)(hx - lx) + 4, (int)(hy - ly) + 4);
		box &= cv::Rect(0, 0, r->canvas.width, r->canvas.height);
		if (p.exact == 1 && box.area()) {
			r->cov_tri(box).setTo(0);
			r->cov_black(box).setTo(0);
		}
		add_coverage(p.exact == 1 ? r->cov_tri : r->cov_black, x, touched);
	}
}

/* The target: each pixel's covered fraction, exactly, so its corners land
 * where the geometry puts them; the squares lie on the triangle. */
static void draw_target(ra_sim_camera_renderer *r, const View &v, const std::vector<Poly> &polys)
{
	r->cov_tri.create(r->canvas, CV_32F);
	r->cov_black.create(r->canvas, CV_32F);
	std::vector<std::vector<cv::Point2d>> tq;
	if (!target_outlines(v, polys, tq))
		return;
	cv::Rect touched;
	target_coverage(r, polys, tq, touched);
	for (int j = touched.y; j < touched.y + touched.height; j++) {
		float *px = r->f32.ptr<float>(j);
		const float *at = r->cov_tri.ptr<float>(j), *ab = r->cov_black.ptr<float>(j);
		for (int i = touched.x; i < touched.x + touched.width; i++) {
			float t_ = std::min(at[i], 1.0f), b_ = std::min(ab[i], t_);
			px[i] = px[i] * (1 - t_) + (float)TRIANGLE * (t_ - b_) + (float)BLACK * b_;
		}
	}
}

/* What stands in front of the target, laid over r->f32 by its coverage. */
static void draw_in_front(ra_sim_camera_renderer *r, const View &v, const std::vector<Poly> &polys,
			  double target_depth)
{
	std::vector<cv::Point2d> q;
	r->big.setTo(cv::Scalar(0));
	r->near_mask.create(r->big.size(), CV_8U);
	r->near_mask.setTo(cv::Scalar(0));
	for (const Poly &p : polys)
		if (!p.exact && p.depth < target_depth && to_canvas(v, p, q)) {
			fill(r->big, q, p.grey);
			fill(r->near_mask, q, 255);
		}
	cv::Mat grey, mask;
	cv::resize(r->big, grey, r->canvas, 0, 0, cv::INTER_AREA);
	cv::resize(r->near_mask, mask, r->canvas, 0, 0, cv::INTER_AREA);
	grey.convertTo(r->near_grey, CV_32F);
	mask.convertTo(mask, CV_32F, 1.0 / 255);
	cv::Mat keep = 1.0 - mask;
	r->f32 = r->f32.mul(keep) + r->near_grey;
}

/* The canvas through the lens (its distortion, then blur) and the sensor's
 * noise, seeded by the frame number, into img. */
static void lens_and_noise(ra_sim_camera_renderer *r, uint64_t frame, uint8_t *img, size_t stride)
{
	const ra_scenario *s = r->s;
	const ra_sim_camera &c = s->camera;
	cv::remap(r->f32, r->out32, r->mapx, r->mapy, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
	if (c.blur_px > 0)
		cv::GaussianBlur(r->out32, r->out32, cv::Size(0, 0), c.blur_px, c.blur_px, cv::BORDER_REPLICATE);
	ra_rng rng;
	ra_rng_seed(&rng, (s->seed + 0x63616d657261ull) * 0x9E3779B97F4A7C15ull + frame);
	for (unsigned v = 0; v < c.height; v++) {
		const float *src = r->out32.ptr<float>((int)v);
		uint8_t *dst = img + (size_t)v * stride;
		for (unsigned u = 0; u < c.width; u++) {
			double g = src[u] + (c.noise_sigma > 0 ? c.noise_sigma * ra_rng_normal(&rng) : 0.0);
			dst[u] = (uint8_t)(g <= 0 ? 0 : g >= 255 ? 255 : std::lround(g));
		}
	}
}

/* The frame at t: the scene's polygons far to near, the target exactly,
 * what stands in front of it, then the lens. */
static void render_frame(ra_sim_camera_renderer *r, double t, uint64_t frame, uint8_t *img, size_t stride)
{
	const ra_scenario *s = r->s;
	ra_sim_state st;
	ra_sim_scene sc;
	ra_sim_state_at(s, t, &st);
	ra_sim_scene_at(s, t, &st, &sc);
	View v;
	view_at(r, st, v);
	std::vector<Poly> polys;
	scene_polys(s, sc, v.cam, polys);
	/* far to near by object; an object's own polygons keep their order */
	std::stable_sort(polys.begin(), polys.end(), [](const Poly &a, const Poly &b) {
		return a.depth != b.depth ? a.depth > b.depth : a.group < b.group;
	});
	/* the target's distance splits the rest: behind it, drawn first;
	 * in front of it, laid over it */
	double target_depth = INFINITY;
	for (const Poly &p : polys)
		if (p.exact)
			target_depth = p.depth;
	bool any_near = draw_behind(r, v, polys, target_depth);
	if (std::isfinite(target_depth))
		draw_target(r, v, polys);
	if (any_near)
		draw_in_front(r, v, polys, target_depth);
	lens_and_noise(r, frame, img, stride);
}

extern "C" int ra_sim_camera_render(struct ra_sim_camera_renderer *r, double t, uint64_t frame, uint8_t *img,
				    size_t stride, char *err, size_t len)
{
	try {
		const ra_sim_camera &c = r->s->camera;
		if (stride < c.width) {
			snprintf(err, len, "camera: stride %zu below the width %u", stride, c.width);
			return -EINVAL;
		}
		render_frame(r, t, frame, img, stride);
		return 0;
	} catch (const std::bad_alloc &) {
		snprintf(err, len, "camera frame at %.3f s: out of memory", t);
		return -ENOMEM;
	} catch (const std::exception &e) {
		snprintf(err, len, "camera frame at %.3f s: %s", t, e.what());
		return -EIO;
	} catch (...) {
		snprintf(err, len, "camera frame at %.3f s: unexpected failure", t);
		return -EIO;
	}
}

/* ---- the session's files and truth ---- */

/* A new file in the session's own temporary directory: O_EXCL and
 * O_NOFOLLOW, so nothing planted there is written through. */
static int write_file(const std::string &path, const void *data, size_t n)
{
	int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
	if (fd < 0)
		return -errno;
	FILE *f = fdopen(fd, "wb");
	if (!f) {
		int e = errno;
		close(fd);
		return -e;
	}
	int rc = 0;
	if (fwrite(data, 1, n, f) != n || fflush(f) || fsync(fileno(f)))
		rc = errno ? -errno : -EIO;
	if (fclose(f) && !rc)
		rc = -errno;
	return rc;
}

/* Remove a camera directory this simulator wrote: only its own files, so a
 * directory holding anything else is left alone (rmdir fails). A symbolic
 * link in its place is not followed (O_NOFOLLOW: ELOOP), so no file
 * elsewhere is removed through it. */
static int remove_camera_dir(const std::string &d)
{
	int fd = open(d.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	if (fd < 0)
		return errno == ENOENT ? 0 : -errno;
	DIR *dp = fdopendir(fd);
	if (!dp) {
		int e = errno;
		close(fd);
		return -e;
	}
	while (struct dirent *e = readdir(dp)) {
		const char *n = e->d_name;
		size_t l = strlen(n);
		bool ours = !strcmp(n, "frames.csv") || !strcmp(n, "intrinsics.json") ||
			    (!strncmp(n, "frame_", 6) && l > 4 && !strcmp(n + l - 4, ".png"));
		if (ours)
			unlinkat(fd, n, 0);
	}
	closedir(dp);
	return rmdir(d.c_str()) ? -errno : 0;
}

/* The estimator's convention: x_r = Rz(θz)·Ry(θy)·Rx(θx)·x_c + p. */
static cJSON *radar_from_camera(const ra_scenario *s)
{
	ra_pose vr, vc, rv, rc;
	ra_mount_pose(&s->radar_mount, &vr);
	ra_mount_pose(&s->camera.mount, &vc);
	ra_pose_inverse(&vr, &rv);
	ra_pose_compose(&rv, &vc, &rc);
	cJSON *o = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "p_x", rc.t[0]);
	cJSON_AddNumberToObject(o, "p_y", rc.t[1]);
	cJSON_AddNumberToObject(o, "p_z", rc.t[2]);
	cJSON_AddNumberToObject(o, "theta_z", atan2(rc.R[3], rc.R[0]) / DEG);
	cJSON_AddNumberToObject(o, "theta_y", -asin(rc.R[6]) / DEG);
	cJSON_AddNumberToObject(o, "theta_x", atan2(rc.R[7], rc.R[8]) / DEG);
	return o;
}

/* A camera-frame point in the (distorted) image. */
static bool project(const ra_sim_camera &c, const double *x, double *uv)
{
	if (x[2] <= NEAR_M)
		return false;
	double a = x[0] / x[2], b = x[1] / x[2], r2 = a * a + b * b, k = 1 + c.k1 * r2 + c.k2 * r2 * r2;
	uv[0] = c.fx * a * k + c.cx;
	uv[1] = c.fy * b * k + c.cy;
	return true;
}

/* intrinsics.json: what a calibration of this camera would give. */
static int write_intrinsics(const ra_sim_camera &c, const std::string &tmp, char *err, size_t len)
{
	cJSON *in = cJSON_CreateObject();
	cJSON_AddNumberToObject(in, "width", c.width);
	cJSON_AddNumberToObject(in, "height", c.height);
	cJSON_AddNumberToObject(in, "fx", c.fx);
	cJSON_AddNumberToObject(in, "fy", c.fy);
	cJSON_AddNumberToObject(in, "cx", c.cx);
	cJSON_AddNumberToObject(in, "cy", c.cy);
	cJSON_AddNumberToObject(in, "k1", c.k1);
	cJSON_AddNumberToObject(in, "k2", c.k2);
	cJSON_AddStringToObject(in, "distortion_model", "radial: x_d = x (1 + k1 r^2 + k2 r^4)");
	cJSON_AddNumberToObject(in, "rate_hz", c.rate_hz);
	char *text = cJSON_Print(in);
	cJSON_Delete(in);
	if (!text)
		throw std::bad_alloc();
	std::string js = std::string(text) + "\n";
	free(text);
	int rc = write_file(tmp + "/intrinsics.json", js.data(), js.size());
	if (rc)
		snprintf(err, len, "%s/intrinsics.json: %s", tmp.c_str(), strerror(-rc));
	return rc;
}

/* The frames while the target session runs (not during the drive), and
 * frames.csv; *n: how many. */
static int write_frames(const struct ra_scenario *s, ra_sim_camera_renderer *r, const std::string &tmp,
			unsigned long *n, char *err, size_t len)
{
	const ra_sim_camera &c = s->camera;
	const double session = ra_sim_pose_count(s) * (s->move_s + s->rest_s);
	std::vector<uint8_t> px((size_t)c.width * c.height), png;
	std::string csv = "t,file\n";
	const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 1};
	int rc = 0;
	*n = 0;
	for (double t = 0; t < session; t = ++*n / c.rate_hz) {
		if ((rc = ra_sim_camera_render(r, t, *n, px.data(), c.width, err, len)))
			return rc;
		cv::Mat m((int)c.height, (int)c.width, CV_8U, px.data());
		if (!cv::imencode(".png", m, png, params)) {
			snprintf(err, len, "camera frame %lu: PNG encoding failed", *n);
			return -EIO;
		}
		char name[32], line[64];
		snprintf(name, sizeof name, "frame_%06lu.png", *n);
		if ((rc = write_file(tmp + "/" + name, png.data(), png.size()))) {
			snprintf(err, len, "%s/%s: %s", tmp.c_str(), name, strerror(-rc));
			return rc;
		}
		snprintf(line, sizeof line, "%.6f,%s\n", s->start_time_s + t, name);
		csv += line;
	}
	if ((rc = write_file(tmp + "/frames.csv", csv.data(), csv.size())))
		snprintf(err, len, "%s/frames.csv: %s", tmp.c_str(), strerror(-rc));
	return rc;
}

/* The whole target pattern inside the image at the camera pose cw, 3 pixels
 * clear of its edges (occlusion is not considered). */
static bool pattern_in_frame(const ra_sim_camera &c, const ra_target &tg, const ra_sim_scene &sc, const ra_pose &cw)
{
	double hw = tg.pattern_cols * tg.square_m / 2, hh = tg.pattern_rows * tg.square_m / 2;
	for (int q = 0; q < 4; q++) {
		double pt[3] = {tg.triangle_offset_x, q & 1 ? hw : -hw, tg.triangle_center_z + (q & 2 ? hh : -hh)};
		double w[3], xc[3], uv[2];
		ra_pose_apply(&sc.target, pt, w);
		ra_pose_apply(&cw, w, xc);
		if (!(project(c, xc, uv) && uv[0] >= 3 && uv[1] >= 3 && uv[0] <= c.width - 4.0 && uv[1] <= c.height - 4.0))
			return false;
	}
	return true;
}

/* The camera's part of truth.json: its calibration, mount, frame count,
 * and each pose's reflector in the camera frame. */
static void camera_truth(const struct ra_scenario *s, cJSON *truth, unsigned long n)
{
	const ra_sim_camera &c = s->camera;
	cJSON_AddItemToObject(truth, "radar_from_camera", radar_from_camera(s));
	cJSON *mounts = cJSON_GetObjectItemCaseSensitive(truth, "mounts");
	if (mounts) {
		cJSON *m = cJSON_CreateObject();
		cJSON_AddItemToObject(m, "position_m", cJSON_CreateDoubleArray(c.mount.pos, 3));
		cJSON_AddNumberToObject(m, "roll_deg", c.mount.roll_deg);
		cJSON_AddNumberToObject(m, "pitch_deg", c.mount.pitch_deg);
		cJSON_AddNumberToObject(m, "yaw_deg", c.mount.yaw_deg);
		cJSON_AddItemToObject(mounts, "camera", m);
	}
	cJSON *counts = cJSON_GetObjectItemCaseSensitive(truth, "counts");
	if (counts)
		cJSON_AddNumberToObject(counts, "camera_frames", (double)n);
	cJSON *poses = cJSON_GetObjectItemCaseSensitive(truth, "target_poses");
	const double per = s->move_s + s->rest_s;
	for (unsigned k = 0; k < ra_sim_pose_count(s); k++) {
		cJSON *p = cJSON_GetArrayItem(poses, (int)k);
		if (!p)
			break;
		ra_sim_state st;
		ra_sim_scene sc;
		double tr = k * per + s->move_s, x[3];
		ra_sim_state_at(s, tr, &st);
		ra_sim_scene_at(s, tr, &st, &sc);
		ra_pose cw;
		ra_sim_camera_from_world(s, &st, &cw);
		ra_pose_apply(&cw, st.target_pos, x);
		cJSON_AddItemToObject(p, "reflector_camera_m", cJSON_CreateDoubleArray(x, 3));
		cJSON_AddBoolToObject(p, "camera_pattern_in_frame", pattern_in_frame(c, s->target, sc, cw));
	}
}

/* DIR/camera from the frames in tmp, replacing one this simulator wrote. */
static int publish(const std::string &tmp, const std::string &fin, char *err, size_t len)
{
	int rc;
	if ((rc = remove_camera_dir(fin))) {
		if (rc == -ENOTDIR || rc == -ELOOP)
			snprintf(err, len, "%s: not a directory (a symbolic link or a file): left alone, not replaced",
				 fin.c_str());
		else
			snprintf(err, len, "%s: cannot replace it (%s)", fin.c_str(), strerror(-rc));
		return rc;
	}
	if (chmod(tmp.c_str(), 0755) || rename(tmp.c_str(), fin.c_str())) {
		rc = -errno;
		snprintf(err, len, "%s: %s", fin.c_str(), strerror(errno));
	}
	return rc;
}

extern "C" int ra_sim_camera_session(const struct ra_scenario *s, const char *dir, struct cJSON *truth, char *err,
				     size_t len)
{
	ra_sim_camera_renderer *r = nullptr;
	std::string tmp;
	try {
		/* the frames go to a new directory of a random name (mkdtemp: no
		 * fixed name to plant), renamed to DIR/camera when complete */
		std::string tpl = std::string(dir) + "/.camera.XXXXXX";
		std::vector<char> t(tpl.begin(), tpl.end());
		t.push_back('\0');
		if (!mkdtemp(t.data())) {
			snprintf(err, len, "%s/.camera.XXXXXX: cannot make it: %s", dir, strerror(errno));
			return -errno;
		}
		tmp = t.data();
		std::string fin = std::string(dir) + "/camera";
		unsigned long n = 0;
		int rc = ra_sim_camera_open(s, &r, err, len);
		if (!rc && !(rc = write_intrinsics(s->camera, tmp, err, len)))
			rc = write_frames(s, r, tmp, &n, err, len);
		ra_sim_camera_close(r);
		r = nullptr;
		if (!rc)
			rc = publish(tmp, fin, err, len);
		if (rc) {
			remove_camera_dir(tmp);
			return rc;
		}
		camera_truth(s, truth, n);
		return 0;
	} catch (const std::bad_alloc &) {
		snprintf(err, len, "camera: out of memory");
	} catch (const std::exception &e) {
		snprintf(err, len, "camera: %s", e.what());
	} catch (...) {
		snprintf(err, len, "camera: unexpected failure");
	}
	ra_sim_camera_close(r);
	if (!tmp.empty())
		remove_camera_dir(tmp);
	return -EIO;
}
