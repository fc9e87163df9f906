/* SPDX-License-Identifier: Apache-2.0 */
/* The loop → worker ring: see ring.h. */
#include "daemon/ring.h"

#include <errno.h>
#include <stdlib.h>

int ra_ring_init(struct ra_ring *q, size_t cap)
{
	size_t c = 1;
	while (c < cap)
		c <<= 1;
	q->slot = calloc(c, sizeof *q->slot);
	q->cap = q->slot ? c : 0;
	atomic_init(&q->head, 0);
	atomic_init(&q->tail, 0);
	return q->slot ? 0 : -ENOMEM;
}

void ra_ring_free(struct ra_ring *q)
{
	free(q->slot);
	q->slot = NULL;
	q->cap = 0;
}

size_t ra_ring_space(struct ra_ring *q)
{
	size_t h = atomic_load_explicit(&q->head, memory_order_relaxed);
	size_t t = atomic_load_explicit(&q->tail, memory_order_acquire);
	return q->cap - (h - t);
}

struct ra_item *ra_ring_reserve(struct ra_ring *q)
{
	if (!ra_ring_space(q))
		return NULL;
	size_t h = atomic_load_explicit(&q->head, memory_order_relaxed);
	return &q->slot[h & (q->cap - 1)];
}

void ra_ring_push(struct ra_ring *q)
{
	size_t h = atomic_load_explicit(&q->head, memory_order_relaxed);
	atomic_store_explicit(&q->head, h + 1, memory_order_release);
}

const struct ra_item *ra_ring_peek(struct ra_ring *q)
{
	size_t t = atomic_load_explicit(&q->tail, memory_order_relaxed);
	size_t h = atomic_load_explicit(&q->head, memory_order_acquire);
	return t == h ? NULL : &q->slot[t & (q->cap - 1)];
}

void ra_ring_pop(struct ra_ring *q)
{
	size_t t = atomic_load_explicit(&q->tail, memory_order_relaxed);
	atomic_store_explicit(&q->tail, t + 1, memory_order_release);
}
