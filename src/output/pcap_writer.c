/* SPDX-License-Identifier: Apache-2.0 */
#include "output/pcap_writer.h"

#include <errno.h>
#include <string.h>

#include "util/bytes.h"

void ra_pcap_file_header(uint8_t h[RA_PCAP_FILE_HEADER_LEN])
{
	ra_put_le32(h, 0xa1b2c3d4u);      /* microsecond timestamps, little-endian file */
	h[4] = 2, h[5] = 0;        /* version 2.4 */
	h[6] = 4, h[7] = 0;
	ra_put_le32(h + 8, 0);            /* thiszone */
	ra_put_le32(h + 12, 0);           /* sigfigs */
	ra_put_le32(h + 16, 65535);       /* snaplen */
	ra_put_le32(h + 20, 1);           /* LINKTYPE_ETHERNET */
}

int ra_pcap_writer_init(struct ra_pcap_writer *w, FILE *f, uint32_t src_ip, uint32_t dst_ip)
{
	uint8_t h[RA_PCAP_FILE_HEADER_LEN];
	memset(w, 0, sizeof *w);
	w->f = f;
	w->src_ip = src_ip;
	w->dst_ip = dst_ip;
	ra_pcap_file_header(h);
	return fwrite(h, sizeof h, 1, f) == 1 ? 0 : -EIO;
}

int ra_pcap_udp_header(struct ra_pcap_writer *w, int64_t t_ns, uint16_t sport, uint16_t dport, size_t len,
		       uint8_t out[RA_PCAP_UDP_HEADER_LEN])
{
	uint8_t *rec = out, *hdr = out + 16;
	if (len > 65535 - 28)
		return -EMSGSIZE;
	size_t frame = RA_PCAP_UDP_HEADER_LEN - 16 + len;
	ra_put_le32(rec, (uint32_t)(t_ns / 1000000000));
	ra_put_le32(rec + 4, (uint32_t)((t_ns % 1000000000) / 1000));
	ra_put_le32(rec + 8, (uint32_t)frame);
	ra_put_le32(rec + 12, (uint32_t)frame);
	/* Ethernet: broadcast from a Velodyne-like address */
	memset(hdr, 0xff, 6);
	const uint8_t src_mac[6] = {0x60, 0x76, 0x88, 0x00, 0x00, 0x01};
	memcpy(hdr + 6, src_mac, 6);
	ra_put_be16(hdr + 12, 0x0800);
	/* IPv4 */
	uint8_t *ip = hdr + 14;
	ip[0] = 0x45, ip[1] = 0;
	ra_put_be16(ip + 2, (uint16_t)(20 + 8 + len));
	ra_put_be16(ip + 4, w->ip_id++);
	ra_put_be16(ip + 6, 0x4000); /* don't fragment */
	ip[8] = 64, ip[9] = 17;
	ra_put_be16(ip + 10, 0);
	ra_put_be32(ip + 12, w->src_ip);
	ra_put_be32(ip + 16, w->dst_ip);
	uint32_t sum = 0;
	for (int i = 0; i < 20; i += 2)
		sum += (uint32_t)(ip[i] << 8 | ip[i + 1]);
	while (sum >> 16)
		sum = (sum & 0xffff) + (sum >> 16);
	ra_put_be16(ip + 10, (uint16_t)~sum);
	/* UDP, no checksum (allowed over IPv4, as the sensor does) */
	uint8_t *udp = ip + 20;
	ra_put_be16(udp, sport);
	ra_put_be16(udp + 2, dport);
	ra_put_be16(udp + 4, (uint16_t)(8 + len));
	ra_put_be16(udp + 6, 0);
	w->records++;
	return 0;
}

int ra_pcap_write_udp(struct ra_pcap_writer *w, int64_t t_ns, uint16_t sport, uint16_t dport, const uint8_t *payload,
		      size_t len)
{
	uint8_t h[RA_PCAP_UDP_HEADER_LEN];
	int rc = ra_pcap_udp_header(w, t_ns, sport, dport, len, h);
	if (rc)
		return rc;
	if (fwrite(h, sizeof h, 1, w->f) != 1 || (len && fwrite(payload, len, 1, w->f) != 1)) {
		w->records--; /* as before: a record counts once it is written */
		return -EIO;
	}
	return 0;
}
