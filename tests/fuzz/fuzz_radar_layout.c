/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: radar layout descriptions (JSON). A layout that loads
 * must drive the decoder and the encoder without faults. */
#include "radalign/radar.h"

#include <stdlib.h>
#include <string.h>

static struct ra_radar_layout lay;
static struct ra_radar_decoder dec;
static struct ra_radar_codec codec;
static struct ra_radar_cycle cyc, out;
static struct ra_can_frame frames[600];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	char *json = malloc(size + 1), err[256];
	if (!json)
		return 0;
	memcpy(json, data, size);
	json[size] = 0;
	int rc = ra_radar_layout_from_json(json, &lay, err, sizeof err);
	free(json);
	if (rc) {
		if (!err[0])
			abort(); /* a refusal must say why */
		return 0;
	}
	if (ra_radar_decoder_init(&dec, &lay, 0, err, sizeof err) || ra_radar_codec_init(&codec, &lay, 0, err, sizeof err))
		return 0;
	memset(&cyc, 0, sizeof cyc);
	cyc.n = 3;
	for (int i = 0; i < 3; i++) {
		cyc.det[i].key = (uint32_t)i;
		cyc.det[i].v[RA_F_RANGE] = 5 + i;
		cyc.det[i].v[RA_F_AZIMUTH] = 0.1 * i;
		cyc.det[i].has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH);
	}
	int n = ra_radar_encode(&codec, &cyc, frames, 600);
	for (int i = 0; i < n; i++)
		ra_radar_decode(&dec, &frames[i], &out);
	return 0;
}
