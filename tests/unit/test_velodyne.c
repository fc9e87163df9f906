/* SPDX-License-Identifier: Apache-2.0 */
/* The Velodyne decoder against VeloView's own expected outputs for the two
 * real captures (the .test files in tests/data/velodyne/veloview-golden/,
 * read at run time), then crafted bad packets (each counted under its reason), position
 * packets and the calibration XML reader. */
#include "harness.h"

#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"
#include "util/bytes.h"
#include "util/file.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DATA "tests/data/velodyne/"
#define MAX_EXPECT 32
#define MAX_FRAMES 128

/* One expectation of a .test file, the numbers kept as printed. */
struct expect_point {
	int frame;
	long index;
	char xyz[3][32];
	int intensity, dual;
	bool seen;
	float got[3];
	int got_intensity, got_dual;
};

struct golden {
	int frame_count;
	int n_counts;
	struct { int frame; long count; } counts[MAX_EXPECT];
	int n_points;
	struct expect_point pts[MAX_EXPECT];
};

/* VeloView's test script: "frame_count N", "frame F" selecting a frame,
 * "point_count C" and "point_values INDEX X Y Z INTENSITY DUAL". */
static int read_golden(const char *path, struct golden *g)
{
	FILE *f = fopen(path, "r");
	char line[256];
	int frame = -1;
	memset(g, 0, sizeof *g);
	g->frame_count = -1;
	if (!f)
		return -errno;
	while (fgets(line, sizeof line, f)) {
		char *save = NULL, *tok = strtok_r(line, " \t\r\n", &save);
		if (!tok)
			continue;
		if (!strcmp(tok, "frame_count")) {
			g->frame_count = atoi(strtok_r(NULL, " \t\r\n", &save));
		} else if (!strcmp(tok, "frame")) {
			frame = atoi(strtok_r(NULL, " \t\r\n", &save));
		} else if (!strcmp(tok, "point_count") && g->n_counts < MAX_EXPECT) {
			g->counts[g->n_counts].frame = frame;
			g->counts[g->n_counts++].count = atol(strtok_r(NULL, " \t\r\n", &save));
		} else if (!strcmp(tok, "point_values") && g->n_points < MAX_EXPECT) {
			struct expect_point *e = &g->pts[g->n_points++];
			char *t[6];
			for (int i = 0; i < 6; i++)
				t[i] = strtok_r(NULL, " \t\r\n", &save);
			if (!t[5]) {
				fclose(f);
				return -EINVAL;
			}
			e->frame = frame;
			e->index = atol(t[0]);
			for (int k = 0; k < 3; k++)
				snprintf(e->xyz[k], sizeof e->xyz[k], "%s", t[1 + k]);
			e->intensity = atoi(t[4]);
			e->dual = atoi(t[5]);
		}
	}
	fclose(f);
	return g->frame_count > 0 ? 0 : -EINVAL;
}

/* Does v show as the printed s? Half a unit of s's last printed decimal
 * (trailing zeros carry no precision: "77.564000" is 77.564). */
static bool as_printed(double v, const char *s, double *tol_out)
{
	const char *dot = strchr(s, '.');
	int decimals = 0;
	if (dot) {
		decimals = (int)strlen(dot + 1);
		while (decimals > 0 && dot[decimals] == '0')
			decimals--;
	}
	double tol = 0.5 * pow(10, -decimals) * (1 + 1e-9);
	*tol_out = tol;
	return fabs(v - atof(s)) <= tol;
}

struct run {
	int frames;
	long counts[MAX_FRAMES];
	long points, packets, position_packets;
	struct ra_velo_stats stats;
	struct ra_lidar_stats src;
	bool dual_seen;
	struct ra_velo_autodet autodet;
};

static struct ra_velo_point pts[RA_VELO_MAX_POINTS];

/* Decode a capture the way the daemon would: pcap replay, every 1206-byte
 * payload into the streaming decoder, revolutions from its marks. */
static int decode_capture(const char *pcap, enum ra_velo_model model, const struct ra_velo_calib *cal,
			  struct golden *g, struct run *r)
{
	static struct ra_velo_decoder d;
	static struct ra_lidar_packet p;
	struct ra_lidar_source s;
	struct ra_pcap_opts po = {.realtime = false};
	struct ra_velo_packet_info info;
	char err[256];
	int rc = ra_pcap_open(&s, pcap, &po, err, sizeof err);
	if (rc) {
		fprintf(stderr, "%s: %s\n", pcap, err);
		return rc;
	}
	memset(r, 0, sizeof *r);
	ra_velo_decoder_init(&d, model);
	if (cal && ra_velo_decoder_set_calib(&d, model, cal))
		return -EINVAL;
	long idx = 0;
	while ((rc = s.ops->read(&s, &p)) == 0) {
		if (p.len == RA_VELO_POSITION_LEN) {
			r->position_packets++;
			continue;
		}
		int n = ra_velo_decode(&d, p.data, p.len, pts, RA_VELO_MAX_POINTS, &info);
		if (n < 0)
			continue;
		r->packets++;
		r->dual_seen |= info.return_mode == RA_VELO_RET_DUAL;
		for (int b = 0; b < RA_VELO_BLOCKS; b++) {
			if (info.new_revolution >> b & 1) {
				r->frames++;
				idx = 0;
			}
			for (int k = info.block_start[b]; k < info.block_start[b + 1]; k++, idx++) {
				if (r->frames < MAX_FRAMES)
					r->counts[r->frames]++;
				r->points++;
				for (int e = 0; g && e < g->n_points; e++) {
					struct expect_point *x = &g->pts[e];
					if (x->frame == r->frames && x->index == idx) {
						x->seen = true;
						x->got[0] = pts[k].x;
						x->got[1] = pts[k].y;
						x->got[2] = pts[k].z;
						x->got_intensity = pts[k].intensity;
						x->got_dual = info.return_mode == RA_VELO_RET_DUAL;
					}
				}
			}
		}
	}
	r->frames++; /* the last, partial one */
	r->stats = d.stats;
	r->autodet = d.autodet;
	r->src = s.stats;
	s.ops->close(&s);
	return rc == -ENODATA ? 0 : rc;
}

/* Returns how many listed values differ (0: the capture reproduces VeloView). */
static int golden_case(const char *name, const char *pcap, const char *test, enum ra_velo_model model,
		       const struct ra_velo_calib *cal, long want_packets, bool verbose)
{
	struct golden g;
	struct run r;
	int bad = 0;
	CHECK(read_golden(test, &g) == 0, "%s: %s readable", name, test);
	CHECK(g.n_counts > 0 && g.n_points > 0, "%s: the golden file lists counts and points", name);
	CHECK(decode_capture(pcap, model, cal, &g, &r) == 0, "%s: decodes to the end", name);
	CHECK(r.packets == want_packets, "%s: %ld data packets decoded, want %ld", name, r.packets, want_packets);
	CHECK(r.stats.bad_length + r.stats.bad_flag + r.stats.bad_azimuth + r.stats.unknown_product +
			      r.stats.bad_return_mode == 0,
	      "%s: no packet rejected", name);
	CHECK(r.src.bad_records == 0 && r.src.malformed == 0 && r.src.truncated == 0,
	      "%s: the pcap reads cleanly", name);
	CHECK(r.src.lost == 0, "%s: no packet lost by the timestamps (%llu)", name, (unsigned long long)r.src.lost);
	CHECK((uint64_t)r.points == r.stats.points, "%s: every point delivered is counted", name);
	CHECK(r.stats.points + r.stats.no_returns == (uint64_t)r.packets * RA_VELO_MAX_POINTS,
	      "%s: points + empty returns = all returns", name);
	CHECK((int)r.stats.revolutions + 1 == r.frames, "%s: revolutions counted", name);

	if (r.frames != g.frame_count)
		bad++;
	if (verbose)
		CHECK(r.frames == g.frame_count, "%s: %d frames, VeloView %d", name, r.frames, g.frame_count);
	for (int i = 0; i < g.n_counts; i++) {
		int f = g.counts[i].frame;
		long got = f >= 0 && f < MAX_FRAMES ? r.counts[f] : -1;
		if (got != g.counts[i].count)
			bad++;
		if (verbose)
			CHECK(got == g.counts[i].count, "%s: frame %d: %ld points, VeloView %ld", name, f, got,
			      g.counts[i].count);
	}
	for (int i = 0; i < g.n_points; i++) {
		struct expect_point *e = &g.pts[i];
		if (verbose)
			CHECK(e->seen, "%s: frame %d point %ld exists", name, e->frame, e->index);
		for (int k = 0; k < 3; k++) {
			double tol = 0;
			bool ok = e->seen && as_printed(e->got[k], e->xyz[k], &tol);
			bad += !ok;
			if (verbose)
				CHECK(ok, "%s: frame %d point %ld %c = %.9g, VeloView %s (±%.2g)", name, e->frame,
				      e->index, "xyz"[k], e->got[k], e->xyz[k], tol);
		}
		bad += e->got_intensity != e->intensity || e->got_dual != e->dual;
		if (verbose) {
			CHECK(e->got_intensity == e->intensity, "%s: frame %d point %ld intensity %d, VeloView %d",
			      name, e->frame, e->index, e->got_intensity, e->intensity);
			CHECK(e->got_dual == e->dual, "%s: frame %d point %ld dual flag %d, VeloView %d", name,
			      e->frame, e->index, e->got_dual, e->dual);
		}
	}
	if (verbose)
		printf("%s: %d frames, %ld points, %ld packets; %d counts and %d points listed by VeloView, %d differ\n",
		       name, r.frames, r.points, r.packets, g.n_counts, g.n_points, bad);
	return bad;
}

/* A copy of a capture with every data packet's factory bytes (1204, 1205)
 * zeroed, as early firmware sends them. */
static int zero_factory_bytes(const char *in, const char *out)
{
	size_t n;
	char err[128];
	uint8_t *b = (uint8_t *)ra_read_file_alloc(in, 1u << 24, &n, err, sizeof err);
	if (!b)
		return -1;
	size_t off = 24, zeroed = 0;
	while (off + 16 <= n) {
		uint32_t incl = ra_get_le32(b + off + 8);
		if (incl == 42 + RA_VELO_PACKET_LEN && off + 16 + incl <= n) {
			b[off + 16 + 42 + 1204] = b[off + 16 + 42 + 1205] = 0;
			zeroed++;
		}
		off += 16 + incl;
	}
	FILE *f = fopen(out, "wb");
	int rc = f && fwrite(b, 1, n, f) == n ? (int)zeroed : -1;
	if (f)
		fclose(f);
	free(b);
	return rc;
}

/* "auto" must not decode a VLP-16 as an HDL-32E: the real capture's byte
 * says 0x21, its block azimuth step (0.8 deg) and packet period (1327 us)
 * say VLP-16, which wins; without the factory bytes the timing decides
 * alone and the capture reproduces VeloView exactly. */
static void test_auto_model(const char *vlp, const char *vlp_test)
{
	struct golden g;
	struct run r;
	CHECK(read_golden(vlp_test, &g) == 0 && decode_capture(vlp, RA_VELO_MODEL_AUTO, NULL, &g, &r) == 0,
	      "vlp-16 auto: decodes");
	CHECK(r.autodet.fixed == RA_VELO_VLP16 && r.stats.packets == 1901 && r.stats.model_pending == 1 &&
		      r.stats.product_mismatch == 1901 && r.stats.model_conflict == 0,
	      "vlp-16 auto: VLP-16 from the second packet on (%s; %llu packets, %llu pending)", r.autodet.note,
	      (unsigned long long)r.stats.packets, (unsigned long long)r.stats.model_pending);
	CHECK(strstr(r.autodet.note, "0x21") && strstr(r.autodet.note, "vlp16"), "the note says why: %s",
	      r.autodet.note);
	/* one packet of frame 0 waited for the evidence; the rest is VeloView's */
	CHECK(golden_case("vlp-16 auto", vlp, vlp_test, RA_VELO_MODEL_AUTO, NULL, 1901, false) == 1,
	      "vlp-16 auto: only frame 0's count differs");

	const char *z = T_TMP "vlp16-zeroed.pcap";
	CHECK(zero_factory_bytes(vlp, z) == 1902, "zeroed copy written");
	CHECK(golden_case("vlp-16 zeroed, auto", z, vlp_test, RA_VELO_MODEL_AUTO, NULL, 1902, true) == 0,
	      "vlp-16 with factory bytes 0 (early firmware), auto: VLP-16, reproduces VeloView");
	CHECK(decode_capture(z, RA_VELO_MODEL_AUTO, NULL, &g, &r) == 0 && r.autodet.fixed == RA_VELO_VLP16 &&
		      r.stats.model_pending == 0 && r.stats.product_mismatch == 0,
	      "zeroed: decided VLP-16 (%s)", r.autodet.note);
	remove(z);
}

static void test_golden(void)
{
	const char *hdl = DATA "monterey-first-100-packets.pcap", *vlp = DATA "vlp-16-test-90deg-1-50-frames.pcap";
	const char *hdl_test = DATA "veloview-golden/monterey.test", *vlp_test = DATA "veloview-golden/vlp-16.test";
	struct ra_velo_calib c;
	char err[256];

	CHECK(golden_case("monterey", hdl, hdl_test, RA_VELO_MODEL_AUTO, NULL, 2702, true) == 0,
	      "monterey (HDL-32E, model from the packets) reproduces VeloView");
	CHECK(golden_case("vlp-16", vlp, vlp_test, RA_VELO_VLP16, NULL, 1902, true) == 0,
	      "vlp-16 (model forced) reproduces VeloView");

	/* VeloView decoded with its XML files; they give the same result */
	CHECK(ra_velo_calib_read_xml(DATA "HDL-32.xml", &c, err, sizeof err) == 0, "HDL-32.xml: %s", err);
	CHECK(golden_case("monterey+xml", hdl, hdl_test, RA_VELO_HDL32E, &c, 2702, false) == 0,
	      "monterey with HDL-32.xml reproduces VeloView");
	CHECK(ra_velo_calib_read_xml(DATA "VLP-16.xml", &c, err, sizeof err) == 0, "VLP-16.xml: %s", err);
	CHECK(golden_case("vlp-16+xml", vlp, vlp_test, RA_VELO_VLP16, &c, 1902, false) == 0,
	      "vlp-16 with VLP-16.xml reproduces VeloView");

	/* the comparison can fail: the VLP-16 capture says 0x21 (HDL-32E), and
	 * decoded as that it does not reproduce VeloView */
	CHECK(golden_case("vlp-16 as an hdl32e", vlp, vlp_test, RA_VELO_HDL32E, NULL, 1902, false) > 0,
	      "the VLP-16 capture decoded as HDL-32E differs from VeloView");
	test_auto_model(vlp, vlp_test);
}

/* The first two data packets of the monterey capture, as templates. */
static uint8_t tmpl[RA_VELO_PACKET_LEN], tmpl2[RA_VELO_PACKET_LEN];

static void load_template(void)
{
	static struct ra_lidar_packet p;
	struct ra_lidar_source s;
	struct ra_pcap_opts po = {.dst_port = RA_VELO_DATA_PORT};
	char err[256];
	CHECK(ra_pcap_open(&s, DATA "monterey-first-100-packets.pcap", &po, err, sizeof err) == 0, "open: %s", err);
	CHECK(s.ops->read(&s, &p) == 0 && p.len == RA_VELO_PACKET_LEN, "a data packet");
	memcpy(tmpl, p.data, sizeof tmpl);
	CHECK(s.ops->read(&s, &p) == 0 && p.len == RA_VELO_PACKET_LEN, "a second data packet");
	memcpy(tmpl2, p.data, sizeof tmpl2);
	s.ops->close(&s);
}

static void test_bad_packets(void)
{
	static struct ra_velo_decoder d;
	static uint8_t b[RA_VELO_PACKET_LEN + 8];
	struct ra_velo_packet_info info;
	int rc;
	load_template();
	ra_velo_decoder_init(&d, RA_VELO_MODEL_AUTO);

	memcpy(b, tmpl, sizeof tmpl);
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN - 1, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EMSGSIZE && d.stats.bad_length == 1, "truncated: %d", rc);
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN + 1, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EMSGSIZE && d.stats.bad_length == 2, "one byte long: %d", rc);
	rc = ra_velo_decode(&d, b, 0, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EMSGSIZE && d.stats.bad_length == 3, "empty: %d", rc);

	b[700] = 0xff; /* block 7's flag: the HDL-64's lower block FF DD */
	b[701] = 0xdd;
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EBADMSG && d.stats.bad_flag == 1, "wrong flag: %d", rc);
	b[1102] = 0xa1; /* and block 11's azimuth 36001 (0x8CA1): still counted as the flag */
	b[1103] = 0x8c;
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EBADMSG && d.stats.bad_flag == 2 && d.stats.bad_azimuth == 0,
	      "two faults count once, under the first check");
	b[700] = 0xff;
	b[701] = 0xee;
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EBADMSG && d.stats.bad_azimuth == 1, "azimuth 36001: %d", rc);
	b[1102] = 0xa0; /* 36000: occurs in real data, it is 0° */
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc > 0 && info.azimuth[11] == 36000, "azimuth 36000 is accepted: %d", rc);
	bool ok = true;
	for (int k = info.block_start[11]; k < info.block_start[12]; k++)
		ok &= pts[k].azimuth >= 0 && pts[k].azimuth < 360;
	CHECK(ok, "and its points lie in [0°, 360°)");

	memcpy(b, tmpl, sizeof tmpl);
	b[1205] = 0x99;
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EPROTONOSUPPORT && d.stats.unknown_product == 1, "unknown product: %d", rc);
	b[1205] = RA_VELO_PRODUCT_HDL32E;
	b[1204] = 0x00;
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == -EPROTONOSUPPORT && d.stats.bad_return_mode == 1, "return mode 0: %d", rc);
	rc = ra_velo_decode(&d, tmpl, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS - 1, &info);
	CHECK(rc == -ENOBUFS, "a small point buffer is refused: %d", rc);

	CHECK(d.stats.packets == 1, "only the good packet was decoded (%llu)", (unsigned long long)d.stats.packets);
	CHECK(d.stats.bad_length == 3 && d.stats.bad_flag == 2 && d.stats.bad_azimuth == 1 &&
		      d.stats.unknown_product == 1 && d.stats.bad_return_mode == 1,
	      "every rejection counted under its reason");

	/* a rejected packet leaves the revolution state alone */
	ra_velo_decoder_init(&d, RA_VELO_MODEL_AUTO);
	CHECK(ra_velo_decode(&d, tmpl, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info) > 0, "template decodes");
	memcpy(b, tmpl, sizeof tmpl);
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		b[100 * i + 2] = 0; /* azimuth 0: a wrap, were it accepted */
		b[100 * i + 3] = 0;
	}
	b[1204] = 0x40;
	CHECK(ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info) < 0, "bad mode rejected");
	CHECK(ra_velo_decode(&d, tmpl2, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info) > 0 &&
		      info.new_revolution == 0 && d.stats.revolutions == 0,
	      "no revolution from the rejected packet");
	CHECK(ra_velo_decode(&d, tmpl, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info) > 0 &&
		      info.new_revolution == 1 && d.stats.revolutions == 1,
	      "going back to the first packet is one (the check can fail)");

	/* the product override: the same packet as a VLP-16 */
	memcpy(b, tmpl, sizeof tmpl);
	b[1205] = 0x99;
	ra_velo_decoder_init(&d, RA_VELO_VLP16);
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc > 0 && info.model == RA_VELO_VLP16 && d.stats.unknown_product == 0, "forced model ignores byte 1205");
	ok = true;
	for (int k = 0; k < rc; k++)
		ok &= pts[k].ring < 16;
	CHECK(ok, "VLP-16 rings are 0..15");

	/* no returns at all */
	memcpy(b, tmpl, sizeof tmpl);
	for (int i = 0; i < RA_VELO_BLOCKS; i++)
		memset(b + 100 * i + 4, 0, 96);
	ra_velo_decoder_init(&d, RA_VELO_MODEL_AUTO);
	rc = ra_velo_decode(&d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(rc == 0 && d.stats.no_returns == RA_VELO_MAX_POINTS && info.block_start[12] == 0,
	      "an empty packet gives no point: %d", rc);
}

static bool nmea_checksum_ok(const char *s)
{
	const char *star = strchr(s, '*');
	unsigned x = 0, want;
	if (s[0] != '$' || !star || sscanf(star + 1, "%2x", &want) != 1)
		return false;
	for (const char *p = s + 1; p < star; p++)
		x ^= (unsigned char)*p;
	return x == want;
}

static void test_position(void)
{
	static struct ra_lidar_packet p;
	struct ra_lidar_source s;
	struct ra_pcap_opts po = {.dst_port = RA_VELO_POSITION_PORT};
	struct ra_velo_position pos;
	char err[256];
	long n = 0, rmc = 0, sum_ok = 0, rising = 0;
	uint32_t last = 0;
	CHECK(ra_pcap_open(&s, DATA "monterey-first-100-packets.pcap", &po, err, sizeof err) == 0, "open: %s", err);
	while (s.ops->read(&s, &p) == 0) {
		if (ra_velo_parse_position(p.data, p.len, &pos))
			continue;
		n++;
		rmc += !strncmp(pos.nmea, "$GPRMC,", 7);
		sum_ok += nmea_checksum_ok(pos.nmea);
		rising += n == 1 || pos.timestamp_us > last;
		last = pos.timestamp_us;
	}
	CHECK(s.stats.filtered == 2702, "the data packets were filtered out by port (%llu)",
	      (unsigned long long)s.stats.filtered);
	s.ops->close(&s);
	CHECK(n == 299, "299 position packets (%ld)", n);
	CHECK(rmc == n && sum_ok == n, "each carries a $GPRMC sentence whose checksum holds (%ld, %ld)", rmc, sum_ok);
	CHECK(rising == n, "their timestamps rise");
	/* the VLP-16 has no GPS attached: empty sentences (and an IP length the
	 * replay must not trust, see pcap_replay.c) */
	po.dst_port = 0;
	CHECK(ra_pcap_open(&s, DATA "vlp-16-test-90deg-1-50-frames.pcap", &po, err, sizeof err) == 0, "open: %s", err);
	long vn = 0, empty = 0;
	while (s.ops->read(&s, &p) == 0)
		if (ra_velo_parse_position(p.data, p.len, &pos) == 0) {
			vn++;
			empty += pos.nmea[0] == 0;
		}
	CHECK(vn == 367 && empty == vn && s.stats.malformed == 0, "VLP-16: %ld position packets, %ld without NMEA", vn,
	      empty);
	s.ops->close(&s);
	uint8_t b[RA_VELO_POSITION_LEN] = {0};
	CHECK(ra_velo_parse_position(b, sizeof b - 1, &pos) == -EMSGSIZE, "511 bytes refused");
	CHECK(ra_velo_parse_position(b, sizeof b, &pos) == 0 && pos.nmea[0] == 0, "no GPS: empty sentence");
	memset(b + 206, 'A', sizeof b - 206);
	CHECK(ra_velo_parse_position(b, sizeof b, &pos) == 0 && strlen(pos.nmea) == sizeof pos.nmea - 1,
	      "an unterminated sentence is cut to the buffer");
}

static void test_calibration(void)
{
	struct ra_velo_calib c;
	char err[256];
	CHECK(ra_velo_calib_read_xml(DATA "HDL-32.xml", &c, err, sizeof err) == 0, "HDL-32.xml: %s", err);
	CHECK(c.n_lasers == 32 && fabs(c.dist_lsb_m - 0.002) < 1e-12, "32 lasers, 2 mm (%u, %g)", c.n_lasers,
	      c.dist_lsb_m);
	double worst = 0, other = 0;
	for (unsigned k = 0; k < 32; k++) {
		worst = fmax(worst, fabs(c.laser[k].vert_deg - ra_velo_elevation_deg(RA_VELO_HDL32E, k)));
		other = fmax(other, fabs(c.laser[k].rot_deg) + fabs(c.laser[k].dist_m) +
					    fabs(c.laser[k].vert_offset_m) + fabs(c.laser[k].horiz_offset_m));
	}
	CHECK(worst < 1e-6 && other == 0, "HDL-32.xml is the built-in table (%.3g) with no other correction", worst);
	CHECK(ra_velo_calib_read_xml(DATA "VLP-16.xml", &c, err, sizeof err) == 0, "VLP-16.xml: %s", err);
	worst = 0;
	for (unsigned k = 0; k < c.n_lasers; k++)
		worst = fmax(worst, fabs(c.laser[k].vert_deg - ra_velo_elevation_deg(RA_VELO_VLP16, k % 16)));
	CHECK(c.n_lasers == 32 && worst == 0, "VLP-16.xml: two copies of the 16-laser table (%u)", c.n_lasers);

	static const char *const bad[][2] = {
		{"<DB><distLSB_>0.2</distLSB_></DB>", "no <points_> element"},
		{"<points_><item><px><id_>0</id_><vertCorrection_>x1</vertCorrection_></px></item></points_>",
		 "<vertCorrection_>: not a number: 'x1'"},
		{"<points_><px><id_>0</id_></px></points_>", "<vertCorrection_> missing"},
		{"<points_><px><id_>0</id_><vertCorrection_>1</vertCorrection_></px>\n"
		 "<px><id_>0</id_><vertCorrection_>2</vertCorrection_></px></points_>", "laser 0 listed twice"},
		{"<points_><px><id_>1</id_><vertCorrection_>1</vertCorrection_></px></points_>", "laser 0 missing"},
		{"<points_><px><id_>0</id_><vertCorrection_>95</vertCorrection_></px></points_>", "out of range"},
		{"<points_><px><id_>0.5</id_><vertCorrection_>1</vertCorrection_></px></points_>", "not a laser number"},
		{"<points_><px><id_>0</id_><vertCorrection_>1</vertCorrection_></points_>", "<px> not closed"},
		{"<points_></points_>", "no laser entries"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		int rc = ra_velo_calib_parse_xml(bad[i][0], strlen(bad[i][0]), "t.xml", &c, err, sizeof err);
		CHECK(rc == -EINVAL && strstr(err, bad[i][1]) && !strncmp(err, "t.xml", 5),
		      "bad XML %zu: %d '%s' (want '%s')", i, rc, err, bad[i][1]);
	}
	const char *two = "<points_><px><id_>0</id_><vertCorrection_>1</vertCorrection_></px>\n"
			  "<px><id_>0</id_><vertCorrection_>2</vertCorrection_></px></points_>";
	ra_velo_calib_parse_xml(two, strlen(two), "t.xml", &c, err, sizeof err);
	CHECK(!strncmp(err, "t.xml:2:", 8), "the message names the line: '%s'", err);
	CHECK(ra_velo_calib_read_xml(DATA "nope.xml", &c, err, sizeof err) == -ENOENT &&
		      strstr(err, "cannot open"),
	      "missing file: '%s'", err);

	/* a calibration with offsets moves points as VeloView's model says */
	static struct ra_velo_decoder d;
	struct ra_velo_packet_info info;
	static struct ra_velo_point ref[RA_VELO_MAX_POINTS];
	ra_velo_calib_default(&c, RA_VELO_HDL32E);
	ra_velo_decoder_init(&d, RA_VELO_HDL32E);
	int n = ra_velo_decode(&d, tmpl, RA_VELO_PACKET_LEN, ref, RA_VELO_MAX_POINTS, &info);
	for (unsigned k = 0; k < 32; k++) {
		c.laser[k].rot_deg = 1.5;
		c.laser[k].dist_m = 0.25;
	}
	CHECK(ra_velo_decoder_set_calib(&d, RA_VELO_HDL32E, &c) == 0, "calibration accepted");
	ra_velo_decoder_reset(&d);
	CHECK(ra_velo_decode(&d, tmpl, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info) == n, "same count");
	double err_r = 0, err_a = 0;
	for (int k = 0; k < n; k++) {
		double a0 = atan2(ref[k].x, ref[k].y), a1 = atan2(pts[k].x, pts[k].y);
		double da = remainder(a0 - a1, 2 * M_PI) * 180 / M_PI;
		err_a = fmax(err_a, fabs(da - 1.5));
		err_r = fmax(err_r, fabs(pts[k].distance - ref[k].distance - 0.25));
	}
	CHECK(err_a < 1e-3 && err_r < 1e-5, "rotCorrection turns by 1.5° (%.2g), distCorrection adds 0.25 m (%.2g)",
	      err_a, err_r);
	c.n_lasers = 16;
	CHECK(ra_velo_decoder_set_calib(&d, RA_VELO_HDL32E, &c) == -EINVAL, "16 lasers do not calibrate an HDL-32E");
}

int main(void)
{
	test_golden();
	test_bad_packets();
	test_position();
	test_calibration();
	return t_finish();
}
