/* SPDX-License-Identifier: Apache-2.0 */
#include "lidar_revs.h"

#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <errno.h>
#include <stdio.h>

int lidar_revs_from_pcap(const char *path, lidar_rev_fn fn, void *ctx)
{
	static struct ra_lidar_pt cloud[LIDAR_REV_MAX];
	static struct ra_velo_point pts[RA_VELO_MAX_POINTS];
	static struct ra_lidar_packet p;
	static struct ra_velo_decoder dec;
	struct ra_lidar_source src;
	struct ra_pcap_opts po = {.dst_port = 2368};
	struct ra_velo_packet_info info;
	char err[256];
	int rc = ra_pcap_open(&src, path, &po, err, sizeof err);
	if (rc)
		return rc;
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	size_t n = 0;
	int revs = 0, started = 0;
	double t0 = 0;
	while (src.ops->read(&src, &p) == 0) {
		int k = ra_velo_decode(&dec, p.data, p.len, pts, RA_VELO_MAX_POINTS, &info);
		if (k < 0)
			continue;
		for (int b = 0; b < 12; b++) {
			if (info.new_revolution & (1u << b)) {
				if (started && n) {
					fn(cloud, n, t0, ctx);
					revs++;
				}
				started = 1;
				n = 0;
				t0 = p.t_ns / 1e9;
			}
			for (int i = info.block_start[b]; i < info.block_start[b + 1]; i++) {
				if (!started || n >= LIDAR_REV_MAX)
					continue;
				struct ra_lidar_pt *q = &cloud[n++];
				q->x = pts[i].x, q->y = pts[i].y, q->z = pts[i].z;
				q->azimuth_deg = pts[i].azimuth;
				q->ring = pts[i].ring;
				q->intensity = pts[i].intensity;
			}
		}
	}
	src.ops->close(&src);
	return revs;
}
