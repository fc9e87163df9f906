/* SPDX-License-Identifier: Apache-2.0 */
/* Radar vertical misalignment against the ground (paper section 5.4). */
#ifndef RADALIGN_MISALIGN_H
#define RADALIGN_MISALIGN_H

struct ra_misalign {
	double n_radar[3];   /* unit ground normal in the radar frame */
	double pitch_rad;    /* −asin(n_x) */
	double roll_rad;     /* atan2(n_y, n_z) */
	double pitch_sigma;  /* propagated standard deviations, rad */
	double roll_sigma;
	double cov[4];       /* [pitch, roll] covariance, rad² */
};

/* n_sensor: upward ground normal in the 3D-sensor frame (need not be unit).
 * n_cov: its 3×3 covariance or NULL. calib: at least the six calibration
 * parameters; calib_cov: their 6×6 covariance (order p_x … θx) or NULL.
 * Returns 0 or -EINVAL (zero normal, or a normal perpendicular to the radar's z). */
int ra_misalign_compute(const double *n_sensor, const double *n_cov, const double *calib,
			const double *calib_cov, struct ra_misalign *out);

#endif
