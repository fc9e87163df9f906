/* SPDX-License-Identifier: Apache-2.0 */
/* Registration from other starts: a rough calibration whose θz is far off
 * (a corner radar with the shipped calibration.initial) puts no radar
 * detection in the gate, so no pose registers and the estimator's own
 * starts (two_step.h) never run. When the configured start registers fewer
 * than the poses needed, the session goes through the core again from θz
 * turned by each further 45° (the caller runs the core: the file runner in
 * radalign check and radalign register; the daemon, live, cannot), and the
 * start with the most poses is adopted if it has enough. */
#ifndef RADALIGN_REG_STARTS_H
#define RADALIGN_REG_STARTS_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/core.h"

#define RA_REG_STARTS 8 /* θz every 45°: the configured one and 7 more */

struct ra_reg_start {
	unsigned tried;            /* starts registered: 1 (the configured one sufficed, or no start would help), or RA_REG_STARTS */
	unsigned won;              /* the one adopted: k of θz + k·45° (0: the configured one) */
	double theta_z;            /* its θz (rad, wrapped) */
	double configured_theta_z; /* calibration.initial's (rad) */
	size_t poses[RA_REG_STARTS]; /* the poses each start tried registered */
	/* won != 0: the technician's warning, how far off calibration.initial's
	 * θz was and what to set it to ("" otherwise) */
	char note[160];
};

/* The session through core once more (core has been reset, with
 * core->cfg.reg.init as the start): 0, or -errno with err. trial: a try
 * whose poses are only counted (no guidance, no progress); false: the
 * start adopted (or the configured one given back), whose run stands. */
typedef int (*ra_reg_run_fn)(struct ra_core *core, bool trial, void *ctx, char *err, size_t errlen);

/* core has run the session from the configured start. s says what was
 * done; when that start registered fewer than min_poses (while the inputs
 * are usable, the LiDAR found the target and the radar reported
 * detections: else no start would help), the further starts are tried (a core run each) and the core ends with the run of the
 * start adopted (s->won), or the configured one's again when none reached
 * min_poses; core->cfg.reg.init[RA_TZ] is that start's. 0, or the first
 * failing run's -errno with err. */
int ra_reg_starts(struct ra_core *core, unsigned min_poses, ra_reg_run_fn run, void *ctx, struct ra_reg_start *s,
		  char *err, size_t errlen);

/* s for a session registered once, from core's configured start (the
 * daemon's, or check's when that start sufficed): tried 1, won 0. */
void ra_reg_start_once(const struct ra_core *core, struct ra_reg_start *s);

#endif
