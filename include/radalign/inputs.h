/* SPDX-License-Identifier: Apache-2.0 */
/* What the readers saw of a session's recordings, and the diagnosis of
 * them: the causes a technician can fix (a wrong radar.layout or sensor id,
 * a log without radar frames, CAN FD or 29-bit frames only, a capture
 * without Velodyne data or of a link type the reader does not take) named
 * with numbers before anyone blames the target; and the degradations
 * (LiDAR loss, a truncated capture, skipped log lines) that, beyond the
 * limits below, make a verdict INCONCLUSIVE. Library code (src/core/
 * diagnose.c): it formats into the caller's buffer, it prints nothing. */
#ifndef RADALIGN_INPUTS_H
#define RADALIGN_INPUTS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/can_source.h"
#include "radalign/lidar_source.h"

/* The limits beyond which the verdict is INCONCLUSIVE (README notes). */
#define RA_INPUT_MAX_LIDAR_LOSS 0.05  /* data packets lost (device-timestamp gaps) over those expected */
#define RA_INPUT_MAX_CAN_SKIPPED 0.01 /* log lines that did not parse over all frame lines */
/* A silence counted as a gap in time (reported, not a limit). */
#define RA_INPUT_GAP_LIDAR_S 0.1      /* a revolution at 10 Hz */
#define RA_INPUT_GAP_RADAR_S 0.5      /* some cycles of any shipped radar */

/* The sources' own counters, copied when they end (the replays). */
struct ra_inputs {
	bool have_can, have_lidar;
	char can_path[256], lidar_path[256];
	struct ra_can_stats can;
	struct ra_lidar_stats lidar;
	int linktype;            /* the capture's link type (pcap DLT), -1 unknown */
	uint16_t lidar_port;     /* the port the replay delivered (0: any) */
	char lidar_error[160];   /* libpcap's reason the capture ended early, "" none */
};

/* The time a stream covered, and its silences. */
struct ra_time_span {
	double first, last;      /* epoch s; 0 before the first item */
	double gap_max, gap_at;  /* the longest silence and when it began */
	unsigned long gaps;      /* silences over the stream's gap threshold */
};
void ra_time_span_add(struct ra_time_span *s, double t, double gap_s);

struct ra_core;

/* The sources' counters into in, as they end (lidar may be NULL). */
void ra_inputs_take(struct ra_inputs *in, const char *can_path, const struct ra_can_source *can,
		    const char *lidar_path, const struct ra_lidar_source *lidar, uint16_t port);

/* 0 when the session can give a result; -ENODATA when a sensor's data is
 * unusable, with each cause and its numbers in msg ("radar.log: 0 of 7,068
 * frames carry ..."; "lidar.pcap: no UDP datagrams to port 2368 ..."). */
int ra_inputs_diagnose(const struct ra_core *c, char *msg, size_t len);

/* The degradations, one line each: beyond a limit (*beyond true) or only
 * worth stating. Their number (at most max). */
struct ra_input_warning {
	bool beyond_limit;       /* makes the verdict INCONCLUSIVE */
	char text[400];
};
#define RA_INPUT_MAX_WARNINGS 8
size_t ra_inputs_warnings(const struct ra_core *c, struct ra_input_warning *w, size_t max);

#endif
