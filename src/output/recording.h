/* SPDX-License-Identifier: Apache-2.0 */
/* A routine's recording: the radar frames and the LiDAR datagrams exactly
 * as the daemon's core was fed them (its order, its timestamps), as a
 * `candump -l` log (radar.log) and a classic pcap (lidar.pcap), so that
 * `radalign check` on them gives the routine's answer again; at the end
 * the routine's result.json beside them.
 *
 * DIR/routine-<start, UTC>[-N]/ is made with mkdir (never an existing
 * one) and each file in it is created O_EXCL|O_NOFOLLOW relative to the
 * directory's descriptor: no fixed temporary name, no symlink followed.
 * Writes go through two buffers taken once (ra_recording_init): nothing is
 * allocated per item. A write error ends the recording (the files keep
 * what was written); the caller decides what to say. One thread owns it. */
#ifndef RADALIGN_RECORDING_H
#define RADALIGN_RECORDING_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include "output/pcap_writer.h"
#include "radalign/can_source.h"
#include "radalign/lidar_source.h"

struct ra_recording {
	char path[512];          /* the routine's directory, while open and after */
	int dir_fd, can_fd, lidar_fd;
	uint8_t *can_buf, *lidar_buf;
	size_t can_used, lidar_used, can_cap, lidar_cap;
	struct ra_pcap_writer pw;
	char iface[16];          /* the radar.log lines' interface name */
	uint64_t frames, packets;
	bool open;
};

/* The buffers; -ENOMEM. */
int ra_recording_init(struct ra_recording *r);
void ra_recording_free(struct ra_recording *r);

/* base/routine-<started>/ and its two files. -errno with err. */
int ra_recording_begin(struct ra_recording *r, const char *base, time_t started, const char *iface, char *err,
		       size_t errlen);
/* One item. -errno with err: the recording is closed (ra_recording_abort). */
int ra_recording_can(struct ra_recording *r, const struct ra_can_frame *f, char *err, size_t errlen);
int ra_recording_lidar(struct ra_recording *r, const struct ra_lidar_packet *p, char *err, size_t errlen);
/* Flush, fsync and close; result (len bytes, may be NULL) as result.json.
 * -errno with err (closed either way). */
int ra_recording_end(struct ra_recording *r, const void *result, size_t len, char *err, size_t errlen);
/* Close without flushing (after an error). */
void ra_recording_abort(struct ra_recording *r);

#endif
