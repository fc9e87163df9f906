/* The ground plane over the drive and the misalignment verdict (paper
 * section 5.4). */
#ifndef RADALIGN_VERDICT_H
#define RADALIGN_VERDICT_H

#include <stddef.h>

#include "radalign/core.h"
#include "radalign/misalign.h"

struct ra_ground_opts {
	double min_share;     /* a revolution's plane must hold this share of the points (0.3) */
	double outlier_deg;   /* normals further than this from the median are left out (0.5°, or 3 MADs) */
};

void ra_ground_opts_default(struct ra_ground_opts *o);

struct ra_ground_result {
	unsigned total, used, low_share, outliers;
	double n[3];          /* averaged unit normal, LiDAR frame */
	double cov[9];        /* covariance of that mean */
	double spread_deg;    /* RMS angle of the normals used about their mean */
};

/* Average the normals of the revolutions from t_from on (the drive) that
 * did not show the target. -ENODATA when none is usable. */
int ra_ground_average(const struct ra_ground_obs *o, size_t n, double t_from, const struct ra_ground_opts *opt,
		      struct ra_ground_result *out);

enum ra_verdict_status { RA_VERDICT_PASS, RA_VERDICT_FAIL, RA_VERDICT_INCONCLUSIVE };

const char *ra_verdict_name(enum ra_verdict_status v); /* "PASS", "FAIL", "INCONCLUSIVE" */

struct ra_verdict {
	enum ra_verdict_status status;
	double pitch_deg, roll_deg, pitch_sigma_deg, roll_sigma_deg;
	double tolerance_deg, k_sigma;
	char correction[200];  /* how far to turn the radar, and which way */
	char advice[200];      /* what to do when inconclusive */
};

/* PASS when both angles are inside the tolerance by k_sigma σ, FAIL when
 * either is outside by k_sigma σ, INCONCLUSIVE otherwise. */
void ra_verdict_decide(const struct ra_misalign *m, double tolerance_deg, double k_sigma, struct ra_verdict *v);

#endif
