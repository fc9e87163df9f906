/* SPDX-License-Identifier: Apache-2.0 */
/* The target in a camera image (paper section 2.2): the checkerboard on the
 * triangle found, its pose from the known pattern, and the reflector's
 * origin in the camera frame with its uncertainty. Implemented in C++ over
 * OpenCV; plain C API.
 *
 * Camera frame: OpenCV's optical frame (x right, y down, z forward). The
 * pattern: struct ra_target's pattern_rows × pattern_cols squares of
 * square_m, centred on the triangle's centroid, the square in the lower
 * corner at target −y, −z black; the detector uses its inner-corner grid of
 * (rows − 1) × (cols − 1) and needs at least 3 × 3. */
#ifndef RADALIGN_CAMERA_TARGET_H
#define RADALIGN_CAMERA_TARGET_H

#include "radalign/target.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Pinhole with OpenCV's five-coefficient distortion on normalised
 * coordinates (r² = x² + y²):
 *   x_d = x·(1 + k1·r² + k2·r⁴ + k3·r⁶) + 2·p1·x·y + p2·(r² + 2x²)
 *   y_d = y·(1 + k1·r² + k2·r⁴ + k3·r⁶) + p1·(r² + 2y²) + 2·p2·x·y
 * (the simulator renders k1, k2 only). */
struct ra_camera_intrinsics {
	unsigned width, height; /* pixels */
	double fx, fy, cx, cy;  /* pixels, pixel centres at whole numbers */
	double k1, k2;          /* radial */
	double p1, p2;          /* tangential */
	double k3;              /* radial, r⁶ */
};

/* Limits of a believable detection (ra_camera_target_opts_default). */
struct ra_camera_target_opts {
	double min_range_m, max_range_m; /* of the pattern from the camera (0.3, 30) */
	double max_rms_px;               /* corner reprojection RMS (1.5) */
	double min_contrast;             /* white minus black squares, grey levels (25) */
	double min_sigma_px;             /* floor of the corner noise behind the covariance (0.07: what
					  * cornerSubPix leaves on clean simulated frames) */
};

void ra_camera_target_opts_default(struct ra_camera_target_opts *o);

struct ra_camera_target {
	double reflector_m[3];  /* the reflector's origin, camera frame */
	double cov_m2[9];       /* its covariance, row-major */
	double R[9], t[3];      /* target frame → camera frame: x_c = R·x_t + t */
	double rms_px;          /* corner reprojection RMS */
	double sigma_px;        /* corner noise used for cov_m2 */
	double contrast;        /* mean white minus mean black square, grey levels */
	unsigned corners;       /* inner corners used */
	double corner_px[2];    /* the first inner corner (target −y, −z side), image */
};

/* Find the target in a grey image (width × height, rows stride bytes apart).
 * Returns 0; -EINVAL for bad arguments (sizes, intrinsics, an inconsistent
 * target description); -ENOENT when the pattern is not found; -ERANGE when a
 * pose was found but is not believable (range, reprojection,
 * facing away); -ENOMEM, -EIO for an internal failure. The reason is in why
 * either way. opts may be NULL (defaults). */
int ra_camera_target_detect(const uint8_t *gray, unsigned width, unsigned height, size_t stride,
			    const struct ra_camera_intrinsics *K, const struct ra_target *tg,
			    const struct ra_camera_target_opts *opts, struct ra_camera_target *out, char *why,
			    size_t whylen);

/* Read an image file (PNG, or anything OpenCV reads) as grey levels into buf
 * (cap bytes; rows width bytes apart). -ENOENT/-EINVAL for an unreadable or
 * broken file, -ENOSPC when buf is too small (width and height are still
 * set). */
int ra_camera_image_read(const char *path, uint8_t *buf, size_t cap, unsigned *width, unsigned *height, char *why,
			 size_t whylen);

#ifdef __cplusplus
}
#endif

#endif
