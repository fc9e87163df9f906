/* Writing pcap files of UDP datagrams (Ethernet, IPv4, UDP), as a sensor's
 * traffic looks on the wire. */
#ifndef RADALIGN_PCAP_WRITER_H
#define RADALIGN_PCAP_WRITER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

struct ra_pcap_writer {
	FILE *f;
	uint32_t src_ip, dst_ip; /* host byte order */
	uint16_t ip_id;
	uint64_t records;
};

/* f stays the caller's. Writes the global header. */
int ra_pcap_writer_init(struct ra_pcap_writer *w, FILE *f, uint32_t src_ip, uint32_t dst_ip);
/* One datagram at t_ns (epoch). -EIO on a write error. */
int ra_pcap_write_udp(struct ra_pcap_writer *w, int64_t t_ns, uint16_t src_port, uint16_t dst_port,
		      const uint8_t *payload, size_t len);

#endif
