/* SPDX-License-Identifier: Apache-2.0 */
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
	unsigned rejected;  /* converged runs left out as outliers (ra_bootstrap_reject) */
	struct ra_stat step1[RA_NCALIB];
	struct ra_stat step2[RA_NSTEP2];
	/* covariance of the final six-parameter calibration (step-1 p_x, p_y, θz
	 * with step-2 p_z, θy, θx), radians and metres */
	double cov6[36];
};

/* Each run starts from the full-data estimates (step1, step2). mult: n
 * entries of scratch. samples: NULL or runs × RA_BOOT_SAMPLE_LEN doubles
 * (NaN rows for failed runs). step2 may be NULL to bootstrap step 1 only.
 * 0; -EINVAL; -ECANCELED when o->cancel was set before the last run. */
int ra_bootstrap(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
		 const struct ra_step_result *step1, const struct ra_step_result *step2,
		 unsigned runs, uint64_t seed, uint32_t *mult, double *samples,
		 struct ra_bootstrap_result *out);

/* The outlier rule of ra_bootstrap_reject, in robust σ. */
#define RA_BOOT_OUTLIER_K 5.0

/* Leave out the converged runs whose final calibration (the six parameters
 * of cov6) lies, in any parameter, more than k robust σ from the median of
 * the converged runs, the robust σ being 1.4826 × their median absolute
 * deviation (a parameter whose deviation is 0 rejects nothing); then
 * recompute out's means, variances and cov6 from the runs kept. A resample
 * that happens to leave out the few poses which pin an angle converges to
 * the unique minimum of its own data, which can be degrees away: a true
 * replicate of a degenerate resample, not of the data, and one such run
 * among 80 can triple a σ. For Gaussian runs the rule rejects about one in
 * 10⁵ runs.
 * samples: runs × RA_BOOT_SAMPLE_LEN from ra_bootstrap (NaN rows failed);
 * rejected: NULL or runs flags, set to 1 for a rejected run, else 0;
 * scratch: runs doubles. Returns the number rejected, or -EINVAL. */
int ra_bootstrap_reject(const double *samples, double k, unsigned char *rejected, double *scratch,
			struct ra_bootstrap_result *out);

/* The final calibration of a two-step solve: p_x, p_y, θz (and Δr) from
 * step 1, p_z, θy, θx from step 2. */
void ra_final_calibration(const struct ra_step_result *step1, const struct ra_step_result *step2,
			  double *calib);

#endif
