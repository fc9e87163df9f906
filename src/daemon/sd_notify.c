/* SPDX-License-Identifier: Apache-2.0 */
/* See sd_notify.h. */
#include "daemon/sd_notify.h"

#include <errno.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

int ra_notify_open(struct ra_notify *n)
{
	memset(n, 0, sizeof *n);
	n->fd = -1;
	const char *wd = getenv("WATCHDOG_USEC"), *wpid = getenv("WATCHDOG_PID");
	if (wd && (!wpid || strtol(wpid, NULL, 10) == (long)getpid()))
		n->watchdog_usec = strtoull(wd, NULL, 10);
	const char *s = getenv("NOTIFY_SOCKET");
	if (!s || !*s)
		return 0;
	size_t len = strlen(s);
	if ((s[0] != '/' && s[0] != '@') || len >= sizeof n->path)
		return -EINVAL;
	memcpy(n->path, s, len);
	if (s[0] == '@')
		n->path[0] = 0; /* the abstract namespace */
	n->path_len = (unsigned)len;
	n->fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	return n->fd < 0 ? -errno : 0;
}

int ra_notify_send(struct ra_notify *n, const char *text)
{
	if (n->fd < 0)
		return 0;
	struct sockaddr_un a;
	memset(&a, 0, sizeof a);
	a.sun_family = AF_UNIX;
	memcpy(a.sun_path, n->path, n->path_len);
	socklen_t alen = (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n->path_len + (n->path[0] ? 1 : 0));
	ssize_t w = sendto(n->fd, text, strlen(text), MSG_NOSIGNAL, (struct sockaddr *)&a, alen);
	return w < 0 ? -errno : 0;
}

int ra_notify_status(struct ra_notify *n, const char *fmt, ...)
{
	char buf[512];
	int k = snprintf(buf, sizeof buf, "STATUS=");
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(buf + k, sizeof buf - (size_t)k, fmt, ap);
	va_end(ap);
	for (char *p = buf; *p; p++)
		if (*p == '\n')
			*p = ' ';
	return ra_notify_send(n, buf);
}

void ra_notify_close(struct ra_notify *n)
{
	if (n->fd >= 0)
		close(n->fd);
	n->fd = -1;
}
