/* SPDX-License-Identifier: Apache-2.0 */
/* The hand-off from radalignd's event loop to its core worker: a bounded
 * single-producer, single-consumer ring of fixed-size items (a CAN frame, a
 * LiDAR packet, or the end of a replay), taken in one allocation at start.
 * The producer (the event loop) owns head and the slots from tail to head's
 * free side; the consumer (the worker) owns tail and the filled slots. Each
 * publishes its index with release and reads the other's with acquire, so
 * a slot's bytes are seen whole. Nothing here blocks: the worker's waiting
 * is the daemon's business (a condition variable in daemon.c). */
#ifndef RADALIGN_RING_H
#define RADALIGN_RING_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/can_source.h"
#include "radalign/lidar_source.h"

/* RA_ITEM_PASS_END: the end of one pass of a repeated replay (the routine
 * sees the end of data; the replay goes on) */
enum ra_item_kind { RA_ITEM_CAN, RA_ITEM_LIDAR, RA_ITEM_END, RA_ITEM_PASS_END };

struct ra_item {
	uint8_t kind;  /* enum ra_item_kind */
	double mono;   /* when the loop received it (CLOCK_MONOTONIC s): liveness is about arrival */
	union {
		struct ra_can_frame can;
		struct ra_lidar_packet lidar;
	} u;
};

struct ra_ring {
	struct ra_item *slot;
	size_t cap;                /* a power of two */
	atomic_size_t head, tail;  /* free-running counts: pushed, popped */
};

/* cap: rounded up to a power of two. -ENOMEM. */
int ra_ring_init(struct ra_ring *q, size_t cap);
void ra_ring_free(struct ra_ring *q);
/* Producer: the free slots (a lower bound: the consumer may free more). */
size_t ra_ring_space(struct ra_ring *q);
/* Producer: the slot to fill, or NULL when full; ra_ring_push publishes it. */
struct ra_item *ra_ring_reserve(struct ra_ring *q);
void ra_ring_push(struct ra_ring *q);
/* Consumer: the oldest item, or NULL when empty; ra_ring_pop releases it. */
const struct ra_item *ra_ring_peek(struct ra_ring *q);
void ra_ring_pop(struct ra_ring *q);

#endif
