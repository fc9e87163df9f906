/* SPDX-License-Identifier: Apache-2.0 */
/* The estimator's own: what model.c's per-item path and model_pass.c's
 * specialised passes share, so both compute each value the same way. */
#ifndef RADALIGN_ESTIMATOR_MODEL_PRIV_H
#define RADALIGN_ESTIMATOR_MODEL_PRIV_H

#include <stdbool.h>

#include "radalign/model.h"

/* The passes ra_model_init finds for a model (ra_model.pass_kind). */
enum {
	RA_PASS_NONE = 0,
	RA_PASS_PC6,  /* point–circle over p, θ */
	RA_PASS_PC7,  /* point–circle over p, θ, Δr */
	RA_PASS_RCS5, /* RCS over p_z, θy, θx, c0, c2 */
	RA_PASS_RCS6, /* and c_φ */
};

bool ra_model_has_x_cov(const struct ra_corr *c);
double ra_model_quad3(const double *u, const double *S, const double *v);
/* The whitening W of a radar-plane residual (model.c explains it), with
 * the azimuth's cos and sin given; gx NULL: without x_cov. */
int ra_model_whitening(const struct ra_noise *noise, const struct ra_corr *c, double cs, double sn,
		       const double gx[2][3], double W[4]);
/* Step 2's RCS variance of an item before x_cov's share (stated or the
 * noise's, plus the added one). */
double ra_model_rcs_var(const struct ra_noise *noise, const struct ra_corr *c, const double *extra, size_t item);
/* ra_reprojection_error with the azimuth's cos and sin given. */
double ra_model_reprojection_error(const struct ra_rot *rot, const double *calib, const struct ra_corr *c, double cs,
				   double sn);

/* The specialised pass of ra_lm_problem (ctx a struct ra_model). */
int ra_model_pass(void *ctx, const uint32_t *multiplicity, double *jtj, double *jtr, double *sum);

#endif
