/* SPDX-License-Identifier: Apache-2.0 */
/* The two-step calibration as one call (paper section 3): step 1 (point–
 * circle over p, θ and optionally Δr), step 2 (RCS over p_z, θy, θx, c0,
 * c2 with the rest fixed), the final calibration, the Fisher information of
 * each step and the identifiability verdict. Every policy the callers
 * differ in (radalign solve, radalign check for the LiDAR and the camera,
 * the daemon's routine) is a field of ra_two_step_opts; the baselines and
 * the bootstrap stay with the caller and take opts.calib.
 * Pure math: no I/O, no allocation, no clock; everything lives in the
 * result the caller passes. */
#ifndef RADALIGN_TWO_STEP_H
#define RADALIGN_TWO_STEP_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/calib.h"
#include "radalign/corr.h"
#include "radalign/fim.h"

/* Length of each identifiability message in the result (with its NUL). */
#define RA_TWO_STEP_MSG_LEN 512

struct ra_two_step_opts {
	/* Step 1's options, also what the bootstrap and the baselines take:
	 * weighting, range offset, noise for items without variances, the c0/c2
	 * start of step 2, the LM's limits. Default: ra_calib_options_default
	 * (unweighted, no range offset, zero noise, c0 18.47 dBm² for l = 0.32 m
	 * at 24 GHz, c2 −3 dB at ±6°). */
	struct ra_calib_options calib;
	/* Step 1's start: p (m), θ (rad), Δr (m). Default all 0. */
	double init[RA_NCALIB];
	/* Step 2 unweighted although calib.weighted: for data with no RCS
	 * variance (no rcs_var column and no noise.rcs_sigma). Default false:
	 * step 2 weighted as step 1. */
	bool step2_unweighted;
	/* Stop with -EDOM after the two steps when either did not converge,
	 * leaving calib, the FIMs and the verdicts cleared (radalign check);
	 * default false: go on and report them anyway (radalign solve). */
	bool require_convergence;
	/* Compute both FIMs and both identifiability verdicts. Default true. An
	 * unweighted step's FIM uses Q = σ²·I with σ the residual's own
	 * (√(2·cost / (residuals − parameters)); 1e-12 for a perfect fit, whose
	 * information is unbounded). Without it f1 and f2 stay zero and id1,
	 * id2 RA_IDENT_OK with empty messages: no verdict at all. */
	bool fim;
	/* The verdict's limits on the CRLB σ; default NULL: ra_ident_verdict's
	 * (0.25 m, 5°). */
	const struct ra_ident_limits *ident_limits;
	/* Step 1's outlier test (ra_step1_worst_item against
	 * ra_outlier_threshold): the worst row beyond it is left out and step 1
	 * refitted from there, up to RA_TWO_STEP_MAX_REJECTED rows and a tenth
	 * of them; step 2 and both FIMs then run without them. Needs mult, n
	 * entries of the caller's scratch (left 1 for a row kept, 0 for a row
	 * rejected). Default false. */
	bool reject_outliers;
	uint32_t *mult;
	/* Step 1 from the other three θz quadrants (start + 90°, 180°, 270°)
	 * when the given start does not converge or is a poor fit, keeping the
	 * converged fit of lowest cost (a good fit before a poor one). Default
	 * true. */
	bool multi_start;
	/* Step 2 chooses its RCS curve from the data (issue #21): it is also
	 * fitted with the azimuth term c_φ·φ² (calib.rcs_azimuth), and that
	 * curve is kept when the likelihood-ratio test of the two nested
	 * weighted fits, Δχ² = χ²(paper's) − χ²(with c_φ) against χ²₁, rejects
	 * the paper's curve at p < RA_RCS_SELECT_P. The FIM, the CRLB and the
	 * result are then the fitted model's. Only for a weighted step 2 (an
	 * unweighted fit has no χ² to test). Default false: the paper's curve.
	 * With rcs_extra (n entries of the caller's scratch) it also weighs the
	 * rests robustly when step 2's χ² test rejects the stated variances
	 * (p < RA_RCS_SELECT_P): an extra variance τ² common to the rests, from
	 * the median of their squared residuals, and a Cauchy weight per rest
	 * (c = RA_RCS_CAUCHY_C), iterated; rcs_extra ends as each rest's added
	 * variance (0 where nothing was added), what calib.rcs_extra_var takes
	 * for the bootstrap. A rest at a floor-multipath null then counts for
	 * little instead of pulling the curve (issue #21). After c_φ's test
	 * (and before the robust weights) the curve as chosen is also fitted
	 * with the quartic elevation term c4·(ψ/10°)⁴ (calib.rcs_psi4), kept by
	 * the same test one parameter apart: an antenna pattern that is not
	 * quadratic in dB (a sinc² main lobe). */
	bool rcs_select;
	double *rcs_extra;
	/* Step 1 also with the radar's range offset Δr (calib.range_offset)
	 * when it was not asked for, kept when the likelihood-ratio test of the
	 * two weighted fits rejects Δr = 0 at p < RA_RCS_SELECT_P: a radar with a
	 * range bias (issue #21). Step 2, the FIMs and the result are then of
	 * the seven-parameter step 1. Then the same for the radar's azimuth
	 * scale error k_φ (calib.azimuth_scale) over step 1 as chosen; when k_φ
	 * is kept and Δr was kept by the data, Δr is tested again beside k_φ
	 * and dropped when the test no longer rejects Δr = 0 (a scale error
	 * alone also makes Δr look needed: a forward shift of p with Δr mimics
	 * it, and moves the elevations step 2 sees). Default false. */
	bool range_select;
};

#define RA_RCS_CAUCHY_C 2.385

#define RA_RCS_SELECT_P 0.01

#define RA_TWO_STEP_MAX_REJECTED 16
#define RA_TWO_STEP_STARTS 4

/* Which covariance a step's printed σ come from. */
enum ra_cov_kind {
	RA_COV_CRLB = 0,  /* weighted: F⁻¹ is the estimate's covariance */
	RA_COV_SANDWICH,  /* unweighted: A⁻¹·B·A⁻¹ with the per-item noise */
};

const char *ra_cov_kind_name(enum ra_cov_kind k); /* "crlb", "sandwich" */

void ra_two_step_opts_default(struct ra_two_step_opts *o);

struct ra_two_step_result {
	/* 0, or the step's -errno (step 2 does not run after step 1 failed) */
	int step_rc[2];
	/* 0, or ra_fim_compute's -errno; the verdict is still made from what
	 * it left (step 1's FIM is computed whenever step 1 ran, step 2's when
	 * step 2 ran) */
	int fim_rc[2];
	struct ra_step_result s1, s2;
	bool step2_weighted;       /* what step 2 ran with */
	/* p_x, p_y, θz (and Δr) from step 1, p_z, θy, θx from step 2 */
	double calib[RA_NCALIB];
	/* step 1's FIM (at s1.calib) and step 2's (at s2.calib, s2.curve) */
	struct ra_fim f1, f2;
	/* residual σ behind an unweighted step's FIM (m, dB); NaN when weighted */
	double sigma1, sigma2;
	enum ra_ident id1, id2;
	char msg1[RA_TWO_STEP_MSG_LEN], msg2[RA_TWO_STEP_MSG_LEN];
	/* the covariance behind each step's σ: the CRLB for a weighted step,
	 * the sandwich (sw1, sw2; sw_rc its -errno) for an unweighted one */
	enum ra_cov_kind cov1, cov2;
	struct ra_sandwich sw1, sw2;
	int sw_rc[2];
	double sigma_1[RA_FIM_MAX], sigma_2[RA_FIM_MAX]; /* the σ of that covariance, the FIMs' order */
	/* step 1's start that won: 0 the given one, k the given θz + k·90°;
	 * starts: how many were tried */
	unsigned start, starts;
	double start_tz;                  /* that start's θz, rad */
	size_t rejected[RA_TWO_STEP_MAX_REJECTED]; /* rows the outlier test left out, in order */
	double rejected_t[RA_TWO_STEP_MAX_REJECTED]; /* their statistic */
	size_t n_rejected;
	/* rcs_select: whether the azimuth term was kept, the test's Δχ² and
	 * p-value, and both fits' AIC (χ² + 2·parameters; NaN when not tried) */
	bool rcs_azimuth;
	double rcs_lr_chi2, rcs_lr_p, rcs_aic[2];
	/* rcs_select: whether the quartic term c4 was kept, and its test's Δχ²
	 * and p-value against the curve without it (NaN when not tried) */
	bool rcs_psi4;
	double psi4_lr_chi2, psi4_lr_p;
	/* the robust weights: whether they were used, τ² (dB²), and how many
	 * rests ended with less than half their stated weight */
	bool rcs_robust;
	double rcs_tau2;
	size_t rcs_downweighted;
	/* range_select: whether Δr was kept, and the test's p-value (NaN when
	 * not tried; beside k_φ when k_φ was kept); whether k_φ was kept (its
	 * value s1.azimuth_scale) and its test's p-value */
	bool range_offset;
	double range_lr_p;
	bool azimuth_scale;
	double scale_lr_p;
};

/* Both steps over corr[0..n) with o (NULL: the defaults) into r (cleared
 * first). Returns 0 when both steps ran and, with o->fim, both FIMs were
 * computed; otherwise the first failure in the order step 1, step 2,
 * convergence (-EDOM, with o->require_convergence), FIM 1, FIM 2, each
 * also kept in r; -EINVAL for bad arguments. Converging is not success:
 * look at r->s1.status and r->s2.status. */
int ra_two_step(const struct ra_corr *corr, size_t n, const struct ra_two_step_opts *o,
		struct ra_two_step_result *r);

#endif
