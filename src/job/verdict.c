/* SPDX-License-Identifier: Apache-2.0 */
/* The verdict: PASS or FAIL only when the angles are clear of the
 * tolerance by k sigma, INCONCLUSIVE otherwise. */
#include "radalign/verdict.h"
#include "util/units.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* No default case: -Wswitch names a new verdict left out here. */
const char *ra_verdict_name(enum ra_verdict_status v)
{
	switch (v) {
	case RA_VERDICT_PASS:
		return "PASS";
	case RA_VERDICT_FAIL:
		return "FAIL";
	case RA_VERDICT_INCONCLUSIVE:
		return "INCONCLUSIVE";
	case RA_VERDICT_NONE:
		return "NONE";
	case RA_VERDICT_COUNT:
		break;
	}
	return "unknown";
}

void ra_verdict_decide(const struct ra_misalign *m, double tol, double k, struct ra_verdict *v)
{
	memset(v, 0, sizeof *v);
	v->pitch_deg = m->pitch_rad / RA_DEG;
	v->roll_deg = m->roll_rad / RA_DEG;
	v->pitch_sigma_deg = m->pitch_sigma / RA_DEG;
	v->roll_sigma_deg = m->roll_sigma / RA_DEG;
	v->tolerance_deg = tol;
	v->k_sigma = k;
	double ap = fabs(v->pitch_deg), ar = fabs(v->roll_deg);
	double sp = k * v->pitch_sigma_deg, sr = k * v->roll_sigma_deg;
	if (ap - sp > tol || ar - sr > tol)
		v->status = RA_VERDICT_FAIL;
	else if (ap + sp <= tol && ar + sr <= tol)
		v->status = RA_VERDICT_PASS;
	else
		v->status = RA_VERDICT_INCONCLUSIVE;
	/* pitch > 0: the boresight points down (below the horizon) */
	snprintf(v->correction, sizeof v->correction,
		 "turn the radar %s by %.2f deg (pitch %+.2f to 0) and roll it %s by %.2f deg, seen from behind it "
		 "looking along its boresight (roll %+.2f to 0)",
		 v->pitch_deg > 0 ? "up" : "down", ap, v->pitch_deg,
		 /* roll is right-handed about the boresight with y to the left: positive raised the left side */
		 v->roll_deg > 0 ? "counter-clockwise" : "clockwise", ar, v->roll_deg);
	if (v->status == RA_VERDICT_INCONCLUSIVE)
		snprintf(v->advice, sizeof v->advice,
			 "The uncertainty (pitch %.2f, roll %.2f deg at %.0f sigma) straddles the %.1f deg tolerance: "
			 "collect more target poses above and below the radar plane, or drive longer.",
			 sp, sr, k, tol);
	else if (v->status == RA_VERDICT_FAIL)
		snprintf(v->advice, sizeof v->advice, "Outside the %.1f deg tolerance: correct the mounting and check again.", tol);
	else
		snprintf(v->advice, sizeof v->advice, "Within the %.1f deg tolerance.", tol);
}
