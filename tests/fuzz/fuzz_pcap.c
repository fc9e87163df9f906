/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: a capture in memory through the pcap replay (libpcap
 * reads the records, our parser the frames), each data packet into the
 * decoder; and the input itself as one frame of every supported link type.
 * Nothing may read outside the input or deliver more than it holds. */
#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <errno.h>
#include <pcap/pcap.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

static struct ra_velo_decoder dec;
static struct ra_velo_point pts[RA_VELO_MAX_POINTS];
static struct ra_lidar_packet pkt;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static const int links[] = {DLT_EN10MB, DLT_LINUX_SLL, 276 /* SLL2 */, DLT_NULL, DLT_LOOP, DLT_RAW};
	for (size_t i = 0; i < sizeof links / sizeof links[0]; i++) {
		struct ra_udp_view v;
		if (ra_frame_udp(links[i], data, size, size, &v) == RA_FRAME_UDP &&
		    (v.payload < data || v.payload + v.len > data + size))
			abort();
	}

	struct ra_lidar_source s;
	struct ra_pcap_opts o = {0};
	char err[PCAP_ERRBUF_SIZE + 64];
	if (ra_pcap_open_mem(&s, data, size, &o, err, sizeof err))
		return 0;
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	uint64_t n = 0;
	int rc;
	while ((rc = s.ops->read(&s, &pkt)) == 0) {
		if (pkt.len > RA_LIDAR_MAX_PAYLOAD || pkt.len > size)
			abort();
		struct ra_velo_packet_info info;
		ra_velo_decode(&dec, pkt.data, pkt.len, pts, RA_VELO_MAX_POINTS, &info);
		n++;
	}
	if ((rc != -ENODATA && rc != -EIO) || s.stats.packets != n)
		abort();
	if (rc == -EIO && s.ops->read(&s, &pkt) != -ENODATA)
		abort();
	s.ops->close(&s);
	return 0;
}
