/* SPDX-License-Identifier: Apache-2.0 */
/* The simulator's camera (internal to the simulator and its tests): frames
 * of the workshop as the scenario's camera sees them, and the session's
 * camera files. Implemented in C++ (OpenCV draws); every entry point returns
 * 0 or a negative errno with the reason in err. */
#ifndef RADALIGN_SIM_CAMERA_H
#define RADALIGN_SIM_CAMERA_H

#include "sim/sim.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* What a run keeps between frames: the distortion map and the work images. */
struct ra_sim_camera_renderer;

int ra_sim_camera_open(const struct ra_scenario *s, struct ra_sim_camera_renderer **r, char *err, size_t errlen);
void ra_sim_camera_close(struct ra_sim_camera_renderer *r);

/* The frame at session time t into img (width × height grey levels, rows
 * stride bytes apart). frame numbers the noise stream, so the same frame
 * gets the same pixels. */
int ra_sim_camera_render(struct ra_sim_camera_renderer *r, double t, uint64_t frame, uint8_t *img, size_t stride,
			 char *err, size_t errlen);

/* The camera's optical frame from the world's at state st. */
void ra_sim_camera_from_world(const struct ra_scenario *s, const struct ra_sim_state *st, struct ra_pose *cw);

/* The camera's part of a session: DIR/camera/ (frame_NNNNNN.png while the
 * target session runs, frames.csv, intrinsics.json), written as
 * DIR/.camera.tmp and renamed when complete; and its truth: mounts.camera,
 * radar_from_camera, counts.camera_frames and, per target pose,
 * reflector_camera_m and camera_pattern_in_frame. */
struct cJSON;
int ra_sim_camera_session(const struct ra_scenario *s, const char *dir, struct cJSON *truth, char *err,
			  size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
