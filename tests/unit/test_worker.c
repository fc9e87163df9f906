/* SPDX-License-Identifier: Apache-2.0 */
/* The core worker's wake-up of the event loop (src/daemon/worker.h): its
 * eventfd is level-triggered in the loop's epoll, so a count nobody reads
 * makes every epoll_wait return at once, a busy loop (issue 18: the soak's
 * radalignd at 15-64 % of a core for whole replay passes under load). The
 * count must be taken on each wake-up, wanted or not, and an answer taken
 * by ra_worker_post must leave none behind. Wake-ups are counted, no time
 * is measured. */
#include "harness.h"
#include "radalign/config.h"
#include "daemon/routine.h"
#include "daemon/worker.h"

#include <poll.h>
#include <stdint.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/stat.h>
#include <unistd.h>

#define DIR_ T_TMP "worker"

static void noop(void *ctx)
{
	(*(unsigned *)ctx)++;
}

static bool readable(int fd)
{
	struct pollfd p = {.fd = fd, .events = POLLIN};
	return poll(&p, 1, 0) == 1 && (p.revents & POLLIN);
}

/* The loop's way: epoll_wait with no wait, the worker's event handed to
 * ra_worker_woken with no UDS request waiting. The wake-ups in `rounds`. */
static unsigned loop_wakeups(struct ra_worker *w, int ep, unsigned rounds)
{
	unsigned n = 0;
	for (unsigned k = 0; k < rounds; k++) {
		struct epoll_event ev;
		if (epoll_wait(ep, &ev, 1, 0) != 1)
			continue;
		n++;
		int rc;
		ra_worker_woken(w, false, &rc);
	}
	return n;
}

/* An answer the loop took (ra_worker_post) but whose wake-up came after
 * its read, as a worker preempted between the two does: one wake-up of
 * the loop, then quiet. */
static void test_late_wakeup(struct ra_worker *w)
{
	int ep = epoll_create1(EPOLL_CLOEXEC);
	struct epoll_event ev = {.events = EPOLLIN, .data.u32 = 6};
	CHECK(ep >= 0 && epoll_ctl(ep, EPOLL_CTL_ADD, w->efd, &ev) == 0, "epoll on the worker's eventfd");
	unsigned calls = 0;
	int rc = -1;
	CHECK(ra_worker_post(w, RA_CMD_CALL, 0, noop, &calls, 10.0, &rc) == 1 && rc == 0 && calls == 1,
	      "a command answered (rc %d, calls %u)", rc, calls);
	uint64_t one = 1;
	CHECK(write(w->efd, &one, sizeof one) == sizeof one, "the worker's late write");
	unsigned n = loop_wakeups(w, ep, 1000);
	CHECK(n == 1, "a late wake-up wakes the loop once, not on every round: %u of 1000 rounds", n);
	CHECK(!readable(w->efd), "nothing left to wake it");
	close(ep);
}

/* Each answer ra_worker_post takes leaves the eventfd empty: the worker
 * counts it before it lets the loop see the answer. */
static void test_post_leaves_none(struct ra_worker *w)
{
	unsigned calls = 0, answered = 0, left = 0;
	for (int k = 0; k < 2000; k++) {
		int rc = -1;
		if (ra_worker_post(w, RA_CMD_CALL, 0, noop, &calls, 10.0, &rc) != 1)
			continue;
		answered++;
		left += readable(w->efd);
		uint64_t x;
		if (read(w->efd, &x, sizeof x) < 0) {
			/* empty, as it should be */
		}
	}
	CHECK(answered == 2000 && calls == 2000, "2000 commands answered: %u (%u calls)", answered, calls);
	CHECK(left == 0, "no answer left a wake-up behind: %u of %u did", left, answered);
}

int main(void)
{
	static struct ra_config cfg;
	static struct ra_routine r;
	static struct ra_worker w;
	char err[512];
	mkdir(DIR_, 0777);
	unlink(DIR_ "/result.json");
	unlink(DIR_ "/dtc.json");
	ra_config_default(&cfg);
	CHECK(ra_routine_init(&r, &cfg, DIR_, 1000, err, sizeof err) == 0, "routine: %s", err);
	r.replay = true;
	CHECK(ra_worker_init(&w, &r, 0.1, 64) == 0, "worker init");
	CHECK(ra_worker_start(&w) == 0, "worker start");
	test_late_wakeup(&w);
	test_post_leaves_none(&w);
	ra_worker_stop(&w);
	ra_worker_free(&w);
	ra_routine_free(&r);
	return t_finish();
}
