/* SPDX-License-Identifier: Apache-2.0 */
/* The systemd notification protocol without libsystemd: one datagram of
 * "KEY=VALUE\n" lines to the AF_UNIX socket named by $NOTIFY_SOCKET (a path,
 * or '@' for the abstract namespace). Without the variable every call is a
 * no-op that succeeds, so the daemon runs the same outside systemd. */
#ifndef RADALIGN_SD_NOTIFY_H
#define RADALIGN_SD_NOTIFY_H

#include <stdint.h>

struct ra_notify {
	int fd;           /* -1: not under systemd (or the socket is unusable) */
	char path[108];
	unsigned path_len;
	uint64_t watchdog_usec; /* from $WATCHDOG_USEC when $WATCHDOG_PID is ours or unset; 0: none */
};

/* Reads the environment. 0, or -errno when $NOTIFY_SOCKET is set but
 * unusable (then every send is skipped). */
int ra_notify_open(struct ra_notify *n);
/* Send text (e.g. "READY=1\nSTATUS=collecting"). 0 or -errno. */
int ra_notify_send(struct ra_notify *n, const char *text);
/* "STATUS=..." with printf formatting; newlines in the status are replaced. */
int ra_notify_status(struct ra_notify *n, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void ra_notify_close(struct ra_notify *n);

#endif
