/* SPDX-License-Identifier: Apache-2.0 */
/* SocketCAN (CAN_RAW) source, after can-utils' candump: kernel filters for
 * the layout's IDs, SO_TIMESTAMPNS receive times, the SO_RXQ_OVFL drop
 * counter (the kernel reports it with the next frame it delivers after the
 * drops), non-blocking reads. When the interface disappears (ENODEV) the
 * socket is reopened by name on the next read; ENETDOWN while it is down is
 * reported and the same socket carries on once it is up again. */
#include "radalign/can_drivers.h"

#include <errno.h>
#include <fcntl.h>
#include <libsocketcan.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

struct sock {
	int fd;
	char ifname[IFNAMSIZ];
	struct ra_socketcan_opts opts;
	uint32_t ids[RA_SOCKETCAN_MAX_FILTERS];
	uint32_t last_drops;
};

static int open_socket(struct sock *k)
{
	int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0)
		return -errno;
	int one = 1, rc = 0;
	unsigned idx = if_nametoindex(k->ifname);
	if (!idx) {
		rc = -ENODEV;
		goto fail;
	}
	if (k->opts.n_ids) {
		struct can_filter flt[RA_SOCKETCAN_MAX_FILTERS];
		for (size_t i = 0; i < k->opts.n_ids; i++) {
			flt[i].can_id = k->ids[i];
			/* exact standard IDs: data frames only */
			flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
		}
		if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(sizeof flt[0] * k->opts.n_ids))) {
			rc = -errno;
			goto fail;
		}
	}
	if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) ||
	    setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one)) {
		rc = -errno;
		goto fail;
	}
	if (k->opts.rcvbuf > 0 && setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &k->opts.rcvbuf, sizeof k->opts.rcvbuf)) {
		rc = -errno;
		goto fail;
	}
	struct sockaddr_can addr = {.can_family = AF_CAN, .can_ifindex = (int)idx};
	if (bind(fd, (struct sockaddr *)&addr, sizeof addr)) {
		rc = -errno;
		goto fail;
	}
	k->fd = fd;
	return 0;
fail:
	close(fd);
	return rc;
}

static int sock_read(struct ra_can_source *s, struct ra_can_frame *f)
{
	struct sock *k = s->priv;
	if (k->fd < 0) {
		/* the interface went away: try to come back */
		int rc = open_socket(k);
		if (rc)
			return rc == -ENODEV ? -EAGAIN : rc;
		s->stats.reopens++;
	}
	struct can_frame cf;
	char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t))];
	struct iovec iov = {.iov_base = &cf, .iov_len = sizeof cf};
	struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl, .msg_controllen = sizeof ctrl};
	ssize_t n = recvmsg(k->fd, &msg, 0);
	if (n < 0) {
		int e = errno;
		if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR)
			return -EAGAIN;
		s->stats.errors++;
		if (e == ENODEV) {
			close(k->fd);
			k->fd = -1;
		}
		return -e;
	}
	if ((size_t)n < sizeof cf) {
		s->stats.errors++;
		return -EBADMSG;
	}
	memset(f, 0, sizeof *f);
	for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
		if (c->cmsg_level != SOL_SOCKET)
			continue;
		if (c->cmsg_type == SO_TIMESTAMPNS) {
			struct timespec ts;
			memcpy(&ts, CMSG_DATA(c), sizeof ts);
			f->t_ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
		} else if (c->cmsg_type == SO_RXQ_OVFL) {
			uint32_t drops;
			memcpy(&drops, CMSG_DATA(c), sizeof drops);
			/* a running total per socket: add what is new */
			if (drops >= k->last_drops)
				s->stats.kernel_drops += drops - k->last_drops;
			k->last_drops = drops;
		}
	}
	if (!f->t_ns) {
		struct timespec ts;
		clock_gettime(CLOCK_REALTIME, &ts);
		f->t_ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
	}
	f->id = cf.can_id & CAN_EFF_MASK;
	if (cf.can_id & CAN_EFF_FLAG)
		f->id |= RA_CAN_EFF;
	if (cf.can_id & CAN_RTR_FLAG)
		f->id |= RA_CAN_RTR;
	if (cf.can_id & CAN_ERR_FLAG)
		f->id |= RA_CAN_ERR;
	f->len = cf.can_dlc > 8 ? 8 : cf.can_dlc;
	memcpy(f->data, cf.data, f->len);
	s->stats.frames++;
	return 0;
}

static int sock_fd(const struct ra_can_source *s)
{
	const struct sock *k = s->priv;
	return k->fd;
}

static int64_t sock_next_due(const struct ra_can_source *s)
{
	(void)s;
	return -1;
}

static void sock_close(struct ra_can_source *s)
{
	struct sock *k = s->priv;
	if (k) {
		if (k->fd >= 0)
			close(k->fd);
		free(k);
	}
	s->priv = NULL;
}

static const struct ra_can_source_ops sock_ops = {
	.name = "socketcan",
	.read = sock_read,
	.fd = sock_fd,
	.next_due_ns = sock_next_due,
	.close = sock_close,
};

int ra_socketcan_open(struct ra_can_source *s, const char *ifname, const struct ra_socketcan_opts *o)
{
	memset(s, 0, sizeof *s);
	if (!ifname || strlen(ifname) >= IFNAMSIZ || (o && o->n_ids > RA_SOCKETCAN_MAX_FILTERS))
		return -EINVAL;
	struct sock *k = calloc(1, sizeof *k);
	if (!k)
		return -ENOMEM;
	k->fd = -1;
	strcpy(k->ifname, ifname);
	if (o) {
		k->opts = *o;
		if (o->n_ids)
			memcpy(k->ids, o->ids, sizeof k->ids[0] * o->n_ids);
		k->opts.ids = k->ids;
	}
	if (k->opts.bring_up) {
		/* libsocketcan: stop, set the bitrate, start (vcan has no bitrate) */
		if (can_do_stop(ifname) < 0 || (k->opts.bitrate && can_set_bitrate(ifname, k->opts.bitrate) < 0) ||
		    can_do_start(ifname) < 0) {
			free(k);
			return -EIO;
		}
	}
	int rc = open_socket(k);
	if (rc) {
		free(k);
		return rc;
	}
	s->ops = &sock_ops;
	s->priv = k;
	return 0;
}
