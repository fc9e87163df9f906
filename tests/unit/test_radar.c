/* SPDX-License-Identifier: Apache-2.0 */
/* Radar CAN: signals, every shipped layout encode→decode, the JSON layout
 * path, malformed frames, and the real ARS408 log decoding completely. */
#include "harness.h"

#include "radalign/can_drivers.h"
#include "radalign/candump.h"
#include "radalign/core.h"
#include "radalign/radar.h"
#include "util/file.h"
#include "util/rng.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define DEG (M_PI / 180.0)

static void frame_from_hex(const char *hex, struct ra_can_frame *f)
{
	memset(f, 0, sizeof *f);
	size_t n = strlen(hex) / 2;
	for (size_t i = 0; i < n; i++) {
		unsigned b;
		sscanf(hex + 2 * i, "%2x", &b);
		f->data[i] = (uint8_t)b;
	}
	f->len = (uint8_t)n;
}

static void test_signals(void)
{
	struct ra_can_signal s;
	struct ra_can_frame f;
	/* PROTOCOLS.md worked examples, checked there with cantools */
	frame_from_hex("004E81FC80200147", &f);
	CHECK(ra_can_signal_parse("15|13@0+ (0.2,-500)", &s) == 0, "parse");
	CHECK_NEAR(ra_can_signal_get(&s, f.data), 2.4, 1e-9, "DistLong");
	CHECK(ra_can_signal_parse("17|10@0+ (0.2,-102.3)", &s) == 0, "parse");
	CHECK_NEAR(ra_can_signal_get(&s, f.data), -0.7, 1e-9, "DistLat");
	CHECK(ra_can_signal_parse("63|8@0+ (0.5,-64)", &s) == 0, "parse");
	CHECK_NEAR(ra_can_signal_get(&s, f.data), -28.5, 1e-9, "RCS");
	CHECK(ra_can_signal_parse("50|3@0+", &s) == 0, "parse without scaling");
	CHECK_NEAR(ra_can_signal_get(&s, f.data), 1, 0, "DynProp");
	frame_from_hex("5024581110", &f);
	CHECK(ra_can_signal_parse("23|16@0+ (1,0)", &s) == 0, "parse");
	CHECK_NEAR(ra_can_signal_get(&s, f.data), 22545, 0, "MeasCounter");
	/* signed Motorola (ESR angle) and Intel */
	CHECK(ra_can_signal_parse("12|10@0- (0.1,0)", &s) == 0, "parse signed");
	uint8_t d[8] = {0};
	CHECK(ra_can_signal_set(&s, d, -12.3) == 0, "set");
	CHECK_NEAR(ra_can_signal_get(&s, d), -12.3, 1e-9, "signed round trip");
	CHECK(ra_can_signal_set(&s, d, 60.0) == -ERANGE, "out of range refused");
	CHECK_NEAR(ra_can_signal_get(&s, d), -12.3, 1e-9, "nothing written on -ERANGE");
	CHECK(ra_can_signal_parse("8|5@1+ (1,-10)", &s) == 0, "parse intel");
	memset(d, 0, sizeof d);
	CHECK(ra_can_signal_set(&s, d, 7) == 0 && d[1] == 17 && d[0] == 0, "intel placement %u", d[1]);
	/* every bit position of both orders round-trips and touches only its bits */
	struct ra_rng rng;
	ra_rng_seed(&rng, 1);
	for (int it = 0; it < 2000; it++) {
		struct ra_can_signal t = {.start = (uint16_t)ra_rng_below(&rng, 64), .len = (uint8_t)(1 + ra_rng_below(&rng, 16)),
					  .intel = ra_rng_below(&rng, 2), .factor = 1};
		if (ra_can_signal_last_byte(&t) >= 8 || (t.intel && t.start + t.len > 64))
			continue;
		uint8_t buf[8], before[8];
		for (int k = 0; k < 8; k++)
			buf[k] = before[k] = (uint8_t)ra_rng_next(&rng);
		uint64_t raw = ra_rng_next(&rng) & ((1ull << t.len) - 1);
		ra_can_signal_put_raw(&t, buf, raw);
		CHECK(ra_can_signal_raw(&t, buf) == raw, "raw round trip start %u len %u intel %d", t.start, t.len, t.intel);
		ra_can_signal_put_raw(&t, buf, ra_can_signal_raw(&t, before));
		CHECK(memcmp(buf, before, 8) == 0, "only the signal's bits change (start %u len %u)", t.start, t.len);
	}
	const char *bad[] = {"", "15|13", "15|13@2+", "15|0@0+", "15|13@0+ (0,1)", "15|13@0+ (a,b)", "15|13@0+ (1,0) x",
			     "600|8@1+"};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
		CHECK(ra_can_signal_parse(bad[i], &s) == -EINVAL, "'%s' refused", bad[i]);
}

/* A cycle of random detections, in range for the layout. */
static void random_cycle(const struct ra_radar_layout *l, struct ra_rng *rng, struct ra_radar_cycle *c, unsigned n)
{
	memset(c, 0, sizeof *c);
	c->t_ns = 1700000000123456000LL;
	c->counter = 3;
	c->n = n;
	bool fixed = l->count_mode == RA_COUNT_FIXED;
	unsigned slots = l->det.id_last - l->det.id_first + 1;
	for (unsigned i = 0; i < n; i++) {
		struct ra_detection *d = &c->det[i];
		d->key = fixed ? (unsigned)(i * (slots / n)) : i * 2 + 1;
		double r = 2 + 40 * ra_rng_uniform(rng), az = (ra_rng_uniform(rng) - 0.5) * 80 * DEG;
		if (l->cartesian) {
			d->v[RA_F_X] = r * cos(az);
			d->v[RA_F_Y] = r * sin(az);
			d->v[RA_F_VX] = -3 + 6 * ra_rng_uniform(rng);
			d->v[RA_F_VY] = -2 + 4 * ra_rng_uniform(rng);
			d->has = (1u << RA_F_X) | (1u << RA_F_Y) | (1u << RA_F_VX) | (1u << RA_F_VY);
		} else {
			d->v[RA_F_RANGE] = r;
			d->v[RA_F_AZIMUTH] = az;
			d->v[RA_F_RANGE_RATE] = -5 + 10 * ra_rng_uniform(rng);
			d->has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RANGE_RATE);
		}
		d->v[RA_F_RCS] = 5 + 14 * ra_rng_uniform(rng);
		d->has |= 1u << RA_F_RCS;
		if (l->keep_field >= 0) {
			d->v[l->keep_field] = 1;
			d->has |= 1u << l->keep_field;
		}
	}
}

static double resolution(const struct ra_radar_layout *l, int f)
{
	const struct ra_can_signal *s = &l->det.field[f];
	if (!s->len)
		for (unsigned a = 0; a < l->n_aux; a++)
			if (l->aux[a].field[f].len)
				s = &l->aux[a].field[f];
	double r = fabs(s->factor);
	return f == RA_F_AZIMUTH ? r * fabs(l->azimuth_scale) : r;
}

static void test_layout_round_trip(const char *name)
{
	const struct ra_radar_layout *l = ra_radar_layout_builtin(name);
	CHECK(l != NULL, "%s shipped", name);
	if (!l)
		return;
	for (unsigned sensor = 0; sensor < (l->id_stride_per_sensor ? 3u : 1u); sensor++) {
		static struct ra_radar_codec codec;
		static struct ra_radar_decoder dec;
		static struct ra_radar_cycle in, out;
		static struct ra_can_frame frames[1024];
		char err[256];
		struct ra_rng rng;
		ra_rng_seed(&rng, 42 + sensor);
		CHECK(ra_radar_codec_init(&codec, l, sensor, err, sizeof err) == 0, "%s: %s", name, err);
		CHECK(ra_radar_decoder_init(&dec, l, sensor, err, sizeof err) == 0, "%s: %s", name, err);
		int got = 0;
		for (int cyc = 0; cyc < 3; cyc++) {
			random_cycle(l, &rng, &in, 20 + cyc);
			in.counter = 100 + cyc;
			int nf = ra_radar_encode(&codec, &in, frames, 1024);
			CHECK(nf > 0, "%s: encode %d", name, nf);
			for (int i = 0; i < nf; i++) {
				int rc = ra_radar_decode(&dec, &frames[i], &out);
				CHECK(rc >= 0, "%s: frame %d id %#x rejected: %s", name, i, frames[i].id,
				      ra_radar_reject_name(dec.last_reject));
				got += rc == 1;
			}
			if (cyc == 2)
				got += ra_radar_flush(&dec, &out);
		}
		CHECK(got == 3, "%s sensor %u: %d cycles", name, sensor, got);
		uint32_t wrapped = l->counter.len ? in.counter % (1u << l->counter.len) : 2; /* or counted locally */
		CHECK(out.complete && out.n == in.n && out.counter == wrapped, "%s: n %u of %u, counter %u", name,
		      out.n, in.n, out.counter);
		CHECK(out.t_ns == in.t_ns, "time of the header");
		for (unsigned i = 0; i < out.n && i < in.n; i++) {
			struct ra_detection e = in.det[i];
			ra_detection_derive(&e);
			const struct ra_detection *d = &out.det[i];
			CHECK(d->key == e.key, "%s: key %u vs %u", name, d->key, e.key);
			const int fields[] = {l->cartesian ? RA_F_X : RA_F_RANGE, l->cartesian ? RA_F_Y : RA_F_AZIMUTH, RA_F_RCS};
			for (int k = 0; k < 3; k++) {
				int f = fields[k];
				if (!(d->has & (1u << f)))
					continue;
				CHECK(fabs(d->v[f] - e.v[f]) <= 0.5 * resolution(l, f) + 1e-9, "%s: %s %g vs %g (resolution %g)", name,
				      ra_det_field_name(f), d->v[f], e.v[f], resolution(l, f));
			}
			CHECK(d->has & (1u << RA_F_RCS), "%s: RCS present", name);
			CHECK((d->has & (1u << RA_F_RANGE)) && (d->has & (1u << RA_F_AZIMUTH)), "%s: polar derived", name);
		}
		/* the sensor-id offset moves every ID */
		if (sensor)
			CHECK(frames[0].id == l->header_id + sensor * l->id_stride_per_sensor, "%s: header id %#x", name, frames[0].id);
	}
}

static void test_bad_frames(void)
{
	static struct ra_radar_decoder dec;
	static struct ra_radar_cycle out;
	struct ra_can_frame f;
	char err[128];
	CHECK(ra_radar_decoder_init(&dec, ra_radar_layout_builtin("srr208"), 0, err, sizeof err) == 0, "init");
	/* a cluster before any header */
	frame_from_hex("0180140A00000000", &f);
	f.id = 0x70C;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_NO_HEADER, "no header");
	/* header announcing 2 clusters */
	frame_from_hex("0201", &f);
	f.id = 0x70B;
	CHECK(ra_radar_decode(&dec, &f, &out) == 0, "header");
	frame_from_hex("01801400", &f);
	f.id = 0x70C;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_SHORT, "short");
	frame_from_hex("0180140A00000000", &f);
	f.id = 0x70C;
	CHECK(ra_radar_decode(&dec, &f, &out) == 0, "cluster 1");
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_DUPLICATE, "duplicate");
	f.id = 0x123;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_UNKNOWN_ID, "unknown");
	f.id = 0x70C | RA_CAN_RTR;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_FRAME_TYPE, "rtr");
	f.id = 0x70C | RA_CAN_EFF;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_FRAME_TYPE, "extended");
	/* an FD frame on a layout ID and an error frame: each counted as itself */
	f.id = 0x70C;
	f.fd = 1;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_FD, "fd");
	f.fd = 0;
	f.id = 0x70C | RA_CAN_ERR;
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_ERROR_FRAME, "error frame");
	frame_from_hex("0280140A00000000", &f);
	f.id = 0x70C;
	CHECK(ra_radar_decode(&dec, &f, &out) == 1 && out.complete && out.n == 2, "second cluster completes");
	CHECK(ra_radar_decode(&dec, &f, &out) == -EBADMSG && dec.last_reject == RA_REJ_NO_HEADER, "after the list");
	/* a header that cuts a list short: the old cycle comes out incomplete */
	frame_from_hex("0302", &f);
	f.id = 0x70B;
	CHECK(ra_radar_decode(&dec, &f, &out) == 0, "header 3");
	frame_from_hex("0180140A00000000", &f);
	f.id = 0x70C;
	ra_radar_decode(&dec, &f, &out);
	frame_from_hex("0003", &f);
	f.id = 0x70B;
	CHECK(ra_radar_decode(&dec, &f, &out) == 1 && !out.complete && out.received == 1 && out.expected == 3,
	      "incomplete cycle delivered");
	CHECK(dec.stats.incomplete_cycles == 1 && dec.stats.rejected[RA_REJ_DUPLICATE] == 1, "counted");
	/* SRR208 cluster values: RCS 0x80·0.5−50 = 14, range 0x14·0.2 = 4, azimuth 0x0A·2−90 = −70 */
	CHECK_NEAR(out.det[0].v[RA_F_RCS], 14.0, 1e-12, "rcs");
	CHECK_NEAR(out.det[0].v[RA_F_RANGE], 4.0, 1e-12, "range");
	CHECK_NEAR(out.det[0].v[RA_F_AZIMUTH] / DEG, -70.0, 1e-9, "azimuth");
}

/* the shipped srr208 written as a layout file (the README's example) */
#define SRR208_JSON "tests/data/layouts/srr208.json"

static void test_json_layout(void)
{
	static struct ra_radar_layout jl;
	static struct ra_radar_decoder a, b;
	static struct ra_radar_codec codec;
	static struct ra_radar_cycle in, oa, ob;
	static struct ra_can_frame frames[300];
	char err[256];
	char *srr208_json = ra_read_file_alloc(SRR208_JSON, 65535, NULL, err, sizeof err);
	CHECK(srr208_json != NULL, "%s", err);
	int rc = srr208_json ? ra_radar_layout_from_json(srr208_json, &jl, err, sizeof err) : -1;
	free(srr208_json);
	CHECK(rc == 0, "srr208 as JSON: %s", err);
	CHECK(ra_radar_decoder_init(&a, &jl, 1, err, sizeof err) == 0, "%s", err);
	CHECK(ra_radar_decoder_init(&b, ra_radar_layout_builtin("srr208"), 1, err, sizeof err) == 0, "%s", err);
	CHECK(ra_radar_codec_init(&codec, ra_radar_layout_builtin("srr208"), 1, err, sizeof err) == 0, "%s", err);
	struct ra_rng rng;
	ra_rng_seed(&rng, 5);
	random_cycle(&b.codec.lay, &rng, &in, 30);
	int nf = ra_radar_encode(&codec, &in, frames, 300);
	int ca = 0, cb = 0;
	for (int i = 0; i < nf; i++) {
		ca += ra_radar_decode(&a, &frames[i], &oa) == 1;
		cb += ra_radar_decode(&b, &frames[i], &ob) == 1;
	}
	CHECK(ca == 1 && cb == 1 && oa.n == ob.n && oa.n == 30, "both decode: %d %d", ca, cb);
	CHECK(memcmp(oa.det, ob.det, sizeof oa.det[0] * oa.n) == 0, "JSON layout decodes exactly like the shipped one");

	struct {
		const char *json, *want;
	} bad[] = {
		{"[", "not valid JSON"},
		{"{\"name\": \"x\", \"colour\": 1}", "colour: unknown key"},
		{"{\"name\": \"x\", \"header\": {\"id\": \"0x70B\", \"count\": \"0|8@1+\"}, \"detection\": {\"id\": \"0x70C\","
		 " \"key\": \"0|8@1+\", \"fields\": {\"range\": \"16|8@3+\", \"azimuth\": \"24|7@1+\"}}}",
		 "detection.fields.range: bad signal '16|8@3+'"},
		{"{\"name\": \"x\", \"header\": {\"id\": \"0x70B\", \"count\": \"0|8@1+\"}, \"detection\": {\"id\": \"0x70C\","
		 " \"key\": \"0|8@1+\", \"fields\": {\"range\": \"16|8@1+\", \"azimuth\": \"24|7@1+\", \"speed\": \"0|1@1+\"}}}",
		 "detection.fields.speed: unknown field"},
		{"{\"name\": \"x\", \"header\": {\"id\": \"0x900\"}}", "header.id: 2304 is not an 11-bit CAN ID"},
		{"{\"name\": \"x\", \"header\": {\"id\": \"0x70B\", \"count\": \"0|8@1+\"}, \"detection\": {\"id\": \"0x70C\","
		 " \"key\": \"0|8@1+\", \"fields\": {\"range\": \"16|8@1+\"}}}",
		 "detections need range and azimuth"},
		{"{\"name\": \"x\", \"coordinates\": \"spherical\"}", "coordinates: expected 'polar' or 'cartesian'"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		err[0] = 0;
		CHECK(ra_radar_layout_from_json(bad[i].json, &jl, err, sizeof err) == -EINVAL, "case %zu refused", i);
		CHECK(strstr(err, bad[i].want) != NULL, "case %zu: '%s' lacks '%s'", i, err, bad[i].want);
	}
}

static void test_candump_lines(void)
{
	struct ra_can_frame f;
	char ifc[16];
	enum ra_candump_error why;
	const char *l1 = "(1782308579.163860) can1 60A#03FBF710";
	CHECK(ra_candump_parse_line(l1, strlen(l1), &f, ifc, sizeof ifc, &why) == 0, "parse");
	CHECK(f.id == 0x60A && f.len == 4 && f.data[1] == 0xFB && !strcmp(ifc, "can1"), "fields");
	CHECK(f.t_ns == 1782308579163860000LL, "time %lld", (long long)f.t_ns);
	char buf[256];
	ra_candump_format(&f, "can1", buf, sizeof buf);
	CHECK(!strcmp(buf, l1), "format mirrors parse: %s", buf);
	const char *ext = "(1.000001) vcan0 18FF0001#0102";
	CHECK(ra_candump_parse_line(ext, strlen(ext), &f, NULL, 0, &why) == 0 && f.id == (0x18FF0001u | RA_CAN_EFF), "extended");
	const char *rtr = "(1.000001) vcan0 123#R";
	CHECK(ra_candump_parse_line(rtr, strlen(rtr), &f, NULL, 0, &why) == 0 && (f.id & RA_CAN_RTR), "rtr");
	const char *fd = "(1.000001) vcan0 123##1" "00112233445566778899AABB";
	CHECK(ra_candump_parse_line(fd, strlen(fd), &f, NULL, 0, &why) == 0 && f.fd && f.len == 12, "fd");
	CHECK(f.fd_flags == RA_CANFD_BRS, "fd flags %u", f.fd_flags);
	/* candump -l -x: "(%010lu.%06lu) %*s %s%s", the last " R" or " T";
	 * interfaces right-aligned to the longest name */
	const char *x_tx = "(0000000001.000001)  vcan0 70C#0011223344556677 T";
	CHECK(ra_candump_parse_line(x_tx, strlen(x_tx), &f, ifc, sizeof ifc, &why) == 0 && f.dir == RA_CAN_DIR_TX &&
		      f.len == 8 && f.data[7] == 0x77 && !strcmp(ifc, "vcan0"),
	      "-x tx: %s", ra_candump_error_name(why));
	ra_candump_format(&f, "vcan0", buf, sizeof buf);
	CHECK(!strcmp(buf, "(1.000001) vcan0 70C#0011223344556677 T"), "format keeps the direction: %s", buf);
	const char *x_rtr = "(0000000001.000001) vcan10 123#R R";
	CHECK(ra_candump_parse_line(x_rtr, strlen(x_rtr), &f, NULL, 0, &why) == 0 && (f.id & RA_CAN_RTR) &&
		      f.dir == RA_CAN_DIR_RX,
	      "-x rtr");
	const char *x_fd = "(0000000001.000001) vcan0 123##3AABB R";
	CHECK(ra_candump_parse_line(x_fd, strlen(x_fd), &f, NULL, 0, &why) == 0 && f.fd && f.len == 2 &&
		      f.fd_flags == (RA_CANFD_BRS | RA_CANFD_ESI),
	      "-x fd");
	const char *err = "(0000000001.000001) vcan0 20000080#0000000000000000 R";
	CHECK(ra_candump_parse_line(err, strlen(err), &f, NULL, 0, &why) == 0 && (f.id & RA_CAN_ERR) &&
		      (f.id & RA_CAN_ID_MASK) == 0x80,
	      "error frame");
	const char *len8 = "(001.000001) vcan0 123#11.22.33.44.55.66.77.88_C";
	CHECK(ra_candump_parse_line(len8, strlen(len8), &f, NULL, 0, &why) == 0 && f.len == 8 && f.data[7] == 0x88,
	      "-tz time, dots and a raw DLC: %s", ra_candump_error_name(why));
	uint64_t drops = 0;
	const char *dc = "DROPCOUNT: dropped 12 CAN frames on 'can0' socket (total drops 12)";
	CHECK(ra_candump_parse_dropcount(dc, strlen(dc), &drops) == 0 && drops == 12, "dropcount");
	struct {
		const char *line;
		enum ra_candump_error why;
	} bad[] = {{"(1.000000) can0 123#00 X", RA_CANDUMP_BAD_DIRECTION},
		   {"(1.000000) can0 123#00 R R", RA_CANDUMP_BAD_DIRECTION},
		   {"(1.000000) can0 123#11:22:33334444#00", RA_CANDUMP_CAN_XL},
		   {"(1.000000) can0 123#0011223344556677_7", RA_CANDUMP_BAD_DATA},
		   {"(1.000000) can0 123#R9", RA_CANDUMP_BAD_DATA},
		   {"1.0 can0 123#00", RA_CANDUMP_NO_TIMESTAMP}, {"(1.00) can0 123#00", RA_CANDUMP_NO_TIMESTAMP},
		   {"(1.000000)can0 123#00", RA_CANDUMP_NO_IFACE},  {"(1.000000) can0 12G#00", RA_CANDUMP_BAD_ID},
		   {"(1.000000) can0 1234#00", RA_CANDUMP_BAD_ID},  {"(1.000000) can0 800#00", RA_CANDUMP_BAD_ID},
		   {"(1.000000) can0 123#0", RA_CANDUMP_BAD_DATA},  {"(1.000000) can0 123#000102030405060708", RA_CANDUMP_BAD_DATA},
		   {"(1.000000) can0 123#ZZ", RA_CANDUMP_BAD_DATA}};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
		CHECK(ra_candump_parse_line(bad[i].line, strlen(bad[i].line), &f, NULL, 0, &why) == -EINVAL && why == bad[i].why,
		      "'%s': %s", bad[i].line, ra_candump_error_name(why));
}

/* The real ARS408 log decodes completely: every cycle's object count equals
 * its list header and no frame is left unexplained. */
static void test_real_log(void)
{
	static struct ra_radar_decoder dec;
	static struct ra_radar_cycle out;
	struct ra_can_source src;
	struct ra_candump_opts o = {0};
	char err[128];
	CHECK(ra_candump_open(&src, "tests/data/can/ars408_candump-2026-06-24_154259.log", &o) == 0, "open log");
	CHECK(ra_radar_decoder_init(&dec, ra_radar_layout_builtin("ars408-objects"), 0, err, sizeof err) == 0, "%s", err);
	struct ra_can_frame f;
	unsigned cycles = 0, mismatched = 0, objects = 0;
	while (src.ops->read(&src, &f) == 0) {
		int rc = ra_radar_decode(&dec, &f, &out);
		if (rc == 1) {
			cycles++;
			objects += out.n;
			/* the header's count, the general messages and both auxiliary kinds agree */
			mismatched += !(out.complete && out.n == out.expected && out.aux[0] == out.n && out.aux[1] == out.n);
		}
	}
	if (ra_radar_flush(&dec, &out) == 1) {
		cycles++;
		objects += out.n;
		mismatched += !(out.complete && out.aux[0] == out.n && out.aux[1] == out.n);
	}
	src.ops->close(&src);
	uint64_t rejected = 0;
	for (int r = 0; r < RA_NREJECT; r++)
		rejected += dec.stats.rejected[r];
	printf("ARS408 log: %llu frames, %u cycles, %u objects, %llu other, %llu rejected\n",
	       (unsigned long long)dec.stats.frames, cycles, objects, (unsigned long long)dec.stats.other,
	       (unsigned long long)rejected);
	CHECK(dec.stats.frames == 9579, "frames %llu", (unsigned long long)dec.stats.frames);
	CHECK(cycles == 515 && mismatched == 0, "cycles %u, mismatched %u", cycles, mismatched);
	CHECK(objects == 2996, "objects %u", objects);
	CHECK(rejected == 0, "no frame unexplained (%llu rejected)", (unsigned long long)rejected);
	CHECK(dec.stats.headers + dec.stats.detections + dec.stats.aux + dec.stats.other == dec.stats.frames, "all accounted");
	/* first object of the log: 60B#384F04028020019C → ID 56, 5.6 m / +0.6 m, 14 dBm² */
}

static void test_replay_pacing(void)
{
	/* real-time replay holds frames until their time; fast replay does not */
	FILE *f = fopen(T_TMP "pace.log", "w");
	CHECK(f != NULL, "tmp");
	if (!f)
		return;
	fprintf(f, "(100.000000) can0 123#01\n(100.050000) can0 123#02\ngarbage line\n(100.100000) can0 123#03\n");
	fclose(f);
	struct ra_can_source s;
	struct ra_candump_opts o = {.realtime = true};
	struct ra_can_frame fr;
	CHECK(ra_candump_open(&s, T_TMP "pace.log", &o) == 0, "open");
	CHECK(s.ops->read(&s, &fr) == 0 && fr.data[0] == 1, "first frame at once");
	CHECK(s.ops->read(&s, &fr) == -EAGAIN, "second frame not due yet");
	int64_t due = s.ops->next_due_ns(&s);
	CHECK(due > 0, "due time known");
	struct timespec ts = {due / 1000000000, due % 1000000000};
	clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
	CHECK(s.ops->read(&s, &fr) == 0 && fr.data[0] == 2 && fr.t_ns == 100050000000LL, "second frame, recorded time");
	s.ops->close(&s);
	o.realtime = false;
	CHECK(ra_candump_open(&s, T_TMP "pace.log", &o) == 0, "open");
	int n = 0;
	while (s.ops->read(&s, &fr) == 0)
		n++;
	CHECK(n == 3 && s.stats.bad_lines == 1, "fast: %d frames, %llu bad lines", n, (unsigned long long)s.stats.bad_lines);
	s.ops->close(&s);
	remove(T_TMP "pace.log");
}

/* The table of shipped layouts is the one source of their names: each name
 * resolves to itself, the list that messages and help texts print is the
 * table's, and ra_layout_load knows each name and lists them all when it
 * refuses one (its round trip is test_layout_round_trip). */
static void test_builtin_table(void)
{
	char list[512], want[512] = "", err[512];
	unsigned n = 0;
	for (const char *name; (name = ra_radar_layout_builtin_name(n)); n++) {
		const struct ra_radar_layout *l = ra_radar_layout_builtin(name);
		CHECK(l && !strcmp(l->name, name), "'%s' resolves to itself", name);
		struct ra_radar_layout copy;
		CHECK(ra_layout_load(name, &copy, err, sizeof err) == 0 && l && !memcmp(&copy, l, sizeof copy),
		      "ra_layout_load('%s') is the shipped layout: %s", name, err);
		for (unsigned k = 0; k < n; k++)
			CHECK(strcmp(ra_radar_layout_builtin_name(k), name), "'%s' listed twice", name);
		snprintf(want + strlen(want), sizeof want - strlen(want), "%s%s", n ? ", " : "", name);
	}
	CHECK(n >= 5, "%u shipped layouts", n);
	size_t need = ra_radar_layout_builtin_list(list, sizeof list);
	CHECK(need == strlen(want) && !strcmp(list, want), "list '%s' is the table's '%s'", list, want);
	char small[8];
	CHECK(ra_radar_layout_builtin_list(small, sizeof small) == need && strlen(small) == sizeof small - 1 &&
		      !strncmp(small, want, sizeof small - 1), "a short buffer: cut, the whole length returned");
	CHECK(ra_layout_load("no-such-layout.json", &(struct ra_radar_layout){0}, err, sizeof err) == -ENOENT,
	      "unknown and unreadable refused");
	CHECK(strstr(err, want) != NULL, "the refusal lists the table: %s", err);
}

int main(void)
{
	test_signals();
	test_builtin_table();
	for (unsigned i = 0; ra_radar_layout_builtin_name(i); i++)
		test_layout_round_trip(ra_radar_layout_builtin_name(i));
	test_bad_frames();
	test_json_layout();
	test_candump_lines();
	test_real_log();
	test_replay_pacing();
	return t_finish();
}
