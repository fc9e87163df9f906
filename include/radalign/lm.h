/* SPDX-License-Identifier: Apache-2.0 */
/* A small fixed-size Levenberg–Marquardt solver (after the design of Ceres'
 * tiny_solver: all memory on the stack, explicit stop status). Residuals are
 * streamed item by item and folded into the normal equations, so the memory
 * used does not grow with the number of correspondences. */
#ifndef RADALIGN_LM_H
#define RADALIGN_LM_H

#include <stddef.h>
#include <stdint.h>

#define RA_LM_MAX_PARAMS 8
#define RA_LM_MAX_RESID 3

enum ra_lm_status {
	RA_LM_CONVERGED = 0,
	RA_LM_MAX_ITERATIONS,
	RA_LM_DIVERGED,       /* non-finite cost or a residual that cannot be evaluated */
	RA_LM_RANK_DEFICIENT, /* the normal matrix is singular at the solution */
	/* the solver stopped (no step lowers the cost, or a stopping test
	 * fired) where a Gauss–Newton step would still lower the cost
	 * noticeably: not a minimum (a wrong Jacobian, a residual that cannot
	 * be evaluated around x) */
	RA_LM_STALLED,
};

const char *ra_lm_status_name(enum ra_lm_status s);

/* Which test stopped the solver. */
enum ra_lm_stop {
	RA_LM_STOP_GRADIENT = 0, /* the scaled gradient ≤ gradient_tol */
	RA_LM_STOP_STEP,         /* the step ≤ step_tol·(|x| + step_tol) */
	RA_LM_STOP_COST,         /* the relative cost decrease ≤ cost_tol */
	RA_LM_STOP_NO_DECREASE,  /* no damped step lowered the cost */
	RA_LM_STOP_ITERATIONS,   /* max_iterations */
	RA_LM_STOP_EVALUATION,   /* the cost at the start is not finite */
};

const char *ra_lm_stop_name(enum ra_lm_stop s);

struct ra_lm_problem {
	unsigned n_params;  /* ≤ RA_LM_MAX_PARAMS */
	unsigned resid_dim; /* ≤ RA_LM_MAX_RESID */
	size_t n_items;
	const uint32_t *multiplicity; /* per item (bootstrap); NULL means 1 each */
	/* Called once per evaluation pass, before any item (e.g. to build R). */
	int (*prepare)(void *ctx, const double *x);
	/* Residual of one item (r[resid_dim]) and, when J is not NULL, its
	 * Jacobian dr/dx (resid_dim × n_params, row-major). Negative errno to fail. */
	int (*eval)(const void *ctx, size_t item, const double *x, double *r, double *J);
	/* Optional: a whole pass at once (after prepare), the items' sums
	 * Σ m_i·|r_i|² into *sum and, when jtj is not NULL, JᵀJ's upper
	 * triangle and Jᵀr added into jtj and jtr, bit for bit what the loop
	 * over eval would give: a model's specialised loop (no call per item).
	 * NULL: the loop over eval. Negative errno to fail. */
	int (*pass)(void *ctx, const uint32_t *multiplicity, double *jtj, double *jtr, double *sum);
	void *ctx;
};

struct ra_lm_options {
	unsigned max_iterations; /* default 100 */
	double gradient_tol;     /* stop when max|g_i|·scale ≤ this, default 1e-12 */
	double step_tol;         /* stop when |h| ≤ step_tol·(|x| + step_tol), default 1e-12 */
	double cost_tol;         /* stop when the relative cost decrease ≤ this, default 1e-14 */
	double rank_tol;         /* smallest eigenvalue of the Jacobi-scaled normal matrix, default 1e-12 */
	/* "converged" needs a small gradient, whichever test stopped it: a full
	 * Gauss–Newton step would move the estimate by at most this many of its
	 * standard deviations (default 0.2: its predicted cost decrease
	 * ½·gᵀA⁻¹g at most 0.04 of the residual variance cost/dof), or that
	 * step is at most 1e-9 of |x| (a noise-free fit, whose cost is rounding) */
	double converged_shift;
};

void ra_lm_options_default(struct ra_lm_options *o);

struct ra_lm_summary {
	enum ra_lm_status status;
	unsigned iterations;
	double initial_cost; /* ½ Σ m_i |r_i|² */
	double final_cost;
	enum ra_lm_stop stop;
	double gn_shift;     /* at the end: ½·gᵀA⁻¹g·dof/cost, the squared shift in σ a full Gauss–Newton
			      * step would make (NaN: A not positive definite) */
	size_t used_items;   /* Σ multiplicity */
	double jtj[RA_LM_MAX_PARAMS * RA_LM_MAX_PARAMS]; /* JᵀJ at x (n_params²) */
};

/* x is the start on entry and the estimate on return. Returns 0 when the
 * solver ran (look at summary->status), negative errno on bad arguments. */
int ra_lm_solve(const struct ra_lm_problem *p, const struct ra_lm_options *o,
		double *x, struct ra_lm_summary *summary);

/* Accumulate JᵀJ, Jᵀr and the cost at x (the building block of the solver,
 * also used for the FIM). jtj and jtr may be NULL. */
int ra_lm_normal_equations(const struct ra_lm_problem *p, const double *x,
			   double *jtj, double *jtr, double *cost);

#endif
