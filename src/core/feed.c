/* SPDX-License-Identifier: Apache-2.0 */
/* The feeder (see feed.h): the radar, the LiDAR and the camera's frames
 * merged by their timestamps. The camera's frames come through
 * f->cam.frame, set by ra_feed_camera_open (feed_camera.c, with the file
 * runner), so the feeder links no camera code. */
#include "core/feed.h"
#include "radalign/can_drivers.h"

#include <errno.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void ra_feed_init(struct ra_feed *f, struct ra_core *core, struct ra_can_source *can, struct ra_lidar_source *lidar,
		  const struct ra_feed_sink *sink)
{
	memset(f, 0, sizeof *f);
	f->core = core;
	f->can = can;
	f->lidar = lidar;
	if (sink)
		f->sink = *sink;
	f->can_ended = !can;
	f->lidar_ended = !lidar;
}

void ra_feed_set_live(struct ra_feed *f)
{
	f->live = true;
	f->live_can_max = f->live_lidar_max = INT64_MIN;
}

/* Live: t to the microsecond, then no earlier than lo (feed.h). */
static int64_t live_stamp(struct ra_feed *f, int64_t t, int64_t lo)
{
	int64_t q = t - ((t % 1000) + 1000) % 1000; /* floor, negative times too */
	if (q >= lo)
		return q;
	f->live_restamped++;
	if (lo - q > f->live_shift_max_ns)
		f->live_shift_max_ns = lo - q;
	return lo;
}

/* Live: the held item's stamp as the order it is delivered in needs. */
static void live_restamp_can(struct ra_feed *f)
{
	/* strictly after every LiDAR packet delivered: the next microsecond */
	int64_t lo = f->live_lidar_max == INT64_MIN ? INT64_MIN : f->live_lidar_max + 1000;
	f->frame.t_ns = live_stamp(f, f->frame.t_ns, lo);
	if (f->frame.t_ns > f->live_can_max)
		f->live_can_max = f->frame.t_ns;
}

static void live_restamp_lidar(struct ra_feed *f)
{
	f->pkt.t_ns = live_stamp(f, f->pkt.t_ns, f->live_can_max);
	if (f->pkt.t_ns > f->live_lidar_max)
		f->live_lidar_max = f->pkt.t_ns;
}

void ra_feed_free(struct ra_feed *f)
{
	free(f->cam.f);
	f->cam.f = NULL;
	f->cam.n = f->cam.next = 0;
}

/* Each source's next item, when it has one ready; a paused source stays
 * neither held nor ended. */
static void refill(struct ra_feed *f)
{
	if (!f->have_frame && !f->can_ended) {
		int rc = f->can->ops->read(f->can, &f->frame);
		if (rc == 0)
			f->have_frame = true;
		else if (rc != -EAGAIN && !f->live)
			f->can_ended = true;
	}
	if (!f->have_pkt && !f->lidar_ended) {
		int rc = f->lidar->ops->read(f->lidar, &f->pkt);
		if (rc == 0)
			f->have_pkt = true;
		else if (rc != -EAGAIN && !f->live)
			f->lidar_ended = true;
	}
}

/* The earliest due of the paused sources, -1 when none says. */
static int64_t paused_due(const struct ra_feed *f, bool can_wait, bool lidar_wait)
{
	int64_t due = -1, a = can_wait ? f->can->ops->next_due_ns(f->can) : -1;
	int64_t b = lidar_wait ? f->lidar->ops->next_due_ns(f->lidar) : -1;
	if (a >= 0)
		due = a;
	if (b >= 0 && (due < 0 || b < due))
		due = b;
	return due;
}

/* One item to its place: the earliest of the three (ties: radar, LiDAR, camera). */
static void feed_one(struct ra_feed *f)
{
	double tf = f->have_frame ? f->frame.t_ns / 1e9 : INFINITY, tp = f->have_pkt ? f->pkt.t_ns / 1e9 : INFINITY;
	double tc = f->cam.next < f->cam.n ? f->cam.f[f->cam.next].t : INFINITY;
	if (f->have_frame && (!f->have_pkt || f->frame.t_ns <= f->pkt.t_ns) && tf <= tc) {
		f->have_frame = false;
		if (f->live)
			live_restamp_can(f);
		if (f->sink.can)
			f->sink.can(f->sink.ctx, &f->frame);
		else
			ra_core_can(f->core, &f->frame);
	} else if (f->have_pkt && tp <= tc) {
		f->have_pkt = false;
		if (f->live)
			live_restamp_lidar(f);
		if (f->sink.lidar)
			f->sink.lidar(f->sink.ctx, &f->pkt);
		else
			ra_core_lidar(f->core, &f->pkt);
	} else {
		f->cam.frame(f->core, &f->cam);
	}
}

enum ra_feed_status ra_feed_step(struct ra_feed *f, unsigned max_items, int64_t *due_ns)
{
	for (unsigned k = 0; k < max_items; k++) {
		refill(f);
		if (f->live) {
			if (!f->have_frame && !f->have_pkt) {
				*due_ns = -1;
				return RA_FEED_WAIT;
			}
			feed_one(f);
			continue;
		}
		/* a source that is only paused may hold the earliest item: wait for it */
		bool can_wait = !f->have_frame && !f->can_ended, lidar_wait = !f->have_pkt && !f->lidar_ended;
		if (can_wait || lidar_wait) {
			*due_ns = paused_due(f, can_wait, lidar_wait);
			return RA_FEED_WAIT;
		}
		if (!f->have_frame && !f->have_pkt && f->cam.next >= f->cam.n)
			return RA_FEED_ENDED;
		feed_one(f);
	}
	return RA_FEED_MORE;
}
