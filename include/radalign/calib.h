/* SPDX-License-Identifier: Apache-2.0 */
/* The two-step calibration (paper section 3) and the paper's baselines. */
#ifndef RADALIGN_CALIB_H
#define RADALIGN_CALIB_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/corr.h"
#include "radalign/lm.h"
#include "radalign/model.h"

struct ra_calib_options {
	bool range_offset;      /* step 1 also estimates Δr (7th parameter) */
	/* step 1 also estimates the radar's azimuth scale error k_φ (reported
	 * azimuth = (1 + k_φ)·true, from 0; issue #21), after Δr when both.
	 * ra_two_step chooses it by the data (range_select there). */
	bool azimuth_scale;
	bool weighted;          /* whiten residuals by the radar's covariance (+ the 3D point's, x_cov) */
	struct ra_noise noise;  /* for items without variances (weighted fits) */
	double c0_init;         /* step 2 start: target RCS at zero elevation, dBm² */
	double c2_init;         /* step 2 start: curvature, dBm²/deg² */
	/* step 2 also fits the azimuth term c_φ·φ² of the RCS curve (from 0):
	 * a radar whose gain falls with azimuth (issue #21). ra_two_step
	 * chooses it by the data (rcs_select there). */
	bool rcs_azimuth;
	/* step 2 also fits the quartic elevation term c4·(ψ/10°)⁴ (from 0): an
	 * antenna's main lobe that is not quadratic in dB (a sinc² pattern,
	 * issue #21). ra_two_step chooses it by the data as it does c_φ. */
	bool rcs_psi4;
	/* Per item (n entries, dB²; NULL: none), added to each item's RCS
	 * variance in step 2's weighting: the robust weights ra_two_step gives
	 * rests far off the curve (a floor-multipath null, issue #21). */
	const double *rcs_extra_var;
	struct ra_lm_options lm;
	/* Scratch of n entries for what each correspondence contributes to
	 * every pass of a solve unchanged (NULL: none): each step fills it once
	 * (the bootstrap once for all its runs) and its passes read the radar
	 * azimuth's cos and sin, and a weighted fit's whitening, instead of
	 * making them again for every item in every pass. The same results
	 * bit for bit; without it a solve is slower (issue #20). */
	struct ra_corr_const *consts;
	/* The steps on the per-item path: the model's eval called once per item
	 * with every derivative made, instead of the model's specialised pass.
	 * What that pass is checked against (tests, bench_solve): the same
	 * results bit for bit, about three times slower. Default false. */
	bool per_item;
	/* A cancel flag another thread may set (NULL: none): the bootstrap
	 * reads it between its runs and stops early (no clock here: the caller
	 * decides when). */
	const atomic_bool *cancel;
};

/* Defaults: unweighted, no range offset, c0/c2 from the paper's target
 * (l = 0.32 m at 24 GHz, −3 dB at ±6°). */
void ra_calib_options_default(struct ra_calib_options *o);

/* Eq. (1): maximum RCS of a triangular trihedral, dBm². */
double ra_reflector_rcs_dbsm(double edge_m, double frequency_hz);
/* c2 so that the RCS curve is −3 dB at the vertical FoV edge (half of vfov). */
double ra_curve_c2_init(double vfov_deg);

struct ra_step_result {
	enum ra_lm_status status;
	enum ra_lm_stop stop;     /* the test that stopped the solver */
	unsigned iterations;
	unsigned n_params;
	double calib[RA_NCALIB];  /* full calibration after this step */
	double curve[4];          /* c0, c2, c_φ, c4 (step 2 only; c_φ, c4 0 unless fitted) */
	double azimuth_scale;     /* k_φ (step 1 only; 0 unless fitted) */
	double cost;              /* ½ Σ residual² (whitened when weighted) */
	double rms;               /* RMS of the unwhitened residual norm: m, or dB for step 2 */
	size_t n_used;
	/* Goodness of fit: chi2 = Σ whitened residual² (2·cost when weighted;
	 * an unweighted fit's residual whitened by the stated noise, the items'
	 * variances or o->noise), against dof = residuals − parameters, and its
	 * p-value P(χ²_dof ≥ chi2). NaN when no noise is stated (nothing to test
	 * against) or dof ≤ 0. poor_fit: p_value < RA_POOR_FIT_P and chi2/dof >
	 * RA_POOR_FIT_RATIO (a wrong minimum, a wrong model or noise much larger
	 * than stated); the LM's status still says how the solver stopped. */
	double chi2, dof, p_value;
	bool poor_fit;
};

#define RA_POOR_FIT_P 1e-3
#define RA_POOR_FIT_RATIO 3.0

/* P(χ²_dof ≥ x), the upper tail of the chi-square distribution; NaN for
 * dof ≤ 0 or x not a number. */
double ra_chi2_sf(double x, double dof);

/* Step 1's outlier test at res (the fit over the items mult leaves in):
 * the item with the largest residual, *idx, and its statistic *t, its
 * whitened |r|² over the other items' variance factor (the fit's own
 * χ²/dof without it, at least 1 when whitened by a stated noise; the plain
 * residual's per-component variance otherwise), to compare with
 * ra_outlier_threshold. -ENODATA with fewer than 2 degrees of freedom left. */
int ra_step1_worst_item(const struct ra_corr *corr, size_t n, const uint32_t *mult,
			const struct ra_calib_options *o, const struct ra_step_result *res, size_t *idx, double *t);

/* The threshold of that statistic for m items: the χ²₂ quantile at
 * probability RA_OUTLIER_ALPHA/m (Bonferroni), 2·ln(m/α). */
#define RA_OUTLIER_ALPHA 1e-3
double ra_outlier_threshold(size_t m);

/* Step 1: point–circle LM over [p, θ] (+Δr). init: RA_NCALIB values. */
int ra_step1_solve(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const struct ra_calib_options *o, const double *init,
		   struct ra_step_result *out);

/* Step 2: RCS LM over [p_z, θy, θx, c0, c2] (and c_φ with o->rcs_azimuth),
 * the rest fixed at step1->calib. */
int ra_step2_solve(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const struct ra_calib_options *o, const struct ra_step_result *step1,
		   struct ra_step_result *out);

/* "2D" baseline: p_x, p_y, θz only; 3D points projected on the radar plane;
 * the other parameters stay at init. */
int ra_baseline_2d(const struct ra_corr *corr, size_t n, const struct ra_calib_options *o,
		   const double *init, struct ra_step_result *out);

/* "MAN" baseline: only items with RCS ≥ threshold, radar points put at zero
 * elevation, point–point over all six parameters. Needs ≥ 3 such items
 * (-ENODATA otherwise). sel: n entries of scratch for the selection. */
int ra_baseline_man(const struct ra_corr *corr, size_t n, double rcs_threshold,
		    const struct ra_calib_options *o, const double *init,
		    uint32_t *sel, struct ra_step_result *out);

#endif
