/* SPDX-License-Identifier: Apache-2.0 */
/* The target in a camera image: OpenCV's sector-based chessboard detector on
 * the pattern's inner corners, the board's pose by IPPE refined by LM, and
 * the reflector's origin — the origin of the target frame — with the
 * covariance of the pose's translation.
 *
 * Which way round the detector numbered the corners is not known: it may
 * start at any corner of the grid, and a labelling mirrored left to right
 * fits the image just as well (seen from behind). Each labelling is solved;
 * the mirrored ones face away from the camera, and of the others the one
 * whose black and white squares fall where the image has them wins (with an
 * odd rows + cols the board turned by 180° swaps the colours). */
#include "radalign/camera_target.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <unistd.h>
#include <vector>

namespace {

bool finite(double x) { return std::isfinite(x); }

/* The description must make a board the detector can use, on the triangle. */
int check_target(const ra_target *t, char *why, size_t len)
{
	if (!finite(t->square_m) || !(t->square_m > 0) || !finite(t->height_m) || !(t->height_m > 0) ||
	    !finite(t->base_m) || !(t->base_m > 0) || !finite(t->triangle_offset_x) || !finite(t->triangle_center_z)) {
		snprintf(why, len, "target: sizes must be positive and finite");
		return -EINVAL;
	}
	if (t->pattern_rows < 4 || t->pattern_cols < 4 || t->pattern_rows > 32 || t->pattern_cols > 32) {
		snprintf(why, len,
			 "target: a %ux%u-square pattern has too few inner corners for the detector (needs at least "
			 "4x4 squares, 3x3 inner corners; at most 32x32)",
			 t->pattern_rows, t->pattern_cols);
		return -EINVAL;
	}
	/* as the scenario loader checks it: the top corners inside the sides */
	double half_w = t->pattern_cols * t->square_m / 2.0, half_h = t->pattern_rows * t->square_m / 2.0;
	double top = half_h + t->height_m / 3.0;
	if (top >= t->height_m || half_w > t->base_m * (1.0 - top / t->height_m) / 2.0) {
		snprintf(why, len, "target: a %ux%u pattern of %g m squares does not fit the %g x %g m triangle",
			 t->pattern_rows, t->pattern_cols, t->square_m, t->base_m, t->height_m);
		return -EINVAL;
	}
	return 0;
}

int check_camera(unsigned w, unsigned h, size_t stride, const ra_camera_intrinsics *K, char *why, size_t len)
{
	if (w < 16 || h < 16 || w > 16384 || h > 16384) {
		snprintf(why, len, "image: %ux%u pixels is not a usable size", w, h);
		return -EINVAL;
	}
	if (stride < w) {
		snprintf(why, len, "image: stride %zu is below the width %u", stride, w);
		return -EINVAL;
	}
	if (K->width != w || K->height != h) {
		snprintf(why, len, "image: %ux%u pixels but the intrinsics are for %ux%u", w, h, K->width, K->height);
		return -EINVAL;
	}
	if (!finite(K->fx) || !finite(K->fy) || !(K->fx > 0) || !(K->fy > 0) || !finite(K->cx) || !finite(K->cy) ||
	    K->cx < 0 || K->cy < 0 || K->cx > w || K->cy > h || !finite(K->k1) || !finite(K->k2) ||
	    !finite(K->p1) || !finite(K->p2) || !finite(K->k3)) {
		snprintf(why, len, "intrinsics: fx, fy must be positive, cx, cy inside the image, k1, k2, p1, p2, k3 finite");
		return -EINVAL;
	}
	return 0;
}

/* Grey level around an image point: the mean of 3 × 3 bilinear samples
 * half a pixel apart (a little smoothing against the noise). */
double sample(const cv::Mat &img, cv::Point2f p)
{
	double sum = 0;
	int n = 0;
	for (int dy = -1; dy <= 1; dy++)
		for (int dx = -1; dx <= 1; dx++) {
			float x = p.x + 0.5f * dx, y = p.y + 0.5f * dy;
			if (x < 0 || y < 0 || x > img.cols - 1 || y > img.rows - 1)
				continue;
			int x0 = (int)x, y0 = (int)y, x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
			float fx = x - x0, fy = y - y0;
			double a = img.at<uint8_t>(y0, x0), b = img.at<uint8_t>(y0, x1), c = img.at<uint8_t>(y1, x0),
			       d = img.at<uint8_t>(y1, x1);
			sum += (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
			n++;
		}
	return n ? sum / n : NAN;
}

struct Candidate {
	cv::Mat rvec, tvec;
	double contrast = -1e300, rms = 0;
	std::vector<cv::Point3f> obj;
	bool facing = false;
};

/* The camera and the board: what every step below works with. */
struct Board {
	cv::Mat img;
	cv::Matx33d Km;
	cv::Mat D;
	int W, H;                /* inner corners per row, per column */
	double s, hw, hh, x0, zc; /* square, half width and height, the pattern's centre in the target frame */
};

/* 1. The inner corners, refined on the saddles with the window well inside
 * the smallest square. -ENOENT when the pattern is not there. */
int find_corners(const Board &bd, const ra_target *tg, std::vector<cv::Point2f> &corners, char *why, size_t len)
{
	const int W = bd.W, H = bd.H;
	/* EXHAUSTIVE finds the small far boards; ACCURACY would cost four
	 * times the time for corners no better than cornerSubPix makes them */
	bool found = cv::findChessboardCornersSB(bd.img, cv::Size(W, H), corners,
						 cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
	if (!found || corners.size() != (size_t)(W * H)) {
		snprintf(why, len, "pattern not found (looked for %dx%d inner corners of a %ux%u-square board)", W, H,
			 tg->pattern_rows, tg->pattern_cols);
		return -ENOENT;
	}
	double spacing = 1e300;
	for (int j = 0; j < H; j++)
		for (int i = 0; i < W; i++) {
			const cv::Point2f &a = corners[(size_t)(j * W + i)];
			if (i + 1 < W)
				spacing = std::min(spacing, (double)cv::norm(a - corners[(size_t)(j * W + i + 1)]));
			if (j + 1 < H)
				spacing = std::min(spacing, (double)cv::norm(a - corners[(size_t)((j + 1) * W + i)]));
		}
	/* clamped before the conversion: a board without neighbours keeps 1e300 */
	int half = (int)std::max(2.0, std::min(6.0, 0.35 * spacing));
	cv::cornerSubPix(bd.img, corners, cv::Size(half, half), cv::Size(-1, -1),
			 cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-4));
	return 0;
}

/* The model's inner corners under labelling L: the detector's (i, j) taken
 * as model (a along target y, b along z), the axes swapped (L & 4) and
 * mirrored (L & 1, L & 2). */
void label_corners(const Board &bd, int L, std::vector<cv::Point3f> &obj)
{
	const int W = bd.W, H = bd.H;
	obj.resize((size_t)(W * H));
	for (int j = 0; j < H; j++)
		for (int i = 0; i < W; i++) {
			int a = i, b = j;
			if (L & 4)
				a = j, b = i;
			if (L & 1)
				a = W - 1 - a;
			if (L & 2)
				b = H - 1 - b;
			obj[(size_t)(j * W + i)] = cv::Point3f((float)bd.x0, (float)(-bd.hw + (a + 1) * bd.s),
							       (float)(bd.zc - bd.hh + (b + 1) * bd.s));
		}
}

/* White minus black: the mean grey level at the projected square centres pc
 * of each colour (-1e300 when a colour has no sample in the image). */
double contrast_at(const cv::Mat &img, const std::vector<cv::Point2f> &pc, const std::vector<int> &black)
{
	double sb = 0, sw = 0;
	int nb = 0, nw = 0;
	for (size_t k = 0; k < pc.size(); k++) {
		double g = sample(img, pc[k]);
		if (std::isnan(g))
			continue;
		if (black[k])
			sb += g, nb++;
		else
			sw += g, nw++;
	}
	return nb && nw ? sw / nw - sb / nb : -1e300;
}

/* 2. Each labelling solved; of those facing the camera, the one whose
 * squares' colours match the image best into best. Returns how many faced. */
int best_labelling(const Board &bd, const ra_target *tg, const std::vector<cv::Point2f> &corners, Candidate &best)
{
	/* the square centres and their colours, for the colour test */
	std::vector<cv::Point3f> centres;
	std::vector<int> black;
	for (unsigned j = 0; j < tg->pattern_rows; j++)
		for (unsigned i = 0; i < tg->pattern_cols; i++) {
			centres.emplace_back((float)bd.x0, (float)(-bd.hw + (i + 0.5) * bd.s),
					     (float)(bd.zc - bd.hh + (j + 0.5) * bd.s));
			black.push_back((i + j) % 2 == 0);
		}
	int n_facing = 0;
	const int labellings = bd.W == bd.H ? 8 : 4;
	for (int L = 0; L < labellings; L++) {
		Candidate c;
		label_corners(bd, L, c.obj);
		if (!cv::solvePnP(c.obj, corners, bd.Km, bd.D, c.rvec, c.tvec, false, cv::SOLVEPNP_IPPE))
			continue;
		cv::solvePnPRefineLM(c.obj, corners, bd.Km, bd.D, c.rvec, c.tvec);
		cv::Matx33d R;
		cv::Rodrigues(c.rvec, R);
		cv::Vec3d t(c.tvec.at<double>(0), c.tvec.at<double>(1), c.tvec.at<double>(2));
		cv::Vec3d centre = R * cv::Vec3d(bd.x0, 0, bd.zc) + t, normal(R(0, 0), R(1, 0), R(2, 0));
		c.facing = centre[2] > 0 && normal.dot(centre) < 0;
		if (!c.facing)
			continue;
		n_facing++;
		std::vector<cv::Point2f> pc;
		cv::projectPoints(centres, c.rvec, c.tvec, bd.Km, bd.D, pc);
		c.contrast = contrast_at(bd.img, pc, black);
		if (c.contrast > best.contrast)
			best = c;
	}
	return n_facing;
}

/* 3. The pose believable (range, reprojection RMS) and its translation's
 * covariance from the Jacobian, into out. -ERANGE when it is not. */
int pose_result(const Board &bd, const Candidate &best, const std::vector<cv::Point2f> &corners,
		const ra_camera_target_opts &o, ra_camera_target *out, char *why, size_t len)
{
	/* residuals and the Jacobian of the image points in (rvec, tvec) */
	std::vector<cv::Point2f> proj;
	cv::Mat J;
	cv::projectPoints(best.obj, best.rvec, best.tvec, bd.Km, bd.D, proj, J);
	double ss = 0;
	for (size_t k = 0; k < proj.size(); k++) {
		cv::Point2f d = proj[k] - corners[k];
		ss += d.x * d.x + d.y * d.y;
	}
	const int N = (int)proj.size();
	double rms = std::sqrt(ss / N);
	cv::Matx33d R;
	cv::Rodrigues(best.rvec, R);
	cv::Vec3d t(best.tvec.at<double>(0), best.tvec.at<double>(1), best.tvec.at<double>(2));
	double range = cv::norm(R * cv::Vec3d(bd.x0, 0, bd.zc) + t);
	if (range < o.min_range_m || range > o.max_range_m) {
		snprintf(why, len, "pattern at %.2f m: outside the believable %.2f..%.2f m (wrong square size?)", range,
			 o.min_range_m, o.max_range_m);
		return -ERANGE;
	}
	if (rms > o.max_rms_px) {
		snprintf(why, len, "pattern reprojection RMS %.2f px above %.2f px: corners inconsistent with the board",
			 rms, o.max_rms_px);
		return -ERANGE;
	}
	/* corner noise from the fit (2N − 6 degrees of freedom), floored so a
	 * perfect synthetic image does not claim a zero covariance */
	double sigma = std::max(std::sqrt(ss / std::max(1, 2 * N - 6)), o.min_sigma_px);
	cv::Mat J6 = J.colRange(0, 6).clone(), info = J6.t() * J6, cov6;
	if (cv::invert(info, cov6, cv::DECOMP_SVD) == 0) {
		snprintf(why, len, "pattern pose is degenerate (singular Jacobian)");
		return -ERANGE;
	}
	cov6 *= sigma * sigma;
	/* the reflector is the target frame's origin: x_c = t */
	for (int i = 0; i < 3; i++) {
		out->reflector_m[i] = t[i];
		out->t[i] = t[i];
		for (int j = 0; j < 3; j++) {
			out->cov_m2[i * 3 + j] = 0.5 * (cov6.at<double>(3 + i, 3 + j) + cov6.at<double>(3 + j, 3 + i));
			out->R[i * 3 + j] = R(i, j);
		}
	}
	out->rms_px = rms;
	out->sigma_px = sigma;
	out->contrast = best.contrast;
	out->corners = (unsigned)N;
	return 0;
}

/* 4. Where the model's first inner corner (−y, −z side) shows in the image. */
void first_corner(const Board &bd, const Candidate &best, ra_camera_target *out)
{
	std::vector<cv::Point3f> first{cv::Point3f((float)bd.x0, (float)(-bd.hw + bd.s), (float)(bd.zc - bd.hh + bd.s))};
	std::vector<cv::Point2f> fp;
	cv::projectPoints(first, best.rvec, best.tvec, bd.Km, bd.D, fp);
	out->corner_px[0] = fp[0].x;
	out->corner_px[1] = fp[0].y;
}

/* The detection's steps, once the arguments are checked. */
int detect(const Board &bd, const ra_target *tg, const ra_camera_target_opts &o, ra_camera_target *out, char *why,
	   size_t len)
{
	std::vector<cv::Point2f> corners;
	int rc = find_corners(bd, tg, corners, why, len);
	if (rc)
		return rc;
	Candidate best;
	if (!best_labelling(bd, tg, corners, best)) {
		snprintf(why, len, "pattern found but no pose has it facing the camera");
		return -ERANGE;
	}
	if (!(best.contrast >= o.min_contrast)) {
		/* a grid of corners, but not black and white where the board has
		 * them: something else, or another board */
		snprintf(why, len,
			 "pattern not found: a %dx%d corner grid was, but its squares' colours do not match the "
			 "description (contrast %.1f, want >= %.1f)",
			 bd.W, bd.H, best.contrast, o.min_contrast);
		return -ENOENT;
	}
	rc = pose_result(bd, best, corners, o, out, why, len);
	if (rc)
		return rc;
	first_corner(bd, best, out);
	return 0;
}

} // namespace

extern "C" int ra_camera_target_detect(const uint8_t *gray, unsigned width, unsigned height, size_t stride,
				       const struct ra_camera_intrinsics *K, const struct ra_target *tg,
				       const struct ra_camera_target_opts *opts, struct ra_camera_target *out, char *why,
				       size_t len)
{
	try {
		if (!gray || !K || !tg || !out) {
			snprintf(why, len, "missing image, intrinsics, target or result");
			return -EINVAL;
		}
		int rc = check_camera(width, height, stride, K, why, len);
		if (rc || (rc = check_target(tg, why, len)))
			return rc;
		ra_camera_target_opts def;
		ra_camera_target_opts_default(&def);
		const ra_camera_target_opts &o = opts ? *opts : def;
		Board bd;
		bd.img = cv::Mat((int)height, (int)width, CV_8U, const_cast<uint8_t *>(gray), stride);
		bd.Km = cv::Matx33d(K->fx, 0, K->cx, 0, K->fy, K->cy, 0, 0, 1);
		bd.D = (cv::Mat_<double>(1, 5) << K->k1, K->k2, K->p1, K->p2, K->k3); /* OpenCV's order */
		bd.W = (int)tg->pattern_cols - 1, bd.H = (int)tg->pattern_rows - 1;
		bd.s = tg->square_m, bd.hw = tg->pattern_cols * bd.s / 2, bd.hh = tg->pattern_rows * bd.s / 2;
		bd.x0 = tg->triangle_offset_x, bd.zc = tg->triangle_center_z;
		return detect(bd, tg, o, out, why, len);
	} catch (const std::bad_alloc &) {
		snprintf(why, len, "camera target: out of memory");
		return -ENOMEM;
	} catch (const std::exception &e) {
		snprintf(why, len, "camera target: OpenCV failed: %s", e.what());
		return -EIO;
	} catch (...) {
		snprintf(why, len, "camera target: unexpected failure");
		return -EIO;
	}
}

extern "C" int ra_camera_image_read(const char *path, uint8_t *buf, size_t cap, unsigned *width, unsigned *height,
				    char *why, size_t len)
{
	try {
		*width = *height = 0;
		if (access(path, R_OK)) {
			int e = errno;
			snprintf(why, len, "%s: %s", path, strerror(e));
			return -e;
		}
		cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
		if (m.empty() || m.type() != CV_8U) {
			snprintf(why, len, "%s: not an image OpenCV can decode (broken or truncated?)", path);
			return -EINVAL;
		}
		*width = (unsigned)m.cols;
		*height = (unsigned)m.rows;
		if ((size_t)m.cols * (size_t)m.rows > cap) {
			snprintf(why, len, "%s: %dx%d pixels do not fit a %zu-byte buffer", path, m.cols, m.rows, cap);
			return -ENOSPC;
		}
		for (int r = 0; r < m.rows; r++)
			memcpy(buf + (size_t)r * (size_t)m.cols, m.ptr<uint8_t>(r), (size_t)m.cols);
		return 0;
	} catch (const std::bad_alloc &) {
		snprintf(why, len, "%s: out of memory", path);
		return -ENOMEM;
	} catch (const std::exception &e) {
		snprintf(why, len, "%s: OpenCV failed: %s", path, e.what());
		return -EIO;
	} catch (...) {
		snprintf(why, len, "%s: unexpected failure", path);
		return -EIO;
	}
}
