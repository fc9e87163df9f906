/* SPDX-License-Identifier: Apache-2.0 */
/* The estimator's own: the normal equations' per-item update, shared by
 * lm.c's loop over eval and the models' specialised passes so both add
 * the same products in the same order. */
#ifndef RADALIGN_ESTIMATOR_LM_PRIV_H
#define RADALIGN_ESTIMATOR_LM_PRIV_H

/* One item's contribution to JᵀJ (upper triangle) and Jᵀr, weight w. Always
 * inlined and called with constant sizes, so each model gets unrolled loops
 * (and w = 1.0 folds away: x·1.0 is x exactly). */
static inline __attribute__((always_inline)) void
ra_lm_accumulate(unsigned np, unsigned m, const double *J, const double *r, double w, double *jtj, double *jtr)
{
	for (unsigned a = 0; a < np; a++) {
		double s = 0.0;
		for (unsigned k = 0; k < m; k++)
			s += J[k * np + a] * r[k];
		jtr[a] += w * s;
		for (unsigned b = a; b < np; b++) {
			double t = 0.0;
			for (unsigned k = 0; k < m; k++)
				t += J[k * np + a] * J[k * np + b];
			jtj[a * np + b] += w * t;
		}
	}
}

#endif
