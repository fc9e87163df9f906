/* SPDX-License-Identifier: Apache-2.0 */
/* Levenberg–Marquardt with Marquardt's diagonal scaling and Nielsen's damping
 * update. Written in C rather than on Eigen: the problems have at most eight
 * parameters, so a few loops over stack arrays are all that is needed and the
 * solver stays allocation-free and exception-free by construction. */
#include "radalign/lm.h"
#include "radalign/linalg.h"
#include "estimator/lm_priv.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

_Static_assert(RA_LM_MAX_PARAMS <= RA_LA_MAX, "linalg too small for the LM");

const char *ra_lm_status_name(enum ra_lm_status s)
{
	switch (s) {
	case RA_LM_CONVERGED: return "converged";
	case RA_LM_MAX_ITERATIONS: return "max_iterations";
	case RA_LM_DIVERGED: return "diverged";
	case RA_LM_RANK_DEFICIENT: return "rank_deficient";
	case RA_LM_STALLED: return "stalled";
	}
	return "unknown";
}

const char *ra_lm_stop_name(enum ra_lm_stop s)
{
	switch (s) {
	case RA_LM_STOP_GRADIENT: return "gradient";
	case RA_LM_STOP_STEP: return "step";
	case RA_LM_STOP_COST: return "cost";
	case RA_LM_STOP_NO_DECREASE: return "no_decrease";
	case RA_LM_STOP_ITERATIONS: return "iterations";
	case RA_LM_STOP_EVALUATION: return "evaluation";
	}
	return "unknown";
}

void ra_lm_options_default(struct ra_lm_options *o)
{
	o->max_iterations = 100;
	o->gradient_tol = 1e-12;
	o->step_tol = 1e-12;
	o->cost_tol = 1e-14;
	o->rank_tol = 1e-12;
	o->converged_shift = 0.2;
}

/* The loop over eval: one call per item. */
static int item_loop(const struct ra_lm_problem *p, const double *x, double *jtj, double *jtr, double *sum)
{
	const unsigned np = p->n_params, m = p->resid_dim;
	double r[RA_LM_MAX_RESID], J[RA_LM_MAX_RESID * RA_LM_MAX_PARAMS];
	const int want_j = jtj != NULL;
	double c = 0.0;
	for (size_t i = 0; i < p->n_items; i++) {
		double w = p->multiplicity ? (double)p->multiplicity[i] : 1.0;
		if (w == 0.0)
			continue;
		int rc = p->eval(p->ctx, i, x, r, want_j ? J : NULL);
		if (rc < 0)
			return rc;
		for (unsigned k = 0; k < m; k++)
			c += w * r[k] * r[k];
		if (!want_j)
			continue;
		switch (np * 4 + m) {
		case 6 * 4 + 2: ra_lm_accumulate(6, 2, J, r, w, jtj, jtr); break;
		case 7 * 4 + 2: ra_lm_accumulate(7, 2, J, r, w, jtj, jtr); break;
		case 5 * 4 + 1: ra_lm_accumulate(5, 1, J, r, w, jtj, jtr); break;
		case 3 * 4 + 2: ra_lm_accumulate(3, 2, J, r, w, jtj, jtr); break;
		case 6 * 4 + 3: ra_lm_accumulate(6, 3, J, r, w, jtj, jtr); break;
		default: ra_lm_accumulate(np, m, J, r, w, jtj, jtr); break;
		}
	}
	*sum = c;
	return 0;
}

int ra_lm_normal_equations(const struct ra_lm_problem *p, const double *x,
			   double *jtj_out, double *jtr_out, double *cost)
{
	const unsigned np = p->n_params;
	double jtj[RA_LM_MAX_PARAMS * RA_LM_MAX_PARAMS] = {0}, jtr[RA_LM_MAX_PARAMS] = {0};
	const int want_j = jtj_out || jtr_out;
	double c = 0.0;
	int rc;

	if (p->prepare && (rc = p->prepare(p->ctx, x)) < 0)
		return rc;
	/* the model's own pass when it has one: the same sums, no call per item */
	if (p->pass)
		rc = p->pass(p->ctx, p->multiplicity, want_j ? jtj : NULL, want_j ? jtr : NULL, &c);
	else
		rc = item_loop(p, x, want_j ? jtj : NULL, want_j ? jtr : NULL, &c);
	if (rc < 0)
		return rc;
	for (unsigned a = 0; a < np; a++)
		for (unsigned b = 0; b < a; b++)
			jtj[a * np + b] = jtj[b * np + a];
	if (jtj_out)
		memcpy(jtj_out, jtj, sizeof(double) * np * np);
	if (jtr_out)
		memcpy(jtr_out, jtr, sizeof(double) * np);
	*cost = 0.5 * c;
	if (!isfinite(c))
		return -ERANGE;
	/* a Jacobian that is not finite where the residual is (a point on an
	 * axis of the model) cannot be stepped from: as a cost that is not */
	for (unsigned a = 0; want_j && a < np; a++)
		if (!isfinite(jtr[a]) || !isfinite(jtj[a * np + a]))
			return -ERANGE;
	return 0;
}

/* Whether x is a minimum to the solver's resolution: a full Gauss–Newton
 * step would move the estimate by a negligible part of its own standard
 * deviation (its predicted decrease ½·gᵀA⁻¹g over the residual variance
 * cost/dof is that shift squared, in σ), or the step itself is negligible
 * against x (noise-free data, cost at rounding). The stopping tests alone
 * do not say it: a wrong-sign Jacobian or a residual that fails around x
 * stops on "no decrease" where it started. m: the residual components. */
static bool small_gradient(const double *A, const double *g, const double *x, unsigned np, double cost, double m,
			   const struct ra_lm_options *o, double *decrease)
{
	double L[RA_LM_MAX_PARAMS * RA_LM_MAX_PARAMS], h[RA_LM_MAX_PARAMS];
	*decrease = NAN;
	memcpy(L, A, sizeof(double) * np * np);
	if (ra_la_cholesky(L, np))
		return true; /* singular: the rank test that follows says it */
	for (unsigned i = 0; i < np; i++)
		h[i] = -g[i];
	ra_la_cholesky_solve(L, np, h);
	double d = 0.0, hn = 0.0, xn = 0.0;
	for (unsigned i = 0; i < np; i++) {
		d -= g[i] * h[i];
		hn += h[i] * h[i];
		xn += x[i] * x[i];
	}
	double dof = fmax(m - np, 1.0);
	*decrease = cost > 0 ? 0.5 * d * dof / cost : 0.0;
	return *decrease <= o->converged_shift * o->converged_shift || sqrt(hn) <= 1e-9 * (sqrt(xn) + 1e-9);
}

/* Smallest eigenvalue of D^-½·A·D^-½: scale-free, so translations in metres
 * and angles in radians are judged alike. A parameter whose curvature is
 * negligible against the largest one (metres against radians differ by far
 * less than this) carries no information, however independent it looks. */
static double scaled_min_eigen(const double *a, unsigned n, double tol)
{
	double s[RA_LA_MAX * RA_LA_MAX], ev[RA_LA_MAX], dmax = 0.0;
	for (unsigned i = 0; i < n; i++)
		dmax = fmax(dmax, a[i * n + i]);
	for (unsigned i = 0; i < n; i++)
		if (!(a[i * n + i] > dmax * tol))
			return 0.0;
	for (unsigned i = 0; i < n; i++)
		for (unsigned j = 0; j < n; j++)
			s[i * n + j] = a[i * n + j] / sqrt(a[i * n + i] * a[j * n + j]);
	if (ra_la_sym_eigen(s, n, ev, NULL))
		return 0.0;
	return ev[n - 1];
}

/* The solver's working set: the normal equations at x (A, g, cost) and at
 * the trial point (An, gn), the damped factor L and the step h. */
struct lm_state {
	unsigned np;
	double A[RA_LM_MAX_PARAMS * RA_LM_MAX_PARAMS], g[RA_LM_MAX_PARAMS];
	double An[RA_LM_MAX_PARAMS * RA_LM_MAX_PARAMS], gn[RA_LM_MAX_PARAMS];
	double L[RA_LM_MAX_PARAMS * RA_LM_MAX_PARAMS], h[RA_LM_MAX_PARAMS];
	double xn[RA_LM_MAX_PARAMS], D[RA_LM_MAX_PARAMS];
	double cost, mu, nu, maxdiag;
};

/* The gradient test, each component relative to its curvature and the cost. */
static bool gradient_converged(const struct lm_state *s, const struct ra_lm_options *opt)
{
	const unsigned np = s->np;
	double gmax = 0.0;
	for (unsigned i = 0; i < np; i++) {
		double scale = sqrt(fmax(s->A[i * np + i], 1e-300) * fmax(2.0 * s->cost, 1e-300));
		gmax = fmax(gmax, fabs(s->g[i]) / scale);
	}
	return gmax <= opt->gradient_tol || s->cost == 0.0;
}

/* The damped step h and the trial point xn; -1 when the damped matrix is not
 * positive definite. Marquardt scaling with the diagonal clamped, so a
 * parameter with no information still gets a finite, damped step. */
static int damped_step(struct lm_state *s, const double *x)
{
	const unsigned np = s->np;
	for (unsigned i = 0; i < np; i++)
		s->D[i] = fmin(fmax(s->A[i * np + i], s->maxdiag * 1e-12 + 1e-300), 1e32);
	memcpy(s->L, s->A, sizeof(double) * np * np);
	for (unsigned i = 0; i < np; i++)
		s->L[i * np + i] += s->mu * s->D[i];
	if (ra_la_cholesky(s->L, np))
		return -1;
	for (unsigned i = 0; i < np; i++)
		s->h[i] = -s->g[i];
	ra_la_cholesky_solve(s->L, np, s->h);
	for (unsigned i = 0; i < np; i++)
		s->xn[i] = x[i] + s->h[i];
	return 0;
}

/* The step's size is under the tolerance relative to x. */
static bool step_converged(const struct lm_state *s, const double *x, const struct ra_lm_options *opt)
{
	double hn = 0.0, xnorm = 0.0;
	for (unsigned i = 0; i < s->np; i++) {
		hn += s->h[i] * s->h[i];
		xnorm += x[i] * x[i];
	}
	hn = sqrt(hn);
	xnorm = sqrt(xnorm);
	return hn <= opt->step_tol * (xnorm + opt->step_tol);
}

/* Evaluates the trial point and takes it when it lowers the cost (the gain
 * ratio's damping update), else raises the damping. Returns the stop, or
 * RA_LM_STOP_ITERATIONS to go on. */
static int try_step(const struct ra_lm_problem *p, const struct ra_lm_options *opt, struct lm_state *s, double *x)
{
	const unsigned np = s->np;
	double cost_n;
	int rc = ra_lm_normal_equations(p, s->xn, s->An, s->gn, &cost_n);
	double predicted = 0.0;
	for (unsigned i = 0; i < np; i++)
		predicted += s->h[i] * (s->mu * s->D[i] * s->h[i] - s->g[i]);
	predicted *= 0.5;
	double rho = (rc == 0 && predicted > 0.0) ? (s->cost - cost_n) / predicted : -1.0;
	if (rho > 0.0) {
		double decrease = s->cost - cost_n;
		memcpy(x, s->xn, sizeof(double) * np);
		memcpy(s->A, s->An, sizeof(double) * np * np);
		memcpy(s->g, s->gn, sizeof(double) * np);
		double old = s->cost;
		s->cost = cost_n;
		double t = 2.0 * rho - 1.0;
		s->mu *= fmax(1.0 / 3.0, 1.0 - t * t * t);
		s->nu = 2.0;
		return decrease <= opt->cost_tol * old ? RA_LM_STOP_COST : RA_LM_STOP_ITERATIONS;
	}
	s->mu *= s->nu;
	s->nu *= 2.0;
	/* no step reduces the cost: a minimum to rounding, if the gradient
	 * agrees (the caller's last test) */
	return !isfinite(s->mu) || s->mu > 1e32 ? RA_LM_STOP_NO_DECREASE : RA_LM_STOP_ITERATIONS;
}

/* The iterations from x; sum's status, stop and iteration count. */
static void iterate(const struct ra_lm_problem *p, const struct ra_lm_options *opt, struct lm_state *s, double *x,
		    struct ra_lm_summary *sum)
{
	sum->status = RA_LM_MAX_ITERATIONS;
	sum->stop = RA_LM_STOP_ITERATIONS;
	for (unsigned it = 0; it < opt->max_iterations; it++) {
		sum->iterations = it + 1;
		int stop = RA_LM_STOP_ITERATIONS;
		if (gradient_converged(s, opt))
			stop = RA_LM_STOP_GRADIENT;
		else if (damped_step(s, x)) {
			s->mu *= s->nu;
			s->nu *= 2.0;
			continue;
		} else if (step_converged(s, x, opt))
			stop = RA_LM_STOP_STEP;
		else
			stop = try_step(p, opt, s, x);
		if (stop != RA_LM_STOP_ITERATIONS) {
			sum->status = RA_LM_CONVERGED;
			sum->stop = stop;
			return;
		}
	}
}

int ra_lm_solve(const struct ra_lm_problem *p, const struct ra_lm_options *opt,
		double *x, struct ra_lm_summary *sum)
{
	struct ra_lm_options def;
	struct lm_state s = {.np = p ? p->n_params : 0, .nu = 2.0};
	const unsigned np = s.np;

	if (!p || !x || !sum || !p->eval || np == 0 || np > RA_LM_MAX_PARAMS ||
	    p->resid_dim == 0 || p->resid_dim > RA_LM_MAX_RESID)
		return -EINVAL;
	if (!opt) {
		ra_lm_options_default(&def);
		opt = &def;
	}
	memset(sum, 0, sizeof *sum);
	sum->used_items = 0;
	for (size_t i = 0; i < p->n_items; i++)
		sum->used_items += p->multiplicity ? p->multiplicity[i] : 1;

	if (ra_lm_normal_equations(p, x, s.A, s.g, &s.cost) < 0) {
		sum->status = RA_LM_DIVERGED;
		sum->stop = RA_LM_STOP_EVALUATION;
		sum->final_cost = NAN;
		sum->gn_shift = NAN;
		return 0;
	}
	sum->initial_cost = s.cost;
	for (unsigned i = 0; i < np; i++)
		s.maxdiag = fmax(s.maxdiag, s.A[i * np + i]);
	s.mu = 1e-4;
	iterate(p, opt, &s, x, sum);

	double m = (double)sum->used_items * p->resid_dim;
	if (!small_gradient(s.A, s.g, x, np, s.cost, m, opt, &sum->gn_shift) && sum->status == RA_LM_CONVERGED)
		sum->status = RA_LM_STALLED;
	for (unsigned i = 0; i < np; i++)
		if (!isfinite(x[i]) || !isfinite(s.cost))
			sum->status = RA_LM_DIVERGED;
	sum->final_cost = s.cost;
	memcpy(sum->jtj, s.A, sizeof(double) * np * np);
	if (sum->status != RA_LM_DIVERGED && scaled_min_eigen(s.A, np, opt->rank_tol) < opt->rank_tol)
		sum->status = RA_LM_RANK_DEFICIENT;
	return 0;
}
