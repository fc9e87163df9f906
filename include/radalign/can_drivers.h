/* SPDX-License-Identifier: Apache-2.0 */
/* The CAN sources: SocketCAN (live) and candump-log replay. */
#ifndef RADALIGN_CAN_DRIVERS_H
#define RADALIGN_CAN_DRIVERS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/can_source.h"

struct ra_candump_opts {
	bool realtime;      /* pace frames as recorded; otherwise as fast as possible */
	double speed;       /* with realtime: recorded seconds per second (0: 1) */
	const char *iface;  /* only frames of this interface (NULL: all) */
};

/* Open a `candump -l` log. -errno when it cannot be opened. */
int ra_candump_open(struct ra_can_source *s, const char *path, const struct ra_candump_opts *o);

#define RA_SOCKETCAN_MAX_FILTERS 128

struct ra_socketcan_opts {
	const uint32_t *ids;   /* receive only these standard IDs (kernel filter); NULL: all */
	size_t n_ids;
	bool bring_up;         /* set the bitrate and start the interface (libsocketcan) */
	uint32_t bitrate;      /* bit/s, with bring_up */
	int rcvbuf;            /* SO_RCVBUF bytes, 0: the kernel's default */
};

/* Open a CAN_RAW socket on ifname (non-blocking, kernel timestamps, drop
 * counter). A failing step says which in the returned errno: -EAFNOSUPPORT
 * (no CAN in the kernel), -ENODEV (no such interface), -EIO (bring-up). */
int ra_socketcan_open(struct ra_can_source *s, const char *ifname, const struct ra_socketcan_opts *o);

#endif
