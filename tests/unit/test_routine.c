/* SPDX-License-Identifier: Apache-2.0 */
/* The alignment routine as the live daemon runs it (not replay): the
 * recorded session fed item by item with the monotonic clock following the
 * data, so the sensor timeouts, the solver thread and the states are the
 * live ones; then a radar that goes silent, a stop while solving, the
 * UDS refusals, the DTCs and the stored result. */
#include "harness.h"
#include "radalign/adjust.h"
#include "radalign/can_drivers.h"
#include "radalign/lidar_source.h"
#include "daemon/routine.h"
#include "sim/sim.h"
#include "diag/status_led.h"
#include "util/clock.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define DIR_ T_TMP "routine"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RA_TEST_SLOW 1
#else
#define RA_TEST_SLOW 0
#endif

static const char scen[] =
	"{\"seed\": 5, \"session\": {\"heights\": 5, \"positions_per_height\": 2, \"height_min_m\": 0.3,"
	" \"height_max_m\": 1.4, \"rest_s\": 1.5, \"move_s\": 0.7}, \"drive\": {\"duration_s\": 10}}";

static double last_mono;

struct feed {
	struct ra_can_source can;
	struct ra_lidar_source lidar;
	struct ra_can_frame f;
	struct ra_lidar_packet p;
	bool hf, hp, ef, ep;
	double t0;
};

static void feed_open(struct feed *d)
{
	char err[256];
	memset(d, 0, sizeof *d);
	struct ra_candump_opts co = {0};
	struct ra_pcap_opts po = {0};
	CHECK(ra_candump_open(&d->can, DIR_ "/radar.log", &co) == 0, "candump");
	CHECK(ra_pcap_open(&d->lidar, DIR_ "/lidar.pcap", &po, err, sizeof err) == 0, "pcap: %s", err);
	d->t0 = -1;
}

static void feed_close(struct feed *d)
{
	d->can.ops->close(&d->can);
	d->lidar.ops->close(&d->lidar);
}

/* The next item in time order into the routine; the "monotonic" clock is the
 * data's time since the start plus 1000 s. silent_radar drops radar frames.
 * Ticks every 0.1 s of data. Returns false at the end. */
static bool step(struct feed *d, struct ra_routine *r, bool silent_radar, double *next_tick)
{
	if (!d->hf && !d->ef)
		d->ef = d->can.ops->read(&d->can, &d->f) != 0, d->hf = !d->ef;
	if (!d->hp && !d->ep)
		d->ep = d->lidar.ops->read(&d->lidar, &d->p) != 0, d->hp = !d->ep;
	if (!d->hf && !d->hp)
		return false;
	bool radar = d->hf && (!d->hp || d->f.t_ns <= d->p.t_ns);
	double t = (radar ? d->f.t_ns : d->p.t_ns) / 1e9;
	if (d->t0 < 0)
		d->t0 = t;
	double mono = 1000 + t - d->t0;
	last_mono = mono;
	if (radar) {
		if (!silent_radar)
			ra_routine_can(r, &d->f, mono);
		d->hf = false;
	} else {
		ra_routine_lidar(r, &d->p, mono);
		d->hp = false;
	}
	if (mono >= *next_tick) {
		*next_tick = mono + 0.1;
		ra_routine_tick(r, mono);
	}
	return true;
}

static void config(struct ra_config *cfg, const char *state)
{
	char err[400];
	ra_config_default(cfg);
	CHECK(ra_config_read_file("systemd/radalign.json", cfg, err, sizeof err) == 0, "config: %s", err);
	cfg->daemon.drive_s = 5;
	cfg->daemon.collect_idle_s = 3;
	cfg->daemon.bootstrap = 30;
	snprintf(cfg->daemon.state_dir, sizeof cfg->daemon.state_dir, "%s", state);
}

/* A stored PASS and a re-check that never completes (stopped, then the
 * daemon killed): the GPIO never shows the old PASS, neither while the
 * routine runs nor after; restarted, the result loads as previous. */
static void previous_pass(const struct ra_config *cfg)
{
	static struct ra_routine r;
	char err[512], dir[] = DIR_ "/pass";
	mkdir(dir, 0777);
	struct ra_stored_result res;
	CHECK(ra_store_read_result(DIR_ "/state", &res, err, sizeof err) == 0, "a stored result to copy: %s", err);
	res.verdict = RA_VERDICT_PASS;
	res.validity = RA_RESULT_CURRENT;
	CHECK(ra_store_write_result(dir, &res, err, sizeof err) == 0, "PASS written: %s", err);
	CHECK(ra_routine_init(&r, cfg, dir, 1000, err, sizeof err) == 0, "init: %s", err);
	r.replay = true; /* no sensors here: let the start through */
	CHECK(ra_status_led_value(r.state, ra_routine_current_verdict(&r), 1000, 1) == 1, "a current PASS lights the line");
	CHECK(ra_routine_start(&r, RA_ROUTINE_WORKSHOP, 1000) == 0, "workshop start over the PASS");
	for (double t = 1000; t < 1002; t += 0.1)
		CHECK(ra_status_led_value(r.state, ra_routine_current_verdict(&r), t, 1) ==
			      (((long)((t - 1000) * 2 + 1e-9)) & 1 ? 0 : 1),
		      "collecting: the line blinks");
	CHECK(ra_routine_stop(&r) == 0 && r.state == RA_STATE_DONE, "stopped");
	CHECK(ra_status_led_value(r.state, ra_routine_current_verdict(&r), 1003, 1) == 0,
	      "stopped re-check: the line is off, not PASS");
	struct ra_uds_status st;
	ra_routine_uds_status(&r, 1003, &st);
	uint8_t rec[RA_UDS_ROUTINE_RECORD_LEN];
	ra_uds_routine_record(&st, rec);
	CHECK(rec[0] == RA_ROUTINE_ABORTED && rec[2] == RA_DETAIL_STOPPED && rec[3] == 0xFF, "stopped run's record: no PASS");
	ra_routine_free(&r); /* as kill -9 would: nothing more is written */
	CHECK(ra_routine_init(&r, cfg, dir, 2000, err, sizeof err) == 0, "restart: %s", err);
	CHECK(r.have_result && ra_routine_validity(&r) == RA_RESULT_PREVIOUS && r.result.verdict == RA_VERDICT_PASS &&
		      ra_routine_current_verdict(&r) == RA_VERDICT_NONE,
	      "restarted: previous result, re-check interrupted (validity %d)", ra_routine_validity(&r));
	CHECK(ra_status_led_value(r.state, ra_routine_current_verdict(&r), 2000, 1) == 0, "restarted: the line is off");
	ra_routine_describe(&r, err, sizeof err);
	CHECK(strstr(err, "previous result, re-check interrupted") != NULL, "described: %s", err);
	ra_routine_free(&r);
	/* a start that cannot mark the result superseded does not start */
	res.validity = RA_RESULT_CURRENT;
	CHECK(ra_store_write_result(dir, &res, err, sizeof err) == 0, "PASS again: %s", err);
	CHECK(ra_routine_init(&r, cfg, dir, 1000, err, sizeof err) == 0, "init: %s", err);
	r.replay = true;
	unlink(DIR_ "/pass/result.json");
	unlink(DIR_ "/pass/dtc.json");
	CHECK(rmdir(dir) == 0, "state directory removed");
	CHECK(ra_routine_start(&r, RA_ROUTINE_WORKSHOP, 1000) == RA_UDS_NRC_CONDITIONS_NOT_CORRECT &&
		      !ra_routine_running(&r) && ra_routine_current_verdict(&r) == RA_VERDICT_PASS,
	      "unwritable state: the start is refused, the PASS stays current (%s)", ra_routine_last_message(&r));
	ra_routine_free(&r);
}

/* 14 FF FF FF with no stored calibration: "not calibrated" is set again at
 * once; the sensors' DTCs once their timeout has run */
static void clear_reevaluates(const struct ra_config *cfg)
{
	static struct ra_routine r;
	char err[512], dir[] = DIR_ "/clear";
	mkdir(dir, 0777);
	unlink(DIR_ "/clear/result.json");
	unlink(DIR_ "/clear/dtc.json");
	CHECK(ra_routine_init(&r, cfg, dir, 1000, err, sizeof err) == 0, "init: %s", err);
	CHECK(r.dtc[RA_DTC_NOT_CALIBRATED] & RA_DTC_TF, "not calibrated at start: %#x", r.dtc[RA_DTC_NOT_CALIBRATED]);
	CHECK(ra_routine_clear_dtcs(&r, RA_DTC_GROUP_ALL, 1000.1) == 0, "clear all");
	CHECK((r.dtc[RA_DTC_NOT_CALIBRATED] & (RA_DTC_TF | RA_DTC_CDTC)) == (RA_DTC_TF | RA_DTC_CDTC),
	      "not calibrated set again at once: %#x", r.dtc[RA_DTC_NOT_CALIBRATED]);
	CHECK(r.dtc[RA_DTC_RADAR_MISSING] == 0x50, "inside the sensor timeout: the radar untested since the clear (%#x)",
	      r.dtc[RA_DTC_RADAR_MISSING]);
	CHECK(r.dtc[RA_DTC_TARGET_NOT_SEEN] == 0x50, "target not seen: untested since the clear");
	uint8_t back[RA_DTC_COUNT];
	CHECK(ra_store_read_dtc(dir, back, RA_DTC_COUNT, err, sizeof err) == 0 && !memcmp(back, r.dtc, sizeof back),
	      "stored as re-evaluated");
	CHECK(ra_routine_clear_dtcs(&r, ra_dtc_code(RA_DTC_RADAR_MISSING), 1000 + cfg->daemon.sensor_timeout_s + 1) == 0 &&
		      (r.dtc[RA_DTC_RADAR_MISSING] & RA_DTC_TF) && (r.dtc[RA_DTC_NOT_CALIBRATED] & RA_DTC_TF),
	      "no radar past its timeout: set again at once (%#x)", r.dtc[RA_DTC_RADAR_MISSING]);
	ra_routine_free(&r);
}

/* Every message reaches the log (issue 18): a corrupt result.json beside a
 * dtc.json that can be neither read nor stored is three errors, all
 * queued in order at error priority (one slot kept only the last); a
 * queue over full drops its oldest, counted. */
static void messages_queued(const struct ra_config *cfg)
{
	static struct ra_routine r;
	char err[512], dir[] = DIR_ "/msgs";
	mkdir(dir, 0777);
	mkdir(DIR_ "/msgs/dtc.json", 0777);
	FILE *f = fopen(DIR_ "/msgs/result.json", "w");
	if (f) {
		fputs("{\"schema_version\": 1, \"mode\"", f);
		fclose(f);
	}
	CHECK(ra_routine_init(&r, cfg, dir, 1000, err, sizeof err) == 0, "init: %s", err);
	static const char *const want[] = {"the stored result is unusable", "the stored DTCs are unusable",
					   "cannot store the DTCs: " DIR_ "/msgs/dtc.json"};
	CHECK(r.msg_said == 3 && r.msg_taken == 0, "%lu messages queued, want 3 (last: %s)", r.msg_said,
	      ra_routine_last_message(&r));
	for (unsigned k = 0; k < 3 && k < r.msg_said; k++)
		CHECK(!strncmp(r.msg[k], want[k], strlen(want[k])) && r.msg_prio[k] == RA_MSG_ERR, "message %u: '%s' (%u)", k,
		      r.msg[k], r.msg_prio[k]);
	for (int k = 0; k < RA_ROUTINE_MSGS + 2; k++)
		ra_routine_say(&r, RA_MSG_NOTICE, "line %d", k);
	CHECK(r.msg_said - r.msg_taken == RA_ROUTINE_MSGS && r.msg_dropped == 5, "full: %lu waiting, %lu dropped",
	      r.msg_said - r.msg_taken, r.msg_dropped);
	CHECK(!strcmp(r.msg[r.msg_taken % RA_ROUTINE_MSGS], "line 2") && !strcmp(ra_routine_last_message(&r), "line 9"),
	      "the oldest dropped: first waiting '%s'", r.msg[r.msg_taken % RA_ROUTINE_MSGS]);
	ra_routine_free(&r);
	unlink(DIR_ "/msgs/result.json");
	rmdir(DIR_ "/msgs/dtc.json");
	CHECK(rmdir(dir) == 0, "only our files were left");
}

/* Takes the routine's waiting messages (as the worker does), counting
 * those that start with what. */
static unsigned take_msgs(struct ra_routine *r, const char *what)
{
	unsigned n = 0;
	for (; r->msg_taken < r->msg_said; r->msg_taken++)
		n += !strncmp(r->msg[r->msg_taken % RA_ROUTINE_MSGS], what, strlen(what));
	return n;
}

/* A state directory where dtc.json cannot be written (a full or read-only
 * one; here a directory in its place: as root, permissions do not stop a
 * write): the failure is said once, not at every tick (issue 18: before,
 * a line each 100 ms); writable again, the DTCs are stored and that said.
 * A clear that cannot be stored is refused and clears nothing, in memory
 * either (before: refused, yet the DTCs read back cleared). */
static void dtc_store_fails(const struct ra_config *cfg)
{
	static struct ra_routine r;
	char err[512], dir[] = DIR_ "/nodtc";
	mkdir(dir, 0777);
	unlink(DIR_ "/nodtc/result.json");
	mkdir(DIR_ "/nodtc/dtc.json", 0777);
	CHECK(ra_routine_init(&r, cfg, dir, 1000, err, sizeof err) == 0, "init: %s", err);
	CHECK(take_msgs(&r, "cannot store the DTCs") == 1, "the failed write said at the start");
	unsigned said = 0;
	double t = 1000;
	for (int k = 0; k < 50; k++, t += 0.1) { /* 5 s: past the sensors' timeout, nothing streams */
		ra_routine_tick(&r, t);
		said += take_msgs(&r, "cannot store the DTCs");
	}
	CHECK(r.dtc[RA_DTC_RADAR_MISSING] & RA_DTC_TF, "the radar missing, in memory: %#x", r.dtc[RA_DTC_RADAR_MISSING]);
	CHECK(said == 0 && r.dtc_dirty, "50 ticks, the write failing: said %u more times (once is enough)", said);
	/* a misalignment failed and passed since: confirmed, which a clear would reset */
	ra_dtc_report(&r.dtc[RA_DTC_MISALIGNED], true);
	ra_dtc_report(&r.dtc[RA_DTC_MISALIGNED], false);
	uint8_t before[RA_DTC_COUNT];
	memcpy(before, r.dtc, sizeof before);
	CHECK(ra_routine_clear_dtcs(&r, RA_DTC_GROUP_ALL, t) == RA_UDS_NRC_CONDITIONS_NOT_CORRECT, "a clear that cannot be stored: 0x22");
	CHECK(!memcmp(before, r.dtc, sizeof before), "refused: nothing cleared (misaligned %#x, was %#x)",
	      r.dtc[RA_DTC_MISALIGNED], before[RA_DTC_MISALIGNED]);
	take_msgs(&r, "");
	rmdir(DIR_ "/nodtc/dtc.json");
	ra_routine_tick(&r, t + 0.1);
	CHECK(take_msgs(&r, "the DTCs are stored again") == 1 && !r.dtc_dirty, "writable again: stored, and said");
	uint8_t back[RA_DTC_COUNT];
	CHECK(ra_store_read_dtc(dir, back, RA_DTC_COUNT, err, sizeof err) == 0 && !memcmp(back, r.dtc, sizeof back),
	      "dtc.json = the DTCs in memory: %s", err);
	ra_routine_free(&r);
	unlink(DIR_ "/nodtc/dtc.json");
	CHECK(rmdir(dir) == 0, "only our files were left");
}

/* A drive-only re-check over a stored FAIL whose new result cannot be
 * written (result.json replaced by a directory after the start): the
 * routine fails with "storage error", and what is acted on stays what is
 * stored, the old result, previous since the start (before: the unstored
 * verdict was shown current, and a PASS would have lit the GPIO, until a
 * restart showed the old one again). Its verdict is in the status line. */
static void result_unstored(const struct ra_config *cfg)
{
	static struct ra_routine r;
	static struct feed d;
	char err[512], dir[] = DIR_ "/unstored";
	mkdir(dir, 0777);
	struct ra_stored_result res;
	CHECK(ra_store_read_result(DIR_ "/state", &res, err, sizeof err) == 0, "a stored result to copy: %s", err);
	res.verdict = RA_VERDICT_PASS;
	res.validity = RA_RESULT_CURRENT;
	CHECK(ra_store_write_result(dir, &res, err, sizeof err) == 0, "PASS written: %s", err);
	CHECK(ra_routine_init(&r, cfg, dir, 1000, err, sizeof err) == 0, "init: %s", err);
	feed_open(&d);
	double tick = 0;
	for (int k = 0; k < 1000 && step(&d, &r, false, &tick); k++)
		;
	CHECK(ra_routine_start(&r, RA_ROUTINE_DRIVE_ONLY, last_mono) == 0, "drive-only start");
	unlink(DIR_ "/unstored/result.json");
	mkdir(DIR_ "/unstored/result.json", 0777);
	while (step(&d, &r, false, &tick) && ra_routine_running(&r))
		;
	feed_close(&d);
	CHECK(r.rstate == RA_ROUTINE_FAILED && r.detail == RA_DETAIL_STORAGE, "failed, storage error: rstate %u detail %u (%s)",
	      r.rstate, r.detail, ra_routine_last_message(&r));
	CHECK(r.have_result && ra_routine_validity(&r) == RA_RESULT_PREVIOUS && r.result.verdict == RA_VERDICT_PASS &&
		      ra_routine_current_verdict(&r) == RA_VERDICT_NONE,
	      "the stored PASS, previous, is what stands (validity %d, verdict %d)", ra_routine_validity(&r),
	      r.result.verdict);
	CHECK(ra_status_led_value(r.state, ra_routine_current_verdict(&r), last_mono, 1) == 0, "the line is off");
	ra_routine_describe(&r, err, sizeof err);
	CHECK(strstr(err, "storage error): FAIL, pitch") && strstr(err, "not stored"), "described: %s", err);
	CHECK(strstr(ra_routine_last_message(&r), "the result could not be stored") != NULL ||
		      take_msgs(&r, "the result could not be stored") == 1,
	      "logged: %s", ra_routine_last_message(&r));
	ra_routine_free(&r);
	rmdir(DIR_ "/unstored/result.json");
	unlink(DIR_ "/unstored/dtc.json");
	CHECK(rmdir(dir) == 0, "only our files were left");
}

/* TSan (make check's tsan build) looks for races in the routine's hand-off
 * to the solver thread, which part 1 runs; the replays that run on one
 * thread only are left to the plain and ASan builds. */
#if defined(__SANITIZE_THREAD__)
#define UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define UNDER_TSAN 1
#endif
#endif
#ifndef UNDER_TSAN
#define UNDER_TSAN 0
#endif

/* 1b. the live adjustment on the same session replayed (the radar does not
 * move): it reads the checked pitch back, names the screw that raises the
 * boresight, and the stored FAIL is no longer current while it runs; the
 * stored workshop result *back is rewritten as it was at the end */
static void adjust_replay(const struct ra_config *cfg, const char *state, struct ra_stored_result *back)
{
	static struct ra_routine r;
	static struct feed d;
	char err[512];
	if (UNDER_TSAN)
		return;
	CHECK(ra_routine_init(&r, cfg, state, 1000, err, sizeof err) == 0, "init 1b: %s", err);
	feed_open(&d);
	double tick = 0;
	for (int k = 0; k < 1000 && step(&d, &r, false, &tick); k++)
		;
	CHECK(ra_routine_start(&r, RA_ROUTINE_ADJUST, last_mono) == 0 && r.state == RA_STATE_ADJUSTING, "adjust start");
	CHECK(ra_store_read_result(state, back, err, sizeof err) == 0 && back->validity == RA_RESULT_PREVIOUS,
	      "adjusting: result.json says previous");
	unsigned live = 0, near = 0, raise = 0, placed = 0;
	double pitch = r.result.pitch_deg, sig = r.result.pitch_sigma_deg;
	while (step(&d, &r, false, &tick) && ra_routine_running(&r)) {
		struct ra_uds_status as;
		ra_routine_uds_status(&r, last_mono, &as);
		if (!as.adjust.valid || as.adjust.status != RA_ADJUST_LIVE)
			continue;
		live++;
		near += fabs(as.adjust.pitch_deg - pitch) <= 3 * hypot(as.adjust.pitch_sigma_deg, sig);
		raise += as.adjust.vertical_turns > 0;
		placed += isfinite(as.adjust.height_m);
	}
	feed_close(&d);
	CHECK(live > 100 && near >= 0.95 * live && raise == live && placed == live,
	      "%u live readings: %u within 3 sigma of the checked pitch %.2f, %u clockwise, %u placed", live, near, pitch,
	      raise, placed);
	ra_routine_end_of_data(&r, last_mono);
	CHECK(r.rstate == RA_ROUTINE_FAILED && r.state == RA_STATE_DONE, "the data ended unadjusted: failed (%u)", r.rstate);
	ra_routine_free(&r);
	/* the workshop's result as it was, for the parts below */
	back->validity = RA_RESULT_CURRENT;
	CHECK(ra_store_write_result(state, back, err, sizeof err) == 0, "restore: %s", err);
}

int main(void)
{
	static struct ra_scenario s;
	static struct ra_config cfg;
	static struct ra_routine r;
	static struct feed d;
	char err[512], state[256];
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(scen, &s, err, sizeof err) == 0, "%s", err);
	mkdir(DIR_, 0777);
	CHECK(ra_simulate(&s, DIR_, NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	snprintf(state, sizeof state, "%s/state", DIR_);
	mkdir(state, 0777);
	unlink(DIR_ "/state/result.json");
	unlink(DIR_ "/state/dtc.json");
	config(&cfg, state);
	messages_queued(&cfg);

	/* 1. the workshop routine, live */
	CHECK(ra_routine_init(&r, &cfg, state, 1000, err, sizeof err) == 0, "init: %s", err);
	CHECK(r.state == RA_STATE_IDLE && !r.have_result, "idle, not calibrated");
	CHECK(ra_routine_start(&r, RA_ROUTINE_WORKSHOP, 1000) == RA_UDS_NRC_CONDITIONS_NOT_CORRECT,
	      "no start before the sensors stream");
	CHECK(ra_routine_start(&r, RA_ROUTINE_DRIVE_ONLY, 1000) == RA_UDS_NRC_CONDITIONS_NOT_CORRECT,
	      "no drive-only without a stored calibration");
	CHECK(ra_routine_start(&r, 9, 1000) == RA_UDS_NRC_REQUEST_OUT_OF_RANGE, "unknown mode");
	CHECK(ra_routine_stop(&r) == RA_UDS_NRC_REQUEST_SEQUENCE_ERROR, "stop with nothing running");
	feed_open(&d);
	double tick = 0;
	/* half a second of data, then the tester starts the routine */
	for (int k = 0; k < 1000 && step(&d, &r, false, &tick); k++)
		;
	double now = last_mono;
	CHECK(ra_routine_radar_ok(&r, now) && ra_routine_lidar_ok(&r, now), "both sensors stream");
	CHECK(ra_routine_start(&r, RA_ROUTINE_WORKSHOP, now) == 0, "workshop start");
	CHECK(ra_routine_start(&r, RA_ROUTINE_WORKSHOP, now) == RA_UDS_NRC_CONDITIONS_NOT_CORRECT, "second start");
	unsigned seen = 0, guided = 0, held = 0, next_given = 0, after = 0;
	bool threaded = false;
	while (step(&d, &r, false, &tick)) {
		seen |= 1u << r.state;
		struct ra_uds_status gs;
		ra_routine_uds_status(&r, last_mono, &gs);
		/* the guidance DID while poses are collected, and only then */
		if (r.state == RA_STATE_COLLECTING) {
			guided += gs.guide.valid;
			held += gs.guide.hold && gs.guide.pairs < gs.guide.pairs_needed;
			next_given += gs.guide.next && gs.guide.poses > 0 && gs.guide.range_m >= 2 && gs.guide.range_m <= 7;
		} else {
			after += gs.guide.valid;
		}
		threaded |= r.state == RA_STATE_SOLVING && atomic_load(&r.solve_state) != RA_SOLVE_IDLE;
		if (r.state == RA_STATE_SOLVING)
			usleep(20); /* let the solver thread run while data goes on */
		if (!ra_routine_running(&r))
			break;
	}
	feed_close(&d);
	CHECK((seen & 0x0e) == 0x0e, "collecting, solving and driving seen: %#x", seen);
	CHECK(threaded, "the solve ran on the solver thread");
	CHECK(guided > 0 && held > 0 && next_given > 0 && after == 0,
	      "guidance while collecting: %u steps valid, %u holding still, %u with a next pose; %u after", guided, held,
	      next_given, after);
	CHECK(r.have_guide && r.guide.n >= 6 && isfinite(r.guide.pitch_sigma_deg) && r.guide.estimated,
	      "the last pose's guidance: %u poses, pitch sigma %.2f", r.guide.n, r.guide.pitch_sigma_deg);
	CHECK(r.rstate == RA_ROUTINE_COMPLETED && r.state == RA_STATE_DONE, "completed: rstate %u state %u detail %u (%s)",
	      r.rstate, r.state, r.detail, ra_routine_last_message(&r));
	CHECK(r.have_result && r.result.verdict == RA_VERDICT_FAIL, "FAIL (the radar is pitched 4.8 deg)");
	CHECK(fabs(r.result.pitch_deg - 4.8) < 3 * r.result.pitch_sigma_deg + 0.3, "pitch %.2f +- %.2f",
	      r.result.pitch_deg, r.result.pitch_sigma_deg);
	CHECK(r.dtc[RA_DTC_MISALIGNED] & 0x08, "misaligned DTC confirmed: %#x", r.dtc[RA_DTC_MISALIGNED]);
	CHECK(!(r.dtc[RA_DTC_NOT_CALIBRATED] & 0x01), "not-calibrated DTC passed");
	struct ra_uds_status st;
	ra_routine_uds_status(&r, now, &st);
	CHECK(st.have_result && st.verdict == RA_VERDICT_FAIL && st.progress_pct == 100 &&
		      st.routine_state == RA_ROUTINE_COMPLETED,
	      "UDS status");
	struct ra_stored_result back;
	CHECK(ra_store_read_result(state, &back, err, sizeof err) == 0 && !memcmp(&back, &r.result, sizeof back),
	      "stored result = the one in memory: %s", err);
	CHECK(back.has_curve && back.curve[1] < 0 && fabs(back.curve[0] - r.chk.s2.curve[0]) < 1e-12,
	      "the step-2 curve stored: c0 %.2f, c2 %.4f", back.curve[0], back.curve[1]);
	ra_routine_free(&r);

	adjust_replay(&cfg, state, &back);

	/* 2. the radar goes silent during the routine: it fails, the state is fault */
	CHECK(ra_routine_init(&r, &cfg, state, 1000, err, sizeof err) == 0, "init 2: %s", err);
	CHECK(r.state == RA_STATE_DONE && r.have_result, "the stored result is read back");
	feed_open(&d);
	tick = 0;
	for (int k = 0; k < 1000 && step(&d, &r, false, &tick); k++)
		;
	now = last_mono;
	CHECK(r.result.validity == RA_RESULT_CURRENT && ra_routine_current_verdict(&r) == RA_VERDICT_FAIL,
	      "the stored result is current before the re-check");
	CHECK(ra_routine_start(&r, RA_ROUTINE_DRIVE_ONLY, now) == 0, "drive-only start with the stored calibration");
	/* the re-check runs: the stored result is previous, on disk already */
	CHECK(ra_routine_validity(&r) == RA_RESULT_PREVIOUS && ra_routine_current_verdict(&r) == RA_VERDICT_NONE,
	      "running: previous result, no current verdict");
	CHECK(ra_store_read_result(state, &back, err, sizeof err) == 0 && back.validity == RA_RESULT_PREVIOUS &&
		      back.verdict == RA_VERDICT_FAIL,
	      "running: result.json says previous (%s)", err);
	for (int k = 0; k < 40000 && step(&d, &r, true, &tick); k++)
		if (!ra_routine_running(&r))
			break;
	CHECK(r.rstate == RA_ROUTINE_FAILED && r.detail == RA_DETAIL_RADAR_MISSING && r.state == RA_STATE_FAULT,
	      "radar silent: rstate %u detail %u state %u", r.rstate, r.detail, r.state);
	/* the failed run's 31 03 record is the run's: its detail, no verdict, no angles */
	ra_routine_uds_status(&r, last_mono, &st);
	uint8_t rec[RA_UDS_ROUTINE_RECORD_LEN];
	ra_uds_routine_record(&st, rec);
	CHECK(rec[0] == RA_ROUTINE_FAILED && rec[2] == RA_DETAIL_RADAR_MISSING && rec[3] == 0xFF && rec[4] == 0x80 &&
		      rec[5] == 0x00, /* angles "not available": 0x8000, the status frame's code too */
	      "failed run's record: %02X %02X %02X %02X %02X%02X", rec[0], rec[1], rec[2], rec[3], rec[4], rec[5]);
	CHECK(st.have_result && st.validity == RA_RESULT_PREVIOUS && st.verdict == RA_VERDICT_FAIL,
	      "the result DID: the previous FAIL, flagged previous");
	CHECK(r.dtc[RA_DTC_RADAR_MISSING] & 0x01, "radar-missing DTC failed");
	for (int k = 0; k < 3000 && step(&d, &r, false, &tick); k++)
		;
	CHECK(r.state == RA_STATE_DONE, "the radar is back: done again (%u)", r.state);
	CHECK(r.have_result && r.result.verdict == RA_VERDICT_FAIL, "the previous result is kept");
	CHECK(ra_routine_validity(&r) == RA_RESULT_PREVIOUS, "... as previous");
	feed_close(&d);

	/* 3. stop while the solver runs: joined, aborted */
	ra_routine_free(&r);
	cfg.daemon.bootstrap = 5000; /* seconds of solving: the stop must not wait for it */
	CHECK(ra_routine_init(&r, &cfg, state, 1000, err, sizeof err) == 0, "init 3: %s", err);
	feed_open(&d);
	tick = 0;
	for (int k = 0; k < 1000 && step(&d, &r, false, &tick); k++)
		;
	now = last_mono;
	CHECK(ra_routine_start(&r, RA_ROUTINE_WORKSHOP, now) == 0, "workshop start 3");
	while (step(&d, &r, false, &tick) && r.state != RA_STATE_SOLVING)
		;
	while (atomic_load(&r.solve_state) == RA_SOLVE_IDLE && r.state == RA_STATE_SOLVING && step(&d, &r, false, &tick))
		;
	CHECK(r.state == RA_STATE_SOLVING && atomic_load(&r.solve_state) == RA_SOLVE_RUNNING, "solving on the thread");
	usleep(200000); /* well into the bootstrap */
	double t0 = ra_mono_s();
	int src = ra_routine_stop(&r);
	double stop_ms = (ra_mono_s() - t0) * 1e3;
	/* ISO 14229-2's P2 natively; the sanitizers slow a bootstrap run 5-15x */
	double bound = RA_TEST_SLOW ? 250 : 50;
	printf("stop during a bootstrap of 5000: %.1f ms (bound %.0f ms)\n", stop_ms, bound);
	CHECK(stop_ms < bound, "a stop cancels the bootstrap within P2: %.1f ms", stop_ms);
	CHECK(src == 0 && r.rstate == RA_ROUTINE_ABORTED && r.detail == RA_DETAIL_STOPPED &&
		      r.state == RA_STATE_DONE && atomic_load(&r.solve_state) == RA_SOLVE_IDLE,
	      "stopped while solving");
	feed_close(&d);
	CHECK(ra_routine_clear_dtcs(&r, 0x123456, now) == RA_UDS_NRC_REQUEST_OUT_OF_RANGE, "clear an unknown DTC");
	CHECK(ra_routine_clear_dtcs(&r, RA_DTC_GROUP_ALL, now) == 0 && r.dtc[RA_DTC_MISALIGNED] == 0x50, "clear all");
	uint8_t dtc[RA_DTC_COUNT];
	CHECK(ra_store_read_dtc(state, dtc, RA_DTC_COUNT, err, sizeof err) == 0 && dtc[RA_DTC_MISALIGNED] == 0x50,
	      "the cleared DTCs are stored");
	ra_routine_free(&r);

	previous_pass(&cfg);
	clear_reevaluates(&cfg);
	dtc_store_fails(&cfg);
	if (!UNDER_TSAN) /* a drive-only replay on one thread */
		result_unstored(&cfg);
	return t_finish();
}
