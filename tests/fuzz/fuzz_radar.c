/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: arbitrary CAN frames into the radar decoder of every
 * shipped layout. Input: records of [id_hi, id_lo, flags, len, data...]. */
#include "radalign/radar.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static struct ra_radar_decoder dec;
static struct ra_radar_cycle out;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size < 1)
		return 0;
	static unsigned n_layouts; /* from the table, so a layout added there is fuzzed too */
	if (!n_layouts)
		while (ra_radar_layout_builtin_name(n_layouts))
			n_layouts++;
	const char *name = ra_radar_layout_builtin_name(data[0] % n_layouts);
	if (ra_radar_decoder_init(&dec, ra_radar_layout_builtin(name), data[0] / n_layouts % 3, NULL, 0))
		return 0;
	size_t i = 1;
	while (i + 4 <= size) {
		struct ra_can_frame f;
		memset(&f, 0, sizeof f);
		f.id = ((uint32_t)data[i] << 8 | data[i + 1]) & 0x7ff;
		if (data[i + 2] & 1)
			f.id |= RA_CAN_RTR;
		if (data[i + 2] & 2)
			f.fd = 1;
		f.len = data[i + 3] % 9;
		i += 4;
		size_t n = f.len < size - i ? f.len : size - i;
		memcpy(f.data, data + i, n);
		i += n;
		int rc = ra_radar_decode(&dec, &f, &out);
		if (rc == 1 && (out.n > RA_RADAR_MAX_DET || out.received < out.n))
			abort();
	}
	ra_radar_flush(&dec, &out);
	return 0;
}
