/* SPDX-License-Identifier: Apache-2.0 */
/* Test helper: a pcap file's revolutions as ra_lidar_pt clouds. */
#ifndef RADALIGN_TEST_LIDAR_REVS_H
#define RADALIGN_TEST_LIDAR_REVS_H

#include <stddef.h>
#include <stdint.h>

#include "radalign/lidar_target.h"

#define LIDAR_REV_MAX 80000

/* Called for each complete revolution: t0 = receive time of its first packet (s). */
typedef void (*lidar_rev_fn)(const struct ra_lidar_pt *pts, size_t n, double t0, void *ctx);

/* Returns the number of revolutions, or a negative errno. */
int lidar_revs_from_pcap(const char *path, lidar_rev_fn fn, void *ctx);

#endif
