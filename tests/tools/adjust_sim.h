/* SPDX-License-Identifier: Apache-2.0 */
/* A radar being adjusted, for the adjustment's test and bench: the checked
 * mounting (a calibration against a level LiDAR), the screws turning the
 * radar in its own frame, and the radar's view of a fixed reflector with
 * an SRR208's noise and azimuth steps. */
#ifndef RADALIGN_TEST_ADJUST_SIM_H
#define RADALIGN_TEST_ADJUST_SIM_H

#include "radalign/adjust.h"
#include "util/rng.h"

struct adjust_sim {
	double checked[RA_NCALIB];  /* the mounting at the check */
	double now[RA_NCALIB];      /* after the turns so far */
	double c0, c2;              /* the radar's true curve */
	double c_phi, c4;           /* its azimuth and quartic terms (0: the paper's curve) */
	double up[3], lidar_height_m;
	double x[3];                /* the reflector, LiDAR frame */
	double rcs_sd, az_sd, az_step;
	double rate_hz;
	double t;
};

/* A mounting pitched by pitch_deg (boresight down: > 0) and rolled, 2.2 m
 * ahead of and 1.3 m below a level LiDAR 1.8 m above the floor. */
void adjust_sim_setup(struct adjust_sim *s, double pitch_deg, double roll_deg, double yaw_deg);
/* The reference a check of the mounting would store (the truth as the
 * check's answer; its σ as given). */
void adjust_sim_ref(const struct adjust_sim *s, double pitch_sigma_deg, struct ra_adjust_ref *ref);
/* The screws: the boresight down by dpitch and left by dyaw (degrees). */
void adjust_sim_turn(struct adjust_sim *s, double dpitch_deg, double dyaw_deg);
/* The true pitch against the floor now, and the yaw change since the check. */
double adjust_sim_pitch(const struct adjust_sim *s);
double adjust_sim_yaw_change(const struct adjust_sim *s);
/* seconds of radar cycles fed to a (each a pair with the LiDAR's fix) */
void adjust_sim_feed(struct adjust_sim *s, struct ra_adjust *a, double seconds, struct ra_rng *rng);

#endif
