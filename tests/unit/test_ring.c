/* SPDX-License-Identifier: Apache-2.0 */
/* The event loop → core worker ring (src/daemon/ring.h) across two
 * threads: every item arrives, whole and in order, and a full ring refuses
 * (the back-pressure the replay relies on). Run under ThreadSanitizer too
 * (make check's tsan tier). */
#include "harness.h"
#include "daemon/ring.h"

#include <pthread.h>
#include <string.h>

#define N 200000

static struct ra_ring q;
static unsigned long bad, got;

static void *consumer(void *arg)
{
	(void)arg;
	while (got < N) {
		const struct ra_item *it = ra_ring_peek(&q);
		if (!it)
			continue;
		int64_t k = it->u.can.t_ns;
		if (it->kind != RA_ITEM_CAN || k != (int64_t)got || it->u.can.data[0] != (uint8_t)k ||
		    it->u.can.data[63] != (uint8_t)(k >> 8))
			bad++;
		got++;
		ra_ring_pop(&q);
	}
	return NULL;
}

int main(void)
{
	CHECK(ra_ring_init(&q, 100) == 0 && q.cap == 128, "a power of two: %zu", q.cap);
	int slots = 0;
	for (int k = 0; k < 128; k++)
		if (ra_ring_reserve(&q)) {
			slots++;
			ra_ring_push(&q);
		}
	CHECK(slots == 128, "128 slots: %d", slots);
	CHECK(ra_ring_space(&q) == 0 && ra_ring_reserve(&q) == NULL, "a full ring refuses");
	for (int k = 0; k < 128; k++)
		ra_ring_pop(&q);
	CHECK(ra_ring_space(&q) == 128 && ra_ring_peek(&q) == NULL, "empty again");

	pthread_t th;
	CHECK(pthread_create(&th, NULL, consumer, NULL) == 0, "consumer");
	unsigned long full = 0;
	for (int64_t k = 0; k < N;) {
		struct ra_item *it = ra_ring_reserve(&q);
		if (!it) {
			full++;
			continue;
		}
		memset(it, 0, sizeof *it);
		it->kind = RA_ITEM_CAN;
		it->u.can.t_ns = k;
		it->u.can.data[0] = (uint8_t)k;
		it->u.can.data[63] = (uint8_t)(k >> 8);
		ra_ring_push(&q);
		k++;
	}
	pthread_join(th, NULL);
	printf("%d items through a ring of %zu, the producer held back %lu times\n", N, q.cap, full);
	CHECK(got == N && bad == 0, "all %lu in order and whole (%lu wrong)", got, bad);
	ra_ring_free(&q);
	return t_finish();
}
