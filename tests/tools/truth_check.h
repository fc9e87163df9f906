/* SPDX-License-Identifier: Apache-2.0 */
/* The two-step estimator on registered correspondences, judged against a
 * simulated session's truth: every parameter within k σ of its own CRLB
 * (step 1's for p_x, p_y, θz; step 2's for p_z, θy, θx). For the unit tests
 * of registration (LiDAR and camera). */
#ifndef RADALIGN_TEST_TRUTH_CHECK_H
#define RADALIGN_TEST_TRUTH_CHECK_H

#include <stddef.h>

#include "radalign/calib.h"
#include "radalign/fim.h"

struct t_truth_run {
	struct ra_step_result s1, s2;
	struct ra_fim f1, f2;    /* at each step's estimate, weighted */
	double full1[RA_NFULL];  /* the points the FIMs were taken at */
	double full2[RA_NFULL];
	double worst_sigma;      /* the largest |error|/σ */
};

/* truth: p_x, p_y, p_z (m), θz, θy, θx (rad). CHECKs each step's
 * convergence and each parameter's error, printing them under label. */
void t_check_against_truth(const char *label, const struct ra_corr *c, size_t n, const double *init,
			   const double truth[6], double k_sigma, struct t_truth_run *out);

#endif
