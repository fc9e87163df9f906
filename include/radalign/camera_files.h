/* SPDX-License-Identifier: Apache-2.0 */
/* The camera files of a session (as radalign simulate writes them, and as a
 * capture should): DIR/camera/intrinsics.json and DIR/camera/frames.csv. */
#ifndef RADALIGN_CAMERA_FILES_H
#define RADALIGN_CAMERA_FILES_H

#include "radalign/camera_target.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* intrinsics.json: {"width", "height", "fx", "fy", "cx", "cy", "k1", "k2",
 * "p1", "p2", "k3"} (OpenCV's pinhole and five distortion coefficients; the
 * distortion defaults to 0; other keys are ignored). -ENOENT, or -EINVAL with
 * "FILE: KEY: reason" in err. */
int ra_camera_intrinsics_read(const char *path, struct ra_camera_intrinsics *K, char *err, size_t errlen);

struct ra_camera_frame {
	double t;       /* epoch seconds */
	char file[64];  /* relative to the CSV's directory */
};

/* frames.csv: a "t,file" header, then one frame a line, times rising.
 * Fills f[0..max) and *n; -ENOSPC when there are more than max, -EINVAL
 * with "FILE:LINE: reason". */
int ra_camera_frames_read(const char *path, struct ra_camera_frame *f, size_t max, size_t *n, char *err,
			  size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
