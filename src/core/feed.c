/* The feeder (see feed.h): the radar, the LiDAR and the camera's frames
 * merged by their timestamps. The camera's frames come through
 * f->cam.frame, set by ra_feed_camera_open (feed_camera.c, with the file
 * runner), so the feeder links no camera code. */
#include "core/feed.h"
#include "radalign/can_drivers.h"

#include <errno.h>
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
		if (f->sink.can)
			f->sink.can(f->sink.ctx, &f->frame);
		else
			ra_core_can(f->core, &f->frame);
	} else if (f->have_pkt && tp <= tc) {
		f->have_pkt = false;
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
