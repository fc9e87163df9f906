/* SPDX-License-Identifier: Apache-2.0 */
/* The kernel's ISO-TP socket (CAN_ISOTP, in mainline since 5.10) as a UDS
 * transport: whole messages in and out of a non-blocking SOCK_DGRAM socket,
 * padding and our flow-control parameters set through socket options. No
 * allocation: the socket, and the name and options to open it again when
 * its interface went away and came back (ra_isotp_reopen), are all the
 * state there is. */
#include "radalign/isotp.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/isotp.h>
#include <net/if.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#ifndef CAN_ISOTP
#define CAN_ISOTP 6
#endif

void ra_isotp_opts_default(struct ra_isotp_opts *o)
{
	memset(o, 0, sizeof *o);
	o->padding = CAN_ISOTP_DEFAULT_PAD_CONTENT; /* 0xCC: few stuff bits */
}

/* The interface went away: the kernel unbinds the socket for good (it
 * reports ENODEV once; sends then fail EADDRNOTAVAIL or ENXIO). */
static int lost(struct ra_uds_transport *t, int e)
{
	if (e == ENODEV || e == EADDRNOTAVAIL || e == ENXIO) {
		close(t->fd);
		t->fd = -1;
		return -ENODEV;
	}
	return -e;
}

static int isotp_recv(struct ra_uds_transport *t, uint8_t *buf, size_t cap)
{
	if (t->fd < 0)
		return -EBADF;
	/* MSG_TRUNC: the true length, so an oversized message is reported as
	 * such instead of arriving cut short */
	ssize_t n = recv(t->fd, buf, cap, MSG_TRUNC);
	if (n < 0) {
		int e = errno;
		if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR)
			return -EAGAIN;
		t->stats.rx_errors++;
		return lost(t, e);
	}
	/* a functional socket listens without Flow Control: a message longer
	 * than a classic single frame was a First Frame and its Consecutive
	 * Frames, which functional addressing does not allow */
	if ((size_t)n > cap || (t->single_frame_only && n > 7)) {
		t->stats.rx_errors++;
		return -EMSGSIZE;
	}
	t->stats.rx_msgs++;
	return (int)n;
}

static int isotp_send(struct ra_uds_transport *t, const uint8_t *buf, size_t n)
{
	if (t->fd < 0)
		return -EBADF;
	if (!n || n > 4095)
		return -EMSGSIZE;
	for (int waited = 0;; waited = 1) {
		ssize_t w = write(t->fd, buf, n);
		if (w == (ssize_t)n) {
			t->stats.tx_msgs++;
			return 0;
		}
		int e = w < 0 ? errno : EIO;
		if (e == EINTR)
			continue;
		if ((e == EAGAIN || e == EWOULDBLOCK) && !waited && t->tx_wait_ms > 0) {
			/* the previous message is still going out: the socket polls
			 * writable once its transfer is over */
			struct pollfd p = {.fd = t->fd, .events = POLLOUT};
			poll(&p, 1, t->tx_wait_ms);
			continue;
		}
		if (e == EWOULDBLOCK)
			e = EAGAIN;
		if (e != EAGAIN)
			t->stats.tx_errors++;
		return lost(t, e);
	}
}

static void isotp_close(struct ra_uds_transport *t)
{
	if (t->fd >= 0)
		close(t->fd);
	t->fd = -1;
}

static const struct ra_uds_transport_ops isotp_ops = {
	.name = "isotp",
	.recv = isotp_recv,
	.send = isotp_send,
	.close = isotp_close,
};

static bool id_ok(uint32_t id)
{
	return id & RA_ISOTP_EFF ? (id & ~RA_ISOTP_EFF) <= CAN_EFF_MASK : id <= CAN_SFF_MASK;
}

static canid_t kernel_id(uint32_t id)
{
	return id & RA_ISOTP_EFF ? (id & CAN_EFF_MASK) | CAN_EFF_FLAG : id;
}

/* The socket from t's saved interface name and options. */
static int open_fd(struct ra_uds_transport *t)
{
	const struct ra_isotp_opts *o = &t->opts;
	int fd = socket(PF_CAN, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_ISOTP);
	if (fd < 0)
		return errno == EPROTONOSUPPORT ? -EAFNOSUPPORT : -errno;
	int rc = 0;
	struct can_isotp_options opts = {
		.flags = (o->padding >= 0 ? CAN_ISOTP_TX_PADDING : 0) | (o->functional ? CAN_ISOTP_LISTEN_MODE : 0),
		.frame_txtime = CAN_ISOTP_DEFAULT_FRAME_TXTIME,
		.txpad_content = (uint8_t)(o->padding >= 0 ? o->padding : 0),
		.rxpad_content = CAN_ISOTP_DEFAULT_PAD_CONTENT,
	};
	struct can_isotp_fc_options fc = {.bs = o->block_size, .stmin = o->stmin, .wftmax = 0};
	if (setsockopt(fd, SOL_CAN_ISOTP, CAN_ISOTP_OPTS, &opts, sizeof opts) ||
	    setsockopt(fd, SOL_CAN_ISOTP, CAN_ISOTP_RECV_FC, &fc, sizeof fc)) {
		rc = -errno;
		goto fail;
	}
	unsigned idx = if_nametoindex(t->ifname);
	if (!idx) {
		rc = -ENODEV;
		goto fail;
	}
	struct sockaddr_can addr = {.can_family = AF_CAN, .can_ifindex = (int)idx};
	addr.can_addr.tp.rx_id = kernel_id(o->rx_id);
	addr.can_addr.tp.tx_id = kernel_id(o->tx_id);
	if (bind(fd, (struct sockaddr *)&addr, sizeof addr)) {
		rc = -errno;
		goto fail;
	}
	t->fd = fd;
	return 0;
fail:
	close(fd);
	return rc;
}

int ra_isotp_open(struct ra_uds_transport *t, const char *ifname, const struct ra_isotp_opts *o)
{
	memset(t, 0, sizeof *t);
	t->ops = &isotp_ops;
	t->fd = -1;
	if (!ifname || !o || strlen(ifname) >= sizeof t->ifname || !id_ok(o->rx_id) || !id_ok(o->tx_id) ||
	    o->rx_id == o->tx_id || o->padding < RA_ISOTP_NO_PADDING || o->padding > 0xFF ||
	    (o->stmin > 0x7F && (o->stmin < 0xF1 || o->stmin > 0xF9)))
		return -EINVAL;
	t->tx_wait_ms = o->tx_wait_ms;
	t->single_frame_only = o->functional;
	strcpy(t->ifname, ifname);
	t->opts = *o;
	return open_fd(t);
}

int ra_isotp_reopen(struct ra_uds_transport *t)
{
	if (t->fd >= 0)
		return 0;
	if (!t->ifname[0])
		return -EBADF;
	int rc = open_fd(t);
	if (!rc)
		t->stats.reopens++;
	return rc;
}
