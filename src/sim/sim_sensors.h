/* SPDX-License-Identifier: Apache-2.0 */
/* The simulator's sensor models (internal to sim_*.c and simulate.c). */
#ifndef RADALIGN_SIM_SENSORS_H
#define RADALIGN_SIM_SENSORS_H

#include "radalign/radar.h"
#include "util/rng.h"
#include "sim/sim_world.h"
#include "radalign/velodyne.h"

/* What the truth records of the target's detection in a cycle. */
struct ra_sim_target_hit {
	bool present;          /* the target is in the scene */
	bool detected;         /* and the radar reported it */
	uint32_t key;
	double range_m, azimuth_rad, elevation_deg, rcs_expected_dbsm, rcs_dbsm;
	double reflector_radar[3], reflector_lidar[3];
};

struct ra_sim_radar {
	const struct ra_scenario *s;
	struct ra_radar_codec codec;
	struct ra_pose radar_from_vehicle;
	struct ra_pose lidar_from_vehicle;
	struct ra_rng rng;
	uint32_t counter;
	/* the Doppler's own noise (sim_doppler.c): the rest of the radar's
	 * draws stay as they were with it off */
	struct ra_rng dop_rng;
	double dop_t;                /* the cycle whose radar velocity dop_v holds (NAN: none) */
	double dop_v[3];             /* the radar's velocity in the world at dop_t */
};

int ra_sim_radar_init(struct ra_sim_radar *r, const struct ra_scenario *s, char *err, size_t errlen);
/* One radar cycle at t: fills c (detections sorted by range, keys 0..) and
 * hit. Returns 0, or 1 when the cycle is dropped (nothing sent). */
int ra_sim_radar_cycle(struct ra_sim_radar *r, double t, const struct ra_sim_state *st,
		       const struct ra_sim_scene *sc, struct ra_radar_cycle *c, struct ra_sim_target_hit *hit);

/* The Doppler (sim_doppler.c), called from the radar model. */
#define RA_SIM_DOP_MAX 48
struct ra_sim_dop_return {
	double xr[3];          /* radar frame */
	double rcs_own_dbsm;   /* before the antenna pattern */
	double range_rate;     /* m/s, positive receding */
};
/* A world point in the radar's frame at the vehicle's pose st. */
void ra_sim_to_radar(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *xw, double *xr);
/* A Poisson draw of the given mean (Knuth's product of uniforms; at most 199). */
unsigned ra_sim_poisson(struct ra_rng *g, double mean);
void ra_sim_doppler_init(struct ra_sim_radar *r);
/* The radial velocity the radar's own motion gives a static world point xw
 * (plus the velocity noise), 0 when the Doppler is off or the vehicle stands. */
double ra_sim_doppler_ego(struct ra_sim_radar *r, double t, const struct ra_sim_state *st, const double *xw);
/* The drive's static world, moving objects and ghosts at t: up to max
 * candidates into out (their count); 0 when the Doppler is off. */
/* vx, vy of a detection from its range rate and azimuth (the radial
 * velocity along the line of sight), for layouts that carry them. */
void ra_sim_doppler_cartesian(struct ra_detection *d);
unsigned ra_sim_doppler_returns(struct ra_sim_radar *r, double t, const struct ra_sim_state *st,
				struct ra_sim_dop_return *out, unsigned max);

struct ra_sim_lidar {
	const struct ra_scenario *s;
	struct ra_pose lidar_in_vehicle;
	struct ra_pose lidar_in_vehicle_drive; /* turned by drive.lidar_yaw_deg */
	double elev_cos[32], elev_sin[32];
	double offset_s[RA_VELO_BLOCKS][RA_VELO_CHANNELS]; /* firing times within a packet */
};

void ra_sim_lidar_init(struct ra_sim_lidar *l, const struct ra_scenario *s);
/* The HDL-32E data packet number index, fired from t (seconds of session
 * time). Depends on nothing but its arguments (thread-safe). */
void ra_sim_lidar_packet(const struct ra_sim_lidar *l, uint64_t index, double t, const struct ra_sim_state *st,
			 struct ra_sim_scene *sc, struct ra_velo_raw *raw);

#endif
