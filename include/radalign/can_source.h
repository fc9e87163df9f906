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

struct ra_can_frame {
	int64_t t_ns;     /* receive time: kernel timestamp, or the log's, ns since the epoch */
	uint32_t id;      /* identifier | RA_CAN_* flags */
	uint8_t len;      /* 0..8 (classic CAN) or up to 64 (CAN FD) */
	uint8_t fd;       /* 1 for a CAN FD frame */
	uint8_t data[64];
};

struct ra_can_stats {
	uint64_t frames;        /* delivered */
	uint64_t kernel_drops;  /* SO_RXQ_OVFL: frames the kernel dropped */
	uint64_t bad_lines;     /* log lines that did not parse */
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
