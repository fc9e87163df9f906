/* Feeding the streaming core from recordings: the radar log and the LiDAR
 * capture merged by their timestamps, as fast as they can be read. */
#include "radalign/can_drivers.h"
#include "radalign/core.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

int ra_core_run_files(struct ra_core *core, const char *can, const char *lidar, char *err, size_t len)
{
	struct ra_can_source cs;
	struct ra_lidar_source ls;
	struct ra_candump_opts co = {0};
	struct ra_pcap_opts po = {.dst_port = RA_VELO_DATA_PORT};
	int rc = ra_candump_open(&cs, can, &co);
	if (rc) {
		snprintf(err, len, "%s: %s", can, strerror(-rc));
		return rc;
	}
	char e2[256];
	if ((rc = ra_pcap_open(&ls, lidar, &po, e2, sizeof e2))) {
		snprintf(err, len, "%s: %s", lidar, e2);
		cs.ops->close(&cs);
		return rc;
	}
	static struct ra_lidar_packet pkt;
	struct ra_can_frame fr;
	bool have_f = cs.ops->read(&cs, &fr) == 0, have_p = ls.ops->read(&ls, &pkt) == 0;
	while (have_f || have_p) {
		if (have_f && (!have_p || fr.t_ns <= pkt.t_ns)) {
			ra_core_can(core, &fr);
			have_f = cs.ops->read(&cs, &fr) == 0;
		} else {
			ra_core_lidar(core, &pkt);
			have_p = ls.ops->read(&ls, &pkt) == 0;
		}
	}
	ra_core_finish(core);
	core->stats.bad_log_lines = cs.stats.bad_lines;
	cs.ops->close(&cs);
	ls.ops->close(&ls);
	return 0;
}
