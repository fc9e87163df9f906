/* SPDX-License-Identifier: Apache-2.0 */
/* The SocketCAN source on a real kernel (run inside the VM by guest.sh):
 * kernel filters, kernel timestamps, the drop counter, bring-up through
 * libsocketcan, the interface going down and up, and disappearing. Peers are
 * can-utils (cansend, cangen). usage: test_socketcan IFACE */
#include "harness.h"

#include "radalign/can_drivers.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const char *ifc;

static void sh(const char *fmt, const char *arg)
{
	char cmd[256];
	snprintf(cmd, sizeof cmd, fmt, arg, arg);
	if (system(cmd) != 0)
		fprintf(stderr, "note: '%s' failed\n", cmd);
}

/* Read everything available within ms; returns the count, last frame in *last. */
static int drain(struct ra_can_source *s, int ms, struct ra_can_frame *last, int *errors)
{
	int n = 0;
	struct timespec t0, t;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		struct ra_can_frame f;
		int rc = s->ops->read(s, &f);
		if (rc == 0) {
			n++;
			if (last)
				*last = f;
			continue;
		}
		if (rc != -EAGAIN && errors)
			(*errors)++;
		clock_gettime(CLOCK_MONOTONIC, &t);
		long el = (t.tv_sec - t0.tv_sec) * 1000 + (t.tv_nsec - t0.tv_nsec) / 1000000;
		if (el >= ms)
			return n;
		struct pollfd p = {.fd = s->ops->fd(s), .events = POLLIN};
		if (p.fd >= 0)
			poll(&p, 1, 20);
		else
			usleep(20000);
	}
}

int main(int argc, char **argv)
{
	ifc = argc > 1 ? argv[1] : "vcan0";
	struct ra_can_source s;
	struct ra_can_frame f;
	const uint32_t ids[] = {0x70B, 0x70C};
	struct ra_socketcan_opts o = {.ids = ids, .n_ids = 2};

	CHECK(ra_socketcan_open(&s, "nosuchcan9", &o) == -ENODEV, "missing interface: -ENODEV");
	CHECK(ra_socketcan_open(&s, ifc, &o) == 0, "open %s", ifc);

	/* filters and timestamps */
	sh("cansend %s 123#01; cansend %s 70C#0102030405060708", ifc);
	int n = drain(&s, 300, &f, NULL);
	struct timespec now;
	clock_gettime(CLOCK_REALTIME, &now);
	int64_t wall = (int64_t)now.tv_sec * 1000000000 + now.tv_nsec;
	CHECK(n == 1, "the kernel filter passed %d frames (want only 0x70C)", n);
	CHECK(f.id == 0x70C && f.len == 8 && f.data[7] == 8, "frame id %#x len %u", f.id, f.len);
	CHECK(f.t_ns > wall - 5000000000LL && f.t_ns <= wall, "kernel timestamp %lld vs now %lld", (long long)f.t_ns,
	      (long long)wall);
	s.ops->close(&s);

	/* the kernel's drop counter: a tiny receive buffer, a burst, then read */
	struct ra_socketcan_opts small = {.ids = ids, .n_ids = 2, .rcvbuf = 1};
	CHECK(ra_socketcan_open(&s, ifc, &small) == 0, "open small");
	sh("cangen %s -I 70C -L 8 -g 0 -n 500", ifc);
	n = drain(&s, 500, NULL, NULL);
	/* the kernel reports the drops with the next frame it delivers */
	sh("cansend %s 70C#00", ifc);
	n += drain(&s, 300, NULL, NULL) - 1;
	printf("burst of 500: %d received, %llu dropped by the kernel\n", n, (unsigned long long)s.stats.kernel_drops);
	CHECK(s.stats.kernel_drops > 0, "drops counted (%llu)", (unsigned long long)s.stats.kernel_drops);
	CHECK(n + (int)s.stats.kernel_drops == 500, "received + dropped = %llu", (unsigned long long)(n + s.stats.kernel_drops));
	s.ops->close(&s);

	/* bring-up through libsocketcan (vcan: stop/start work, no bitrate) */
	struct ra_socketcan_opts up = {.ids = ids, .n_ids = 2, .bring_up = true};
	CHECK(ra_socketcan_open(&s, ifc, &up) == 0, "bring-up open");
	sh("cansend %s 70B#01", ifc);
	CHECK(drain(&s, 300, &f, NULL) == 1 && f.id == 0x70B, "frame after bring-up");

	/* down and up again: the same source carries on */
	sh("ip link set %s down", ifc);
	int errors = 0;
	drain(&s, 200, NULL, &errors);
	sh("ip link set %s up", ifc);
	sh("cansend %s 70C#AA", ifc);
	n = drain(&s, 300, &f, &errors);
	CHECK(n == 1 && f.data[0] == 0xAA, "after down/up: %d frames (errors seen while down: %d)", n, errors);

	/* the interface disappears and comes back: reopened by name */
	sh("ip link del %s", ifc);
	drain(&s, 200, NULL, NULL);
	sh("ip link add dev %s type vcan && ip link set %s up", ifc);
	drain(&s, 200, NULL, NULL); /* the reopen happens on a read */
	sh("cansend %s 70C#BB", ifc);
	n = drain(&s, 300, &f, NULL);
	CHECK(n == 1 && f.data[0] == 0xBB, "after re-creation: %d frames, %llu reopens", n,
	      (unsigned long long)s.stats.reopens);
	CHECK(s.stats.reopens == 1, "one reopen (%llu)", (unsigned long long)s.stats.reopens);
	s.ops->close(&s);
	return t_finish();
}
