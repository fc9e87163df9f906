/* SPDX-License-Identifier: Apache-2.0 */
/* The feeder: the one place that merges the sources by time. A radar CAN
 * source, a LiDAR source and (for radalign check) a camera's recorded frames
 * go into the streaming core, or into a sink that forwards them (the
 * daemon's routine), in timestamp order. The work is cut in bounded steps so
 * an event loop can call it between its other duties; radalign check steps
 * it to the end. A source that is only paused (a replay at the recorded
 * pace: read gives -EAGAIN) is waited for, so the merge stays in order.
 * Live (ra_feed_set_live), a silent source is not waited for: each step
 * delivers what the sources hold now, the earliest first, and no source
 * ever ends (a socket's error is its driver's to recover from). So that a
 * recording of what live delivered merges back to the very same order (the
 * daemon's routine and radalign check on its recording, the same answer),
 * live stamps are kept to the microsecond (candump -l's and pcap's
 * resolution), a LiDAR packet is stamped no earlier than any radar frame
 * delivered before it, and a radar frame later than every LiDAR packet
 * before it (the merge's ties go to the radar): an item that came in late
 * (its socket was read after the other's newer item) takes the stamp that
 * keeps the order, counted in live_restamped.
 *
 * Owned by one thread (the daemon's event loop, or the CLI). The sources
 * are borrowed: the caller opens and closes them. */
#ifndef RADALIGN_FEED_H
#define RADALIGN_FEED_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/camera_files.h"
#include "radalign/core.h"

/* Where the items go; NULL functions: straight into the core. */
struct ra_feed_sink {
	void (*can)(void *ctx, const struct ra_can_frame *f);
	void (*lidar)(void *ctx, const struct ra_lidar_packet *p);
	void *ctx;
};

/* The camera's recorded frames: DIR itself, or DIR/camera of a session. */
struct ra_feed_camera {
	char dir[4096];
	struct ra_camera_frame *f;
	size_t n, next;
	/* the next frame to the core (feed_camera.c, set with the frames) */
	void (*frame)(struct ra_core *core, struct ra_feed_camera *ci);
};

struct ra_feed {
	struct ra_core *core;
	struct ra_can_source *can;     /* may be NULL */
	struct ra_lidar_source *lidar; /* may be NULL */
	struct ra_feed_sink sink;
	bool live;                     /* ra_feed_set_live */
	bool have_frame, have_pkt, can_ended, lidar_ended;
	struct ra_can_frame frame;     /* the next item of each source */
	struct ra_lidar_packet pkt;
	struct ra_feed_camera cam;     /* n == 0: no camera */
	/* live: the latest stamps delivered per source, and what was moved */
	int64_t live_can_max, live_lidar_max;
	uint64_t live_restamped;
	int64_t live_shift_max_ns;
};

enum ra_feed_status {
	RA_FEED_MORE,  /* the step's budget is spent: call again now */
	RA_FEED_WAIT,  /* a paced source is not due yet (*due_ns says when, -1: unknown) */
	RA_FEED_ENDED, /* every source has ended */
};

/* sink may be NULL (the core). */
void ra_feed_init(struct ra_feed *f, struct ra_core *core, struct ra_can_source *can, struct ra_lidar_source *lidar,
		  const struct ra_feed_sink *sink);
/* Live sources (sockets): never wait for a silent one; RA_FEED_WAIT (with
 * *due_ns -1) once neither holds an item. */
void ra_feed_set_live(struct ra_feed *f);
/* Add the camera's frames (dir: the camera directory, or a session holding
 * camera/) and turn the core's camera on with their frame period (the
 * median step). -errno and err. In feed_camera.c (libradalign-camera.a). */
int ra_feed_camera_open(struct ra_feed *f, const char *dir, char *err, size_t errlen);
/* At most max_items items, in time order. *due_ns (CLOCK_MONOTONIC ns) is
 * set with RA_FEED_WAIT. */
enum ra_feed_status ra_feed_step(struct ra_feed *f, unsigned max_items, int64_t *due_ns);
void ra_feed_free(struct ra_feed *f);

#endif
