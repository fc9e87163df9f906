/* SPDX-License-Identifier: Apache-2.0 */
/* The radar's yaw against the direction of travel from its own Doppler
 * (issue 17, the radar path). During a straight drive a stationary
 * detection at azimuth φ has radial velocity
 *     v_r = −v·cos(φ + ψ)
 * (v the speed, ψ the radar's yaw against the direction of travel:
 * positive when the boresight points left of it, as azimuths are positive
 * to the left). Moving objects and ghosts break the model: a RANSAC over
 * pairs of detections (the model is linear in (v·cos ψ, −v·sin ψ)) finds the
 * static world, then a weighted Levenberg–Marquardt over (ψ, v) refines it,
 * with each detection's noise σ_i² = σ_rr² + (v·sin(φ_i + ψ)·σ_φ)² (the
 * velocity's and the azimuth's noise, e.g. their quantisation), and the
 * Cramér–Rao bound (JᵀWJ)⁻¹ gives σ. Pure: no I/O, no allocation (the
 * caller owns the detections and the inlier flags), deterministic for a
 * seed. */
#ifndef RADALIGN_DOPPLER_YAW_H
#define RADALIGN_DOPPLER_YAW_H

#include <stddef.h>
#include <stdint.h>

struct ra_dop_det {
	double t;         /* epoch s (the caller's; the fit does not use it) */
	double azimuth;   /* rad, positive to the left */
	double range_rate;/* m/s, positive receding */
	double range;     /* m (0 or NAN: unknown); only the tilt's systematic uses it */
};

struct ra_dop_opts {
	double rr_sigma;      /* the range rate's noise, m/s (> 0) */
	double az_sigma;      /* the azimuth's noise, rad */
	double inlier_k;      /* a detection within k σ_i of the model is static (3) */
	unsigned iterations;  /* RANSAC draws (300) */
	uint64_t seed;        /* for the draws */
	double min_speed;     /* RANSAC models slower than this are not tried (0.2 m/s) */
};

void ra_dop_opts_default(struct ra_dop_opts *o);

struct ra_dop_fit {
	double psi, v;            /* rad, m/s (v > 0: driving forwards) */
	double sigma_psi, sigma_v;/* the CRLB's, rad and m/s */
	double cov[4];            /* [ψ, v] covariance */
	double chi2;              /* Σ (residual/σ_i)² over the inliers */
	size_t used, rejected;    /* inliers (static), outliers (moving, ghosts) */
	double rms_mps;           /* the inliers' RMS residual */
	unsigned lm_iterations;
};

/* Model value and its Jacobian [∂/∂ψ, ∂/∂v] at one azimuth. */
double ra_dop_model(double psi, double v, double azimuth, double jac[2]);

/* Each detection's noise at (ψ, v). */
double ra_dop_sigma(const struct ra_dop_opts *o, double psi, double v, double azimuth);

/* The fit over n detections; inlier: n flags (the caller's), set for the
 * static detections used. 0; -ENODATA when fewer than 10 detections or no
 * model with 10 inliers is found; -EDOM when the LM does not converge or the
 * information matrix is singular (all detections at one azimuth). */
int ra_dop_fit(const struct ra_dop_det *d, size_t n, const struct ra_dop_opts *o, unsigned char *inlier,
	       struct ra_dop_fit *out);

/* The ψ the fit above would give (its model's weighted least squares over
 * the inlier flags, at speed v) for the exact range rates of a stationary
 * world seen by a 2D radar whose azimuth plane is tilted: travel along the
 * unit dir and the ground's unit normal up, both in the radar's frame, and
 * each detection's point dh metres above the radar (its elevation
 * asin(dh / range), 0 where the range is unknown), its elevation in the
 * radar's frame what that and its azimuth make it. NAN when the sums are
 * singular. The tilt's bias (job/yaw.c) is this minus the ground's ψ. A
 * first scratch of n doubles and offset (both may be NULL): the constant
 * of those range rates' fit on (1, cos φ, sin φ), as ra_dop_offset. */
double ra_dop_tilted_psi(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
			 double v, const double dir[3], const double up[3], double dh, double *scratch, double *offset);

/* The constant of a weighted least-squares fit of the inliers' range rates
 * on (1, cos φ, sin φ), the weights at (psi, v), and its σ from the
 * weights; scratch: n doubles. ra_dop_tilted_psi gives the same constant of
 * its modelled range rates (offset; scratch n doubles, both may be NULL):
 * a pitched radar's static world above or below it reads as one (v·θ·sin ε).
 * 0, or -EDOM when singular. */
int ra_dop_offset(const struct ra_dop_det *d, size_t n, const unsigned char *in, const struct ra_dop_opts *o,
		  double psi, double v, double *scratch, double *offset, double *sigma);

#endif
