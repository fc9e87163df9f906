/* SPDX-License-Identifier: Apache-2.0 */
/* The camera detector's defaults, apart from the detector (camera_target.cpp,
 * OpenCV): the configuration needs them in every program, the detector only
 * in those with a camera. */
#include "radalign/camera_target.h"

void ra_camera_target_opts_default(struct ra_camera_target_opts *o)
{
	o->min_range_m = 0.3;
	o->max_range_m = 30.0;
	o->max_rms_px = 1.5;
	o->min_contrast = 25.0;
	o->min_sigma_px = 0.07;
}
