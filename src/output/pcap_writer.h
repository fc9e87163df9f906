/* SPDX-License-Identifier: Apache-2.0 */
/* Writing pcap files of UDP datagrams (Ethernet, IPv4, UDP), as a sensor's
 * traffic looks on the wire: the classic format, microsecond timestamps,
 * little-endian. The simulator writes its LiDAR sessions with it (through a
 * FILE), radalignd its recordings (the same bytes into its own buffer). */
#ifndef RADALIGN_PCAP_WRITER_H
#define RADALIGN_PCAP_WRITER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define RA_PCAP_FILE_HEADER_LEN 24
/* a record's header (16) and the frame's Ethernet, IPv4 and UDP headers (42) */
#define RA_PCAP_UDP_HEADER_LEN 58

struct ra_pcap_writer {
	FILE *f;                 /* NULL: the caller writes the bytes */
	uint32_t src_ip, dst_ip; /* host byte order */
	uint16_t ip_id;
	uint64_t records;
};

/* The file's global header. */
void ra_pcap_file_header(uint8_t out[RA_PCAP_FILE_HEADER_LEN]);
/* The headers before a datagram's len bytes of payload at t_ns (epoch; kept
 * to the microsecond): counts the record. -EMSGSIZE when len cannot be one
 * IPv4 datagram. */
int ra_pcap_udp_header(struct ra_pcap_writer *w, int64_t t_ns, uint16_t src_port, uint16_t dst_port, size_t len,
		       uint8_t out[RA_PCAP_UDP_HEADER_LEN]);

/* f stays the caller's. Writes the global header. */
int ra_pcap_writer_init(struct ra_pcap_writer *w, FILE *f, uint32_t src_ip, uint32_t dst_ip);
/* One datagram at t_ns (epoch). -EIO on a write error. */
int ra_pcap_write_udp(struct ra_pcap_writer *w, int64_t t_ns, uint16_t src_port, uint16_t dst_port,
		      const uint8_t *payload, size_t len);

#endif
