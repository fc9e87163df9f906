/* SPDX-License-Identifier: Apache-2.0 */
/* A radar–3D-sensor correspondence: one averaged target observation. */
#ifndef RADALIGN_CORR_H
#define RADALIGN_CORR_H

enum ra_sensor {
	RA_SENSOR_LIDAR = 0,
	RA_SENSOR_CAMERA = 1,
};

struct ra_corr {
	double range_m;     /* radar range */
	double azimuth_rad; /* radar azimuth, positive towards +y */
	double rcs_dbsm;    /* radar cross-section, dBm² */
	/* Variances of the radar values above (m², rad², dB²), as used by the
	 * weighted fit; 0 means "not given" (the solver options then apply). */
	double range_var, azimuth_var, rcs_var;
	double x[3];        /* reflector origin in the 3D-sensor frame, metres */
	/* Covariance of x (row-major, m², 3D-sensor frame); all zero means "not
	 * given": x is then taken as exact. When given, the weighted fits and the
	 * FIM add its effect on each residual (J_x·Σ_x·J_xᵀ) to the radar's. */
	double x_cov[9];
	enum ra_sensor sensor;
};

/* Calibration parameters: p is the 3D sensor's position in the radar frame,
 * x_r = Rz(θz)·Ry(θy)·Rx(θx)·x_s + p; Δr is the radar's range offset. */
enum ra_calib_index {
	RA_PX = 0, RA_PY, RA_PZ, RA_TZ, RA_TY, RA_TX, RA_DR,
	RA_NCALIB
};

/* Step 2 parameters: [p_z, θy, θx, c0, c2] with RCS model c2·ψ² + c0
 * (ψ in degrees, c0 in dBm², c2 in dBm²/deg²). */
enum ra_step2_index {
	RA_S2_PZ = 0, RA_S2_TY, RA_S2_TX, RA_S2_C0, RA_S2_C2,
	RA_NSTEP2
};

const char *ra_calib_name(unsigned i);  /* "p_x" … "range_offset" */
const char *ra_step2_name(unsigned i);  /* "p_z" … "c2" */

#endif
