/* SPDX-License-Identifier: Apache-2.0 */
/* Synthetic correspondences for the estimator tests: target positions drawn
 * in the radar frame, mapped to the 3D-sensor frame with a true calibration,
 * radar values with Gaussian noise and the RCS curve c2·ψ² + c0. */
#ifndef RADALIGN_TEST_SIMCORR_H
#define RADALIGN_TEST_SIMCORR_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/corr.h"
#include "util/rng.h"

struct sim_opts {
	double r_min, r_max;          /* m */
	double az_max_deg;            /* |φ| ≤ */
	double el_min_deg, el_max_deg;
	double truth[RA_NCALIB];      /* radians for angles */
	double c0, c2;
	double range_sigma;           /* m */
	double az_sigma_deg;
	double rcs_sigma;             /* dB */
	bool set_variances;           /* write the noise variances into each item */
};

/* A session like the paper's: 2–7 m, ±45°, −10…+10° elevation, the Continental
 * calibration of Table 5 as truth, noise-free. */
void sim_default(struct sim_opts *o);

void sim_generate(const struct sim_opts *o, struct ra_rng *rng, struct ra_corr *out, size_t n);

/* A point given in radar spherical coordinates (degrees) to the sensor frame. */
void sim_point(const double *truth, double r, double az_deg, double el_deg, double *xs);

#endif
