/* SPDX-License-Identifier: Apache-2.0 */
/* The core worker: see worker.h. */
#include "daemon/worker.h"

#include <errno.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "radalign/version.h"
#include "util/clock.h"
#include "util/file.h"
#include "util/sha256.h"
#include "output/run_set.h"

/* At most this many items between two looks at the mailbox and two
 * publications: a command waits one batch at most. */
#define BATCH 64

int ra_worker_init(struct ra_worker *w, struct ra_routine *rt, double tick_s, size_t ring_cap)
{
	memset(w, 0, sizeof *w);
	w->rt = rt;
	w->tick_s = tick_s;
	w->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (w->efd < 0)
		return -errno;
	int rc = ra_ring_init(&w->ring, ring_cap);
	if (rc) {
		close(w->efd);
		w->efd = -1;
		return rc;
	}
	pthread_mutex_init(&w->mu, NULL);
	pthread_condattr_t ca;
	pthread_condattr_init(&ca);
	pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
	pthread_cond_init(&w->cv, &ca);
	pthread_cond_init(&w->answered, &ca);
	pthread_condattr_destroy(&ca);
	return 0;
}

void ra_worker_free(struct ra_worker *w)
{
	if (w->rec) {
		ra_recording_free(w->rec);
		free(w->rec);
		w->rec = NULL;
	}
	if (!w->ring.slot)
		return; /* never initialised (or its init failed, undoing itself) */
	ra_ring_free(&w->ring);
	if (w->efd >= 0)
		close(w->efd);
	w->efd = -1;
	pthread_mutex_destroy(&w->mu);
	pthread_cond_destroy(&w->cv);
	pthread_cond_destroy(&w->answered);
}

bool ra_view_radar_ok(const struct ra_view *v, double now)
{
	return v->replay ? v->radar_cycles > 0 : now - v->mono_radar <= v->sensor_timeout_s;
}

bool ra_view_lidar_ok(const struct ra_view *v, double now)
{
	return v->replay ? v->lidar_packets > 0 : now - v->mono_lidar <= v->sensor_timeout_s;
}

void ra_view_frames(const struct ra_view *v, double now, uint8_t counter, uint8_t status[RA_STATUS_FRAME_LEN],
		    uint8_t yaw[RA_STATUS_FRAME_LEN])
{
	struct ra_status_frame s = {
		.state = v->state,
		.verdict = v->verdict,
		.radar_ok = ra_view_radar_ok(v, now),
		.lidar_ok = ra_view_lidar_ok(v, now),
		.progress = v->progress,
		.have_angles = v->have_result,
		.pitch_deg = v->pitch_deg,
		.roll_deg = v->roll_deg,
		.detail = v->detail,
		.counter = counter & 0x0f,
		.result_state = v->validity,
	};
	ra_status_frame_encode(&s, status);
	struct ra_yaw_frame y;
	ra_yaw_frame_from_status(&v->ust, &y);
	y.counter = s.counter;
	ra_yaw_frame_encode(&y, yaw);
}

/* Worker (or the loop before the start and after the join): the routine
 * into w->view. */
static void publish(struct ra_worker *w)
{
	struct ra_routine *r = w->rt;
	double now = ra_mono_s();
	pthread_mutex_lock(&w->mu);
	struct ra_view *v = &w->view;
	v->state = r->state;
	v->rstate = r->rstate, v->mode = r->mode, v->detail = r->detail, v->progress = r->progress;
	v->running = ra_routine_running(r);
	v->have_result = r->have_result;
	v->verdict = ra_routine_current_verdict(r);
	v->validity = ra_routine_validity(r);
	v->pitch_deg = r->result.pitch_deg, v->roll_deg = r->result.roll_deg;
	v->replay = r->replay;
	v->sensor_timeout_s = r->cfg.daemon.sensor_timeout_s;
	v->mono_radar = r->mono_radar, v->mono_lidar = r->mono_lidar;
	v->radar_cycles = r->radar_cycles, v->lidar_packets = r->lidar_packets;
	v->ended = w->ended_w;
	v->passes_ended = w->passes_w;
	ra_routine_uds_status(r, now, &v->ust);
	ra_routine_describe(r, v->describe, sizeof v->describe);
	for (; r->msg_taken < r->msg_said; r->msg_taken++) {
		size_t k = r->msg_taken % RA_ROUTINE_MSGS, j = v->msg_seq++ % RA_VIEW_MSGS;
		memcpy(v->msg[j], r->msg[k], sizeof v->msg[j]);
		v->msg_prio[j] = r->msg_prio[k];
	}
	v->msg_dropped = r->msg_dropped;
	memcpy(v->report, w->rep_latest, sizeof v->report);
	pthread_mutex_unlock(&w->mu);
}

void ra_worker_view(struct ra_worker *w, struct ra_view *v)
{
	if (!w->started)
		publish(w); /* no worker (yet, or any more): the loop's own routine */
	pthread_mutex_lock(&w->mu);
	*v = w->view;
	pthread_mutex_unlock(&w->mu);
}

int ra_worker_record(struct ra_worker *w, const char *dir, const char *iface)
{
	if (strlen(dir) >= sizeof w->rec_dir)
		return -ENAMETOOLONG;
	w->rec = malloc(sizeof *w->rec);
	if (!w->rec || ra_recording_init(w->rec)) {
		free(w->rec);
		w->rec = NULL;
		return -ENOMEM;
	}
	strcpy(w->rec_dir, dir);
	snprintf(w->rec_iface, sizeof w->rec_iface, "%s", iface);
	return 0;
}

/* Worker: a line for the log, through the routine's message queue, and
 * published at once. */
static void note(struct ra_worker *w, int prio, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void note(struct ra_worker *w, int prio, const char *fmt, ...)
{
	char line[RA_MSG_LEN];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(line, sizeof line, fmt, ap);
	va_end(ap);
	ra_routine_say(w->rt, prio, "%s", line);
	publish(w);
}

/* Worker: the routine has ended (or the daemon stops): the files closed,
 * the result beside them when the routine stored one. */
static void rec_end(struct ra_worker *w)
{
	struct ra_recording *rec = w->rec;
	struct ra_routine *r = w->rt;
	char err[700], path[300], why[300];
	if (!rec->open)
		return; /* stopped by an error, already said */
	size_t len = 0;
	char *res = NULL;
	if (r->rstate == RA_ROUTINE_COMPLETED && r->have_result) {
		snprintf(path, sizeof path, "%s/result.json", r->state_dir);
		res = ra_read_file_alloc(path, 1 << 20, &len, why, sizeof why);
	}
	unsigned long frames = (unsigned long)rec->frames, packets = (unsigned long)rec->packets;
	if (ra_recording_end(rec, res, len, err, sizeof err))
		note(w, RA_MSG_WARN, "the routine's recording is incomplete: %s", err);
	else
		note(w, RA_MSG_NOTICE, "recorded the routine: %lu radar frames, %lu LiDAR packets%s in %s", frames, packets,
		     res ? " and its result" : "", rec->path);
	free(res);
}

int ra_worker_reports(struct ra_worker *w, const char *config, const char *can, const char *lidar)
{
	if (strlen(config) >= sizeof w->rep_config || strlen(can) >= sizeof w->rep_can ||
	    strlen(lidar) >= sizeof w->rep_lidar)
		return -ENAMETOOLONG;
	strcpy(w->rep_config, config);
	strcpy(w->rep_can, can);
	strcpy(w->rep_lidar, lidar);
	w->rep = true;
	int k = ra_reports_sweep(w->rt->state_dir);
	if (k > 0)
		ra_routine_say(w->rt, RA_MSG_NOTICE, "removed %d unfinished report director%s left by a crash", k,
			       k == 1 ? "y" : "ies");
	if (ra_reports_latest(w->rt->state_dir, w->rep_latest))
		w->rep_latest[0] = 0;
	return 0;
}

/* Worker: the ended routine's report, radalign check's files, in its own
 * directory; the oldest beyond daemon.reports_keep removed. */
static void rep_write(struct ra_worker *w)
{
	struct ra_routine *r = w->rt;
	struct ra_check_result *c = malloc(sizeof *c);
	struct ra_check_outcome *o = malloc(sizeof *o);
	char err[700], name[RA_REPORT_NAME_MAX], why[300];
	if (!c || !o) {
		note(w, RA_MSG_WARN, "the routine's report is not written: out of memory");
		goto out;
	}
	ra_routine_report(r, c, o);
	c->config = w->rep_config, c->can = w->rep_can, c->lidar = w->rep_lidar;
	struct ra_check_header *h = &c->header;
	memset(h, 0, sizeof *h);
	h->vehicle = r->cfg.vehicle.vin, h->radar_part = r->cfg.vehicle.radar_part;
	h->radar_serial = r->cfg.vehicle.radar_serial;
	h->time_s = r->started_utc;
	h->program = "radalignd";
	size_t len;
	char *bytes = ra_read_file_alloc(w->rep_config, 1 << 20, &len, why, sizeof why);
	if (bytes)
		ra_sha256_hex(bytes, len, h->config_sha256);
	free(bytes);
	if (ra_run_id_new(h->run_id, err, sizeof err) ||
	    ra_reports_write(r->state_dir, r->started_utc, c, name, err, sizeof err)) {
		note(w, RA_MSG_WARN, "the routine's report is not written: %s", err);
		goto out;
	}
	pthread_mutex_lock(&w->mu);
	memcpy(w->rep_latest, name, sizeof name);
	pthread_mutex_unlock(&w->mu);
	note(w, RA_MSG_NOTICE, "the routine's report: %s/" RA_REPORTS_DIR "/%s/report.html", r->state_dir, name);
	if (ra_reports_prune(r->state_dir, r->cfg.daemon.reports_keep, err, sizeof err) < 0)
		note(w, RA_MSG_WARN, "old reports: %s", err);
out:
	free(c);
	free(o);
}

/* Worker: a routine that computes (workshop, drive-only; not the
 * self-test, not the adjustment, which judge nothing) has a report
 * once it ends, with a verdict or the reason it stopped short. */
static void rep_sync(struct ra_worker *w)
{
	const struct ra_routine *r = w->rt;
	bool on = ra_routine_running(r) && r->mode != RA_ROUTINE_SELFTEST && r->mode != RA_ROUTINE_ADJUST;
	if (!w->rep || on == w->rep_on)
		return;
	w->rep_on = on;
	if (!on && r->cfg.daemon.reports_keep > 0)
		rep_write(w);
}

/* Worker: a routine that computes (workshop, drive-only) is recorded from
 * its start (the core was just reset) to its end; its report at the end. */
static void rec_sync(struct ra_worker *w)
{
	rep_sync(w);
	if (!w->rec)
		return;
	const struct ra_routine *r = w->rt;
	bool on = ra_routine_running(r) && r->mode != RA_ROUTINE_SELFTEST && r->mode != RA_ROUTINE_ADJUST;
	if (on == w->rec_on)
		return;
	w->rec_on = on;
	if (!on) {
		rec_end(w);
		return;
	}
	char err[700];
	if (ra_recording_begin(w->rec, w->rec_dir, time(NULL), w->rec_iface, err, sizeof err))
		note(w, RA_MSG_WARN, "the routine is not recorded: %s", err);
	else
		note(w, RA_MSG_NOTICE, "recording the routine to %s", w->rec->path);
}

/* Worker: one item into the recording; a write error ends the recording,
 * not the routine. */
static void rec_item(struct ra_worker *w, const struct ra_item *it)
{
	if (!w->rec || !w->rec->open)
		return;
	char err[700];
	int rc = it->kind == RA_ITEM_CAN ? ra_recording_can(w->rec, &it->u.can, err, sizeof err)
					 : ra_recording_lidar(w->rec, &it->u.lidar, err, sizeof err);
	if (rc && !w->rec->open)
		note(w, RA_MSG_WARN, "the routine's recording stopped (the routine goes on): %s", err);
}

/* Worker: one command, the routine's answer (0 or an NRC). */
static int run_cmd(struct ra_worker *w, int cmd, uint32_t arg, void (*call)(void *), void *ctx)
{
	switch (cmd) {
	case RA_CMD_START: return ra_routine_start(w->rt, (uint8_t)arg, ra_mono_s());
	case RA_CMD_STOP: return ra_routine_stop(w->rt);
	case RA_CMD_CLEAR: return ra_routine_clear_dtcs(w->rt, arg, ra_mono_s());
	case RA_CMD_CALL: call(ctx); return 0;
	default: return 0;
	}
}

/* Worker: the mailbox's command, if one waits; true when one ran. */
static bool take_cmd(struct ra_worker *w)
{
	pthread_mutex_lock(&w->mu);
	int cmd = w->cmd_done ? RA_CMD_NONE : w->cmd;
	uint32_t arg = w->cmd_arg;
	void (*call)(void *) = w->call;
	void *ctx = w->call_ctx;
	pthread_mutex_unlock(&w->mu);
	if (cmd == RA_CMD_NONE)
		return false;
	int rc = run_cmd(w, cmd, arg, call, ctx); /* outside the lock: a clear writes to storage */
	rec_sync(w);
	publish(w);
	/* the wake-up is counted before the answer can be seen: a loop that
	 * takes the answer (ra_worker_post) and then reads the eventfd finds
	 * it there, never a count written after its read that nobody takes */
	uint64_t one = 1;
	pthread_mutex_lock(&w->mu);
	w->cmd_rc = rc;
	w->cmd_done = true;
	if (write(w->efd, &one, sizeof one) < 0) {
		/* the counter is full: the loop has a wake-up pending anyway */
	}
	pthread_cond_signal(&w->answered);
	pthread_mutex_unlock(&w->mu);
	return true;
}

/* Worker: up to BATCH items in ring order. Replay ticks the routine on the
 * data's clock after each item, as the feeder's own order has it, so a
 * fast replay decides exactly as a paced one (and as radalign check). */
static unsigned drain(struct ra_worker *w)
{
	struct ra_routine *r = w->rt;
	unsigned n = 0;
	for (const struct ra_item *it; n < BATCH && (it = ra_ring_peek(&w->ring)); n++) {
		uint8_t kind = it->kind; /* the slot is the loop's again once popped */
		rec_sync(w);
		bool data = kind == RA_ITEM_CAN || kind == RA_ITEM_LIDAR;
		if (data)
			rec_item(w, it);
		if (kind == RA_ITEM_CAN)
			ra_routine_can(r, &it->u.can, it->mono);
		else if (kind == RA_ITEM_LIDAR)
			ra_routine_lidar(r, &it->u.lidar, it->mono);
		else {
			ra_routine_end_of_data(r, ra_mono_s());
			w->ended_w = kind == RA_ITEM_END;
			w->passes_w += kind == RA_ITEM_PASS_END;
		}
		ra_ring_pop(&w->ring);
		if (r->replay && data && r->t_data >= w->data_tick) {
			w->data_tick = r->t_data + w->tick_s;
			ra_routine_tick(r, ra_mono_s());
		}
	}
	rec_sync(w);
	return n;
}

/* Worker: sleep until an item, a command, the quit or the next tick. */
static void idle(struct ra_worker *w)
{
	double until = w->rt->replay ? ra_mono_s() + 0.05 : w->next_tick;
	struct timespec ts = {.tv_sec = (time_t)until, .tv_nsec = (long)((until - (double)(time_t)until) * 1e9)};
	pthread_mutex_lock(&w->mu);
	while (!w->quit && !w->kick && !(w->cmd != RA_CMD_NONE && !w->cmd_done) && !ra_ring_peek(&w->ring))
		if (pthread_cond_timedwait(&w->cv, &w->mu, &ts) == ETIMEDOUT)
			break;
	w->kick = false;
	pthread_mutex_unlock(&w->mu);
}

static bool quitting(struct ra_worker *w)
{
	pthread_mutex_lock(&w->mu);
	bool q = w->quit;
	pthread_mutex_unlock(&w->mu);
	return q;
}

static void *worker_main(void *arg)
{
	struct ra_worker *w = arg;
	struct ra_routine *r = w->rt;
	w->next_tick = ra_mono_s();
	rec_sync(w); /* a routine started before the worker (--start) */
	while (!quitting(w)) {
		bool busy = take_cmd(w);
		busy |= drain(w) > 0;
		double now = ra_mono_s();
		if (!r->replay && now >= w->next_tick) {
			ra_routine_tick(r, now);
			w->next_tick = now + w->tick_s;
			rec_sync(w);
		}
		publish(w);
		if (!busy)
			idle(w);
	}
	if (w->rec && w->rec_on) { /* stopped with a routine running: what it had */
		w->rec_on = false;
		rec_end(w);
	}
	return NULL;
}

int ra_worker_start(struct ra_worker *w)
{
	publish(w);
	int rc = pthread_create(&w->th, NULL, worker_main, w);
	if (rc)
		return -rc;
	w->started = true;
	return 0;
}

void ra_worker_stop(struct ra_worker *w)
{
	if (!w->started)
		return;
	ra_routine_cancel(w->rt);
	pthread_mutex_lock(&w->mu);
	w->quit = true;
	pthread_cond_signal(&w->cv);
	pthread_mutex_unlock(&w->mu);
	pthread_join(w->th, NULL);
	w->started = false;
	publish(w);
}

static bool push(struct ra_worker *w, struct ra_item *it)
{
	if (!it) {
		w->dropped++;
		return false;
	}
	ra_ring_push(&w->ring);
	return true;
}

bool ra_worker_push_can(struct ra_worker *w, const struct ra_can_frame *f, double mono)
{
	struct ra_item *it = ra_ring_reserve(&w->ring);
	if (it) {
		it->kind = RA_ITEM_CAN;
		it->mono = mono;
		it->u.can = *f;
	}
	return push(w, it);
}

bool ra_worker_push_lidar(struct ra_worker *w, const struct ra_lidar_packet *p, double mono)
{
	struct ra_item *it = ra_ring_reserve(&w->ring);
	if (it) {
		it->kind = RA_ITEM_LIDAR;
		it->mono = mono;
		/* the header and the bytes used, not the whole 1500-byte buffer */
		memcpy(&it->u.lidar, p, offsetof(struct ra_lidar_packet, data) + p->len);
	}
	return push(w, it);
}

bool ra_worker_push_end(struct ra_worker *w)
{
	struct ra_item *it = ra_ring_reserve(&w->ring);
	if (!it)
		return false;
	it->kind = RA_ITEM_END;
	ra_ring_push(&w->ring);
	return true;
}

bool ra_worker_push_pass_end(struct ra_worker *w)
{
	struct ra_item *it = ra_ring_reserve(&w->ring);
	if (!it)
		return false;
	it->kind = RA_ITEM_PASS_END;
	ra_ring_push(&w->ring);
	return true;
}

void ra_worker_kick(struct ra_worker *w)
{
	pthread_mutex_lock(&w->mu);
	w->kick = true;
	pthread_cond_signal(&w->cv);
	pthread_mutex_unlock(&w->mu);
}

int ra_worker_post(struct ra_worker *w, int cmd, uint32_t arg, void (*call)(void *), void *ctx, double wait_s,
		   int *rc)
{
	if (!w->started) { /* no worker: the loop owns the routine */
		*rc = run_cmd(w, cmd, arg, call, ctx);
		return 1;
	}
	pthread_mutex_lock(&w->mu);
	if (w->cmd != RA_CMD_NONE) {
		pthread_mutex_unlock(&w->mu);
		return -EBUSY;
	}
	w->cmd = cmd, w->cmd_arg = arg, w->call = call, w->call_ctx = ctx;
	w->cmd_done = false;
	pthread_cond_signal(&w->cv);
	double until = ra_mono_s() + wait_s;
	struct timespec ts = {.tv_sec = (time_t)until, .tv_nsec = (long)((until - (double)(time_t)until) * 1e9)};
	while (!w->cmd_done && wait_s > 0)
		if (pthread_cond_timedwait(&w->answered, &w->mu, &ts) == ETIMEDOUT)
			break;
	pthread_mutex_unlock(&w->mu);
	return ra_worker_answer(w, rc);
}

int ra_worker_answer(struct ra_worker *w, int *rc)
{
	pthread_mutex_lock(&w->mu);
	int done = w->cmd != RA_CMD_NONE && w->cmd_done;
	if (done) {
		*rc = w->cmd_rc;
		w->cmd = RA_CMD_NONE;
		w->cmd_done = false;
	}
	pthread_mutex_unlock(&w->mu);
	if (done) {
		uint64_t x;
		if (read(w->efd, &x, sizeof x) < 0) {
			/* nothing to drain */
		}
	}
	return done;
}

int ra_worker_woken(struct ra_worker *w, bool want_answer, int *rc)
{
	/* the count taken first, wanted or not: the loop's epoll is
	 * level-triggered, and a count left there would make every epoll_wait
	 * return at once until the next answer (issue 18). An answer given
	 * after this read writes a new count: the next round sees it. */
	uint64_t x;
	if (read(w->efd, &x, sizeof x) < 0) {
		/* empty: an answer taken by ra_worker_post read it already */
	}
	return want_answer ? ra_worker_answer(w, rc) : 0;
}
