/* SPDX-License-Identifier: Apache-2.0 */
/* The simulator's world at one instant: what a LiDAR ray hits, and where the
 * target and the people are. Internal to the simulator (sim_*.c). */
#ifndef RADALIGN_SIM_WORLD_H
#define RADALIGN_SIM_WORLD_H

#include "sim/sim.h"

struct ra_sim_scene {
	const struct ra_scenario *s;
	bool target_present;
	struct ra_pose target;          /* target frame → world */
	double tri[3][3];               /* triangle corners, world */
	double tri_n[3];                /* its unit normal, world */
	double tri_center[3], tri_radius;
	double stand_base[3], stand_top_z;
	double people[RA_SIM_MAX_PEOPLE][2];
	struct ra_pose box_inv[RA_SIM_MAX_BOXES]; /* world → box frame */
	double ground_n[3];             /* the sloped plane's unit normal */
	double ground_k;                /* tan(slope) */
	double box_center[RA_SIM_MAX_BOXES][3], box_radius[RA_SIM_MAX_BOXES]; /* bounding spheres */
	double stand_center[3], stand_radius;
	double origin[3];                          /* of the rays (ra_sim_raycast_from) */
	double box_origin[RA_SIM_MAX_BOXES][3];    /* the origin in each box's frame */
};

/* The scene at time t (state from ra_sim_state_at). */
void ra_sim_scene_at(const struct ra_scenario *s, double t, const struct ra_sim_state *st, struct ra_sim_scene *sc);

/* Set the origin of the rays that follow (a packet's rays share it). */
void ra_sim_raycast_from(struct ra_sim_scene *sc, const double *o);

/* First hit of the ray origin + λ·d (d unit) within (0, max]: λ, or
 * INFINITY. *intensity gets the material's LiDAR intensity. */
double ra_sim_raycast(const struct ra_sim_scene *sc, const double *d, double max, unsigned *intensity);

/* Ground height under (x, y) in the world. */
double ra_sim_ground_z(const struct ra_scenario *s, double x, double y);

/* Position of person i at time t (walking back and forth). */
void ra_sim_person_at(const struct ra_sim_person *p, double t, double xy[2]);

#endif
