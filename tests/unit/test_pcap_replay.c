/* SPDX-License-Identifier: Apache-2.0 */
/* pcap replay: captures written by libpcap's own dump writer with crafted
 * frames (802.1Q and QinQ tags, IP options, fragments, other protocols,
 * snap-length truncation, bad lengths), read back from a file and from
 * memory; pacing in real time; a broken record; losses from timestamp gaps. */
#include "harness.h"

#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <errno.h>
#include <pcap/pcap.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

struct frame_opts {
	int vlans;            /* 0, 1 (802.1Q) or 2 (802.1ad + 802.1Q) */
	int ip_options;       /* extra 32-bit words of IP options */
	unsigned frag;        /* IP flags/fragment offset field */
	int proto;            /* IP protocol (17 UDP) */
	unsigned ethertype;   /* 0x0800 unless set */
	int ip_len_delta;     /* added to the true IP total length */
	int udp_len_delta;    /* added to the true UDP length */
	int pad;              /* Ethernet padding after the datagram */
	uint16_t dport;
};

static size_t put16(uint8_t *p, unsigned v)
{
	p[0] = (uint8_t)(v >> 8);
	p[1] = (uint8_t)v;
	return 2;
}

/* An Ethernet frame carrying payload[0..n) as 10.0.0.1:2368 -> 10.0.0.255:dport. */
static size_t build(uint8_t *f, const struct frame_opts *o, const uint8_t *payload, size_t n)
{
	size_t off = 0;
	memset(f, 0xaa, 6);
	memset(f + 6, 0xbb, 6);
	off = 12;
	if (o->vlans == 2) {
		off += put16(f + off, 0x88a8);
		off += put16(f + off, 100);
	}
	if (o->vlans >= 1) {
		off += put16(f + off, 0x8100);
		off += put16(f + off, 5);
	}
	off += put16(f + off, o->ethertype ? o->ethertype : 0x0800);
	uint8_t *ip = f + off;
	size_t ihl = 20 + 4 * (size_t)o->ip_options;
	size_t total = ihl + 8 + n;
	memset(ip, 0, ihl);
	ip[0] = (uint8_t)(0x40 | ihl / 4);
	put16(ip + 2, (unsigned)((int)total + o->ip_len_delta));
	put16(ip + 6, o->frag);
	ip[8] = 64;
	ip[9] = (uint8_t)(o->proto ? o->proto : 17);
	ip[12] = 10, ip[13] = 0, ip[14] = 0, ip[15] = 1;
	ip[16] = 10, ip[17] = 0, ip[18] = 0, ip[19] = 255;
	for (int i = 0; i < o->ip_options; i++)
		ip[20 + 4 * i] = 1; /* NOP options */
	uint8_t *udp = ip + ihl;
	put16(udp, 2368);
	put16(udp + 2, o->dport ? o->dport : 2368);
	put16(udp + 4, (unsigned)((int)(8 + n) + o->udp_len_delta));
	put16(udp + 6, 0);
	memcpy(udp + 8, payload, n);
	off += total;
	memset(f + off, 0, (size_t)o->pad);
	return off + (size_t)o->pad;
}

struct writer {
	pcap_t *dead;
	pcap_dumper_t *dump;
	char path[64];
};

static void w_open(struct writer *w, int linktype)
{
	snprintf(w->path, sizeof w->path, "/tmp/radalign-pcap-XXXXXX");
	int fd = mkstemp(w->path);
	close(fd);
	w->dead = pcap_open_dead(linktype, 65535);
	w->dump = pcap_dump_open(w->dead, w->path);
	CHECK(w->dump != NULL, "pcap_dump_open: %s", pcap_geterr(w->dead));
}

static void w_put(struct writer *w, long sec, long usec, const uint8_t *f, size_t caplen, size_t len)
{
	struct pcap_pkthdr h;
	h.ts.tv_sec = sec;
	h.ts.tv_usec = usec;
	h.caplen = (bpf_u_int32)caplen;
	h.len = (bpf_u_int32)len;
	pcap_dump((u_char *)w->dump, &h, f);
}

static void w_close(struct writer *w)
{
	pcap_dump_close(w->dump);
	pcap_close(w->dead);
}

static uint8_t frame[70000];
static uint8_t payload[66000];
static struct ra_lidar_packet pkt;

/* A data-packet-shaped payload (flags FF EE) with device timestamp ts. */
static void data_payload(uint32_t ts)
{
	memset(payload, 0, RA_VELO_PACKET_LEN);
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		payload[100 * i] = 0xff;
		payload[100 * i + 1] = 0xee;
	}
	memcpy(payload + 1200, &ts, 4); /* little-endian host */
	payload[1204] = RA_VELO_RET_STRONGEST;
	payload[1205] = RA_VELO_PRODUCT_HDL32E;
}

/* Every kind of frame, in order; returns how many should be delivered. */
static int write_mixed(struct writer *w)
{
	struct frame_opts o;
	size_t n;
	int good = 0;
	long t = 1355263592;

	data_payload(1000);
	memset(&o, 0, sizeof o);
	n = build(frame, &o, payload, RA_VELO_PACKET_LEN);
	w_put(w, t, 1, frame, n, n), good++; /* 1: plain */
	memcpy(payload, "vlan-one", 8);
	o.vlans = 1;
	n = build(frame, &o, payload, 8);
	w_put(w, t, 2, frame, n, n), good++; /* 2: 802.1Q */
	memcpy(payload, "qinq-two", 8);
	o.vlans = 2;
	n = build(frame, &o, payload, 8);
	w_put(w, t, 3, frame, n, n), good++; /* 3: QinQ */
	memcpy(payload, "options!", 8);
	o.vlans = 0;
	o.ip_options = 10; /* IHL 15 */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 4, frame, n, n), good++; /* 4: IP options */
	o.ip_options = 0;
	memcpy(payload, "padded", 6);
	o.pad = 20;
	n = build(frame, &o, payload, 6);
	w_put(w, t, 5, frame, n, n), good++; /* 5: Ethernet padding */
	o.pad = 0;
	memcpy(payload, "overstated", 10);
	o.ip_len_delta = 680; /* the VLP-16 position packet's fault */
	n = build(frame, &o, payload, 10);
	w_put(w, t, 6, frame, n, n), good++; /* 6 */
	o.ip_len_delta = 0;

	o.frag = 0x2000; /* more fragments */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 7, frame, n, n);
	o.frag = 0x0010; /* offset 128 */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 8, frame, n, n);
	o.frag = 0x4000; /* don't fragment: fine */
	memcpy(payload, "df", 2);
	n = build(frame, &o, payload, 2);
	w_put(w, t, 9, frame, n, n), good++; /* 9 */
	o.frag = 0;
	o.proto = 6; /* TCP */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 10, frame, n, n);
	o.proto = 0;
	o.ethertype = 0x86dd; /* IPv6 */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 11, frame, n, n);
	o.ethertype = 0x0806; /* ARP */
	w_put(w, t, 12, frame, 42, 42);
	o.ethertype = 0;
	data_payload(1553);
	n = build(frame, &o, payload, RA_VELO_PACKET_LEN);
	w_put(w, t, 13, frame, 200, n); /* snap length 200: truncated */
	o.udp_len_delta = 50; /* UDP longer than the IP datagram */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 14, frame, n, n);
	o.udp_len_delta = -12; /* 4: shorter than its own header */
	n = build(frame, &o, payload, 8);
	w_put(w, t, 15, frame, n, n);
	o.udp_len_delta = 0;
	n = build(frame, &o, payload, 8);
	frame[14] = 0x44; /* IHL 4 */
	w_put(w, t, 16, frame, n, n);
	w_put(w, t, 17, frame, 10, 10); /* shorter than an Ethernet header */
	memset(payload, 'J', 2000);
	n = build(frame, &o, payload, 2000); /* a jumbo datagram: over the payload buffer */
	w_put(w, t, 18, frame, n, n);
	o.dport = 8308;
	memset(payload, 0, RA_VELO_POSITION_LEN);
	n = build(frame, &o, payload, RA_VELO_POSITION_LEN);
	w_put(w, t, 19, frame, n, n), good++; /* 19: another port */
	o.dport = 0;
	data_payload(1553); /* the next data packet, 553 µs on */
	n = build(frame, &o, payload, RA_VELO_PACKET_LEN);
	w_put(w, t + 1, 999998, frame, n, n), good++; /* 20 */
	data_payload(1553 + 553 * 3); /* two missing before this one */
	n = build(frame, &o, payload, RA_VELO_PACKET_LEN);
	w_put(w, t + 1, 999999, frame, n, n), good++; /* 21 */
	return good;
}

static void check_mixed(struct ra_lidar_source *s, const char *how, int good)
{
	int rc, n = 0;
	static const char *const want[] = {NULL, "vlan-one", "qinq-two", "options!", "padded", "overstated", "df"};
	static const size_t want_len[] = {RA_VELO_PACKET_LEN, 8, 8, 8, 6, 10, 2};
	bool contents = true, addrs = true, times = true;
	while ((rc = s->ops->read(s, &pkt)) == 0) {
		if (n < 7) {
			contents &= pkt.len == want_len[n] && (!want[n] || !memcmp(pkt.data, want[n], want_len[n]));
			times &= pkt.t_ns == 1355263592LL * 1000000000 + (n < 6 ? n + 1 : 9) * 1000;
		}
		addrs &= pkt.src_addr == 0x0a000001 && pkt.src_port == 2368 &&
			 pkt.dst_port == (n == 7 ? 8308 : 2368);
		n++;
	}
	CHECK(rc == -ENODATA, "%s: ends with -ENODATA (%d)", how, rc);
	CHECK(s->ops->read(s, &pkt) == -ENODATA, "%s: and stays there", how);
	CHECK(n == good, "%s: %d delivered, want %d", how, n, good);
	CHECK(contents, "%s: payloads through VLAN tags, IP options, padding, an overstated IP length", how);
	CHECK(times, "%s: the records' timestamps, in ns", how);
	CHECK(addrs, "%s: source address and ports", how);
	CHECK(pkt.len == RA_VELO_PACKET_LEN, "%s: the last is the second data packet", how);
	const struct ra_lidar_stats *st = &s->stats;
	CHECK(st->packets == (uint64_t)good, "%s: packets counted", how);
	CHECK(st->fragments == 2, "%s: 2 fragments (%llu)", how, (unsigned long long)st->fragments);
	CHECK(st->not_udp == 3, "%s: TCP, IPv6, ARP not UDP (%llu)", how, (unsigned long long)st->not_udp);
	CHECK(st->truncated == 2, "%s: snap length and jumbo truncated (%llu)", how, (unsigned long long)st->truncated);
	CHECK(st->malformed == 4, "%s: 4 malformed (%llu)", how, (unsigned long long)st->malformed);
	CHECK(st->bad_records == 0 && st->filtered == 0, "%s: nothing else skipped", how);
	CHECK(st->lost == 2, "%s: 2 data packets lost by their timestamps (%llu)", how, (unsigned long long)st->lost);
	CHECK(s->ops->fd(s) == -1 && s->ops->next_due_ns(s) == -1, "%s: no fd, nothing to wait for", how);
}

static void test_mixed(void)
{
	struct writer w;
	struct ra_lidar_source s;
	struct ra_pcap_opts po = {0};
	char err[256];
	w_open(&w, DLT_EN10MB);
	int good = write_mixed(&w);
	w_close(&w);

	CHECK(ra_pcap_open(&s, w.path, &po, err, sizeof err) == 0, "open: %s", err);
	check_mixed(&s, "file", good);
	s.ops->close(&s);

	FILE *f = fopen(w.path, "rb");
	static uint8_t mem[200000];
	size_t len = fread(mem, 1, sizeof mem, f);
	fclose(f);
	CHECK(ra_pcap_open_mem(&s, mem, len, &po, err, sizeof err) == 0, "open_mem: %s", err);
	check_mixed(&s, "memory", good);
	s.ops->close(&s);

	po.dst_port = 8308;
	CHECK(ra_pcap_open(&s, w.path, &po, err, sizeof err) == 0, "open: %s", err);
	int n = 0;
	while (s.ops->read(&s, &pkt) == 0)
		n++;
	/* the other good ones and the jumbo datagram, which is UDP to 2368 */
	CHECK(n == 1 && s.stats.filtered == (uint64_t)good, "port filter: %d delivered, %llu filtered", n,
	      (unsigned long long)s.stats.filtered);
	s.ops->close(&s);

	/* a file cut inside a record: what came before, then one error */
	CHECK(ra_pcap_open_mem(&s, mem, len - 100, &(struct ra_pcap_opts){0}, err, sizeof err) == 0, "cut");
	int rc;
	n = 0;
	while ((rc = s.ops->read(&s, &pkt)) == 0)
		n++;
	CHECK(rc == -EIO && s.stats.bad_records == 1 && n == good - 1, "cut file: %d then %d", n, rc);
	CHECK(ra_pcap_last_error(&s) != NULL, "libpcap says why: %s", ra_pcap_last_error(&s));
	CHECK(s.ops->read(&s, &pkt) == -ENODATA, "then the end");
	s.ops->close(&s);

	/* a record header with an absurd length */
	memcpy(mem + 24 + 8, "\xff\xff\xff\x7f", 4);
	CHECK(ra_pcap_open_mem(&s, mem, len, &(struct ra_pcap_opts){0}, err, sizeof err) == 0, "open");
	rc = s.ops->read(&s, &pkt);
	CHECK(rc == -EIO && s.stats.bad_records == 1, "absurd caplen: %d", rc);
	s.ops->close(&s);

	unlink(w.path);
	CHECK(ra_pcap_open(&s, w.path, &po, err, sizeof err) == -ENOENT && err[0], "missing file: %s", err);
	CHECK(ra_pcap_open_mem(&s, "not a pcap file at all", 22, &po, err, sizeof err) == -EINVAL && err[0],
	      "not a capture: %s", err);
	CHECK(ra_pcap_open_mem(&s, "", 0, &po, err, sizeof err) == -EINVAL, "empty");
}

static int64_t mono(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static void test_pacing(void)
{
	struct writer w;
	struct ra_lidar_source s;
	struct ra_pcap_opts po = {.realtime = true};
	struct frame_opts o = {0};
	char err[256];
	w_open(&w, DLT_EN10MB);
	for (int i = 0; i < 4; i++) {
		size_t n = build(frame, &o, payload, 16);
		w_put(&w, 100, 30000 * i, frame, n, n);
	}
	w_close(&w);
	CHECK(ra_pcap_open(&s, w.path, &po, err, sizeof err) == 0, "open: %s", err);
	int64_t t0 = mono(), due0 = s.ops->next_due_ns(&s);
	CHECK(due0 >= 0 && due0 - t0 < 5000000, "the first packet is due now");
	int got = 0, eagain = 0, early = 0, rc;
	int64_t due = due0;
	while ((rc = s.ops->read(&s, &pkt)) != -ENODATA) {
		if (rc == -EAGAIN) {
			eagain++;
			int64_t d = s.ops->next_due_ns(&s);
			struct timespec ts = {d / 1000000000, d % 1000000000};
			clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
			continue;
		}
		early += mono() < due;
		CHECK(pkt.t_ns == 100000000000LL + got * 30000000LL, "recorded time kept");
		got++;
		due = s.ops->next_due_ns(&s);
		if (got < 4)
			CHECK(due - due0 == got * 30000000LL, "packet %d due 30 ms after the one before", got);
	}
	int64_t took = mono() - t0;
	s.ops->close(&s);
	unlink(w.path);
	CHECK(got == 4 && early == 0, "4 packets, none before its time (%d, %d early)", got, early);
	CHECK(eagain >= 3, "-EAGAIN while waiting (%d)", eagain);
	CHECK(took >= 90000000 && took < 400000000, "took %.1f ms for a 90 ms recording", took / 1e6);
}

static void test_link_types(void)
{
	struct frame_opts o = {0};
	struct ra_udp_view v;
	size_t n = build(frame, &o, (const uint8_t *)"cooked", 6);
	static uint8_t f2[256];
	/* Linux cooked: 16 bytes, protocol at 14 */
	memset(f2, 0, 16);
	f2[14] = 0x08;
	memcpy(f2 + 16, frame + 14, n - 14);
	CHECK(ra_frame_udp(DLT_LINUX_SLL, f2, n + 2, n + 2, &v) == RA_FRAME_UDP && v.len == 6 &&
		      !memcmp(v.payload, "cooked", 6),
	      "Linux cooked");
	/* raw IPv4 */
	CHECK(ra_frame_udp(DLT_RAW, frame + 14, n - 14, n - 14, &v) == RA_FRAME_UDP && v.len == 6, "raw IP");
	/* BSD loopback, either byte order */
	uint8_t fam_le[4] = {2, 0, 0, 0}, fam_be[4] = {0, 0, 0, 2};
	memcpy(f2, fam_le, 4);
	memcpy(f2 + 4, frame + 14, n - 14);
	CHECK(ra_frame_udp(DLT_NULL, f2, n - 10, n - 10, &v) == RA_FRAME_UDP, "DLT_NULL little-endian");
	memcpy(f2, fam_be, 4);
	CHECK(ra_frame_udp(DLT_NULL, f2, n - 10, n - 10, &v) == RA_FRAME_UDP, "DLT_NULL big-endian");
	f2[3] = 24; /* AF_INET6 on BSD */
	CHECK(ra_frame_udp(DLT_NULL, f2, n - 10, n - 10, &v) == RA_FRAME_NOT_UDP, "DLT_NULL IPv6");
	CHECK(ra_frame_udp(DLT_IEEE802_11, frame, n, n, &v) == RA_FRAME_NOT_UDP, "unknown link type");
	/* every prefix of a good frame is truncated or short, never a read past it */
	int bad = 0;
	for (size_t k = 0; k < n; k++) {
		enum ra_frame_verdict r = ra_frame_udp(DLT_EN10MB, frame, k, n, &v);
		bad += r != RA_FRAME_TRUNCATED;
		r = ra_frame_udp(DLT_EN10MB, frame, k, k, &v);
		bad += r != RA_FRAME_MALFORMED;
	}
	CHECK(bad == 0, "prefixes: %d misjudged", bad);
}

int main(void)
{
	test_mixed();
	test_pacing();
	test_link_types();
	return t_finish();
}
