/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's detection floor and the RCS of a rest group.
 *
 * A radar reports a return only when it is stronger than its detection
 * threshold. Near the edge of the vertical field of view the target's RCS
 * falls towards that threshold, the weaker readings of a rest are never
 * reported, and the mean of the ones that are is too high — by 0.3 dB for a
 * pose whose true RCS is one noise σ above the floor. Those poses sit where
 * the RCS curve is steepest, so they pull the elevation (pitch, roll) most.
 *
 * The readings of a rest are N(μ, σ²) seen only above the floor τ: a
 * truncated normal. Given σ (pooled over the rests well above the floor) the
 * maximum-likelihood μ solves  x̄ = μ + σ·λ(α),  α = (τ − μ)/σ,
 * λ(α) = φ(α)/(1 − Φ(α)), and its variance is σ²/(n·(1 − δ)),
 * δ = λ·(λ − α) (the Fisher information of the truncated normal). */
#ifndef RADALIGN_RCS_FLOOR_H
#define RADALIGN_RCS_FLOOR_H

#include <stddef.h>

#include "radalign/corr.h"

struct ra_reg_group;

/* λ(α) = φ(α)/(1 − Φ(α)), the inverse Mills ratio, for any α. */
double ra_mills_ratio(double alpha);

/* μ with E[X | X > floor] = xbar for X ~ N(μ, sigma²), and the information
 * share 1 − δ at that μ (0 < share ≤ 1; *share may be NULL). A mean at or
 * below the floor gives the lowest μ searched (floor − 16σ). */
double ra_truncated_normal_mean(double xbar, double sigma, double floor_dbsm, double *share);

/* How the floor was used on a session's groups. */
struct ra_rcs_floor_result {
	double floor_dbsm;   /* τ used (NAN: none) */
	double sigma_db;     /* the pooled reading σ (NAN: too few rests to pool) */
	unsigned pooled;     /* rests the σ was pooled from */
	unsigned corrected;  /* correspondences whose RCS moved */
	double max_shift_db; /* the largest move, dB (≤ 0) */
	char note[120];      /* why nothing was corrected, or "" */
};

/* Correct the RCS of the accepted groups' correspondences for the floor:
 * groups[i].corr_index names its correspondence in corr[0..n). The groups'
 * rcs_mean/rcs_sd/pairs are the readings as seen; rcs_shift_db is set on
 * each corrected group. Pure. */
void ra_rcs_floor_correct(struct ra_corr *corr, size_t n, struct ra_reg_group *groups, size_t ng,
			  double floor_dbsm, struct ra_rcs_floor_result *res);

#endif
