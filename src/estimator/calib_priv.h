/* SPDX-License-Identifier: Apache-2.0 */
/* The estimator's own: the steps with their constants already made. */
#ifndef RADALIGN_ESTIMATOR_CALIB_PRIV_H
#define RADALIGN_ESTIMATOR_CALIB_PRIV_H

#include "radalign/calib.h"

/* Fill o->consts (when given) for both steps over corr[0..n) as o weighs
 * them: what ra_step1_solve and ra_step2_solve fill each time. */
void ra_calib_consts_fill(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o);

/* ra_step1_solve and ra_step2_solve, o->consts (when given) already filled
 * by ra_calib_consts_fill for this corr and o's weighting, noise and added
 * RCS variances: a bootstrap's runs differ only in multiplicities. */
int ra_step1_solve_filled(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			  const struct ra_calib_options *o, const double *init, struct ra_step_result *out);
int ra_step2_solve_filled(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			  const struct ra_calib_options *o, const struct ra_step_result *step1,
			  struct ra_step_result *out);

#endif
