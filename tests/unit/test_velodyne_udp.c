/* SPDX-License-Identifier: Apache-2.0 */
/* The live UDP driver for real, over loopback: the monterey capture's
 * payloads sent with sendto to an ephemeral port arrive byte for byte,
 * with kernel timestamps, and decode exactly as the pcap replay does; the
 * source filter, losses from timestamp gaps and oversize datagrams; the
 * port held exclusively (no second binder, even with SO_REUSEADDR or
 * SO_REUSEPORT); datagrams from other sources or of the wrong size refused,
 * counted and said in the daemon's status text. */
#include "harness.h"

#include "daemon/lidar_watch.h"
#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define MAX_PKTS 4000
#define MAX_REVS 64

static uint8_t payload[MAX_PKTS][RA_VELO_PACKET_LEN];
static uint16_t plen[MAX_PKTS];
static int npkts;
static struct ra_lidar_packet pkt;
static struct ra_velo_point pts[RA_VELO_MAX_POINTS];

/* What a decode produced: points per revolution and a digest of every point. */
struct digest {
	int revs;
	long counts[MAX_REVS];
	long points;
	uint64_t hash;
};

static void digest_add(struct digest *g, struct ra_velo_decoder *d, const uint8_t *b, size_t len)
{
	struct ra_velo_packet_info info;
	int n = ra_velo_decode(d, b, len, pts, RA_VELO_MAX_POINTS, &info);
	if (n < 0)
		return;
	for (int blk = 0; blk < RA_VELO_BLOCKS; blk++) {
		if (info.new_revolution >> blk & 1 && g->revs < MAX_REVS - 1)
			g->revs++;
		for (int k = info.block_start[blk]; k < info.block_start[blk + 1]; k++) {
			const struct ra_velo_point *p = &pts[k];
			float v[4] = {p->x, p->y, p->z, (float)p->time_us};
			uint64_t h = g->hash;
			for (size_t i = 0; i < sizeof v; i++)
				h = (h ^ ((const uint8_t *)v)[i]) * 0x100000001b3ull; /* FNV-1a */
			g->hash = h ^ p->intensity ^ (uint64_t)p->ring << 8;
			g->counts[g->revs]++;
			g->points++;
		}
	}
}

static void load_capture(struct digest *ref)
{
	static struct ra_velo_decoder d;
	struct ra_lidar_source s;
	struct ra_pcap_opts po = {0};
	char err[256];
	CHECK(ra_pcap_open(&s, "tests/data/velodyne/monterey-first-100-packets.pcap", &po, err, sizeof err) == 0,
	      "open: %s", err);
	ra_velo_decoder_init(&d, RA_VELO_MODEL_AUTO);
	memset(ref, 0, sizeof *ref);
	while (npkts < MAX_PKTS && s.ops->read(&s, &pkt) == 0) {
		if (pkt.len > RA_VELO_PACKET_LEN)
			continue;
		memcpy(payload[npkts], pkt.data, pkt.len);
		plen[npkts++] = pkt.len;
		digest_add(ref, &d, pkt.data, pkt.len);
	}
	s.ops->close(&s);
	CHECK(npkts == 3001 && ref->revs == 18, "the capture: %d payloads, %d revolutions", npkts, ref->revs);
}

static int sender(const char *addr)
{
	struct sockaddr_in a = {.sin_family = AF_INET};
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	inet_pton(AF_INET, addr, &a.sin_addr);
	CHECK(fd >= 0 && bind(fd, (struct sockaddr *)&a, sizeof a) == 0, "sender bound to %s: %s", addr,
	      strerror(errno));
	return fd;
}

static int send_failures;

static void send_to(int fd, uint16_t port, const void *b, size_t len)
{
	struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons(port)};
	to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
	if (sendto(fd, b, len, 0, (struct sockaddr *)&to, sizeof to) != (ssize_t)len)
		send_failures++;
}

static int64_t real_ns(void)
{
	struct timespec t;
	clock_gettime(CLOCK_REALTIME, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

/* Read until `want` packets arrived or 2 s pass without one; calls got() for each. */
static int drain(struct ra_lidar_source *s, int want, void (*got)(void *), void *ctx)
{
	int n = 0;
	while (n < want) {
		int rc = s->ops->read(s, &pkt);
		if (rc == -EAGAIN) {
			struct pollfd p = {.fd = s->ops->fd(s), .events = POLLIN};
			if (poll(&p, 1, 2000) <= 0)
				break;
			continue;
		}
		if (rc < 0)
			break;
		got(ctx);
		n++;
	}
	return n;
}

struct live {
	struct ra_velo_decoder d;
	struct digest g;
	int next;         /* index of the payload expected next */
	int same;         /* arrived byte for byte */
	int stamped;      /* kernel timestamp within the send/receive window */
	int from_ok;
	int64_t sent_ns;
	uint16_t from_port;
};

static void on_live(void *ctx)
{
	struct live *l = ctx;
	int i = l->next++;
	l->same += pkt.len == plen[i] && !memcmp(pkt.data, payload[i], pkt.len);
	int64_t now = real_ns();
	l->stamped += pkt.t_ns >= l->sent_ns && pkt.t_ns <= now;
	l->from_ok += pkt.src_addr == INADDR_LOOPBACK && pkt.src_port == l->from_port;
	digest_add(&l->g, &l->d, pkt.data, pkt.len);
}

static void test_loopback(const struct digest *ref)
{
	static struct live l;
	struct ra_lidar_source s;
	struct ra_velo_udp_opts o = {.bind_addr = "127.0.0.1", .port = 0, .rcvbuf = 1 << 20};
	char err[256];
	CHECK(ra_velo_udp_open(&s, &o, err, sizeof err) == 0, "open: %s", err);
	uint16_t port = ra_velo_udp_port(&s);
	CHECK(port != 0 && s.ops->fd(&s) >= 0 && s.ops->next_due_ns(&s) == -1, "bound to port %u", port);
	printf("loopback: port %u, SO_RCVBUF %d\n", port, ra_velo_udp_rcvbuf(&s));
	CHECK(ra_velo_udp_rcvbuf(&s) > 0, "SO_RCVBUF readable");
	CHECK(s.ops->read(&s, &pkt) == -EAGAIN, "nothing yet: -EAGAIN");

	int fd = sender("127.0.0.1");
	struct sockaddr_in me;
	socklen_t ml = sizeof me;
	getsockname(fd, (struct sockaddr *)&me, &ml);
	memset(&l, 0, sizeof l);
	l.from_port = ntohs(me.sin_port);
	ra_velo_decoder_init(&l.d, RA_VELO_MODEL_AUTO);
	int received = 0;
	/* bursts of 64, each drained before the next, so loopback drops none */
	for (int i = 0; i < npkts; i += 64) {
		int k = npkts - i < 64 ? npkts - i : 64;
		l.sent_ns = real_ns();
		for (int j = 0; j < k; j++)
			send_to(fd, port, payload[i + j], plen[i + j]);
		received += drain(&s, k, on_live, &l);
	}
	CHECK(received == npkts, "%d of %d datagrams received", received, npkts);
	CHECK(l.same == npkts, "byte for byte (%d)", l.same);
	CHECK(l.stamped == npkts, "kernel timestamps between send and receive (%d)", l.stamped);
	CHECK(l.from_ok == npkts, "source 127.0.0.1:%u (%d)", l.from_port, l.from_ok);
	CHECK(l.g.points == ref->points && l.g.revs == ref->revs && l.g.hash == ref->hash,
	      "decodes as the pcap replay: %ld points, %d revolutions, digest %s", l.g.points, l.g.revs,
	      l.g.hash == ref->hash ? "equal" : "differs");
	bool counts = true;
	for (int r = 0; r <= ref->revs; r++)
		counts &= l.g.counts[r] == ref->counts[r];
	CHECK(counts, "the same points per revolution");
	CHECK(s.stats.packets == (uint64_t)npkts && s.stats.kernel_drops == 0 && s.stats.lost == 0,
	      "stats: %llu packets, %llu kernel drops, %llu lost", (unsigned long long)s.stats.packets,
	      (unsigned long long)s.stats.kernel_drops, (unsigned long long)s.stats.lost);

	close(fd);
	s.ops->close(&s);
}

static void noop(void *ctx)
{
	(void)ctx;
}

static void test_loss_and_filter(void)
{
	struct ra_lidar_source s;
	struct ra_velo_udp_opts o = {.bind_addr = "127.0.0.1", .source_addr = "127.0.0.2"};
	char err[256];
	CHECK(ra_velo_udp_open(&s, &o, err, sizeof err) == 0, "open: %s", err);
	uint16_t port = ra_velo_udp_port(&s);
	int a = sender("127.0.0.1"), b = sender("127.0.0.2");

	/* the data packets from .2 with some withheld, every datagram also from .1 */
	int withheld = 0, sent = 0, n = 0;
	for (int i = 0; i < npkts; i++) {
		if (plen[i] != RA_VELO_PACKET_LEN)
			continue;
		send_to(a, port, payload[i], plen[i]);
		if (i % 300 == 150) {
			withheld++;
			continue;
		}
		send_to(b, port, payload[i], plen[i]);
		sent++;
		if (sent % 32 == 0)
			n += drain(&s, 32, noop, NULL);
	}
	n += drain(&s, sent - n, noop, NULL);
	CHECK(n == sent, "only 127.0.0.2 delivered: %d of %d", n, sent);
	CHECK(s.stats.filtered >= (uint64_t)sent, "127.0.0.1 filtered (%llu)", (unsigned long long)s.stats.filtered);
	CHECK(s.stats.lost == (uint64_t)withheld, "%llu lost by the timestamps, %d withheld",
	      (unsigned long long)s.stats.lost, withheld);

	static uint8_t big[3000];
	send_to(b, port, big, sizeof big);
	send_to(b, port, payload[0], plen[0]);
	CHECK(drain(&s, 1, noop, NULL) == 1 && s.stats.truncated == 1 && pkt.len == plen[0],
	      "an oversize datagram counted, the next delivered");
	close(a);
	close(b);
	s.ops->close(&s);

	struct ra_velo_udp_opts bad = {.source_addr = "not-an-address"};
	CHECK(ra_velo_udp_open(&s, &bad, err, sizeof err) == -EINVAL && strstr(err, "source address"), "%s", err);
	struct ra_velo_udp_opts busy = {.bind_addr = "192.0.2.1"};
	CHECK(ra_velo_udp_open(&s, &busy, err, sizeof err) == -EADDRNOTAVAIL && strstr(err, "bind"),
	      "an address not ours: %s", err);
}

/* A second socket's bind to the driver's port at addr, plain or asking to share it. */
static int bind_one(uint16_t port, uint32_t addr, int opt)
{
	static const int one = 1;
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	if (opt)
		setsockopt(fd, SOL_SOCKET, opt, &one, sizeof one);
	struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons(port)};
	a.sin_addr.s_addr = htonl(addr);
	int rc = bind(fd, (struct sockaddr *)&a, sizeof a) ? errno : 0;
	close(fd);
	return rc;
}

/* EADDRINUSE when neither loopback nor the wildcard can be bound, else the other's error (0: bound) */
static int second_bind(uint16_t port, int opt)
{
	int lo = bind_one(port, INADDR_LOOPBACK, opt);
	return lo != EADDRINUSE ? lo : bind_one(port, INADDR_ANY, opt);
}

static void test_exclusive(void)
{
	struct ra_lidar_source s;
	struct ra_velo_udp_opts o = {.port = 0};
	char err[256];
	CHECK(ra_velo_udp_open(&s, &o, err, sizeof err) == 0, "open: %s", err);
	uint16_t port = ra_velo_udp_port(&s);
	int plain = second_bind(port, 0), reuse = second_bind(port, SO_REUSEADDR), rport = second_bind(port, SO_REUSEPORT);
	CHECK(plain == EADDRINUSE, "a second plain bind of port %u: %s", port, strerror(plain));
	CHECK(reuse == EADDRINUSE, "a second bind with SO_REUSEADDR: %s", strerror(reuse));
	CHECK(rport == EADDRINUSE, "a second bind with SO_REUSEPORT: %s", strerror(rport));
	s.ops->close(&s);

	/* the other way round: a socket holds the port first, the driver says so */
	int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
	struct sockaddr_in a = {.sin_family = AF_INET};
	socklen_t al = sizeof a;
	CHECK(bind(fd, (struct sockaddr *)&a, sizeof a) == 0 && getsockname(fd, (struct sockaddr *)&a, &al) == 0, "holder");
	char want[64];
	snprintf(want, sizeof want, "port %u", ntohs(a.sin_port));
	struct ra_velo_udp_opts taken = {.port = ntohs(a.sin_port)};
	int rc = ra_velo_udp_open(&s, &taken, err, sizeof err);
	CHECK(rc == -EADDRINUSE && strstr(err, want) && strstr(err, "Address already in use"),
	      "a port held first: %d, '%s'", rc, err);
	close(fd);
}

static void test_refused(void)
{
	struct ra_lidar_source s;
	struct ra_velo_udp_opts o = {.bind_addr = "127.0.0.1", .source_addr = "127.0.0.1"};
	char err[256], text[200], msg[300] = "";
	CHECK(ra_velo_udp_open(&s, &o, err, sizeof err) == 0, "open: %s", err);
	uint16_t port = ra_velo_udp_port(&s);
	int me = sender("127.0.0.1"), other = sender("127.0.0.3");
	struct ra_lidar_watch w = {0};
	ra_lidar_refused_text(&s.stats, text, sizeof text);
	CHECK(text[0] == 0 && !ra_lidar_watch_step(&w, &s.stats, "127.0.0.1", msg, sizeof msg), "nothing refused yet");
	static uint8_t odd[700];
	for (int i = 0; i < 5; i++)
		send_to(other, port, payload[0], RA_VELO_PACKET_LEN);
	for (int i = 0; i < 3; i++)
		send_to(me, port, odd, sizeof odd);
	send_to(me, port, odd, RA_VELO_POSITION_LEN); /* a position packet's size: taken */
	send_to(me, port, payload[0], RA_VELO_PACKET_LEN);
	CHECK(drain(&s, 2, noop, NULL) == 2 && pkt.len == RA_VELO_PACKET_LEN, "the position and the data packet delivered");
	CHECK(s.stats.filtered == 5 && ra_tally_count(&s.stats.other_sources, 0x7F000003u) == 5,
	      "5 from 127.0.0.3 counted, by source (%llu)", (unsigned long long)s.stats.filtered);
	CHECK(s.stats.wrong_size == 3 && s.stats.packets == 2, "3 of the wrong size refused (%llu), 2 delivered",
	      (unsigned long long)s.stats.wrong_size);
	ra_lidar_refused_text(&s.stats, text, sizeof text);
	CHECK(!strcmp(text, "LiDAR datagrams refused: 5 from other sources (most from 127.0.0.3), 3 of the wrong size"),
	      "status: '%s'", text);
	CHECK(ra_lidar_watch_step(&w, &s.stats, "127.0.0.1", msg, sizeof msg) && strstr(msg, "from 127.0.0.3 refused") &&
	      strstr(msg, "daemon.lidar_source is 127.0.0.1"), "logged once: '%s'", msg);
	CHECK(ra_lidar_watch_step(&w, &s.stats, "127.0.0.1", msg, sizeof msg) && strstr(msg, "wrong size"),
	      "the size logged once: '%s'", msg);
	CHECK(!ra_lidar_watch_step(&w, &s.stats, "127.0.0.1", msg, sizeof msg), "then not again");
	close(me);
	close(other);
	s.ops->close(&s);
}

int main(void)
{
	static struct digest ref;
	load_capture(&ref);
	test_loopback(&ref);
	test_loss_and_filter();
	test_exclusive();
	test_refused();
	CHECK(send_failures == 0, "every sendto succeeded (%d failed)", send_failures);
	return t_finish();
}
