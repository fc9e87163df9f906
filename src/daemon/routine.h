/* SPDX-License-Identifier: Apache-2.0 */
/* The daemon's alignment routine: a state machine over the streaming core
 * (idle, collecting target poses, solving, driving, done, fault), fed the
 * live or replayed radar frames and LiDAR packets, and ticked by the event
 * loop. It keeps the stored result and the DTCs in the state directory.
 * No I/O of its own besides the state directory; the daemon (daemon.c)
 * owns the sockets, the timers, the GPIO and the UDS server. */
#ifndef RADALIGN_ROUTINE_H
#define RADALIGN_ROUTINE_H

#include <pthread.h>

#include "radalign/adjust.h"
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "radalign/check.h"
#include "radalign/config.h"
#include "radalign/core.h"
#include "diag/daemon_state.h"
#include "diag/dtc.h"
#include "output/state_store.h"
#include "diag/uds.h"

enum { RA_SOLVE_IDLE, RA_SOLVE_RUNNING, RA_SOLVE_DONE };

#define RA_ROUTINE_MSGS 8
#define RA_MSG_LEN 800
enum { RA_MSG_ERR = 3, RA_MSG_WARN = 4, RA_MSG_NOTICE = 5 }; /* syslog's priorities */

/* Threads (radalignd): the core worker owns the whole routine, the core
 * included: it feeds the items, ticks the state machine and writes the
 * state directory; the event loop sees only what the worker publishes
 * (daemon/worker.h). The solver thread reads the sealed registrar (corr,
 * reg, groups: no writer after the seal) and r->cfg (not changed while a
 * routine runs), and writes chk and solve_* only, which the worker reads
 * after joining it. cancel is the one field any thread may write. Tests
 * drive all of it from one thread. */
struct ra_routine {
	struct ra_config cfg;
	char state_dir[256];
	struct ra_core core;
	bool core_ready;
	struct ra_check_result chk;

	enum ra_daemon_state state;
	uint8_t mode, rstate, detail, progress;
	double t_state;         /* data time the state was entered */
	double t_data;          /* the latest sensor timestamp (s since the epoch) */
	double drive_from;      /* data time the search for the drive began (the poses' end, as radalign check's) */
	struct ra_drive drive;  /* the drive found so far (the job's finder, fed as revolutions come) */
	size_t drive_next;      /* the next of core.ground[] to feed it */
	double mono_radar, mono_lidar, mono_start; /* receive times (monotonic s) */
	bool replay;            /* no sensor timeouts: the data's pace is not the clock's */
	unsigned long radar_frames, radar_cycles, lidar_packets;

	int64_t started_utc;    /* wall clock at the start (epoch s): the report's time and directory */
	/* how the last routine ended, for its report: RA_CHECK_OK with a
	 * verdict, else the job's reason and message */
	enum ra_check_fail stop_why;
	char stop_msg[600];

	/* the live adjustment (mode RA_ROUTINE_ADJUST): its estimator over the
	 * registrar's pairs, the last reading, and where the target goes */
	struct ra_adjust adj;
	struct ra_adjust_reading adj_read;
	double adj_range_m, adj_height_m; /* the height NAN until the floor is seen */

	/* the guidance after the last accepted pose of a workshop routine */
	bool have_guide;
	struct ra_guidance guide;

	bool have_result;
	struct ra_stored_result result;
	uint8_t dtc[RA_DTC_COUNT];
	bool dtc_dirty;
	/* dtc.json writes that failed in a row (a full or read-only state
	 * directory): retried at each tick, logged at the first and when one
	 * succeeds again, not every tick */
	unsigned long dtc_store_fails;
	/* the last routine's verdict that could not be stored ("" none): in the
	 * status line only; the stored (old) result stays the one acted on */
	char unstored[160];
	/* the solver thread (live only) */
	pthread_t solver;
	atomic_int solve_state; /* RA_SOLVE_* */
	atomic_bool cancel;     /* a stop: the solve gives up between bootstrap runs */
	int solve_rc;
	enum ra_check_fail solve_why;
	char solve_err[600];

	/* What is worth logging (an input diagnosis included), oldest first:
	 * a queue, so a message never overwrites one not yet published (the
	 * worker takes them, daemon/worker.h). msg_said - msg_taken wait; when
	 * more than RA_ROUTINE_MSGS would, the oldest is dropped and counted. */
	char msg[RA_ROUTINE_MSGS][RA_MSG_LEN];
	uint8_t msg_prio[RA_ROUTINE_MSGS]; /* RA_MSG_* */
	unsigned long msg_said, msg_taken, msg_dropped;
};

/* A line for the log at priority prio (RA_MSG_*, syslog's numbers). */
void ra_routine_say(struct ra_routine *r, int prio, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* The latest message said ("" when none), for tests and diagnostics. */
const char *ra_routine_last_message(const struct ra_routine *r);

/* Config and state dir; loads the stored result and DTCs (a broken file is
 * reported as a message and treated as none). -errno with err. */
int ra_routine_init(struct ra_routine *r, const struct ra_config *cfg, const char *state_dir, double mono_now, char *err,
		    size_t errlen);
void ra_routine_free(struct ra_routine *r);

void ra_routine_can(struct ra_routine *r, const struct ra_can_frame *f, double mono_now);
void ra_routine_lidar(struct ra_routine *r, const struct ra_lidar_packet *p, double mono_now);
/* Advance the state machine. */
void ra_routine_tick(struct ra_routine *r, double mono_now);
/* Replay only: no more data; the collection and the drive end now. */
void ra_routine_end_of_data(struct ra_routine *r, double mono_now);

/* 0, or a UDS NRC (0x22 conditions not correct, 0x31 unknown mode, 0x24 stop with nothing running).
 * A workshop or drive-only start marks the stored result previous in the
 * state directory first (0x22 when that write fails). */
int ra_routine_start(struct ra_routine *r, uint8_t mode, double mono_now);
int ra_routine_stop(struct ra_routine *r);
/* Any thread, at once: a running solve stops at its next bootstrap run
 * (a stop's first half; ra_routine_stop, on the owner's thread, follows). */
void ra_routine_cancel(struct ra_routine *r);
/* Clear DTCs (RA_DTC_GROUP_ALL or one code) and re-run at once the tests
 * whose outcome is known (a condition that still holds is set again); persisted.
 * 0, or 0x31 for an unknown DTC, 0x22 when the write failed. */
int ra_routine_clear_dtcs(struct ra_routine *r, uint32_t group, double mono_now);

/* The ended routine's report as radalign check writes it (output/
 * report.h): *out a shallow copy of the routine's result (its pointers the
 * routine's: valid until the next start), with o as its outcome (the
 * verdict, or the reason the routine stopped short, and what it saw). The
 * caller fills in out->header and the inputs' names. */
void ra_routine_report(const struct ra_routine *r, struct ra_check_result *out, struct ra_check_outcome *o);

/* Why a failed or aborted routine gave no result, as radalign check names
 * it (for the exit status, ra_check_exit_status). */
enum ra_check_fail ra_routine_fail_why(const struct ra_routine *r);
bool ra_routine_running(const struct ra_routine *r);
/* The stored result's verdict (current or previous); RA_VERDICT_NONE when there is none. */
enum ra_verdict_status ra_routine_verdict(const struct ra_routine *r);
/* RA_RESULT_NONE, CURRENT, or PREVIOUS (a re-check started since: running or interrupted). */
enum ra_result_validity ra_routine_validity(const struct ra_routine *r);
/* The verdict to act on (the status frame's Verdict, the GPIO, the exit
 * status): the stored one when current, else RA_VERDICT_NONE. */
enum ra_verdict_status ra_routine_current_verdict(const struct ra_routine *r);
bool ra_routine_radar_ok(const struct ra_routine *r, double mono_now);
bool ra_routine_lidar_ok(const struct ra_routine *r, double mono_now);
void ra_routine_uds_status(const struct ra_routine *r, double mono_now, struct ra_uds_status *st);
const char *ra_daemon_state_name(enum ra_daemon_state s);
/* One line for STATUS= and the log: "collecting target poses: 5 of 7 (40%)" */
void ra_routine_describe(const struct ra_routine *r, char *buf, size_t len);

#endif
