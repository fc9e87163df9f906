/* SPDX-License-Identifier: Apache-2.0 */
/* The LiDAR datagrams the drivers refused (another source than
 * daemon.lidar_source, or not a Velodyne packet's size), said where an
 * operator looks: once in the log when the first one comes, and as counts
 * in the daemon's status line (STATUS=) and its stop line. A foreign sender
 * on the LiDAR's port is then visible, not only filtered. */
#ifndef RADALIGN_LIDAR_WATCH_H
#define RADALIGN_LIDAR_WATCH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/lidar_source.h"

struct ra_lidar_watch {
	bool other_logged, size_logged;
};

/* Datagrams refused for their source / for their size (oversize included). */
uint64_t ra_lidar_refused_other(const struct ra_lidar_stats *s);
uint64_t ra_lidar_refused_size(const struct ra_lidar_stats *s);

/* "LiDAR datagrams refused: 12 from other sources (most from 10.0.0.5),
 * 3 of the wrong size"; "" when none was refused. */
void ra_lidar_refused_text(const struct ra_lidar_stats *s, char *buf, size_t len);

/* true once per kind, when its first refused datagram has come: the log
 * line is in msg (source: daemon.lidar_source, for the text). */
bool ra_lidar_watch_step(struct ra_lidar_watch *w, const struct ra_lidar_stats *s, const char *source, char *msg,
			 size_t len);

#endif
