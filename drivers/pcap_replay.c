/* SPDX-License-Identifier: Apache-2.0 */
/* pcap replay: libpcap reads the records (pcap or pcapng), our own parser
 * takes each frame down to its UDP payload. No BPF filter: a filter would
 * hide the records we count as skipped, and it could not see through
 * VLAN tags or IP options the way the parser does. */
#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <errno.h>
#include <pcap/pcap.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/bytes.h"
#include "util/clock.h"

#ifndef DLT_LINUX_SLL2
#define DLT_LINUX_SLL2 276
#endif
#ifndef DLT_IPV4
#define DLT_IPV4 228
#endif

struct replay {
	pcap_t *pc;
	int linktype;
	struct ra_pcap_opts o;
	struct ra_lidar_packet pending;
	bool have_pending, started;
	int pending_rc;             /* 0, or how the file ended */
	int64_t first_rec_ns, start_mono_ns;
	struct ra_velo_gap gap;
	char err[PCAP_ERRBUF_SIZE];
};

/* A header that does not fit in caplen: cut by the snap length if the frame
 * on the wire was long enough, else simply short. */
static enum ra_frame_verdict short_of(size_t need, size_t wirelen)
{
	return need <= wirelen ? RA_FRAME_TRUNCATED : RA_FRAME_MALFORMED;
}

static enum ra_frame_verdict ipv4_udp(const uint8_t *ip, size_t caplen, size_t wirelen,
				      struct ra_udp_view *v)
{
	if (caplen < 20)
		return short_of(20, wirelen);
	if (ip[0] >> 4 != 4)
		return RA_FRAME_NOT_UDP;
	size_t ihl = (size_t)(ip[0] & 15) * 4, total = ra_get_be16(ip + 2);
	if (ihl < 20 || total < ihl)
		return RA_FRAME_MALFORMED;
	/* The 2014 VLP-16's position packets claim an IP length of 1234 in a
	 * 554-byte frame: when the header overstates, the frame bounds the
	 * datagram and the UDP length decides. */
	if (total > wirelen)
		total = wirelen;
	if (ra_get_be16(ip + 6) & 0x3fff)
		return RA_FRAME_FRAGMENT;   /* more-fragments flag or an offset */
	if (ip[9] != 17)
		return RA_FRAME_NOT_UDP;
	if (total < ihl + 8)
		return RA_FRAME_MALFORMED;
	if (total > caplen)
		return RA_FRAME_TRUNCATED;
	const uint8_t *udp = ip + ihl;
	size_t ulen = ra_get_be16(udp + 4);
	if (ulen < 8 || ulen > total - ihl)
		return RA_FRAME_MALFORMED;
	v->src_addr = ra_get_be32(ip + 12);
	v->dst_addr = ra_get_be32(ip + 16);
	v->src_port = ra_get_be16(udp);
	v->dst_port = ra_get_be16(udp + 2);
	v->payload = udp + 8;
	v->len = ulen - 8;
	return RA_FRAME_UDP;
}

const char *ra_frame_linktype_name(int linktype)
{
	switch (linktype) {
	case DLT_EN10MB: return "Ethernet";
	case DLT_LINUX_SLL: return "Linux cooked";
	case DLT_LINUX_SLL2: return "Linux cooked v2";
	case DLT_NULL: return "BSD loopback";
	case DLT_LOOP: return "OpenBSD loopback";
	case DLT_RAW: return "raw IP";
	case DLT_IPV4: return "raw IPv4";
	default: return NULL;
	}
}

bool ra_frame_linktype_supported(int linktype)
{
	return ra_frame_linktype_name(linktype) != NULL;
}

enum ra_frame_verdict ra_frame_udp(int linktype, const uint8_t *f, size_t caplen, size_t wirelen,
				   struct ra_udp_view *v)
{
	size_t off;
	unsigned proto;
	if (wirelen < caplen)
		wirelen = caplen;
	switch (linktype) {
	case DLT_EN10MB:
		if (caplen < 14)
			return short_of(14, wirelen);
		off = 12;
		proto = ra_get_be16(f + off);
		/* 802.1Q, 802.1ad and the old QinQ tag: 4 bytes each */
		while (proto == 0x8100 || proto == 0x88a8 || proto == 0x9100) {
			off += 4;
			if (caplen < off + 2)
				return short_of(off + 2, wirelen);
			proto = ra_get_be16(f + off);
		}
		off += 2;
		break;
	case DLT_LINUX_SLL:
		if (caplen < 16)
			return short_of(16, wirelen);
		proto = ra_get_be16(f + 14);
		off = 16;
		break;
	case DLT_LINUX_SLL2:
		if (caplen < 20)
			return short_of(20, wirelen);
		proto = ra_get_be16(f);
		off = 20;
		break;
	case DLT_NULL:
	case DLT_LOOP:
		if (caplen < 4)
			return short_of(4, wirelen);
		/* AF_INET is 2 everywhere; DLT_NULL is in the writer's byte order */
		proto = (f[0] == 2 && !f[3]) || (f[3] == 2 && !f[0]) ? 0x0800 : 0;
		off = 4;
		break;
	case DLT_RAW:
	case DLT_IPV4:
		proto = 0x0800;
		off = 0;
		break;
	default:
		return RA_FRAME_NOT_UDP;
	}
	if (proto != 0x0800)
		return RA_FRAME_NOT_UDP;
	return ipv4_udp(f + off, caplen - off, wirelen - off, v);
}

/* The next deliverable record into r->pending, counting what is skipped. */
static void fetch(struct ra_lidar_source *s, struct replay *r)
{
	struct pcap_pkthdr *h;
	const u_char *d;
	struct ra_udp_view v;
	while (!r->pending_rc) {
		int rc = pcap_next_ex(r->pc, &h, &d);
		if (rc == PCAP_ERROR_BREAK) {
			r->pending_rc = -ENODATA;
			break;
		}
		if (rc < 0) {
			/* a record header libpcap cannot trust: nothing after it can be */
			snprintf(r->err, sizeof r->err, "%s", pcap_geterr(r->pc));
			s->stats.bad_records++;
			r->pending_rc = -EIO;
			break;
		}
		if (rc == 0)
			continue;
		s->stats.records++;
		switch (ra_frame_udp(r->linktype, d, h->caplen, h->len, &v)) {
		case RA_FRAME_UDP:
			break;
		case RA_FRAME_NOT_UDP: s->stats.not_udp++; continue;
		case RA_FRAME_FRAGMENT: s->stats.fragments++; continue;
		case RA_FRAME_TRUNCATED: s->stats.truncated++; continue;
		case RA_FRAME_MALFORMED: s->stats.malformed++; continue;
		}
		if (r->o.dst_port && v.dst_port != r->o.dst_port) {
			s->stats.filtered++;
			ra_tally_add(&s->stats.other_ports, v.dst_port);
			continue;
		}
		if (r->o.src_addr && v.src_addr != r->o.src_addr) {
			s->stats.filtered++;
			ra_tally_add(&s->stats.other_sources, v.src_addr);
			continue;
		}
		if (v.len > RA_LIDAR_MAX_PAYLOAD) {
			s->stats.truncated++;
			continue;
		}
		ra_tally_add(&s->stats.sources, v.src_addr);
		if (v.len != RA_VELO_PACKET_LEN && v.len != RA_VELO_POSITION_LEN)
			s->stats.wrong_size++; /* delivered: the capture's other traffic is the core's to count */
		struct ra_lidar_packet *p = &r->pending;
		/* opened with nanosecond precision: tv_usec holds ns */
		p->t_ns = (int64_t)h->ts.tv_sec * 1000000000 + h->ts.tv_usec;
		p->src_addr = v.src_addr;
		p->src_port = v.src_port;
		p->dst_port = v.dst_port;
		p->len = (uint16_t)v.len;
		memcpy(p->data, v.payload, v.len);
		r->have_pending = true;
		break;
	}
}

static int64_t replay_due(const struct ra_lidar_source *s)
{
	struct replay *r = s->priv;
	if (!r->o.realtime)
		return -1;
	if (!r->have_pending)
		fetch((struct ra_lidar_source *)s, r);
	if (!r->have_pending)
		return -1;
	if (!r->started) {
		r->started = true;
		r->first_rec_ns = r->pending.t_ns;
		r->start_mono_ns = ra_mono_ns();
	}
	double speed = r->o.speed > 0 ? r->o.speed : 1.0;
	return r->start_mono_ns + (int64_t)((r->pending.t_ns - r->first_rec_ns) / speed);
}

static int replay_read(struct ra_lidar_source *s, struct ra_lidar_packet *p)
{
	struct replay *r = s->priv;
	if (!r->have_pending)
		fetch(s, r);
	if (!r->have_pending) {
		int rc = r->pending_rc;
		if (rc == -EIO)
			r->pending_rc = -ENODATA; /* reported once */
		return rc;
	}
	if (r->o.realtime && ra_mono_ns() < replay_due(s))
		return -EAGAIN;
	const struct ra_lidar_packet *q = &r->pending;
	p->t_ns = q->t_ns;
	p->src_addr = q->src_addr;
	p->src_port = q->src_port;
	p->dst_port = q->dst_port;
	p->len = q->len;
	memcpy(p->data, q->data, q->len);
	r->have_pending = false;
	s->stats.packets++;
	s->stats.bytes += p->len;
	uint32_t ts;
	if (ra_velo_data_timestamp(p->data, p->len, &ts) == 0) {
		s->stats.lost += ra_velo_gap_update(&r->gap, ts);
		s->stats.reordered = r->gap.reordered;
	}
	return 0;
}

static int replay_fd(const struct ra_lidar_source *s)
{
	(void)s;
	return -1;
}

static void replay_close(struct ra_lidar_source *s)
{
	struct replay *r = s->priv;
	if (r) {
		pcap_close(r->pc); /* also closes a FILE given to pcap_fopen_offline */
		free(r);
	}
	s->priv = NULL;
}

static const struct ra_lidar_source_ops replay_ops = {
	.name = "pcap",
	.read = replay_read,
	.fd = replay_fd,
	.next_due_ns = replay_due,
	.close = replay_close,
};

static int start(struct ra_lidar_source *s, pcap_t *pc, const struct ra_pcap_opts *o)
{
	struct replay *r = calloc(1, sizeof *r);
	if (!r) {
		pcap_close(pc);
		return -ENOMEM;
	}
	r->pc = pc;
	r->linktype = pcap_datalink(pc);
	if (o)
		r->o = *o;
	memset(s, 0, sizeof *s);
	s->ops = &replay_ops;
	s->priv = r;
	return 0;
}

int ra_pcap_open(struct ra_lidar_source *s, const char *path, const struct ra_pcap_opts *o,
		 char *err, size_t errlen)
{
	char eb[PCAP_ERRBUF_SIZE] = "";
	errno = 0;
	pcap_t *pc = pcap_open_offline_with_tstamp_precision(path, PCAP_TSTAMP_PRECISION_NANO, eb);
	if (!pc) {
		int e = errno; /* set when the file could not be opened; not for a bad format */
		snprintf(err, errlen, "%s", eb);
		return e == ENOENT || e == EACCES || e == EISDIR ? -e : -EINVAL;
	}
	return start(s, pc, o);
}

int ra_pcap_open_mem(struct ra_lidar_source *s, const void *buf, size_t len,
		     const struct ra_pcap_opts *o, char *err, size_t errlen)
{
	char eb[PCAP_ERRBUF_SIZE] = "";
	if (len == 0) {
		snprintf(err, errlen, "empty capture");
		return -EINVAL;
	}
	FILE *f = fmemopen((void *)buf, len, "rb");
	if (!f) {
		snprintf(err, errlen, "fmemopen: %s", strerror(errno));
		return -errno;
	}
	pcap_t *pc = pcap_fopen_offline_with_tstamp_precision(f, PCAP_TSTAMP_PRECISION_NANO, eb);
	if (!pc) {
		fclose(f);
		snprintf(err, errlen, "%s", eb);
		return -EINVAL;
	}
	return start(s, pc, o);
}

const char *ra_pcap_last_error(const struct ra_lidar_source *s)
{
	const struct replay *r = s->priv;
	return r && r->err[0] ? r->err : NULL;
}

int ra_pcap_linktype(const struct ra_lidar_source *s)
{
	const struct replay *r = s->priv;
	return r ? r->linktype : -1;
}
