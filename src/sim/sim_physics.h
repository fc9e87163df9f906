/* SPDX-License-Identifier: Apache-2.0 */
/* Radar physics beyond the estimator's model (issue #21): the antenna's
 * azimuth gain and a sinc² elevation pattern, the trihedral's directivity
 * with the technician's aiming error, the two-ray floor multipath and the
 * azimuth scale error. Internal to the simulator; each is off by default
 * (struct ra_sim_physics in sim.h) and then returns exactly what the
 * simulator computed before. */
#ifndef RADALIGN_SIM_PHYSICS_H
#define RADALIGN_SIM_PHYSICS_H

#include <complex.h>

#include "sim/sim_sensors.h"

struct cJSON;

/* The section's defaults (everything off; the strengths a key turns on). */
void ra_sim_physics_default(struct ra_sim_physics *p);
/* The scenario's "physics" section. -EINVAL and "physics.KEY: reason". */
int ra_sim_physics_section(const struct cJSON *j, struct ra_scenario *s, char *err, size_t len);

/* Two-way antenna gain (dB) at azimuth az (rad) and elevation el (deg) of
 * the radar frame: rcs_c2·el² (the model's) unless a pattern is set. */
double ra_sim_antenna_db(const struct ra_scenario *s, double az_rad, double el_deg);

/* The reflector's RCS change (dB) in this state: its directivity loss and
 * the floor's multipath; 0 when both are off. xr is the reflector in the
 * radar frame. */
double ra_sim_target_db(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *xr);

/* The azimuth the radar reports for a true azimuth (rad). */
double ra_sim_azimuth_reported(const struct ra_scenario *s, double az_rad);

/* Parts, for the tests: the off-axis angle (deg) of the reflector's axis
 * to the radar, the Fresnel reflection coefficient of concrete (ITU-R
 * P.2040-1) at grazing angle alpha (rad), and the multipath gain (dB). */
double ra_sim_reflector_off_axis_deg(const struct ra_sim_radar *r, const struct ra_sim_state *st);
double complex ra_sim_concrete_gamma(double alpha_rad, double freq_ghz, bool vertical_pol);
double ra_sim_multipath_db(const struct ra_sim_radar *r, const struct ra_sim_state *st, const double *xr);

#endif
