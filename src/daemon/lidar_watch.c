/* SPDX-License-Identifier: Apache-2.0 */
/* See lidar_watch.h. Runs on the event loop, which owns the LiDAR source:
 * it formats into the caller's buffers and allocates nothing. */
#include "daemon/lidar_watch.h"
#include "radalign/velodyne.h"

#include <arpa/inet.h>
#include <inttypes.h>
#include <netinet/in.h>
#include <stdio.h>

uint64_t ra_lidar_refused_other(const struct ra_lidar_stats *s)
{
	/* the tally, not `filtered`: a replay's filtered also holds other ports */
	return ra_tally_total(&s->other_sources);
}

uint64_t ra_lidar_refused_size(const struct ra_lidar_stats *s)
{
	return s->wrong_size + s->truncated;
}

static const char *top_source(const struct ra_lidar_stats *s, char buf[INET_ADDRSTRLEN])
{
	unsigned order[1];
	if (!ra_tally_top(&s->other_sources, order, 1))
		return NULL;
	struct in_addr a = {.s_addr = htonl(s->other_sources.key[order[0]])};
	return inet_ntop(AF_INET, &a, buf, INET_ADDRSTRLEN);
}

void ra_lidar_refused_text(const struct ra_lidar_stats *s, char *buf, size_t len)
{
	uint64_t other = ra_lidar_refused_other(s), size = ra_lidar_refused_size(s);
	char a[INET_ADDRSTRLEN];
	const char *top = top_source(s, a);
	int n = 0;
	buf[0] = 0;
	if (other)
		n = snprintf(buf, len, "LiDAR datagrams refused: %" PRIu64 " from other sources (most from %s)", other,
			     top ? top : "?");
	if (size && n >= 0 && (size_t)n < len)
		snprintf(buf + n, len - (size_t)n, "%s%" PRIu64 " of the wrong size", other ? ", " : "LiDAR datagrams refused: ",
			 size);
}

bool ra_lidar_watch_step(struct ra_lidar_watch *w, const struct ra_lidar_stats *s, const char *source, char *msg,
			 size_t len)
{
	char a[INET_ADDRSTRLEN];
	if (!w->other_logged && ra_lidar_refused_other(s)) {
		const char *top = top_source(s, a);
		w->other_logged = true;
		snprintf(msg, len, "LiDAR: a datagram from %s refused: daemon.lidar_source is %s (further ones are counted in "
			 "the status)", top ? top : "?", source && source[0] ? source : "unset");
		return true;
	}
	if (!w->size_logged && ra_lidar_refused_size(s)) {
		w->size_logged = true;
		snprintf(msg, len, "LiDAR: a datagram of the wrong size refused (a Velodyne sends %d or %d bytes; further ones "
			 "are counted in the status)", RA_VELO_PACKET_LEN, RA_VELO_POSITION_LEN);
		return true;
	}
	return false;
}
