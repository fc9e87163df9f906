/* SPDX-License-Identifier: Apache-2.0 */
/* Identifiability (paper section 4): the Fisher information of either
 * calibration step, its singular values, numerical rank, condition number,
 * the Cramér–Rao bound, and a verdict a user can act on. */
#ifndef RADALIGN_FIM_H
#define RADALIGN_FIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/corr.h"
#include "radalign/lm.h"
#include "radalign/model.h"

#define RA_FIM_MAX RA_LM_MAX_PARAMS

enum ra_translation {
	RA_TRANSLATION_RADAR,  /* p: the 3D sensor's position in the radar frame */
	RA_TRANSLATION_SENSOR, /* p': the radar's position in the 3D-sensor frame, p = −R·p' */
};

struct ra_fim_options {
	int step;                 /* 1 or 2 */
	enum ra_translation translation; /* step 1 only */
	bool range_offset;        /* step 1 with Δr */
	bool azimuth_scale;       /* step 1 with the azimuth scale error k_φ (the fitted model's) */
	bool rcs_azimuth;         /* step 2 with the curve's azimuth term c_φ (the fitted model's) */
	bool rcs_psi4;            /* step 2 with the curve's quartic elevation term c4 (the fitted model's) */
	const double *rcs_extra_var; /* step 2: per-item RCS variance added (the fit's robust weights), or NULL */
	bool weighted;            /* Q from the radar covariance (items' or noise), plus J_x·Σ_x·J_xᵀ where items give x_cov */
	struct ra_noise noise;
	double sigma;             /* unweighted: Q = σ²·I (m for step 1, dB for step 2) */
	double rank_rtol;         /* singular values ≤ rank_rtol·σ_max count as zero */
};

/* step 1, radar translation, unweighted, rank_rtol = RA_FIM_RANK_RTOL. */
#define RA_FIM_RANK_RTOL 1e-8
void ra_fim_options_default(struct ra_fim_options *o);

struct ra_fim {
	unsigned n_params;
	unsigned index[RA_FIM_MAX];    /* RA_* / RA_FULL_* quantity of each parameter */
	double F[RA_FIM_MAX * RA_FIM_MAX];
	double sv[RA_FIM_MAX];         /* singular values, descending */
	/* share of each parameter in the null space (the singular vectors at or
	 * below the tolerance; the smallest one when of full rank), 0..1 */
	double null_weight[RA_FIM_MAX];
	double condition;              /* σ_max / σ_min (inf when σ_min = 0) */
	unsigned rank;
	double rank_tol;               /* the absolute tolerance used for the rank */
	double diag[RA_FIM_MAX];
	bool invertible;
	double crlb[RA_FIM_MAX * RA_FIM_MAX]; /* F⁻¹ (NaN when not invertible) */
	double crlb_sigma[RA_FIM_MAX];        /* √diag(F⁻¹): m, rad, dBm², dBm²/deg² */
};

/* FIM at the calibration full[RA_NFULL] (calibration then c0, c2). For the
 * sensor translation, full[RA_PX..RA_PZ] holds p'. */
int ra_fim_compute(const struct ra_corr *corr, size_t n, const uint32_t *mult,
		   const double *full, const struct ra_fim_options *o, struct ra_fim *out);

/* Name of the FIM's parameter k ("p_x", …, "c2"). */
const char *ra_fim_param_name(const struct ra_fim *f, unsigned k);

/* The covariance of an unweighted (least-squares) estimate under the
 * radar's real noise, the sandwich A⁻¹·B·A⁻¹ with A = Σ JᵢᵀJᵢ and B = Σ
 * Jᵢᵀ·Σᵢ·Jᵢ (Jᵢ the plain residual's Jacobian, Σᵢ its covariance: diag(σ_r²,
 * r²·σ_φ²) in the measured point's radial/tangential axes for step 1, σ_RCS²
 * for step 2). Each item's variances are its own, else o->noise's, else
 * estimated from the residuals per component (the radial residual for σ_r,
 * the tangential one over the range for σ_φ, the RCS residual), each over
 * its share of the degrees of freedom. The CRLB of an unweighted fit assumes
 * an isotropic σ and is too small when range and azimuth noise differ. The
 * 3D point's covariance (x_cov) is not included. */
struct ra_sandwich {
	unsigned n_params;
	double cov[RA_FIM_MAX * RA_FIM_MAX]; /* NaN when A is singular */
	double sigma[RA_FIM_MAX];            /* √diag: m, rad, dBm², dBm²/deg² */
	/* the noise used for items without variances of their own; estimated[k]
	 * when it came from the residuals (range, azimuth, RCS) */
	struct ra_noise noise;
	bool estimated[3];
};

/* The sandwich at full (as ra_fim_compute; radar translation only), with
 * o->step, o->range_offset, o->noise. -EDOM when A is singular, -errno
 * when an item cannot be evaluated. */
int ra_sandwich_compute(const struct ra_corr *corr, size_t n, const uint32_t *mult, const double *full,
			const struct ra_fim_options *o, struct ra_sandwich *out);

enum ra_ident {
	RA_IDENT_OK = 0,
	RA_IDENT_WEAK,  /* full rank, but a CRLB σ beyond the limits below */
	RA_IDENT_NONE,  /* rank-deficient */
};

const char *ra_ident_name(enum ra_ident v);

struct ra_ident_limits {
	double translation_m;  /* default 0.25 m */
	double angle_rad;      /* default 5° */
	/* calibration indices (1u << RA_PX …) not held to the limits: those a
	 * later step estimates (step 1's p_z, θy, θx, which step 2 refines and
	 * whose σ are step 2's); the rank test still covers them */
	unsigned not_judged;
};

/* 0.25 m, 5°, every parameter judged: what a NULL lim means below. */
void ra_ident_limits_default(struct ra_ident_limits *lim);

/* The verdict, with a message saying what is wrong with the data and what to
 * do about it. full: as for ra_fim_compute (radar translation). */
enum ra_ident ra_ident_verdict(const struct ra_fim *f, const struct ra_corr *corr, size_t n,
			       const double *full, const struct ra_ident_limits *lim,
			       char *msg, size_t msglen);

#endif
