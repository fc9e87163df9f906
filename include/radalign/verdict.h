/* The misalignment verdict (paper section 5.4): PASS, FAIL or
 * INCONCLUSIVE from the radar's pitch and roll against the ground. */
#ifndef RADALIGN_VERDICT_H
#define RADALIGN_VERDICT_H

#include <stddef.h>

#include "radalign/misalign.h"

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
