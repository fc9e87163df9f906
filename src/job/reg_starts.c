/* SPDX-License-Identifier: Apache-2.0 */
/* Registration from other starts: see reg_starts.h. */
#include "radalign/reg_starts.h"
#include "radalign/inputs.h"
#include "radalign/rotation.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/units.h"

#define STEP_RAD (M_PI / 4)

/* How far start k is from the configured one, in 45° steps (0..4). */
static unsigned steps_off(unsigned k)
{
	return k <= RA_REG_STARTS / 2 ? k : RA_REG_STARTS - k;
}

/* k better than best: more poses, or as many and closer to the configured
 * start (the rough calibration is still the best guess of the rest). */
static bool better(const struct ra_reg_start *s, unsigned k, unsigned best)
{
	if (s->poses[k] != s->poses[best])
		return s->poses[k] > s->poses[best];
	return steps_off(k) < steps_off(best);
}

/* Only a start can be at fault when the inputs are usable, the LiDAR found
 * the target and the radar reported detections: otherwise the further runs
 * would find what the first one did. */
static bool other_starts_may_help(const struct ra_core *core)
{
	char why[256];
	return !ra_inputs_diagnose(core, why, sizeof why) && core->stats.targets_found && core->radar.stats.detections;
}

static int run_from(struct ra_core *core, unsigned k, bool trial, const struct ra_reg_start *s, ra_reg_run_fn run,
		    void *ctx, char *err, size_t errlen)
{
	core->cfg.reg.init[RA_TZ] = ra_angle_wrap(s->configured_theta_z + k * STEP_RAD);
	ra_core_reset(core);
	/* the decoders' counts survive a reset (the daemon's are per life):
	 * the run that stands counts the files once */
	memset(&core->radar.stats, 0, sizeof core->radar.stats);
	memset(&core->velo.stats, 0, sizeof core->velo.stats);
	return run(core, trial, ctx, err, errlen);
}

void ra_reg_start_once(const struct ra_core *core, struct ra_reg_start *s)
{
	memset(s, 0, sizeof *s);
	s->configured_theta_z = s->theta_z = core->cfg.reg.init[RA_TZ];
	s->tried = 1;
	s->poses[0] = core->reg.n_out;
}

/* The warning when another start won: how far off, and what to set. */
static void note(struct ra_reg_start *s)
{
	double tz = s->theta_z * RA_RAD2DEG;
	snprintf(s->note, sizeof s->note, "the rough calibration's theta_z was %u deg off: poses registered from theta_z "
		 "%.6g; set calibration.initial.theta_z to %.6g", steps_off(s->won) * 45, tz, tz);
}

int ra_reg_starts(struct ra_core *core, unsigned min_poses, ra_reg_run_fn run, void *ctx, struct ra_reg_start *s,
		  char *err, size_t errlen)
{
	ra_reg_start_once(core, s);
	if (s->poses[0] >= min_poses || !other_starts_may_help(core))
		return 0;
	unsigned best = 0;
	for (unsigned k = 1; k < RA_REG_STARTS; k++) {
		int rc = run_from(core, k, true, s, run, ctx, err, errlen);
		if (rc) {
			core->cfg.reg.init[RA_TZ] = s->configured_theta_z;
			return rc;
		}
		s->poses[k] = core->reg.n_out;
		s->tried++;
		if (better(s, k, best))
			best = k;
	}
	/* none with enough poses: the configured start's run stands, as the
	 * report shows it (what registered, and why not) */
	s->won = s->poses[best] >= min_poses ? best : 0;
	s->theta_z = ra_angle_wrap(s->configured_theta_z + s->won * STEP_RAD);
	if (s->won)
		note(s);
	return run_from(core, s->won, false, s, run, ctx, err, errlen);
}
