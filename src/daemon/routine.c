/* SPDX-License-Identifier: Apache-2.0 */
/* The alignment routine's state machine: see routine.h. */
#include "daemon/routine.h"

#include <errno.h>
#include <pthread.h>
#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static const char *const state_names[RA_STATE_COUNT] = {
	[RA_STATE_IDLE] = "idle",       [RA_STATE_COLLECTING] = "collecting target poses",
	[RA_STATE_SOLVING] = "solving", [RA_STATE_DRIVING] = "driving",
	[RA_STATE_DONE] = "done",       [RA_STATE_FAULT] = "fault",
	[RA_STATE_ADJUSTING] = "adjusting",
};

const char *ra_daemon_state_name(enum ra_daemon_state s)
{
	return (unsigned)s < RA_STATE_COUNT ? state_names[s] : "?";
}

static void vsay(struct ra_routine *r, int prio, const char *fmt, va_list ap)
{
	if (r->msg_said - r->msg_taken >= RA_ROUTINE_MSGS) {
		r->msg_taken++; /* full: the oldest goes, counted */
		r->msg_dropped++;
	}
	size_t k = r->msg_said % RA_ROUTINE_MSGS;
	vsnprintf(r->msg[k], sizeof r->msg[k], fmt, ap);
	r->msg_prio[k] = (uint8_t)prio;
	r->msg_said++;
}

void ra_routine_say(struct ra_routine *r, int prio, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsay(r, prio, fmt, ap);
	va_end(ap);
}

const char *ra_routine_last_message(const struct ra_routine *r)
{
	return r->msg_said ? r->msg[(r->msg_said - 1) % RA_ROUTINE_MSGS] : "";
}

static void say(struct ra_routine *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say(struct ra_routine *r, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsay(r, RA_MSG_NOTICE, fmt, ap);
	va_end(ap);
}

/* An error: the state cannot be kept, a stored file is unusable. */
static void say_err(struct ra_routine *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say_err(struct ra_routine *r, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsay(r, RA_MSG_ERR, fmt, ap);
	va_end(ap);
}

static void dtc(struct ra_routine *r, enum ra_dtc d, bool failed)
{
	uint8_t before = r->dtc[d];
	ra_dtc_report(&r->dtc[d], failed);
	r->dtc_dirty |= r->dtc[d] != before;
}

/* dtc.json written: the failures before it, if any, end here. */
static void dtc_stored(struct ra_routine *r)
{
	r->dtc_dirty = false;
	if (r->dtc_store_fails)
		say(r, "the DTCs are stored again (%lu writes had failed)", r->dtc_store_fails);
	r->dtc_store_fails = 0;
}

/* A write that fails (a full or read-only state directory) is retried at
 * every tick while the DTCs differ from dtc.json; it is said once, with its
 * reason, not ten times a second (the DTCs are served from memory). */
static void persist_dtc(struct ra_routine *r)
{
	char err[400];
	if (!r->dtc_dirty)
		return;
	if (!ra_store_write_dtc(r->state_dir, r->dtc, RA_DTC_COUNT, err, sizeof err))
		dtc_stored(r);
	else if (r->dtc_store_fails++ == 0)
		say_err(r, "cannot store the DTCs: %s (retried; the DTCs are served from memory until then)", err);
}

static void solve_wait(struct ra_routine *r);
static void end_collecting(struct ra_routine *r);

/* Each accepted pose of a workshop routine: the guidance (core/guidance.c)
 * the tester reads (DID 0xA103) and the log's line. It does not touch the
 * core's data: the result is radalign check's with or without it. */
static void on_pose(struct ra_core *c, const struct ra_reg_group *g, void *ctx)
{
	struct ra_routine *r = ctx;
	ra_guidance_compute(c->corr, c->reg.n_out, c->cfg.reg.init, &c->cfg.guidance, ra_core_floor(c), &r->guide);
	r->have_guide = true;
	char next[120] = "";
	if (r->guide.enough)
		snprintf(next, sizeof next, "enough poses");
	else if (r->guide.have_next)
		ra_guidance_pose_text(&r->guide.next, r->guide.floor_known, next, sizeof next);
	if (isfinite(r->guide.pitch_sigma_deg))
		say(r, "pose %u accepted (%u radar pairs): pitch sigma %.2f, roll sigma %.2f deg (goal %.2f); next: %s",
		    r->guide.n, g->pairs, r->guide.pitch_sigma_deg, r->guide.roll_sigma_deg, r->guide.goal_sigma_deg, next);
	else
		say(r, "pose %u accepted (%u radar pairs): not yet identifiable; next: %s", r->guide.n, g->pairs, next);
}

static void guide_status(const struct ra_routine *r, struct ra_uds_guidance *u)
{
	const struct ra_guidance *g = &r->guide;
	const struct ra_registrar *reg = &r->core.reg;
	memset(u, 0, sizeof *u);
	u->valid = r->mode == RA_ROUTINE_WORKSHOP && r->state == RA_STATE_COLLECTING && ra_routine_running(r);
	if (!u->valid)
		return;
	u->poses = (uint16_t)(reg->n_out > 65535 ? 65535 : reg->n_out);
	/* "hold still": a rest has begun and has fewer radar pairs than a pose needs */
	u->hold = reg->open && reg->g.pairs < reg->o.min_pairs;
	u->pairs = (uint16_t)(reg->open ? (reg->g.pairs > 65535 ? 65535 : reg->g.pairs) : 0);
	u->pairs_needed = (uint16_t)reg->o.min_pairs;
	u->goal_sigma_deg = r->cfg.guidance.goal_sigma_deg;
	u->pitch_sigma_deg = u->roll_sigma_deg = NAN;
	if (!r->have_guide)
		return;
	u->pitch_sigma_deg = g->pitch_sigma_deg, u->roll_sigma_deg = g->roll_sigma_deg;
	u->enough = g->enough, u->floor_known = g->floor_known, u->next = g->have_next && !g->enough;
	u->more_poses = (uint16_t)(g->more_poses > 65535 ? 65535 : g->more_poses);
	u->range_m = g->next.range_m, u->azimuth_deg = g->next.azimuth_deg, u->height_m = g->next.height_m;
}

int ra_routine_init(struct ra_routine *r, const struct ra_config *cfg, const char *state_dir, double mono_now, char *err,
		    size_t errlen)
{
	memset(r, 0, sizeof *r);
	r->cfg = *cfg;
	if (strlen(state_dir) >= sizeof r->state_dir) {
		snprintf(err, errlen, "%s: state directory path too long", state_dir);
		return -ENAMETOOLONG;
	}
	strcpy(r->state_dir, state_dir);
	struct ra_radar_layout lay;
	int rc = ra_layout_load(cfg->radar_layout, &lay, err, errlen);
	if (!rc)
		rc = ra_core_init(&r->core, cfg, &lay, err, errlen);
	if (rc)
		return rc;
	r->core_ready = true;
	r->core.on_group = on_pose;
	r->core.ctx = r;
	/* the collection ends by the core's rule on the data clock, the one
	 * radalign check seals at: the same recording, the same answer */
	r->core.collect_rule = true;
	r->mono_start = mono_now;
	r->mono_radar = r->mono_lidar = -1e300;

	char e[400];
	rc = ra_store_read_result(r->state_dir, &r->result, e, sizeof e);
	r->have_result = rc == 0;
	if (rc && rc != -ENOENT)
		say_err(r, "the stored result is unusable, starting uncalibrated: %s", e);
	rc = ra_store_read_dtc(r->state_dir, r->dtc, RA_DTC_COUNT, e, sizeof e);
	if (rc) {
		if (rc != -ENOENT)
			say_err(r, "the stored DTCs are unusable, starting with none: %s", e);
		for (int k = 0; k < RA_DTC_COUNT; k++)
			ra_dtc_clear(&r->dtc[k]);
	}
	for (int k = 0; k < RA_DTC_COUNT; k++)
		ra_dtc_new_cycle(&r->dtc[k]);
	r->dtc_dirty = true;
	dtc(r, RA_DTC_NOT_CALIBRATED, !r->have_result);
	if (r->have_result && r->result.verdict != RA_VERDICT_INCONCLUSIVE)
		dtc(r, RA_DTC_MISALIGNED, r->result.verdict == RA_VERDICT_FAIL);
	r->state = r->have_result ? RA_STATE_DONE : RA_STATE_IDLE;
	r->rstate = RA_ROUTINE_NOT_STARTED;
	r->progress = r->have_result ? 100 : 0;
	persist_dtc(r);
	return 0;
}

void ra_routine_free(struct ra_routine *r)
{
	ra_routine_cancel(r); /* a solve still running need not finish */
	solve_wait(r);
	ra_check_result_free(&r->chk);
	if (r->core_ready)
		ra_core_free(&r->core);
	r->core_ready = false;
}

bool ra_routine_running(const struct ra_routine *r)
{
	return r->rstate == RA_ROUTINE_RUNNING;
}

enum ra_verdict_status ra_routine_verdict(const struct ra_routine *r)
{
	return r->have_result ? r->result.verdict : RA_VERDICT_NONE;
}

enum ra_result_validity ra_routine_validity(const struct ra_routine *r)
{
	return !r->have_result ? RA_RESULT_NONE : r->result.validity;
}

enum ra_verdict_status ra_routine_current_verdict(const struct ra_routine *r)
{
	return ra_routine_validity(r) == RA_RESULT_CURRENT ? r->result.verdict : RA_VERDICT_NONE;
}

/* A routine that will compute a new result marks the stored one previous,
 * on disk first: whatever ends this run (a stop, a fault, kill -9, a power
 * cut) the old verdict is never again presented as current. 0, or the NRC
 * 0x22 when the mark cannot be stored (a run that could leave a stale PASS
 * behind is not started). */
static int supersede(struct ra_routine *r)
{
	if (!r->have_result || r->result.validity != RA_RESULT_CURRENT)
		return 0;
	char err[400];
	r->result.validity = RA_RESULT_PREVIOUS;
	if (ra_store_write_result(r->state_dir, &r->result, err, sizeof err)) {
		r->result.validity = RA_RESULT_CURRENT;
		say_err(r, "routine not started: the stored result cannot be marked superseded: %s", err);
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	}
	return 0;
}

/* The solve reads the sealed registrar only, so the drive's ground goes on
 * being gathered while it runs. */
static void drive_begin(struct ra_routine *r, double after);

static bool collecting_data(const struct ra_routine *r)
{
	return r->state == RA_STATE_COLLECTING || r->state == RA_STATE_SOLVING || r->state == RA_STATE_DRIVING ||
	       r->state == RA_STATE_ADJUSTING;
}

void ra_routine_can(struct ra_routine *r, const struct ra_can_frame *f, double mono_now)
{
	unsigned long before = r->core.stats.radar_cycles;
	r->radar_frames++;
	ra_core_can(&r->core, f);
	if (r->core.stats.radar_cycles != before) {
		r->radar_cycles++;
		r->mono_radar = mono_now;
	}
}

void ra_routine_lidar(struct ra_routine *r, const struct ra_lidar_packet *p, double mono_now)
{
	/* a data packet: 12 blocks, each starting 0xFF 0xEE */
	if (p->len != RA_VELO_PACKET_LEN || p->data[0] != 0xFF || p->data[1] != 0xEE)
		return;
	r->lidar_packets++;
	r->mono_lidar = mono_now;
	if (p->t_ns / 1e9 > r->t_data) {
		if (r->t_data == 0) { /* the first data: the routine's clock starts here */
			r->t_state = p->t_ns / 1e9;
			drive_begin(r, p->t_ns / 1e9); /* a drive-only routine started before any data */
		}
		r->t_data = p->t_ns / 1e9;
	}
	/* the target finder runs only while a routine needs it */
	if (!collecting_data(r))
		return;
	ra_core_lidar(&r->core, p);
	if (r->state == RA_STATE_COLLECTING && r->core.sealed)
		end_collecting(r);
}

bool ra_routine_radar_ok(const struct ra_routine *r, double mono_now)
{
	return r->replay ? r->radar_cycles > 0 : mono_now - r->mono_radar <= r->cfg.daemon.sensor_timeout_s;
}

bool ra_routine_lidar_ok(const struct ra_routine *r, double mono_now)
{
	return r->replay ? r->lidar_packets > 0 : mono_now - r->mono_lidar <= r->cfg.daemon.sensor_timeout_s;
}

static void enter(struct ra_routine *r, enum ra_daemon_state s)
{
	r->state = s;
	r->t_state = r->t_data;
}

static void fail(struct ra_routine *r, enum ra_detail d, const char *why)
{
	r->rstate = RA_ROUTINE_FAILED;
	r->detail = (uint8_t)d;
	enter(r, d == RA_DETAIL_RADAR_MISSING || d == RA_DETAIL_LIDAR_MISSING ? RA_STATE_FAULT
		 : r->have_result			  ? RA_STATE_DONE
							  : RA_STATE_IDLE);
	r->progress = 0;
	r->stop_why = ra_routine_fail_why(r);
	snprintf(r->stop_msg, sizeof r->stop_msg, "%s", why);
	say(r, "the alignment routine failed: %s: %s", ra_detail_text(d), why);
	persist_dtc(r);
}

/* The job's options for the drive and the ground: the daemon's rules, the
 * drive looked for after r->drive_from (radalign check's, from its config). */
static void drive_opts(const struct ra_routine *r, struct ra_check_opts *co)
{
	ra_check_opts_default(co);
	co->tolerance_deg = r->cfg.daemon.tolerance_deg;
	co->k_sigma = r->cfg.daemon.k_sigma;
	co->drive_after = r->drive_from;
	co->drive_s = r->cfg.daemon.drive_s;
	co->drive.min_drive_s = r->cfg.daemon.min_drive_s;
	co->drive.wait_s = r->cfg.daemon.drive_wait_s;
}

/* The drive begins at `after`: the finder starts afresh on the ground kept
 * from there on (the routine's driving state feeds it). */
static void drive_begin(struct ra_routine *r, double after)
{
	struct ra_check_opts co;
	r->drive_from = after;
	drive_opts(r, &co);
	ra_drive_init(&r->drive, &co.drive, co.drive_after, co.drive_s);
	r->drive_next = 0;
}

/* --- the live adjustment --- */

static void adjust_pair(void *ctx, double t, const double *x, double range_m, double az, double rcs)
{
	struct ra_routine *r = ctx;
	(void)range_m;
	ra_adjust_pair(&r->adj, t, x, az, rcs);
}

/* From the stored workshop check: its calibration gates the pairs (the
 * radar moves by degrees at most) and its curve reads the pitch. */
static int adjust_begin(struct ra_routine *r)
{
	struct ra_adjust_ref ref;
	struct ra_adjust_opts o;
	memset(&ref, 0, sizeof ref);
	memcpy(ref.calib, r->result.calib, sizeof r->result.calib);
	ref.c0 = r->result.curve[0], ref.c2 = r->result.curve[1];
	ref.c_phi = r->result.curve[2], ref.c4 = r->result.curve[3];
	ref.up[2] = 1.0; /* the floor, once seen, places the target (adjust_place) */
	ref.pitch_deg = r->result.pitch_deg, ref.pitch_sigma_deg = r->result.pitch_sigma_deg;
	ra_adjust_opts_default(&o);
	o.tolerance_deg = r->cfg.daemon.tolerance_deg, o.k_sigma = r->cfg.daemon.k_sigma;
	o.azimuth_step_rad = r->core.reg.o.azimuth_step_rad;
	if (ra_adjust_init(&r->adj, &ref, &o)) {
		r->rstate = RA_ROUTINE_FAILED;
		say_err(r, "adjustment not started: the stored RCS curve cannot read the pitch");
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	}
	ra_reg_set_init(&r->core.reg, r->result.calib);
	r->core.reg.on_pair = adjust_pair;
	r->core.reg.pair_ctx = r;
	memset(&r->adj_read, 0, sizeof r->adj_read);
	r->adj_read.pitch_deg = r->adj_read.yaw_change_deg = NAN;
	r->adj_range_m = 4.0, r->adj_height_m = NAN;
	enter(r, RA_STATE_ADJUSTING);
	say(r, "adjustment started: pitch %+.2f deg at the check; place the target %.0f m straight ahead", ref.pitch_deg,
	    r->adj_range_m);
	return 0;
}

/* Where the target goes, once the LiDAR has seen the floor. */
static void adjust_place(struct ra_routine *r)
{
	const struct ra_ground_obs *f = ra_core_floor(&r->core);
	if (!f || isfinite(r->adj_height_m))
		return;
	struct ra_adjust_ref ref = r->adj.ref;
	for (int k = 0; k < 3; k++)
		ref.up[k] = f->n[k];
	ref.lidar_height_m = f->height;
	double h;
	if (ra_adjust_place(&ref, &r->adj.o, r->adj_range_m, &h) == 0) {
		r->adj_height_m = h;
		say(r, "adjustment: the target %.1f m straight ahead of the radar, the reflector %.2f m above the floor",
		    r->adj_range_m, h);
	}
}

static void adjust_tick(struct ra_routine *r)
{
	adjust_place(r);
	struct ra_adjust_reading *a = &r->adj_read;
	ra_adjust_read(&r->adj, r->t_data, a);
	r->progress = a->status == RA_ADJUST_DONE	   ? 100
		      : a->status == RA_ADJUST_IN_TOLERANCE ? (uint8_t)(50 + 49 * fmin(1.0, a->held_s / r->adj.o.hold_s))
							    : 0;
	if (a->status == RA_ADJUST_DONE) {
		r->rstate = RA_ROUTINE_COMPLETED;
		r->detail = RA_DETAIL_NONE;
		enter(r, r->have_result ? RA_STATE_DONE : RA_STATE_IDLE);
		say(r, "adjusted: pitch %+.2f +- %.2f deg, yaw change %+.2f deg; confirm with the workshop routine",
		    a->pitch_deg, a->pitch_sigma_deg, a->yaw_change_deg);
	} else if (r->t_data - r->t_state > r->cfg.daemon.collect_timeout_s) {
		r->rstate = RA_ROUTINE_FAILED;
		r->detail = RA_DETAIL_NONE;
		enter(r, r->have_result ? RA_STATE_DONE : RA_STATE_IDLE);
		say_err(r, "the adjustment did not reach the tolerance within %.0f s", r->cfg.daemon.collect_timeout_s);
	}
}

int ra_routine_start(struct ra_routine *r, uint8_t mode, double mono_now)
{
	if (mode != RA_ROUTINE_WORKSHOP && mode != RA_ROUTINE_DRIVE_ONLY && mode != RA_ROUTINE_SELFTEST &&
	    mode != RA_ROUTINE_ADJUST)
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	if (ra_routine_running(r))
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	if (mode == RA_ROUTINE_DRIVE_ONLY && !(r->have_result && r->result.mode == RA_ROUTINE_WORKSHOP))
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT; /* no calibration to drive with */
	if (mode == RA_ROUTINE_ADJUST && !(r->have_result && r->result.mode == RA_ROUTINE_WORKSHOP && r->result.has_curve)) {
		say(r, "adjustment not started: it needs a workshop check's calibration and RCS curve");
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	}
	if (mode != RA_ROUTINE_SELFTEST &&
	    !(ra_routine_radar_ok(r, mono_now) && ra_routine_lidar_ok(r, mono_now)) && !r->replay)
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT; /* a sensor is missing */
	int rc = mode == RA_ROUTINE_SELFTEST ? 0 : supersede(r);
	if (rc)
		return rc;
	r->mode = mode;
	r->rstate = RA_ROUTINE_RUNNING;
	r->started_utc = (int64_t)time(NULL);
	r->stop_why = RA_CHECK_OK;
	r->stop_msg[0] = 0;
	r->detail = RA_DETAIL_NONE;
	r->progress = 0;
	atomic_store(&r->cancel, false);
	ra_check_result_free(&r->chk);
	if (mode == RA_ROUTINE_SELFTEST) {
		r->t_state = mono_now; /* the self-test waits on the clock, not the data */
		say(r, "self-test started");
		return 0;
	}
	ra_core_reset(&r->core);
	r->have_guide = false;
	/* the adjustment's registrar pairs for ever; the others seal by the rule */
	r->core.collect_rule = mode != RA_ROUTINE_ADJUST;
	if (mode == RA_ROUTINE_ADJUST)
		return adjust_begin(r);
	if (mode == RA_ROUTINE_WORKSHOP) {
		enter(r, RA_STATE_COLLECTING);
		say(r, "workshop routine started: place the target in front of the vehicle");
	} else {
		memset(&r->chk, 0, sizeof r->chk);
		memcpy(r->chk.calib, r->result.calib, sizeof r->chk.calib);
		memcpy(r->chk.cov6, r->result.cov6, sizeof r->chk.cov6);
		r->chk.man_rc = -1;
		r->chk.n = r->result.n_poses;
		ra_core_seal(&r->core); /* no registration: the ground only */
		enter(r, RA_STATE_DRIVING);
		drive_begin(r, r->t_data);
		say(r, "drive-only routine started with the stored calibration: drive straight on level road for %.0f s",
		    r->cfg.daemon.drive_s);
	}
	return 0;
}

void ra_routine_cancel(struct ra_routine *r)
{
	atomic_store(&r->cancel, true);
}

int ra_routine_stop(struct ra_routine *r)
{
	if (!ra_routine_running(r))
		return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
	ra_routine_cancel(r); /* the join below waits one bootstrap run at most */
	solve_wait(r);
	r->rstate = RA_ROUTINE_ABORTED;
	r->detail = RA_DETAIL_STOPPED;
	r->stop_why = RA_CHECK_CANCELED;
	snprintf(r->stop_msg, sizeof r->stop_msg, "%s", ra_detail_text(RA_DETAIL_STOPPED));
	r->progress = 0;
	if (r->state != RA_STATE_FAULT)
		enter(r, r->have_result ? RA_STATE_DONE : RA_STATE_IDLE);
	say(r, "the routine was stopped");
	return 0;
}

/* After a clear, the monitors whose condition is known now report again at
 * once (ISO 14229-1: testFailed re-evaluated), so a DTC whose fault still
 * holds is back before the tester reads the DTCs: "not calibrated" from the
 * stored result, "misaligned" from a current one, the sensors once their
 * timeout has run. "Target not seen" is known only from a workshop run and
 * stays "not completed since the clear". */
static void reevaluate(struct ra_routine *r, int one, double now)
{
	bool mine[RA_DTC_COUNT];
	for (int k = 0; k < RA_DTC_COUNT; k++)
		mine[k] = one < 0 || k == one;
	if (mine[RA_DTC_NOT_CALIBRATED])
		dtc(r, RA_DTC_NOT_CALIBRATED, !r->have_result);
	if (mine[RA_DTC_MISALIGNED] && ra_routine_validity(r) == RA_RESULT_CURRENT &&
	    r->result.verdict != RA_VERDICT_INCONCLUSIVE)
		dtc(r, RA_DTC_MISALIGNED, r->result.verdict == RA_VERDICT_FAIL);
	if (!r->replay && now - r->mono_start >= r->cfg.daemon.sensor_timeout_s) {
		if (mine[RA_DTC_RADAR_MISSING])
			dtc(r, RA_DTC_RADAR_MISSING, !ra_routine_radar_ok(r, now));
		if (mine[RA_DTC_LIDAR_MISSING])
			dtc(r, RA_DTC_LIDAR_MISSING, !ra_routine_lidar_ok(r, now));
	}
}

int ra_routine_clear_dtcs(struct ra_routine *r, uint32_t group, double mono_now)
{
	int one = -1;
	if (group != RA_DTC_GROUP_ALL && (one = ra_dtc_find(group)) < 0)
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	uint8_t before[RA_DTC_COUNT];
	memcpy(before, r->dtc, sizeof before);
	bool dirty = r->dtc_dirty;
	for (int k = 0; k < RA_DTC_COUNT; k++)
		if (one < 0 || k == one)
			ra_dtc_clear(&r->dtc[k]);
	reevaluate(r, one, mono_now);
	char err[400];
	if (ra_store_write_dtc(r->state_dir, r->dtc, RA_DTC_COUNT, err, sizeof err)) {
		/* refused means not done: the DTCs stay as they were, in memory
		 * too (a clear the tester was told failed must not show) */
		memcpy(r->dtc, before, sizeof before);
		r->dtc_dirty = dirty;
		say_err(r, "cannot store the cleared DTCs, so none are cleared: %s", err);
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	}
	dtc_stored(r);
	unsigned again = ra_dtc_count_matching(r->dtc, RA_DTC_TF);
	say(r, "DTCs cleared (%s); %u set again at once (their condition still holds)",
	    one < 0 ? "all" : ra_dtc_name((enum ra_dtc)one), again);
	return 0;
}

/* Why too few poses were registered, from the registrar's counts. */
static enum ra_detail why_few(const struct ra_routine *r)
{
	const struct ra_reg_stats *s = &r->core.reg.stats;
	uint64_t crowd = s->rejects[RA_PAIR_TWO_IN_GATE], quiet = s->rejects[RA_PAIR_NONE_IN_GATE] + s->rejects[RA_PAIR_WEAK];
	uint64_t spread = 0;
	for (size_t i = 0; i < r->core.reg.n_groups; i++)
		spread += r->core.groups[i].status == RA_GROUP_SPREAD;
	if (s->fixes_found && (crowd > quiet || spread > s->accepted))
		return RA_DETAIL_INTERFERING_OBJECT;
	if (s->fixes_found && quiet > s->pairs)
		return RA_DETAIL_TARGET_ENERGY_LOW;
	return RA_DETAIL_TOO_FEW_POSES;
}

/* Too few poses while the LiDAR found the target and the radar reported
 * detections, none of them where calibration.initial puts the target: the
 * rough calibration may be far off (a corner radar's θz). Live, the
 * session cannot be registered again from other starts (radalign check on
 * a recording of it can: reg_starts.h), so the reason says it. */
static void far_off_hint(const struct ra_routine *r, char *msg, size_t len)
{
	const struct ra_reg_stats *s = &r->core.reg.stats;
	uint64_t none = s->rejects[RA_PAIR_NONE_IN_GATE];
	size_t used = strlen(msg);
	if (!s->fixes_found || !r->core.radar.stats.detections || none <= s->pairs || used + 1 >= len)
		return;
	snprintf(msg + used, len - used, " The radar reported detections, but in %llu cycles paired with a LiDAR fix "
		 "none within registration.gate_m of where calibration.initial puts the target (%llu paired): the target "
		 "may be too weak for the radar, or the rough calibration far off (a corner radar's theta_z?); radalign "
		 "check on a recording of the session tries theta_z every 45 deg.", (unsigned long long)none,
		 (unsigned long long)s->pairs);
}

/* Both calibration steps and the bootstrap: reads the sealed registrar's
 * correspondences and writes r->chk and r->solve_*, nothing else, so it can
 * run on the solver thread while the event loop goes on serving the tester
 * and the bus and feeding the core the drive (after the seal the core
 * touches only its ground, its counters and the target finder's memory). */
static void solve_compute(struct ra_routine *r)
{
	struct ra_check_opts co;
	ra_check_opts_default(&co);
	co.bootstrap = r->cfg.daemon.bootstrap;
	co.min_poses = r->cfg.daemon.min_poses;
	co.tolerance_deg = r->cfg.daemon.tolerance_deg;
	co.k_sigma = r->cfg.daemon.k_sigma;
	co.cancel = &r->cancel;
	r->solve_rc = ra_check_calibrate(&r->core, &r->cfg, &co, &r->chk, &r->solve_why, r->solve_err,
					 sizeof r->solve_err);
}

static void *solver_thread(void *arg)
{
	struct ra_routine *r = arg;
	solve_compute(r);
	atomic_store(&r->solve_state, RA_SOLVE_DONE);
	return NULL;
}

static void solve_apply(struct ra_routine *r)
{
	r->solve_state = RA_SOLVE_IDLE;
	if (r->solve_why == RA_CHECK_CANCELED)
		return; /* a stop is on its way: it decides the state */
	dtc(r, RA_DTC_TARGET_NOT_SEEN, r->core.reg.n_out == 0);
	if (r->solve_rc) {
		bool few = r->solve_why == RA_CHECK_TOO_FEW_POSES;
		if (few)
			far_off_hint(r, r->solve_err, sizeof r->solve_err);
		enum ra_detail d = few ? why_few(r)
				       : r->solve_why == RA_CHECK_NOT_IDENTIFIABLE ? RA_DETAIL_NOT_IDENTIFIABLE
										     : RA_DETAIL_NOT_CONVERGED;
		fail(r, d, r->solve_err);
		r->stop_why = r->solve_why; /* the job's own reason, as radalign check reports it */
		return;
	}
	enter(r, RA_STATE_DRIVING);
	drive_begin(r, ra_core_collect_end(&r->core)); /* radalign check's drive */
	r->progress = 50;
	say(r, "calibrated from %zu target poses; now drive straight on level road for %.0f s", r->chk.n,
	    r->cfg.daemon.drive_s);
}

/* Live: on the solver thread, checked at each tick. Replay: at once, so
 * the data's clock decides as it does at any pace. */
static void solve(struct ra_routine *r)
{
	if (atomic_load(&r->cancel) && r->solve_state == RA_SOLVE_IDLE)
		return; /* canceled: not again, the stop follows */
	if (r->replay) {
		solve_compute(r);
		solve_apply(r);
		return;
	}
	if (r->solve_state == RA_SOLVE_IDLE) {
		atomic_store(&r->solve_state, RA_SOLVE_RUNNING);
		if (pthread_create(&r->solver, NULL, solver_thread, r)) {
			solve_compute(r); /* no thread: block the loop rather than fail */
			solve_apply(r);
		}
		return;
	}
	if (atomic_load(&r->solve_state) == RA_SOLVE_DONE) {
		pthread_join(r->solver, NULL);
		solve_apply(r);
	}
}

/* A stop or shutdown while the solver runs waits for it: one bootstrap run
 * at most once canceled (ra_routine_cancel). */
static void solve_wait(struct ra_routine *r)
{
	if (r->solve_state != RA_SOLVE_IDLE) {
		pthread_join(r->solver, NULL);
		r->solve_state = RA_SOLVE_IDLE;
	}
}

/* finish(): the new result could not be written. It is not adopted: what
 * the status frame, the GPIO, the DIDs and the DTCs act on stays what is
 * stored (the old result, previous since the start, or none), as after a
 * restart; the routine fails with "storage error", and its verdict and
 * angles are said in the log and the status line only. */
static void unstored(struct ra_routine *r, struct ra_stored_result old, const char *why)
{
	const struct ra_stored_result *s = &r->result;
	snprintf(r->unstored, sizeof r->unstored, "%s, pitch %+.2f, roll %+.2f deg, not stored", ra_verdict_name(s->verdict),
		 s->pitch_deg, s->roll_deg);
	say_err(r, "the result could not be stored: %s; the routine's %s (the stored result is kept)", why, r->unstored);
	r->result = old;
	r->rstate = RA_ROUTINE_FAILED;
	r->detail = RA_DETAIL_STORAGE;
	r->progress = 0;
	r->stop_why = RA_CHECK_OK; /* the report still has the verdict the job found */
	enter(r, r->have_result ? RA_STATE_DONE : RA_STATE_IDLE);
	persist_dtc(r);
}

static void finish(struct ra_routine *r)
{
	struct ra_check_opts co;
	drive_opts(r, &co);
	enum ra_check_fail why;
	char err[600];
	if (ra_check_ground(&r->core, &co, &r->chk, &why, err, sizeof err)) {
		fail(r, RA_DETAIL_NO_GROUND, err);
		r->stop_why = why;
		return;
	}
	r->stop_why = RA_CHECK_OK;
	const struct ra_verdict *v = &r->chk.verdict;
	struct ra_stored_result *s = &r->result, old = r->result;
	bool kept = r->mode == RA_ROUTINE_DRIVE_ONLY;
	unsigned poses = kept ? s->n_poses : (unsigned)r->chk.n;
	bool had_curve = s->has_curve;
	double curve[4];
	memcpy(curve, s->curve, sizeof curve);
	memset(s, 0, sizeof *s);
	/* the yaw of this drive (a drive-only run measures it too) */
	const struct ra_yaw_result *yw = &r->chk.yaw;
	/* a yaw is stored when either path can run: a layout without a radial
	 * velocity still has the LiDAR's (the report's yaw says which judged) */
	s->has_yaw = yw->layout_has_velocity || yw->lidar_on;
	s->yaw_measured = yw->measured;
	s->yaw_status = !s->has_yaw ? RA_VERDICT_PASS : yw->measured ? yw->status : RA_VERDICT_INCONCLUSIVE;
	s->yaw_deg = yw->measured ? yw->yaw_deg : 0; /* 0 when not measured, as result.json reads back */
	s->yaw_sigma_deg = yw->measured ? yw->sigma_deg : 0;
	/* the curve the workshop's step 2 fitted; a drive-only run keeps it */
	if (kept) {
		s->has_curve = had_curve;
		memcpy(s->curve, curve, sizeof curve);
	} else {
		/* the terms only when the data kept them (their fitted values are
		 * 0 otherwise: the paper's curve, and its file as before) */
		s->has_curve = isfinite(r->chk.s2.curve[0]) && r->chk.s2.curve[1] < 0;
		s->curve[0] = r->chk.s2.curve[0], s->curve[1] = r->chk.s2.curve[1];
		s->curve[2] = r->chk.rcs_azimuth ? r->chk.s2.curve[2] : 0.0;
		s->curve[3] = r->chk.rcs_psi4 ? r->chk.s2.curve[3] : 0.0;
	}
	s->mode = r->mode;
	s->verdict = v->status;
	s->pitch_deg = v->pitch_deg, s->roll_deg = v->roll_deg;
	s->pitch_sigma_deg = v->pitch_sigma_deg, s->roll_sigma_deg = v->roll_sigma_deg;
	s->tolerance_deg = v->tolerance_deg;
	memcpy(s->calib, r->chk.calib, sizeof s->calib);
	memcpy(s->cov6, r->chk.cov6, sizeof s->cov6);
	s->n_poses = poses;
	s->n_ground = r->chk.ground.used;
	s->time = (int64_t)r->t_data;
	snprintf(s->correction, sizeof s->correction, "%s", v->correction);
	double worst = fmax(fabs(v->pitch_deg), fabs(v->roll_deg));
	s->detail = worst > r->cfg.daemon.max_correction_deg ? RA_DETAIL_CORRECTION_TOO_LARGE : RA_DETAIL_NONE;
	s->validity = RA_RESULT_CURRENT;
	/* the drive-only routine keeps the workshop calibration for the next drive */
	if (kept)
		s->mode = RA_ROUTINE_WORKSHOP;
	char err2[400];
	if (ra_store_write_result(r->state_dir, s, err2, sizeof err2)) {
		unstored(r, old, err2);
		return;
	}
	r->unstored[0] = 0;
	r->have_result = true;
	r->rstate = RA_ROUTINE_COMPLETED;
	r->detail = s->detail;
	r->progress = 100;
	dtc(r, RA_DTC_NOT_CALIBRATED, false);
	if (s->verdict != RA_VERDICT_INCONCLUSIVE)
		dtc(r, RA_DTC_MISALIGNED, s->verdict == RA_VERDICT_FAIL);
	enter(r, RA_STATE_DONE);
	persist_dtc(r);
	say(r, "%s: radar pitch %+.2f +- %.2f deg, roll %+.2f +- %.2f deg (tolerance +-%.1f deg); %s",
	    ra_verdict_name(v->status), v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg,
	    v->tolerance_deg, v->status == RA_VERDICT_INCONCLUSIVE ? v->advice : v->correction);
	const struct ra_yaw_result *y = &r->chk.yaw;
	if (y->measured)
		say(r, "yaw %s: %+.2f +- %.2f deg against the thrust line (tolerance +-%.1f deg); %s",
		    ra_verdict_name(y->status), y->yaw_deg, y->sigma_deg, y->tolerance_deg, y->correction);
	else
		say(r, "yaw %s: %s", y->status == RA_VERDICT_NONE ? "not measured" : "INCONCLUSIVE", y->reason);
}

static void end_collecting(struct ra_routine *r)
{
	if (r->core.reg.n_out >= r->cfg.daemon.min_poses) {
		enter(r, RA_STATE_SOLVING);
		r->progress = 50;
		return;
	}
	dtc(r, RA_DTC_TARGET_NOT_SEEN, r->core.reg.n_out == 0);
	/* the job's own refusal, at once (too few poses): the inputs before the
	 * target, a wrong layout or no LiDAR data said as such, in radalign
	 * check's words, and the report's fields as its */
	struct ra_check_opts co;
	ra_check_opts_default(&co);
	co.min_poses = r->cfg.daemon.min_poses;
	enum ra_check_fail job = RA_CHECK_TOO_FEW_POSES;
	char why[1024];
	ra_check_calibrate(&r->core, &r->cfg, &co, &r->chk, &job, why, sizeof why);
	if (job == RA_CHECK_BAD_INPUT) {
		fail(r, r->core.stats.radar_cycles ? RA_DETAIL_LIDAR_MISSING : RA_DETAIL_RADAR_MISSING, why);
	} else {
		far_off_hint(r, why, sizeof why);
		fail(r, why_few(r), why);
	}
	r->stop_why = job;
}

static void sensors(struct ra_routine *r, double now)
{
	if (r->replay || now - r->mono_start < r->cfg.daemon.sensor_timeout_s)
		return;
	bool radar = ra_routine_radar_ok(r, now), lidar = ra_routine_lidar_ok(r, now);
	dtc(r, RA_DTC_RADAR_MISSING, !radar);
	dtc(r, RA_DTC_LIDAR_MISSING, !lidar);
	if (r->dtc_dirty)
		persist_dtc(r);
	if (!radar || !lidar) {
		if (r->state != RA_STATE_FAULT)
			say(r, "%s", !radar ? "no radar frames: check the CAN bus and daemon.can_interface"
					    : "no LiDAR packets: check the Ethernet link and daemon.lidar_port");
		if (ra_routine_running(r) && r->mode != RA_ROUTINE_SELFTEST) {
			char why[300];
			snprintf(why, sizeof why,
				 "a sensor stopped streaming (radar: %lu frames, %lu cycles, the last %.1f s ago; LiDAR: %lu "
				 "packets, the last %.1f s ago; %lu revolutions searched, the slowest %.0f ms)",
				 r->radar_frames, r->radar_cycles, now - r->mono_radar, r->lidar_packets, now - r->mono_lidar,
				 r->core.stats.revolutions, r->core.stats.find_ms_max);
			fail(r, !radar ? RA_DETAIL_RADAR_MISSING : RA_DETAIL_LIDAR_MISSING, why);
		}
		else if (!ra_routine_running(r))
			r->state = RA_STATE_FAULT;
	} else if (r->state == RA_STATE_FAULT) {
		r->state = r->have_result ? RA_STATE_DONE : RA_STATE_IDLE;
		say(r, "both sensors stream again");
	}
}

static void self_test(struct ra_routine *r, double now)
{
	bool radar = ra_routine_radar_ok(r, now), lidar = ra_routine_lidar_ok(r, now);
	if (!(radar && lidar) && now - r->t_state < r->cfg.daemon.sensor_timeout_s)
		return; /* give both sensors their timeout */
	dtc(r, RA_DTC_RADAR_MISSING, !radar);
	dtc(r, RA_DTC_LIDAR_MISSING, !lidar);
	dtc(r, RA_DTC_NOT_CALIBRATED, !r->have_result);
	r->progress = 100;
	if (!radar || !lidar) {
		r->rstate = RA_ROUTINE_FAILED;
		r->detail = !radar ? RA_DETAIL_RADAR_MISSING : RA_DETAIL_LIDAR_MISSING;
		say(r, "self-test: %s", ra_detail_text((enum ra_detail)r->detail));
	} else {
		r->rstate = RA_ROUTINE_COMPLETED;
		r->detail = RA_DETAIL_NONE;
		enum ra_verdict_status v = ra_routine_verdict(r);
		bool prev = ra_routine_validity(r) == RA_RESULT_PREVIOUS;
		say(r, "self-test: both sensors stream; %s%s%s%s", v == RA_VERDICT_NONE ? "not calibrated" : prev ? "previous result " : "stored result ",
		    v == RA_VERDICT_NONE ? "" : ra_verdict_name(v), v == RA_VERDICT_FAIL ? " (misaligned)" : "",
		    prev ? ", re-check interrupted: run the routine again" : "");
	}
	persist_dtc(r);
}

void ra_routine_tick(struct ra_routine *r, double now)
{
	sensors(r, now);
	if (!ra_routine_running(r))
		return;
	const struct ra_daemon_config *d = &r->cfg.daemon;
	if (r->mode == RA_ROUTINE_SELFTEST) {
		self_test(r, now);
		return;
	}
	switch (r->state) {
	case RA_STATE_COLLECTING: { /* its end: ra_routine_lidar, when the core seals */
		size_t n = r->core.reg.n_out;
		r->progress = (uint8_t)(n >= d->min_poses ? 45 : 45 * n / d->min_poses);
		break;
	}
	case RA_STATE_SOLVING:
		solve(r);
		break;
	case RA_STATE_ADJUSTING:
		adjust_tick(r);
		break;
	case RA_STATE_DRIVING: {
		double f = r->drive.found ? (r->t_data - r->drive.from) / d->drive_s : 0;
		unsigned base = r->mode == RA_ROUTINE_WORKSHOP ? 50 : 0, span = 100 - base;
		r->progress = (uint8_t)(base + span * fmin(f, 0.99));
		/* the drive found and its span in, or none in the wait: the job
		 * finds on these revolutions radalign check's window */
		if (ra_check_drive_over(&r->core, &r->drive, &r->drive_next))
			finish(r);
		break;
	}
	default:
		break;
	}
}

void ra_routine_end_of_data(struct ra_routine *r, double now)
{
	ra_core_finish(&r->core);
	if (!ra_routine_running(r))
		return;
	if (r->state == RA_STATE_COLLECTING)
		end_collecting(r);
	if (r->state == RA_STATE_SOLVING)
		solve(r); /* replay: at once */
	if (r->state == RA_STATE_DRIVING)
		finish(r);
	if (r->state == RA_STATE_ADJUSTING) {
		adjust_tick(r);
		if (ra_routine_running(r)) {
			r->rstate = RA_ROUTINE_FAILED;
			enter(r, r->have_result ? RA_STATE_DONE : RA_STATE_IDLE);
			say_err(r, "the data ended before the adjustment reached the tolerance");
		}
	}
	if (ra_routine_running(r) && r->mode == RA_ROUTINE_SELFTEST) {
		r->t_state = now - 1e9; /* no more data will come: decide now */
		self_test(r, now);
	}
}

void ra_routine_uds_status(const struct ra_routine *r, double now, struct ra_uds_status *st)
{
	memset(st, 0, sizeof *st);
	st->daemon_state = (uint8_t)r->state;
	st->routine_state = r->rstate;
	st->routine_mode = r->mode;
	st->progress_pct = r->progress;
	st->detail = r->detail;
	st->have_result = r->have_result;
	st->verdict = ra_routine_verdict(r);
	st->validity = ra_routine_validity(r);
	st->pitch_deg = r->have_result ? r->result.pitch_deg : NAN;
	st->roll_deg = r->have_result ? r->result.roll_deg : NAN;
	st->pitch_sigma_deg = r->have_result ? r->result.pitch_sigma_deg : NAN;
	st->roll_sigma_deg = r->have_result ? r->result.roll_sigma_deg : NAN;
	for (int k = 0; k < 6; k++)
		st->calib[k] = r->have_result ? r->result.calib[k] : NAN;
	st->n_poses = (uint16_t)(r->have_result ? (r->result.n_poses > 65535 ? 65535 : r->result.n_poses) : 0);
	st->n_ground = (uint16_t)(r->have_result ? (r->result.n_ground > 65535 ? 65535 : r->result.n_ground) : 0);
	st->result_time = r->have_result ? (uint32_t)r->result.time : 0;
	st->radar_ok = ra_routine_radar_ok(r, now);
	st->lidar_ok = ra_routine_lidar_ok(r, now);
	memcpy(st->dtc_status, r->dtc, sizeof st->dtc_status);
	guide_status(r, &st->guide);
	st->has_yaw = r->have_result && r->result.has_yaw;
	st->yaw_status = r->result.yaw_status;
	st->yaw_deg = st->has_yaw && r->result.yaw_measured ? r->result.yaw_deg : NAN;
	st->yaw_sigma_deg = st->has_yaw && r->result.yaw_measured ? r->result.yaw_sigma_deg : NAN;
	struct ra_uds_adjust *a = &st->adjust;
	memset(a, 0, sizeof *a);
	a->valid = r->state == RA_STATE_ADJUSTING || (r->mode == RA_ROUTINE_ADJUST && r->rstate == RA_ROUTINE_COMPLETED);
	if (a->valid) {
		const struct ra_adjust_reading *q = &r->adj_read;
		a->status = (uint8_t)q->status, a->pairs = q->pairs;
		a->pitch_deg = q->pitch_deg, a->pitch_sigma_deg = q->pitch_sigma_deg;
		a->yaw_change_deg = q->yaw_change_deg, a->yaw_sigma_deg = q->yaw_sigma_deg;
		a->elevation_deg = q->elevation_deg, a->held_s = q->held_s;
		a->range_m = r->adj_range_m, a->height_m = r->adj_height_m;
		a->vertical_turns = q->vertical_turns, a->horizontal_turns = q->horizontal_turns;
	}
}

void ra_routine_describe(const struct ra_routine *r, char *buf, size_t len)
{
	switch (r->state) {
	case RA_STATE_COLLECTING:
		snprintf(buf, len, "collecting target poses: %zu registered, %u needed (%u%%)", r->core.reg.n_out,
			 r->cfg.daemon.min_poses, r->progress);
		break;
	case RA_STATE_DRIVING:
		if (r->drive.found)
			snprintf(buf, len, "driving: %.0f of %.0f s (%u%%)", fmax(0, r->t_data - r->drive.from),
				 r->cfg.daemon.drive_s, r->progress);
		else
			snprintf(buf, len, "waiting for the drive: %.0f of %.0f s (%u%%)", fmax(0, r->t_data - r->drive_from),
				 r->cfg.daemon.drive_wait_s, r->progress);
		break;
	case RA_STATE_DONE:
	case RA_STATE_IDLE: {
		/* the detail, and a verdict that could not be stored, after what is stored */
		char tail[300];
		bool lost = r->detail == RA_DETAIL_STORAGE && r->unstored[0];
		snprintf(tail, sizeof tail, "%s%s%s%s", r->detail ? "; " : "", r->detail ? ra_detail_text((enum ra_detail)r->detail) : "",
			 lost ? ": " : "", lost ? r->unstored : "");
		if (r->have_result)
			snprintf(buf, len, "%s: %s%s, pitch %+.2f, roll %+.2f deg%s", ra_daemon_state_name(r->state),
				 r->result.validity == RA_RESULT_PREVIOUS ? "previous result, re-check interrupted: " : "",
				 ra_verdict_name(r->result.verdict), r->result.pitch_deg, r->result.roll_deg, tail);
		else
			snprintf(buf, len, "%s: not calibrated%s", ra_daemon_state_name(r->state), tail);
		break;
	}
	default:
		snprintf(buf, len, "%s%s%s", ra_daemon_state_name(r->state), r->detail ? ": " : "",
			 r->detail ? ra_detail_text((enum ra_detail)r->detail) : "");
	}
}

void ra_routine_report(const struct ra_routine *r, struct ra_check_result *out, struct ra_check_outcome *o)
{
	*out = r->chk;
	if (!out->core) { /* stopped before the calibration: what the core registered */
		out->core = &r->core;
		out->corr = r->core.corr;
		out->n = r->core.reg.n_out;
	}
	memset(o, 0, sizeof *o);
	o->stopped = r->stop_why;
	snprintf(o->message, sizeof o->message, "%.500s", r->stop_why != RA_CHECK_OK ? r->stop_msg : "");
	struct ra_check_opts co;
	drive_opts(r, &co);
	if (r->mode == RA_ROUTINE_WORKSHOP)
		co.drive_after = NAN; /* after the poses (ra_core_collect_end), as radalign check looks */
	ra_check_seen(&r->core, &co, &o->seen);
	out->outcome = o;
}

enum ra_check_fail ra_routine_fail_why(const struct ra_routine *r)
{
	switch (r->detail) {
	case RA_DETAIL_RADAR_MISSING:
	case RA_DETAIL_LIDAR_MISSING: return RA_CHECK_BAD_INPUT;
	case RA_DETAIL_NOT_CONVERGED: return RA_CHECK_NOT_CONVERGED;
	case RA_DETAIL_NOT_IDENTIFIABLE: return RA_CHECK_NOT_IDENTIFIABLE;
	case RA_DETAIL_NO_GROUND: return RA_CHECK_NO_GROUND;
	case RA_DETAIL_STOPPED: return RA_CHECK_CANCELED;
	default: return RA_CHECK_TOO_FEW_POSES; /* too few poses, energy low, an interfering object */
	}
}
