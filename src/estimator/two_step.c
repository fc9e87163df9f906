/* The one two-step pipeline: see two_step.h. */
#include "radalign/two_step.h"
#include "radalign/bootstrap.h"

#include <errno.h>
#include <math.h>
#include <string.h>

void ra_two_step_opts_default(struct ra_two_step_opts *o)
{
	memset(o, 0, sizeof *o);
	ra_calib_options_default(&o->calib);
	o->fim = true;
}

/* Residual σ of an unweighted fit with m residuals and np parameters, and
 * the σ its FIM is scaled by. */
static double residual_sigma(double cost, double m, unsigned np, double *fim_sigma)
{
	double dof = m - np;
	double s = dof > 0 ? sqrt(2.0 * cost / dof) : NAN;
	*fim_sigma = s > 0 ? s : 1e-12; /* a perfect fit: information is unbounded */
	return s;
}

/* The FIM and the verdict of one step at full (calibration, c0, c2). */
static int step_fim(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o, int step,
		    bool weighted, const struct ra_step_result *s, const double *full, struct ra_fim *f,
		    double *sigma, enum ra_ident *id, char *msg)
{
	struct ra_fim_options fo;
	ra_fim_options_default(&fo);
	fo.step = step;
	fo.range_offset = o->calib.range_offset;
	fo.weighted = weighted;
	fo.noise = o->calib.noise;
	*sigma = NAN;
	if (!weighted)
		*sigma = step == 1 ? residual_sigma(s->cost, 2.0 * (double)n, o->calib.range_offset ? 7 : 6, &fo.sigma)
				   : residual_sigma(s->cost, (double)n, RA_NSTEP2, &fo.sigma);
	int rc = ra_fim_compute(corr, n, NULL, full, &fo, f);
	*id = ra_ident_verdict(f, corr, n, full, o->ident_limits, msg, RA_TWO_STEP_MSG_LEN);
	return rc;
}

/* Both FIMs: step 1's whenever step 1 ran, step 2's when step 2 did. */
static void both_fims(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
		      struct ra_two_step_result *r)
{
	double full[RA_NFULL];
	/* the point–circle model does not see c0, c2: step 1's FIM is the same
	 * at either curve; the start is what exists when step 2 failed */
	memcpy(full, r->s1.calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = r->step_rc[1] ? o->calib.c0_init : r->s2.curve[0];
	full[RA_FULL_C2] = r->step_rc[1] ? o->calib.c2_init : r->s2.curve[1];
	r->fim_rc[0] = step_fim(corr, n, o, 1, o->calib.weighted, &r->s1, full, &r->f1, &r->sigma1, &r->id1,
				r->msg1);
	if (r->step_rc[1])
		return;
	memcpy(full, r->s2.calib, sizeof(double) * RA_NCALIB);
	r->fim_rc[1] = step_fim(corr, n, o, 2, r->step2_weighted, &r->s2, full, &r->f2, &r->sigma2, &r->id2,
				r->msg2);
}

int ra_two_step(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o_in,
		struct ra_two_step_result *r)
{
	struct ra_two_step_opts def;
	if (!r)
		return -EINVAL;
	memset(r, 0, sizeof *r);
	r->sigma1 = r->sigma2 = NAN;
	if (!corr || n == 0)
		return -EINVAL;
	if (!o_in)
		ra_two_step_opts_default(&def);
	const struct ra_two_step_opts *o = o_in ? o_in : &def;

	/* 1. step 1 from the caller's start */
	r->step_rc[0] = ra_step1_solve(corr, n, NULL, &o->calib, o->init, &r->s1);
	if (r->step_rc[0])
		return r->step_rc[0];
	/* 2. step 2 from step 1, weighted unless the caller knows no RCS variance */
	struct ra_calib_options o2 = o->calib;
	r->step2_weighted = o2.weighted = o->calib.weighted && !o->step2_unweighted;
	r->step_rc[1] = ra_step2_solve(corr, n, NULL, &o2, &r->s1, &r->s2);
	bool converged = r->s1.status == RA_LM_CONVERGED && !r->step_rc[1] && r->s2.status == RA_LM_CONVERGED;
	if (o->require_convergence && !converged)
		return r->step_rc[1] ? r->step_rc[1] : -EDOM;
	/* 3. the final calibration */
	ra_final_calibration(&r->s1, r->step_rc[1] ? NULL : &r->s2, r->calib);
	/* 4. the information of each step and what it says */
	if (o->fim)
		both_fims(corr, n, o, r);
	if (r->step_rc[1])
		return r->step_rc[1];
	return r->fim_rc[0] ? r->fim_rc[0] : r->fim_rc[1];
}
