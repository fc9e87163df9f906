/* SPDX-License-Identifier: Apache-2.0 */
/* The UDS transport: one ISO-TP (ISO 15765-2) channel behind a tiny ops
 * struct, so the daemon's tests can put a fake in its place. The real one
 * is the Linux kernel's CAN_ISOTP socket (drivers/isotp.c): the kernel does
 * segmentation, flow control and timing; we see whole messages. A server
 * opens two: physical (rx = request id, tx = response id) and functional
 * (rx = functional id, tx = response id), and answers both on the physical
 * one (functional addressing carries single-frame requests only). */
#ifndef RADALIGN_ISOTP_H
#define RADALIGN_ISOTP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

struct ra_uds_transport;

struct ra_uds_transport_ops {
	const char *name; /* "isotp", or a test's fake */
	/* One whole message into buf: its length; -EAGAIN none now (wait for
	 * EPOLLIN on fd); -EMSGSIZE it was longer than cap (dropped); another
	 * -errno for a failed reception (ISO-TP reports a broken transfer this
	 * way, e.g. -EILSEQ wrong sequence number, -ETIMEDOUT, -ECOMM): the
	 * channel stays usable. */
	int (*recv)(struct ra_uds_transport *t, uint8_t *buf, size_t cap);
	/* Queue one whole message: 0, -EAGAIN while the previous message is
	 * still going out (after waiting tx_wait_ms; the fd reports EPOLLOUT
	 * once it is done), another -errno (e.g. -ECOMM: the peer's flow control
	 * timed out on the previous one). */
	int (*send)(struct ra_uds_transport *t, const uint8_t *buf, size_t n);
	void (*close)(struct ra_uds_transport *t);
};

#define RA_ISOTP_EFF 0x80000000u  /* id flag: 29-bit identifier */
#define RA_ISOTP_NO_PADDING (-1)

struct ra_isotp_opts {
	uint32_t rx_id, tx_id; /* | RA_ISOTP_EFF for 29-bit ids */
	int padding;           /* fill byte of short frames sent (0xCC, 0x55), or RA_ISOTP_NO_PADDING;
				  received frames are accepted padded or not */
	uint8_t block_size;    /* BS in the flow control frames we send; 0: the whole message at once */
	uint8_t stmin;         /* STmin we ask for, ISO 15765-2 encoding (0-0x7F ms, 0xF1-0xF9 100-900 us) */
	int tx_wait_ms;        /* send waits up to this long for the previous message to go out; 0: never */
	bool functional;       /* a functional request id: receive only single frames (ISO 15765-2
				  functional addressing is single-frame), so a First Frame gets no
				  Flow Control (the socket is in CAN_ISOTP_LISTEN_MODE) and a longer
				  message is dropped (-EMSGSIZE); the socket cannot send */
};

struct ra_uds_transport_stats {
	uint64_t rx_msgs, tx_msgs, rx_errors, tx_errors;
	uint64_t reopens;      /* the socket came back after its interface went away */
};

struct ra_uds_transport {
	const struct ra_uds_transport_ops *ops;
	int fd;                /* for epoll: EPOLLIN has a message; -1 when closed */
	int tx_wait_ms;
	bool single_frame_only; /* a functional socket (ra_isotp_opts.functional) */
	struct ra_uds_transport_stats stats;
	void *priv;            /* a fake's state; unused by the ISO-TP driver */
	/* the ISO-TP driver's: what it was opened with, to open it again */
	char ifname[16];
	struct ra_isotp_opts opts;
};

/* Defaults: no ids (set them), padding 0xCC, BS 0, STmin 0, no waiting. */
void ra_isotp_opts_default(struct ra_isotp_opts *o);

/* Open a non-blocking kernel ISO-TP socket on ifname. -EINVAL for a bad id
 * or option, -EAFNOSUPPORT when the kernel has no CAN or no CAN_ISOTP (the
 * development machines), -ENODEV for no such interface, another -errno from
 * the kernel. On failure t->fd is -1 and close is harmless. */
int ra_isotp_open(struct ra_uds_transport *t, const char *ifname, const struct ra_isotp_opts *o);

/* An interface that goes away (ENODEV: the socket is unbound for good)
 * closes the socket: recv or send return -ENODEV and fd becomes -1 (epoll
 * forgets a closed fd). This opens it again by name with the same options:
 * 0 (fd changed: register it again; stats.reopens counts), -ENODEV while
 * the interface is still missing, 0 at once when the socket is open. The
 * caller retries on a timer, never in a loop. */
int ra_isotp_reopen(struct ra_uds_transport *t);

#endif
