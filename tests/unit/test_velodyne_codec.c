/* SPDX-License-Identifier: Apache-2.0 */
/* The packet encoder against the decoder: random blocks written as packets
 * decode back to their distances, intensities, rings and times; each point's
 * direction is recomputed here from the model's geometry (atan2/asin of the
 * decoded xyz against the firing-time azimuth), so the two sides share no
 * code. Also revolution marks, dual-return pairs and the loss estimator. */
#include "harness.h"

#include "util/rng.h"
#include "radalign/velodyne.h"

#include <errno.h>
#include <string.h>

#define DEG (M_PI / 180.0)

static struct ra_velo_point pts[RA_VELO_MAX_POINTS];
static uint8_t buf[RA_VELO_PACKET_LEN];

/* Random returns (a quarter empty) at azimuths start + i·step (per firing). */
static void random_raw(struct ra_rng *g, struct ra_velo_raw *r, unsigned start, unsigned step, bool dual,
		       uint8_t product)
{
	memset(r, 0, sizeof *r);
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		unsigned firing = dual ? (unsigned)i / 2 : (unsigned)i;
		r->block[i].azimuth = (uint16_t)((start + firing * step) % RA_VELO_AZIMUTH_UNITS);
		for (int k = 0; k < RA_VELO_CHANNELS; k++) {
			r->block[i].distance[k] = ra_rng_below(g, 4) ? (uint16_t)(1 + ra_rng_below(g, 60000)) : 0;
			r->block[i].intensity[k] = (uint8_t)ra_rng_below(g, 256);
		}
	}
	r->timestamp_us = (uint32_t)ra_rng_below(g, RA_VELO_US_PER_HOUR);
	r->return_mode = dual ? RA_VELO_RET_DUAL : RA_VELO_RET_STRONGEST;
	r->product = product;
}

/* The firing-time azimuth of (block, channel), in 0.01°, computed the
 * straightforward way: a fraction of the step to the next firing. */
static double expected_azimuth(enum ra_velo_model m, bool dual, unsigned block, unsigned channel,
			       unsigned az, unsigned step)
{
	if (m == RA_VELO_HDL32E) /* 1.152/46.08 = 1/40; rint: ties to even, as the decoder promises */
		return az + rint(step * channel / 40.0);
	(void)dual;
	(void)block;
	return az + step * (((channel / 16) * 55.296 + (channel % 16) * 2.304) / 110.592);
}

/* step: the block azimuth step in 0.01° (3 more at random), 0 for the
 * model's usual (0.20° HDL-32E, 0.80° VLP-16) */
static void round_trip(enum ra_velo_model m, bool dual, uint64_t seed, unsigned step_units)
{
	static struct ra_velo_decoder d;
	struct ra_velo_raw r, back;
	struct ra_velo_packet_info info;
	struct ra_rng g;
	const char *name = ra_velo_model_name(m);
	uint8_t product = m == RA_VELO_HDL32E ? RA_VELO_PRODUCT_HDL32E : RA_VELO_PRODUCT_VLP16;
	unsigned step = step_units ? step_units : m == RA_VELO_HDL32E ? 20 : 80;
	long mismatched = 0, points = 0, checked = 0;
	double worst_dir = 0, worst_el = 0, worst_t = 0;

	ra_rng_seed(&g, seed);
	/* a step the auto model takes for the other model's: the model forced */
	ra_velo_decoder_init(&d, step_units ? m : RA_VELO_MODEL_AUTO);
	for (int rep = 0; rep < 50; rep++) {
		unsigned start = (unsigned)ra_rng_below(&g, RA_VELO_AZIMUTH_UNITS);
		unsigned st = step + (unsigned)ra_rng_below(&g, 3); /* 0.20-0.22° or 0.80-0.82° */
		random_raw(&g, &r, start, st, dual, product);
		CHECK(ra_velo_encode(&r, buf, sizeof buf) == RA_VELO_PACKET_LEN, "%s: encodes", name);
		CHECK(ra_velo_parse_raw(buf, sizeof buf, &back) == 0 && !memcmp(&r, &back, sizeof r),
		      "%s: parse(encode(r)) == r", name);
		ra_velo_decoder_reset(&d);
		int n = ra_velo_decode(&d, buf, sizeof buf, pts, RA_VELO_MAX_POINTS, &info);
		int want = 0;
		for (int i = 0; i < RA_VELO_BLOCKS; i++)
			for (int k = 0; k < RA_VELO_CHANNELS; k++)
				want += r.block[i].distance[k] != 0;
		CHECK(n == want, "%s: %d points for %d returns", name, n, want);
		CHECK(info.model == m && info.timestamp_us == r.timestamp_us && info.return_mode == r.return_mode,
		      "%s: packet fields", name);
		int at = 0;
		for (int i = 0; i < RA_VELO_BLOCKS && at <= n; i++) {
			if (info.block_start[i] != at)
				mismatched++;
			for (int k = 0; k < RA_VELO_CHANNELS; k++) {
				if (!r.block[i].distance[k])
					continue;
				const struct ra_velo_point *p = &pts[at++];
				points++;
				unsigned ring = ra_velo_ring(m, (unsigned)k);
				uint8_t ret = dual ? (i % 2 ? RA_VELO_RET_STRONGEST : RA_VELO_RET_LAST) : r.return_mode;
				if (p->ring != ring || p->block != i || p->intensity != r.block[i].intensity[k] ||
				    p->ret != ret || fabs(p->distance - r.block[i].distance[k] * 0.002) > 1e-5)
					mismatched++;
				/* direction from xyz: azimuth clockwise from +y, elevation */
				double rr = sqrt((double)p->x * p->x + (double)p->y * p->y + (double)p->z * p->z);
				double az = atan2(p->x, p->y) / DEG, el = asin(p->z / rr) / DEG;
				double want_az = expected_azimuth(m, dual, (unsigned)i, (unsigned)k, r.block[i].azimuth,
								  st) / 100;
				worst_dir = fmax(worst_dir, fabs(remainder(az - want_az, 360)) * rr * DEG);
				worst_el = fmax(worst_el, fabs(el - ra_velo_elevation_deg(m, ring)));
				if (fabs(remainder(p->azimuth - want_az, 360)) > 1e-4)
					mismatched++;
				/* firing time: block (or pair) then channel */
				unsigned firing = dual ? (unsigned)i / 2 : (unsigned)i;
				double t = m == RA_VELO_HDL32E ? firing * 46.08 + k * 1.152
							       : firing * 110.592 + (k / 16) * 55.296 + (k % 16) * 2.304;
				worst_t = fmax(worst_t, fabs(p->time_us - r.timestamp_us - t));
				checked++;
			}
		}
		CHECK(at == n && info.block_start[RA_VELO_BLOCKS] == n, "%s: block_start ends at n", name);
	}
	CHECK(mismatched == 0, "%s%s: %ld of %ld points differ in ring, block, intensity, distance or azimuth", name,
	      dual ? " dual" : "", mismatched, points);
	CHECK(worst_dir < 2e-5, "%s%s: direction within 20 µm at range (%.3g m)", name, dual ? " dual" : "",
	      worst_dir);
	CHECK(worst_el < 1e-4, "%s%s: elevation is the laser's (%.3g°)", name, dual ? " dual" : "", worst_el);
	CHECK(worst_t < 1e-6, "%s%s: point times (%.3g µs)", name, dual ? " dual" : "", worst_t);
	CHECK(checked > 1000, "%s: enough points checked (%ld)", name, checked);
}

static void test_encoder_edges(void)
{
	struct ra_velo_raw r;
	memset(&r, 0, sizeof r);
	CHECK(ra_velo_encode(&r, buf, sizeof buf - 1) == -ENOBUFS, "short buffer");
	r.block[3].azimuth = 36001;
	CHECK(ra_velo_encode(&r, buf, sizeof buf) == -EINVAL, "azimuth above 36000 refused");
	r.block[3].azimuth = 0;
	r.timestamp_us = RA_VELO_US_PER_HOUR;
	CHECK(ra_velo_encode(&r, buf, sizeof buf) == -EINVAL, "timestamp past the hour refused");
	CHECK(ra_velo_distance_raw(1.0) == 500 && ra_velo_distance_raw(0.0011) == 1 && ra_velo_distance_raw(0) == 0 &&
		      ra_velo_distance_raw(-1) == 0 && ra_velo_distance_raw(NAN) == 0 &&
		      ra_velo_distance_raw(131.07) == 65535 && ra_velo_distance_raw(131.071) == 0,
	      "distance quantisation");
	CHECK(fabs(ra_velo_packet_period_us(RA_VELO_HDL32E, false) - 552.96) < 1e-9 &&
		      fabs(ra_velo_packet_period_us(RA_VELO_VLP16, false) - 1327.104) < 1e-9 &&
		      fabs(ra_velo_packet_period_us(RA_VELO_VLP16, true) - 663.552) < 1e-9,
	      "packet periods");
	enum ra_velo_model m;
	CHECK(ra_velo_model_parse("vlp16", &m) == 0 && m == RA_VELO_VLP16 && ra_velo_model_parse("hdl32e", &m) == 0 &&
		      m == RA_VELO_HDL32E && ra_velo_model_parse("hdl64", &m) == -EINVAL,
	      "model names");
}

/* Revolution marks: a wrap inside a packet and one across packets. */
static void test_revolutions(void)
{
	static struct ra_velo_decoder d;
	struct ra_velo_raw r;
	struct ra_velo_packet_info info;
	struct ra_rng g;
	ra_rng_seed(&g, 7);
	ra_velo_decoder_init(&d, RA_VELO_HDL32E);
	random_raw(&g, &r, 35800, 20, false, RA_VELO_PRODUCT_HDL32E); /* 358.00 .. 360.20 */
	ra_velo_encode(&r, buf, sizeof buf);
	CHECK(ra_velo_decode(&d, buf, sizeof buf, pts, RA_VELO_MAX_POINTS, &info) > 0, "decodes");
	/* azimuths 35800..35980, 36000 is sent as 0 by the generator: block 10 wraps */
	CHECK(info.new_revolution == 1u << 10 && d.stats.revolutions == 1, "wrap at block 10 (mask %#x)",
	      info.new_revolution);
	random_raw(&g, &r, 40, 20, false, RA_VELO_PRODUCT_HDL32E);
	ra_velo_encode(&r, buf, sizeof buf);
	ra_velo_decode(&d, buf, sizeof buf, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(info.new_revolution == 0 && d.stats.revolutions == 1, "the next packet continues it");
	random_raw(&g, &r, 35000, 20, false, RA_VELO_PRODUCT_HDL32E);
	r.block[0].azimuth = 30; /* below the previous packet's last block */
	r.block[2].azimuth = 10; /* and below block 1 */
	ra_velo_encode(&r, buf, sizeof buf);
	ra_velo_decode(&d, buf, sizeof buf, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(info.new_revolution == 5 && d.stats.revolutions == 3, "a wrap at block 0 and one at block 2 (%#x)",
	      info.new_revolution);
	/* 36000 is 0° for geometry but does not start the revolution */
	ra_velo_decoder_init(&d, RA_VELO_HDL32E);
	random_raw(&g, &r, 35780, 20, false, RA_VELO_PRODUCT_HDL32E);
	r.block[11].azimuth = 36000;
	ra_velo_encode(&r, buf, sizeof buf);
	ra_velo_decode(&d, buf, sizeof buf, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(info.new_revolution == 0, "36000 continues the revolution");
	random_raw(&g, &r, 20, 20, false, RA_VELO_PRODUCT_HDL32E);
	ra_velo_encode(&r, buf, sizeof buf);
	ra_velo_decode(&d, buf, sizeof buf, pts, RA_VELO_MAX_POINTS, &info);
	CHECK(info.new_revolution == 1, "and 0.20° after it starts the next");
}

static void test_gap(void)
{
	struct ra_velo_gap g;
	memset(&g, 0, sizeof g);
	uint32_t t = 1000;
	uint64_t lost = 0, dropped = 0;
	for (int i = 0; i < 2000; i++) {
		t += i % 2 ? 553 : 552; /* the HDL-32E's 552.96 µs in whole µs */
		if (i > 10 && i % 97 == 0) {
			dropped++;
			continue;
		}
		if (i > 10 && i % 331 == 0) {
			t += 552; /* and two in a row */
			dropped += 2;
			continue;
		}
		lost += ra_velo_gap_update(&g, t);
	}
	CHECK(lost == dropped && g.lost == dropped, "lost %llu, dropped %llu", (unsigned long long)lost,
	      (unsigned long long)dropped);
	CHECK(g.period_us == 552, "period learnt: %u", g.period_us);
	/* the hour wraps */
	memset(&g, 0, sizeof g);
	ra_velo_gap_update(&g, RA_VELO_US_PER_HOUR - 1000);
	ra_velo_gap_update(&g, RA_VELO_US_PER_HOUR - 1000 + 1327);
	CHECK(ra_velo_gap_update(&g, 1327 * 2 - 1000) == 0, "no loss across the top of the hour");
	CHECK(ra_velo_gap_update(&g, 1327 * 4 - 1000) == 1, "one lost just after it");
	/* duplicates and a late packet are not losses, and do not move the clock */
	CHECK(ra_velo_gap_update(&g, 1327 * 4 - 1000) == 0 && g.reordered == 1, "duplicate");
	CHECK(ra_velo_gap_update(&g, 1327 * 3 - 1000) == 0 && g.reordered == 2, "late");
	CHECK(ra_velo_gap_update(&g, 1327 * 5 - 1000) == 0, "the stream continues without loss");
	/* a clock reset resynchronises */
	CHECK(ra_velo_gap_update(&g, 5000) == 0 && ra_velo_gap_update(&g, 5000 + 1327) == 0, "reset");
}

int main(void)
{
	round_trip(RA_VELO_HDL32E, false, 1, 0);
	round_trip(RA_VELO_HDL32E, true, 2, 0);
	round_trip(RA_VELO_VLP16, false, 3, 0);
	round_trip(RA_VELO_VLP16, true, 4, 0);
	/* the HDL-32E's tabled azimuth offsets end at a step of 0.63°; beyond
	 * (a sensor spinning at over 38 Hz, or a lost block) they are computed */
	round_trip(RA_VELO_HDL32E, false, 5, 62);
	round_trip(RA_VELO_HDL32E, false, 6, 150);
	test_encoder_edges();
	test_revolutions();
	test_gap();
	return t_finish();
}
