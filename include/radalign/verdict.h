/* SPDX-License-Identifier: Apache-2.0 */
/* The misalignment verdict (paper section 5.4): PASS, FAIL or
 * INCONCLUSIVE from the radar's pitch and roll against the ground, and
 * NONE where a verdict is reported but no result exists yet (the daemon's
 * UDS data, status frame and status line). */
#ifndef RADALIGN_VERDICT_H
#define RADALIGN_VERDICT_H

#include <stddef.h>

#include "radalign/misalign.h"

/* The one verdict enum of the program. The numbers are the ones the daemon's
 * result.json stores (0 PASS, 1 FAIL, 2 INCONCLUSIVE; a stored result always
 * has one of those): never renumber them. The wire encodings are diag's
 * ra_verdict_uds_byte (uds.h) and ra_verdict_frame_value (status_frame.h). */
enum ra_verdict_status {
	RA_VERDICT_PASS = 0,
	RA_VERDICT_FAIL = 1,
	RA_VERDICT_INCONCLUSIVE = 2,
	RA_VERDICT_NONE = 3, /* no result */
	RA_VERDICT_COUNT
};

/* Whether the stored result is the latest word on the radar. A routine that
 * starts over a result marks it PREVIOUS on disk before it collects anything,
 * so a stop, a failure, kill -9 or a power cut mid-routine leaves "previous
 * result, re-check interrupted", never the old verdict as if current; only a
 * completed routine writes CURRENT. The daemon's result.json stores it as
 * "validity": "current" or "previous" (absent in older files: current). The
 * wire encodings: DID 0xA100's last byte (0x00, 0x01, 0xFF none) and the
 * status frame's ResultState signal (0, 1, 2 none). */
enum ra_result_validity {
	RA_RESULT_CURRENT = 0,
	RA_RESULT_PREVIOUS = 1, /* superseded by a re-check that is running or did not complete */
	RA_RESULT_NONE = 2,     /* no stored result (never in a file) */
};

/* "PASS", "FAIL", "INCONCLUSIVE", "NONE"; "unknown" for anything else */
const char *ra_verdict_name(enum ra_verdict_status v);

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
