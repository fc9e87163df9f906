/* Bootstrap Monte Carlo of the two-step calibration (paper section 5.3):
 * resample the correspondences with replacement, re-solve, and report the
 * mean and variance of every parameter after each step (Tables 5–7). */
#ifndef RADALIGN_BOOTSTRAP_H
#define RADALIGN_BOOTSTRAP_H

#include <stddef.h>
#include <stdint.h>

#include "radalign/calib.h"

struct ra_stat {
	double mean, var;
};

/* Per run, the values kept when samples are requested: the step-1
 * calibration (7) then step 2's [p_z, θy, θx, c0, c2]. */
#define RA_BOOT_SAMPLE_LEN (RA_NCALIB + RA_NSTEP2)

struct ra_bootstrap_result {
	unsigned runs;      /* requested */
	unsigned used;      /* runs where both steps converged */
	unsigned failed;    /* runs left out: a step did not converge */
	struct ra_stat step1[RA_NCALIB];
	struct ra_stat step2[RA_NSTEP2];
	/* covariance of the final six-parameter calibration (step-1 p_x, p_y, θz
	 * with step-2 p_z, θy, θx), radians and metres */
	double cov6[36];
};

/* Each run starts from the full-data estimates (step1, step2). mult: n
 * entries of scratch. samples: NULL or runs × RA_BOOT_SAMPLE_LEN doubles
 * (NaN rows for failed runs). step2 may be NULL to bootstrap step 1 only. */
int ra_bootstrap(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
		 const struct ra_step_result *step1, const struct ra_step_result *step2,
		 unsigned runs, uint64_t seed, uint32_t *mult, double *samples,
		 struct ra_bootstrap_result *out);

/* The final calibration of a two-step solve: p_x, p_y, θz (and Δr) from
 * step 1, p_z, θy, θx from step 2. */
void ra_final_calibration(const struct ra_step_result *step1, const struct ra_step_result *step2,
			  double *calib);

#endif
