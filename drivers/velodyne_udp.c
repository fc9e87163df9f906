/* SPDX-License-Identifier: Apache-2.0 */
/* Live Velodyne UDP: one non-blocking socket, read in recvmmsg batches so a
 * 1808 packet/s sensor costs a system call per batch rather than per
 * packet; each datagram carries its kernel receive time (SO_TIMESTAMPNS)
 * and the socket's drop counter (SO_RXQ_OVFL). Everything is allocated at
 * open. */
#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define BATCH 32
#define CTL_LEN (CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64)

struct udp {
	int fd;
	uint16_t port;
	bool filter;
	struct in_addr src;
	int rcvbuf;
	unsigned n, next; /* datagrams in the batch; the next to deliver */
	struct mmsghdr msg[BATCH];
	struct iovec iov[BATCH];
	struct sockaddr_in from[BATCH];
	union {
		char buf[CTL_LEN];
		struct cmsghdr align;
	} ctl[BATCH];
	uint8_t data[BATCH][RA_LIDAR_MAX_PAYLOAD];
	struct ra_velo_gap gap;
};

static int refill(struct udp *u)
{
	for (unsigned i = 0; i < BATCH; i++) {
		struct msghdr *h = &u->msg[i].msg_hdr;
		u->iov[i].iov_base = u->data[i];
		u->iov[i].iov_len = sizeof u->data[i];
		h->msg_name = &u->from[i];
		h->msg_namelen = sizeof u->from[i];
		h->msg_iov = &u->iov[i];
		h->msg_iovlen = 1;
		h->msg_control = u->ctl[i].buf;
		h->msg_controllen = sizeof u->ctl[i].buf;
		h->msg_flags = 0;
	}
	int rc;
	do
		rc = recvmmsg(u->fd, u->msg, BATCH, MSG_DONTWAIT, NULL);
	while (rc < 0 && errno == EINTR);
	if (rc < 0)
		return errno == EWOULDBLOCK ? -EAGAIN : -errno;
	u->n = (unsigned)rc;
	u->next = 0;
	return rc ? 0 : -EAGAIN;
}

static int udp_read(struct ra_lidar_source *s, struct ra_lidar_packet *p)
{
	struct udp *u = s->priv;
	for (;;) {
		if (u->next == u->n) {
			int rc = refill(u);
			if (rc < 0) {
				if (rc != -EAGAIN)
					s->stats.errors++;
				return rc;
			}
		}
		unsigned i = u->next++;
		struct msghdr *h = &u->msg[i].msg_hdr;
		int64_t t_ns = -1;
		for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c)) {
			if (c->cmsg_level != SOL_SOCKET)
				continue;
			if (c->cmsg_type == SCM_TIMESTAMPNS) {
				struct timespec ts;
				memcpy(&ts, CMSG_DATA(c), sizeof ts);
				t_ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
			} else if (c->cmsg_type == SO_RXQ_OVFL) {
				uint32_t drops; /* the socket's cumulative count */
				memcpy(&drops, CMSG_DATA(c), sizeof drops);
				if (drops > s->stats.kernel_drops)
					s->stats.kernel_drops = drops;
			}
		}
		if (h->msg_flags & MSG_TRUNC) {
			s->stats.truncated++;
			continue;
		}
		if (u->filter && u->from[i].sin_addr.s_addr != u->src.s_addr) {
			s->stats.filtered++;
			ra_tally_add(&s->stats.other_sources, ntohl(u->from[i].sin_addr.s_addr));
			continue;
		}
		/* nothing a Velodyne sends: not worth a slot in the worker's ring */
		if (u->msg[i].msg_len != RA_VELO_PACKET_LEN && u->msg[i].msg_len != RA_VELO_POSITION_LEN) {
			s->stats.wrong_size++;
			continue;
		}
		if (t_ns < 0) { /* no timestamp came with it: the best we have */
			struct timespec now;
			clock_gettime(CLOCK_REALTIME, &now);
			t_ns = (int64_t)now.tv_sec * 1000000000 + now.tv_nsec;
		}
		p->t_ns = t_ns;
		p->src_addr = ntohl(u->from[i].sin_addr.s_addr);
		p->src_port = ntohs(u->from[i].sin_port);
		p->dst_port = u->port;
		p->len = (uint16_t)u->msg[i].msg_len;
		memcpy(p->data, u->data[i], p->len);
		s->stats.packets++;
		s->stats.bytes += p->len;
		uint32_t ts;
		if (ra_velo_data_timestamp(p->data, p->len, &ts) == 0) {
			s->stats.lost += ra_velo_gap_update(&u->gap, ts);
			s->stats.reordered = u->gap.reordered;
		}
		return 0;
	}
}

static int udp_fd(const struct ra_lidar_source *s)
{
	const struct udp *u = s->priv;
	return u->fd;
}

static int64_t udp_due(const struct ra_lidar_source *s)
{
	(void)s;
	return -1;
}

static void udp_close(struct ra_lidar_source *s)
{
	struct udp *u = s->priv;
	if (u) {
		close(u->fd);
		free(u);
	}
	s->priv = NULL;
}

static const struct ra_lidar_source_ops udp_ops = {
	.name = "udp",
	.read = udp_read,
	.fd = udp_fd,
	.next_due_ns = udp_due,
	.close = udp_close,
};

static int fail(struct udp *u, int e, char *err, size_t errlen, const char *what)
{
	snprintf(err, errlen, "%s: %s", what, strerror(e));
	if (u->fd >= 0)
		close(u->fd);
	free(u);
	return -e;
}

int ra_velo_udp_open(struct ra_lidar_source *s, const struct ra_velo_udp_opts *o, char *err,
		     size_t errlen)
{
	static const int one = 1;
	struct udp *u = calloc(1, sizeof *u);
	struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons(o->port)};
	if (!u)
		return -ENOMEM;
	u->fd = -1;
	a.sin_addr.s_addr = htonl(INADDR_ANY);
	if (o->bind_addr && inet_pton(AF_INET, o->bind_addr, &a.sin_addr) != 1)
		return fail(u, EINVAL, err, errlen, "bind address: not an IPv4 address");
	if (o->source_addr) {
		if (inet_pton(AF_INET, o->source_addr, &u->src) != 1)
			return fail(u, EINVAL, err, errlen, "source address: not an IPv4 address");
		u->filter = true;
	}
	u->fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (u->fd < 0)
		return fail(u, errno, err, errlen, "socket");
	/* No SO_REUSEADDR or SO_REUSEPORT: with either, another local user could
	 * bind the same port after us and take the sensor's datagrams (the
	 * kernel gives a unicast datagram to one of the sockets only). Without
	 * them the port is ours alone: a second bind fails with EADDRINUSE. */
	if (setsockopt(u->fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) ||
	    setsockopt(u->fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one))
		return fail(u, errno, err, errlen, "setsockopt");
	if (o->rcvbuf > 0) {
		/* FORCE passes net.core.rmem_max when privileged; else the kernel caps */
		if (setsockopt(u->fd, SOL_SOCKET, SO_RCVBUFFORCE, &o->rcvbuf, sizeof o->rcvbuf) &&
		    setsockopt(u->fd, SOL_SOCKET, SO_RCVBUF, &o->rcvbuf, sizeof o->rcvbuf))
			return fail(u, errno, err, errlen, "SO_RCVBUF");
	}
	socklen_t len = sizeof u->rcvbuf;
	if (getsockopt(u->fd, SOL_SOCKET, SO_RCVBUF, &u->rcvbuf, &len))
		return fail(u, errno, err, errlen, "SO_RCVBUF");
	if (bind(u->fd, (struct sockaddr *)&a, sizeof a)) {
		char what[160];
		int e = errno;
		snprintf(what, sizeof what, "bind UDP port %u%s", (unsigned)o->port,
			 e == EADDRINUSE ? " (another socket holds it: is a second radalignd or a dump running?)" : "");
		return fail(u, e, err, errlen, what);
	}
	len = sizeof a;
	if (getsockname(u->fd, (struct sockaddr *)&a, &len))
		return fail(u, errno, err, errlen, "getsockname");
	u->port = ntohs(a.sin_port);
	memset(s, 0, sizeof *s);
	s->ops = &udp_ops;
	s->priv = u;
	return 0;
}

uint16_t ra_velo_udp_port(const struct ra_lidar_source *s)
{
	const struct udp *u = s->priv;
	return u->port;
}

int ra_velo_udp_rcvbuf(const struct ra_lidar_source *s)
{
	const struct udp *u = s->priv;
	return u->rcvbuf;
}
