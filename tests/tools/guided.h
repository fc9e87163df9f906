/* SPDX-License-Identifier: Apache-2.0 */
/* Workshop sessions of synthetic rests for the guidance's test and bench:
 * the technician places the target where the live guidance says (or where
 * the simulator's fixed design puts it), the radar measures it at the true
 * mounting with a rest's noise, and the judged σ (the CRLB of pitch and roll
 * at the truth) is followed pose by pose. */
#ifndef RADALIGN_TEST_GUIDED_H
#define RADALIGN_TEST_GUIDED_H

#include <stdbool.h>
#include <stdint.h>

#include "radalign/register.h"
#include "util/rng.h"

#define GUIDED_MAX 200

struct guided_session {
	double truth[RA_NCALIB], rough[RA_NCALIB];
	struct ra_ground_obs floor;      /* the LiDAR's floor (truth) */
	struct ra_guidance_opts o;
	double range_sd, az_sd, rcs_sd;  /* one radar cycle's noise (m, rad, dB) */
	double q_range, q_az;            /* the layout's steps (m, rad) */
	unsigned cycles;                 /* radar cycles per rest */
	uint64_t seed;
};

/* A mounting drawn from seed: the radar 2.2 m ahead of and 1.3 m below a
 * level LiDAR 1.8 m above the floor, its angles within ±2° (θz ±3°); the
 * rough calibration is the nominal one (all angles 0). SRR208-like noise. */
void guided_setup(uint64_t seed, struct guided_session *s);

/* The rest a pose gives: placed at the truth, measured with noise; false
 * when the LiDAR would not see it or the radar's beam leaves it more than
 * o.rcs_drop_max_db below c0 (no rest). */
bool guided_rest(const struct guided_session *s, const struct ra_guidance_pose *p, struct ra_rng *rng,
		 const struct ra_corr *have, size_t n, struct ra_corr *out);

/* Poses until max(σ_pitch, σ_roll) ≤ goal (deg), placed by the guidance
 * (guided) or by the simulator's fixed heights × positions design; at most
 * max (≤ GUIDED_MAX) poses placed, usable or not: the count, or max + 1 when
 * the goal was not reached.
 * sigma_at: when not NULL, the worse σ after pose k at sigma_at[k−1]. */
unsigned guided_run(const struct guided_session *s, bool guided, unsigned heights, unsigned per_height, double goal,
		    unsigned max, double *sigma_at);

#endif
