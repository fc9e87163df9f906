/* SPDX-License-Identifier: Apache-2.0 */
/* CAN frame sources behind one ops struct: a live SocketCAN interface or a
 * `candump -l` log replayed at real-time pace or as fast as possible. The
 * streaming core reads frames the same way from either. */
#ifndef RADALIGN_CAN_SOURCE_H
#define RADALIGN_CAN_SOURCE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define RA_CAN_EFF 0x80000000u /* id flag: 29-bit identifier */
#define RA_CAN_RTR 0x40000000u
#define RA_CAN_ERR 0x20000000u
#define RA_CAN_ID_MASK 0x1fffffffu

#define RA_CANFD_BRS 0x01
#define RA_CANFD_ESI 0x02
#define RA_CAN_DIR_RX 1 /* received */
#define RA_CAN_DIR_TX 2 /* sent by the logging host (candump -x "T") */

struct ra_can_frame {
	int64_t t_ns;     /* receive time: kernel timestamp, or the log's, ns since the epoch */
	uint32_t id;      /* identifier | RA_CAN_* flags */
	uint8_t len;      /* 0..8 (classic CAN) or up to 64 (CAN FD) */
	uint8_t fd;       /* 1 for a CAN FD frame */
	uint8_t fd_flags; /* CAN FD: RA_CANFD_BRS | RA_CANFD_ESI as logged */
	uint8_t dir;      /* RA_CAN_DIR_*: a log's " R"/" T" (0: not logged) */
	uint8_t data[64];
};

#define RA_CAN_BAD_FIRST 4  /* refused log lines remembered by number */
#define RA_CAN_BAD_REASONS 8 /* >= RA_CANDUMP_NERROR */

struct ra_can_stats {
	uint64_t frames;        /* delivered */
	uint64_t kernel_drops;  /* SO_RXQ_OVFL (or a log's DROPCOUNT notes): frames the kernel dropped */
	uint64_t bad_lines;     /* log lines that did not parse */
	uint64_t bad_by_reason[RA_CAN_BAD_REASONS]; /* per enum ra_candump_error */
	struct {
		uint64_t line;  /* 1-based line number in the log */
		uint8_t why;    /* enum ra_candump_error */
	} bad_first[RA_CAN_BAD_FIRST]; /* the first min(bad_lines, RA_CAN_BAD_FIRST) */
	uint64_t reopens;       /* interface came back after going down */
	uint64_t errors;        /* read errors other than EAGAIN */
};

struct ra_can_source;

struct ra_can_source_ops {
	const char *name; /* "socketcan", "candump" */
	/* Next frame into *f. 0: a frame; -EAGAIN: none now (live: wait on fd;
	 * paced replay: wait until next_due_ns); -ENODATA: end of the log;
	 * other negative errno: an error (the source stays usable when it can). */
	int (*read)(struct ra_can_source *s, struct ra_can_frame *f);
	/* A pollable fd, or -1 (file replay). */
	int (*fd)(const struct ra_can_source *s);
	/* CLOCK_MONOTONIC time at which the next frame is due, or -1 if unknown/now. */
	int64_t (*next_due_ns)(const struct ra_can_source *s);
	void (*close)(struct ra_can_source *s);
};

struct ra_can_source {
	const struct ra_can_source_ops *ops;
	struct ra_can_stats stats;
	void *priv;
};

#endif
