/* SPDX-License-Identifier: Apache-2.0 */
/* The measurement models of the two calibration steps and the baselines:
 * residuals and their analytic Jacobians, shared by the solvers and the FIM. */
#ifndef RADALIGN_MODEL_H
#define RADALIGN_MODEL_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/corr.h"
#include "radalign/lm.h"
#include "radalign/rotation.h"

enum ra_model_kind {
	RA_MODEL_POINT_CIRCLE, /* step 1, eq. (4): 2-vector in the radar plane */
	RA_MODEL_RCS,          /* step 2, eq. (6)–(7): measured minus expected RCS */
	RA_MODEL_PLANAR,       /* "2D" baseline: the 3D point projected on the radar plane */
	RA_MODEL_POINT_POINT,  /* "MAN" baseline: radar point put at zero elevation, 3D */
};

/* Every quantity a model depends on: the calibration, then the RCS curve
 * c2·ψ² + c0, its optional azimuth term c_φ·φ² (φ the radar's azimuth in
 * degrees) and its optional quartic elevation term c4·(ψ/RA_C4_REF_DEG)⁴
 * (issue #21: an antenna's main lobe is quadratic in dB only near
 * boresight; c4 is that term's dB at 10°, so its column is of the size of
 * c0's and the FIM's rank test is not swamped by ψ⁴). c_φ and c4 count
 * only in a model that has them free: in any other they are 0 whatever
 * full[] holds, the paper's curve. Last the radar's azimuth scale error
 * k_φ (reported azimuth = (1 + k_φ)·true; issue #21), in step 1's models
 * only when free, 0 (the azimuth as reported) otherwise. */
enum { RA_FULL_C0 = RA_NCALIB, RA_FULL_C2, RA_FULL_CPHI, RA_FULL_C4, RA_FULL_KPHI, RA_NFULL };
#define RA_C4_REF_DEG 10.0

/* Step 2's free quantities, in the solvers' and the FIM's order: p_z, θy,
 * θx, c0, c2, then c_φ (azimuth) and c4 (psi4) when fitted. Fills idx (at
 * least RA_NSTEP2 + 2 entries) and returns the count. */
unsigned ra_model_rcs_free(bool azimuth, bool psi4, unsigned *idx);
/* Step 1's: p, θ, then Δr (range_offset) and k_φ (azimuth_scale) when
 * fitted; idx holds at least 8 entries. */
unsigned ra_model_pc_free(bool range_offset, bool azimuth_scale, unsigned *idx);

/* Radar noise used to whiten residuals of items without variances of their own. */
struct ra_noise {
	double range_sigma;   /* m */
	double azimuth_sigma; /* rad */
	double rcs_sigma;     /* dB */
};

/* What one correspondence contributes to every pass of a solve that does
 * not change while it runs: the radar azimuth's cos and sin, and for a
 * weighted fit of an item without x_cov its whitening (step 1's W, step
 * 2's 1/σ). The solvers fill it (ra_corr_consts_fill) in memory the caller
 * gives (ra_calib_options.consts); a caller only provides the entries. */
struct ra_corr_const {
	double cs, sn;   /* cos, sin of the radar azimuth */
	double w1[4];    /* step 1: W, row-major (weighted, no x_cov) */
	double w2;       /* step 2: 1/σ (weighted, no x_cov), or σ² before x_cov's share (with x_cov) */
	int rc1, rc2;    /* 0, or the -errno a weighted step's whitening gives the item */
	int eiv;         /* x_cov given: the weights depend on the estimate, made each pass */
};

/* Fill t[0..n) for corr[0..n) and one model kind (point–circle: cs, sn,
 * w1, rc1; RCS: w2, rc2), weighted or not, with the noise for items
 * without variances and step 2's added variances rcs_extra_var[0..n)
 * (NULL: none). */
void ra_corr_consts_fill(const struct ra_corr *corr, size_t n, enum ra_model_kind kind, bool weighted,
			 const struct ra_noise *noise, const double *rcs_extra_var, struct ra_corr_const *t);

struct ra_model {
	enum ra_model_kind kind;
	const struct ra_corr *corr;
	size_t n;
	bool weighted;                  /* whitened by the radar's and, when given, the 3D point's covariance */
	struct ra_noise noise;
	const double *rcs_extra_var;    /* per item, added to the RCS variance when weighted (NULL: none) */
	unsigned n_free;
	unsigned map[RA_LM_MAX_PARAMS]; /* solver index → RA_* / RA_FULL_* index */
	double full[RA_NFULL];          /* current values of everything */
	struct ra_rot rot;              /* rotation of full[] */
	/* n entries filled by ra_corr_consts_fill for this kind and weighting,
	 * or NULL: each pass makes them for a block of items at a time */
	const struct ra_corr_const *consts;
	/* which specialised pass ra_model_problem gives (set by ra_model_init
	 * from kind and free quantities; 0: none, the loop over eval) */
	unsigned pass_kind;
};

/* Set up a model over corr[0..n) with start values full[RA_NFULL] and the
 * free quantities free_idx[0..n_free). -EINVAL on a bad index or count. */
int ra_model_init(struct ra_model *m, enum ra_model_kind kind,
		  const struct ra_corr *corr, size_t n, const double *full,
		  const unsigned *free_idx, unsigned n_free);

/* An LM problem over the model (multiplicity may be NULL). */
void ra_model_problem(struct ra_model *m, const uint32_t *multiplicity,
		      struct ra_lm_problem *p);

void ra_model_get_x(const struct ra_model *m, double *x);
/* Write a solver vector back into m->full (and rebuild the rotation). */
void ra_model_set_x(struct ra_model *m, const double *x);

/* Residual dimension of a model kind. */
unsigned ra_model_resid_dim(enum ra_model_kind kind);

/* A 3D-sensor point in the radar frame for a calibration (first 6 entries);
 * the _rot form takes the calibration's rotation already built. */
void ra_transform_point(const double *calib, const double *xs, double *xr);
void ra_transform_point_rot(const struct ra_rot *rot, const double *calib, const double *xs, double *xr);

/* Elevation of a radar-frame point, degrees. */
double ra_elevation_deg(const double *xr);

/* Unweighted point–circle reprojection error |e| (metres) of one item, for
 * a calibration (with Δr) whose rotation is rot. */
double ra_reprojection_error(const struct ra_rot *rot, const double *calib, const struct ra_corr *c);

#endif
