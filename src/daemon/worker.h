/* SPDX-License-Identifier: Apache-2.0 */
/* radalignd's core worker: the thread that owns the routine (daemon/
 * routine.h) and with it the streaming core. The event loop only reads
 * sockets and pushes the raw items into the ring in feed order; the worker
 * pops them in that order and runs the whole core on them (decoding, the
 * revolutions, the target finder, the registrar, the seal) and the routine's
 * state machine, and writes the state directory; so the registrar sees the
 * radar cycles and LiDAR fixes exactly in the feeder's order, live and in
 * replay, and nothing slow runs on the loop. The loop learns the routine's
 * state from a view the worker publishes under the mutex, and asks for a
 * start, a stop, a DTC clear or a reload through a one-slot mailbox.
 *
 * Who owns what:
 *   set before ra_worker_start, read-only after: rt (its pointer), tick_s, efd
 *   the event loop: the ring's producer side, dropped, th
 *   the worker: *rt (all of it, ra_routine_cancel excepted), the ring's
 *     consumer side, next_tick, data_tick, ended_w
 *   under mu: quit, kick, the mailbox (cmd..cmd_rc) and view
 *   the worker (set up before the start): rec, rec_dir, rec_iface, rec_on,
 *     rep, rep_on, rep_config, rep_can, rep_lidar, rep_latest (published
 *     under mu as view.report)
 *
 * Recording (ra_worker_record): each workshop or drive-only routine's input
 * is recorded from its start to its end, item by item just before the core
 * is fed it, in the order and with the stamps the core saw (output/
 * recording.h), so radalign check on the recording gives its answer. */
#ifndef RADALIGN_WORKER_H
#define RADALIGN_WORKER_H

#include <pthread.h>
#include <stdbool.h>

#include "daemon/reports.h"
#include "daemon/ring.h"
#include "diag/status_frame.h"
#include "daemon/routine.h"
#include "output/recording.h"

#define RA_VIEW_MSGS 8

/* The routine as the loop may see it: a copy, consistent at publication. */
struct ra_view {
	enum ra_daemon_state state;
	uint8_t rstate, mode, detail, progress;
	bool running, have_result, ended; /* ended: the replay's end was taken */
	unsigned passes_ended;            /* a repeated replay's pass ends taken */
	enum ra_verdict_status verdict;   /* the current result's (a previous one's is NONE) */
	enum ra_result_validity validity;
	double pitch_deg, roll_deg;
	bool replay;
	double sensor_timeout_s, mono_radar, mono_lidar;
	unsigned long radar_cycles, lidar_packets;
	struct ra_uds_status ust;        /* radar_ok/lidar_ok: see ra_view_radar_ok */
	char describe[300];
	char msg[RA_VIEW_MSGS][RA_MSG_LEN]; /* the last messages, msg_seq % RA_VIEW_MSGS the next */
	uint8_t msg_prio[RA_VIEW_MSGS];     /* each one's RA_MSG_* */
	unsigned long msg_seq;
	unsigned long msg_dropped;          /* the routine's, dropped before publication (its queue full) */
	char report[RA_REPORT_NAME_MAX];    /* the newest routine's report directory under STATE_DIR/reports ("" none) */
};

enum ra_worker_cmd { RA_CMD_NONE, RA_CMD_START, RA_CMD_STOP, RA_CMD_CLEAR, RA_CMD_CALL };

struct ra_worker {
	struct ra_routine *rt;
	double tick_s;   /* the routine's tick (live: the clock's; replay: the data's) */
	int efd;         /* an eventfd the worker writes when a command is answered */
	struct ra_ring ring;
	unsigned long dropped; /* live items refused by a full ring */
	pthread_t th;
	bool started;

	pthread_mutex_t mu;
	pthread_cond_t cv, answered;
	bool quit, kick;
	int cmd;         /* enum ra_worker_cmd; RA_CMD_NONE: the mailbox is empty */
	uint32_t cmd_arg;
	void (*call)(void *ctx);
	void *call_ctx;
	bool cmd_done;
	int cmd_rc;
	struct ra_view view;

	double next_tick, data_tick;
	bool ended_w;
	unsigned passes_w;

	struct ra_recording *rec; /* NULL: no recording */
	char rec_dir[256], rec_iface[16];
	bool rec_on;              /* a routine is being recorded */

	/* the routines' reports (ra_worker_reports; daemon/reports.h) */
	bool rep;                 /* on */
	bool rep_on;              /* a routine runs that will have one */
	char rep_config[1024], rep_can[256], rep_lidar[256];
	char rep_latest[RA_REPORT_NAME_MAX]; /* published as view.report */
};

/* The ring's memory and the eventfd. -errno. */
int ra_worker_init(struct ra_worker *w, struct ra_routine *rt, double tick_s, size_t ring_cap);
/* Record every routine under dir (before ra_worker_start); iface names
 * the radar's interface in the log. -ENOMEM, -ENAMETOOLONG. */
int ra_worker_record(struct ra_worker *w, const char *dir, const char *iface);
/* Write each ended routine's report under the routine's state directory
 * (before ra_worker_start): config names the configuration file (its
 * SHA-256 in the header), can and lidar the inputs as the report names
 * them. Sweeps a crash's temporaries and finds the newest report there.
 * -ENAMETOOLONG. */
int ra_worker_reports(struct ra_worker *w, const char *config, const char *can, const char *lidar);
int ra_worker_start(struct ra_worker *w);
/* Cancel a solve, quit, join; then the view is final. */
void ra_worker_stop(struct ra_worker *w);
void ra_worker_free(struct ra_worker *w);

/* Loop: push one item (kind, received at mono). Replay waits for room
 * (the caller checks ra_ring_space first); live drops it when full and
 * counts it. false: dropped. */
bool ra_worker_push_can(struct ra_worker *w, const struct ra_can_frame *f, double mono);
bool ra_worker_push_lidar(struct ra_worker *w, const struct ra_lidar_packet *p, double mono);
bool ra_worker_push_end(struct ra_worker *w);
/* A repeated replay's pass has ended (the routine sees the end of data). */
bool ra_worker_push_pass_end(struct ra_worker *w);
/* Loop: wake the worker after a batch of pushes. */
void ra_worker_kick(struct ra_worker *w);
void ra_worker_view(struct ra_worker *w, struct ra_view *v);

/* Loop: post a command (the mailbox holds one; -EBUSY while it is full)
 * and wait at most wait_s for its answer: 1 with *rc, 0 still pending. */
int ra_worker_post(struct ra_worker *w, int cmd, uint32_t arg, void (*call)(void *), void *ctx, double wait_s,
		   int *rc);
/* Loop: the pending command's answer, once there (1 with *rc), else 0. */
int ra_worker_answer(struct ra_worker *w, int *rc);
/* Loop: efd is readable (its epoll event): its count taken, always, so a
 * level-triggered epoll does not wake again for it. With want_answer, the
 * pending command's answer as ra_worker_answer gives it; else 0. */
int ra_worker_woken(struct ra_worker *w, bool want_answer, int *rc);

bool ra_view_radar_ok(const struct ra_view *v, double mono_now);
bool ra_view_lidar_ok(const struct ra_view *v, double mono_now);
/* Loop: the period's two CAN frames from the view, the status frame and the
 * yaw frame (diag/status_frame.h), both with the alive counter given (its
 * low 4 bits). */
void ra_view_frames(const struct ra_view *v, double mono_now, uint8_t counter, uint8_t status[RA_STATUS_FRAME_LEN],
		    uint8_t yaw[RA_STATUS_FRAME_LEN]);

#endif
