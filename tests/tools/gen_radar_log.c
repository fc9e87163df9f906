/* SPDX-License-Identifier: Apache-2.0 */
/* gen_radar_log: a candump -l log of radar cycles with random detections,
 * encoded through a layout's tables (tests and the VM tier).
 * usage: gen_radar_log LAYOUT CYCLES SEED [PERIOD_MS] > FILE.log */
#include "radalign/candump.h"
#include "radalign/radar.h"
#include "util/rng.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
	static struct ra_radar_codec codec;
	static struct ra_radar_cycle c;
	static struct ra_can_frame frames[1024];
	char err[128], line[256];
	if (argc < 4) {
		fprintf(stderr, "usage: gen_radar_log LAYOUT CYCLES SEED [PERIOD_MS]\n");
		return 2;
	}
	const struct ra_radar_layout *l = ra_radar_layout_builtin(argv[1]);
	if (!l || ra_radar_codec_init(&codec, l, 0, err, sizeof err)) {
		fprintf(stderr, "gen_radar_log: unknown layout %s\n", argv[1]);
		return 2;
	}
	int cycles = atoi(argv[2]);
	double period = argc > 4 ? atof(argv[4]) : 50.0;
	struct ra_rng rng;
	ra_rng_seed(&rng, strtoull(argv[3], NULL, 10));
	int64_t t = 1700000000000000000LL;
	unsigned slots = l->det.id_last - l->det.id_first + 1;
	for (int k = 0; k < cycles; k++) {
		memset(&c, 0, sizeof c);
		c.counter = (uint32_t)k;
		c.n = (uint32_t)ra_rng_below(&rng, 20);
		for (unsigned i = 0; i < c.n; i++) {
			struct ra_detection *d = &c.det[i];
			d->key = slots > 1 ? i * (slots / 20) : i;
			d->v[RA_F_RANGE] = 1 + 40 * ra_rng_uniform(&rng);
			d->v[RA_F_AZIMUTH] = (ra_rng_uniform(&rng) - 0.5) * 1.4;
			d->v[RA_F_RCS] = 20 * ra_rng_uniform(&rng);
			d->v[RA_F_RANGE_RATE] = 0;
			d->v[RA_F_STATUS] = d->v[RA_F_QUALITY] = 1;
			d->has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RCS) | (1u << RA_F_RANGE_RATE) |
				 (1u << RA_F_STATUS) | (1u << RA_F_QUALITY);
		}
		c.t_ns = t;
		int n = ra_radar_encode(&codec, &c, frames, 1024);
		if (n < 0) {
			fprintf(stderr, "gen_radar_log: encode failed (%d)\n", n);
			return 1;
		}
		for (int i = 0; i < n; i++) {
			frames[i].t_ns = t + i * 200000; /* 0.2 ms apart on the bus */
			ra_candump_format(&frames[i], "can0", line, sizeof line);
			puts(line);
		}
		t += (int64_t)(period * 1e6);
	}
	return 0;
}
