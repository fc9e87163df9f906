/* SPDX-License-Identifier: Apache-2.0 */
/* How much of the static scene changed between two LiDAR revolutions: the
 * motion evidence of the drive (the job's drive finder, drive.h). Each
 * revolution is reduced to a coarse range image, one cell per laser ring and
 * 2° of azimuth holding the nearest return in it; two images are compared
 * cell by cell. A standing vehicle sees the same image but for the sensor's
 * noise (and a person walking by: a few cells); a moving one sees the walls,
 * parked objects and the far ground rings shift. Bounded work (one pass over
 * the points, one over the cells), no allocation: the caller owns the images. */
#ifndef RADALIGN_SCENE_CHANGE_H
#define RADALIGN_SCENE_CHANGE_H

#include <stddef.h>
#include <stdint.h>

#include "radalign/lidar_target.h"

#define RA_SCENE_RINGS 32     /* laser rings kept (the HDL-32E has 32, the VLP-16 16) */
#define RA_SCENE_AZ_BINS 180  /* 2° of azimuth each */
#define RA_SCENE_MIN_RANGE_M 1.0  /* nearer returns are the vehicle's own body */
/* A revolution is compared with the one this many before it (half a second
 * at 10 Hz): over one revolution a slow vehicle moves no more than the
 * noise of a real sensor (a standing VLP-16 changes 1-4 % of its cells from
 * one revolution to the next), over five it moves well beyond it. */
#define RA_SCENE_LAG 5

struct ra_scene_image {
	uint16_t range_cm[RA_SCENE_RINGS * RA_SCENE_AZ_BINS]; /* nearest return, cm; 0: none */
	unsigned occupied;                                    /* cells with a return */
};

/* The image of one revolution's points (ring and laser azimuth as decoded). */
void ra_scene_image_build(const struct ra_lidar_pt *pts, size_t n, struct ra_scene_image *img);

/* The share (0–1) of the cells occupied in both images whose nearest range
 * moved by more than 0.10 m + 2 % of the range (well above the sensor's
 * few centimetres of noise). NAN when fewer than 100 cells are in both. */
double ra_scene_change(const struct ra_scene_image *a, const struct ra_scene_image *b);

/* How far the sensor turned about its z axis from a to b, in degrees
 * (positive: counter-clockwise seen from above, a left turn for an upright
 * sensor): the whole-cell azimuth shift of b that matches a best (within
 * ±RA_SCENE_TURN_MAX_BINS), refined between cells by a parabola. The yaw's
 * straightness test (job/yaw.c): distant walls and objects turn with the
 * vehicle, the flat ground matches at any shift. NAN when fewer than 100
 * cells are in both or no shift stands out. */
#define RA_SCENE_TURN_MAX_BINS 10
double ra_scene_turn(const struct ra_scene_image *a, const struct ra_scene_image *b);

#endif
