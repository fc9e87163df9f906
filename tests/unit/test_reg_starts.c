/* SPDX-License-Identifier: Apache-2.0 */
/* Registration from other starts (radalign/reg_starts.h) with a scripted
 * run in place of the file runner: the poses each θz registers are set
 * by the script. Which starts are tried and when, the start adopted (most
 * poses; ties to the closer; none below min_poses), the run that stands,
 * the warning's text, a failing run. */
#include "harness.h"
#include "radalign/radar_layout.h"
#include "radalign/reg_starts.h"
#include "radalign/rotation.h"

#include <errno.h>
#include <math.h>
#include <string.h>

/* poses[k]: what θz configured + k·45° registers; the runs made */
struct script {
	double configured;
	size_t poses[RA_REG_STARTS];
	bool detections;  /* the radar reported some */
	int fail_at;      /* the run (1..) that fails with -EIO, 0 none */
	unsigned runs, trials;
	bool last_trial;
	double last_tz;
};

static unsigned start_of(const struct script *s, double tz)
{
	double d = ra_angle_wrap(tz - s->configured);
	return (unsigned)lround((d < -1e-9 ? d + 2 * M_PI : d) / (M_PI / 4)) % RA_REG_STARTS;
}

/* what a run of the files leaves in the core: usable inputs, the target
 * found, and the script's poses */
static void seen(struct ra_core *c, const struct script *s)
{
	c->stats.radar_cycles = 100, c->stats.lidar_packets = 1000, c->stats.targets_found = 50;
	c->radar.stats.detections = s->detections ? 300 : 0;
	c->reg.n_out = s->poses[start_of(s, c->cfg.reg.init[RA_TZ])];
}

static int run(struct ra_core *c, bool trial, void *ctx, char *err, size_t errlen)
{
	struct script *s = ctx;
	s->runs++;
	s->trials += trial;
	s->last_trial = trial;
	s->last_tz = c->cfg.reg.init[RA_TZ];
	CHECK(c->reg.n_out == 0 && c->stats.revolutions == 0 && c->radar.stats.detections == 0,
	      "each run starts from a reset core (and fresh decoder counts)");
	if ((int)s->runs == s->fail_at) {
		snprintf(err, errlen, "scripted failure");
		return -EIO;
	}
	seen(c, s);
	return 0;
}

/* The configured start's run, then the starts. */
static int go(struct ra_core *c, struct script *s, struct ra_reg_start *st, char *err, size_t len)
{
	c->cfg.reg.init[RA_TZ] = s->configured;
	ra_core_reset(c);
	seen(c, s);
	s->runs = s->trials = 0;
	return ra_reg_starts(c, 7, run, s, st, err, len);
}

int main(void)
{
	static struct ra_core core;
	struct ra_config cfg;
	ra_config_default(&cfg);
	char err[256];
	CHECK(ra_core_init(&core, &cfg, ra_radar_layout_builtin("srr208"), err, sizeof err) == 0, "core: %s", err);
	struct ra_reg_start st;
	double conf = -90 * M_PI / 180;

	/* enough from the configured start: nothing more is run */
	struct script s = {.configured = conf, .poses = {12, 30}, .detections = true};
	CHECK(go(&core, &s, &st, err, sizeof err) == 0, "enough");
	CHECK(s.runs == 0 && st.tried == 1 && st.won == 0 && st.poses[0] == 12, "enough: no other start (%u runs)", s.runs);
	CHECK_NEAR(st.theta_z, conf, 1e-12, "enough: the configured theta_z");
	CHECK(st.note[0] == 0, "enough: no warning");

	/* a corner radar: only configured + 315° registers; the last tried, run once more as the one that stands */
	s = (struct script){.configured = conf, .poses = {0, 0, 0, 0, 0, 0, 0, 16}, .detections = true};
	CHECK(go(&core, &s, &st, err, sizeof err) == 0, "corner");
	CHECK(st.tried == 8 && st.won == 7 && s.trials == 7 && s.runs == 8 && !s.last_trial, "corner: %u tried, won %u, %u runs",
	      st.tried, st.won, s.runs);
	CHECK_NEAR(st.theta_z * 180 / M_PI, -135, 1e-9, "corner: theta_z");
	CHECK_NEAR(s.last_tz * 180 / M_PI, -135, 1e-9, "corner: the run that stands is the winner's");
	CHECK_NEAR(core.cfg.reg.init[RA_TZ] * 180 / M_PI, -135, 1e-9, "corner: the core's start");
	CHECK(core.reg.n_out == 16 && st.poses[7] == 16 && st.poses[0] == 0, "corner: the core holds the winner's poses");
	CHECK(!strcmp(st.note, "the rough calibration's theta_z was 45 deg off: poses registered from theta_z -135; set "
			       "calibration.initial.theta_z to -135"), "corner: the warning: %s", st.note);

	/* more poses beat closer; as many: the closer; equally close: the first */
	s = (struct script){.configured = conf, .poses = {0, 8, 9, 0, 0, 0, 9, 3}, .detections = true};
	go(&core, &s, &st, err, sizeof err);
	CHECK(st.won == 2 && strstr(st.note, "was 90 deg off") && strstr(st.note, "theta_z 0;"), "most poses: won %u (%s)",
	      st.won, st.note);
	s = (struct script){.configured = conf, .poses = {0, 0, 9, 9, 9, 0, 0, 0}, .detections = true};
	go(&core, &s, &st, err, sizeof err);
	CHECK(st.won == 2, "a tie goes to the closer start: won %u", st.won);
	s = (struct script){.configured = conf, .poses = {0, 0, 0, 9, 0, 9, 0, 0}, .detections = true};
	go(&core, &s, &st, err, sizeof err);
	CHECK(st.won == 3 && strstr(st.note, "was 135 deg off") && strstr(st.note, "theta_z 45;"), "equally close: won %u (%s)",
	      st.won, st.note);
	s = (struct script){.configured = conf, .poses = {0, 0, 0, 0, 12, 0, 0, 0}, .detections = true};
	go(&core, &s, &st, err, sizeof err);
	CHECK(st.won == 4 && strstr(st.note, "was 180 deg off") && strstr(st.note, "theta_z 90;"), "half a turn: %s", st.note);

	/* none reaches min_poses: the configured start's run stands */
	s = (struct script){.configured = conf, .poses = {3, 6, 0, 5, 0, 0, 0, 6}, .detections = true};
	CHECK(go(&core, &s, &st, err, sizeof err) == 0, "none enough");
	CHECK(st.tried == 8 && st.won == 0 && s.runs == 8 && !s.last_trial && st.note[0] == 0, "none enough: won %u, %u runs",
	      st.won, s.runs);
	CHECK_NEAR(s.last_tz, conf, 1e-12, "none enough: the configured start run again");
	CHECK(core.reg.n_out == 3 && fabs(core.cfg.reg.init[RA_TZ] - conf) < 1e-12, "none enough: the core is the configured run's");

	/* the radar reported nothing: no start would help, none is run */
	s = (struct script){.configured = conf, .poses = {0, 16}, .detections = false};
	go(&core, &s, &st, err, sizeof err);
	CHECK(s.runs == 0 && st.tried == 1 && st.won == 0, "no detections: %u runs", s.runs);
	/* the LiDAR never found the target: the same */
	s = (struct script){.configured = conf, .poses = {0, 16}, .detections = true};
	core.cfg.reg.init[RA_TZ] = conf;
	ra_core_reset(&core);
	seen(&core, &s);
	core.stats.targets_found = 0;
	ra_reg_starts(&core, 7, run, &s, &st, err, sizeof err);
	CHECK(s.runs == 0 && st.tried == 1, "no target found: %u runs", s.runs);

	/* a run that fails: its error, the configured start back */
	s = (struct script){.configured = conf, .poses = {0, 16}, .detections = true, .fail_at = 3};
	CHECK(go(&core, &s, &st, err, sizeof err) == -EIO && !strcmp(err, "scripted failure"), "a failing run");
	CHECK(s.runs == 3 && fabs(core.cfg.reg.init[RA_TZ] - conf) < 1e-12, "a failing run: stops, configured start back");

	/* a configured theta_z near the wrap: the starts wrap into (-180, 180] */
	s = (struct script){.configured = 170 * M_PI / 180, .poses = {0, 10}, .detections = true};
	go(&core, &s, &st, err, sizeof err);
	CHECK_NEAR(st.theta_z * 180 / M_PI, -145, 1e-9, "wrapped start");
	CHECK_NEAR(st.configured_theta_z * 180 / M_PI, 170, 1e-9, "the configured one kept");
	ra_core_free(&core);
	return t_finish();
}
