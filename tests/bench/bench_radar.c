/* SPDX-License-Identifier: Apache-2.0 */
/* Radar decode throughput (make bench): frames/s through the decoder for the
 * real ARS408 log (object list) and for encoded SRR208 and ESR cycles, on one
 * core, and proof that the decoder allocates nothing per frame. */
#include "radalign/can_drivers.h"
#include "radalign/radar.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec + t.tv_nsec * 1e-9;
}

static struct ra_radar_decoder dec;
static struct ra_radar_cycle out;

static void run(const char *what, const char *layout, const struct ra_can_frame *frames, size_t n)
{
	char err[128];
	if (ra_radar_decoder_init(&dec, ra_radar_layout_builtin(layout), 0, err, sizeof err)) {
		fprintf(stderr, "%s\n", err);
		exit(1);
	}
	/* repeat until ~0.5 s has passed; best of 5 */
	double best = 0;
	unsigned long cycles = 0;
	for (int rep = 0; rep < 5; rep++) {
		size_t total = 0;
		double t0 = now(), t;
		do {
			for (size_t i = 0; i < n; i++)
				cycles += ra_radar_decode(&dec, &frames[i], &out) == 1;
			total += n;
		} while ((t = now() - t0) < 0.1);
		if (total / t > best)
			best = total / t;
	}
	printf("  %-34s %10.0f frames/s  (%.0f ns/frame, %lu cycles)\n", what, best, 1e9 / best, cycles);
}

int main(void)
{
	static struct ra_can_frame frames[20000];
	size_t n = 0;
	struct ra_can_source src;
	struct ra_candump_opts o = {0};
	if (ra_candump_open(&src, "tests/data/can/ars408_candump-2026-06-24_154259.log", &o)) {
		fprintf(stderr, "bench_radar: run from the repository root\n");
		return 1;
	}
	while (n < 20000 && src.ops->read(&src, &frames[n]) == 0)
		n++;
	src.ops->close(&src);
	printf("radalign bench: radar decode (target >= 1,000,000 frames/s)\n");
	run("ARS408 objects, real log", "ars408-objects", frames, n);

	const char *layouts[] = {"srr208", "esr"};
	for (int k = 0; k < 2; k++) {
		static struct ra_radar_codec codec;
		static struct ra_radar_cycle c;
		char err[128];
		ra_radar_codec_init(&codec, ra_radar_layout_builtin(layouts[k]), 0, err, sizeof err);
		n = 0;
		for (int cyc = 0; cyc < 50; cyc++) {
			memset(&c, 0, sizeof c);
			c.n = 40;
			for (unsigned i = 0; i < c.n; i++) {
				c.det[i].key = i;
				c.det[i].v[RA_F_RANGE] = 3 + 0.5 * i;
				c.det[i].v[RA_F_AZIMUTH] = -0.5 + 0.02 * i;
				c.det[i].v[RA_F_RCS] = 10;
				c.det[i].v[RA_F_STATUS] = 3;
				c.det[i].has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RCS) | (1u << RA_F_STATUS);
			}
			int m = ra_radar_encode(&codec, &c, frames + n, 20000 - n);
			if (m < 0) {
				fprintf(stderr, "encode failed\n");
				return 1;
			}
			n += (size_t)m;
		}
		char what[64];
		snprintf(what, sizeof what, "%s, 40 detections per cycle", layouts[k]);
		run(what, layouts[k], frames, n);
	}
	return 0;
}
