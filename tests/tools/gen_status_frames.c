/* SPDX-License-Identifier: Apache-2.0 */
/* gen_status_frames: every state of the CAN status frame, encoded by the
 * daemon's own encoder (diag/status_frame.c), one line each:
 *   HEX state verdict radar_ok lidar_ok progress have pitch roll detail counter result_state
 * with the angles as given (nan for NaN, "-" without have), so that a
 * decoder that knows only the DBC (tests/cli/test_status_dbc.py, cantools)
 * can check it reads back what was meant.
 * usage: gen_status_frames */
#include "diag/status_frame.h"
#include "diag/uds.h"

#include <math.h>
#include <stdio.h>

static void emit(const struct ra_status_frame *s)
{
	uint8_t d[RA_STATUS_FRAME_LEN];
	ra_status_frame_encode(s, d);
	for (int k = 0; k < RA_STATUS_FRAME_LEN; k++)
		printf("%02x", d[k]);
	printf(" %d %d %d %d %u %d %.17g %.17g %u %u %d\n", (int)s->state, (int)s->verdict, s->radar_ok, s->lidar_ok,
	       s->progress, s->have_angles, s->pitch_deg, s->roll_deg, s->detail, s->counter, (int)s->result_state);
}

/* the angles: ordinary, rounding, saturation, NaN beside a number, none */
static const double angles[][2] = {
	{4.875, -0.8}, {0.0, 0.0}, {-0.005, 0.004}, {327.67, -327.67}, {1000.0, -1000.0}, {NAN, 1.25}, {-2.5, NAN}, {NAN, NAN},
};

int main(void)
{
	unsigned counter = 0;
	for (int st = 0; st < RA_STATE_COUNT; st++)
		for (int v = 0; v < RA_VERDICT_COUNT; v++)
			for (int rs = 0; rs <= RA_RESULT_NONE; rs++)
				for (unsigned det = 0; det < RA_DETAIL_COUNT; det++)
					for (int ok = 0; ok < 4; ok++) {
						struct ra_status_frame s = {
							.state = (enum ra_daemon_state)st, .verdict = (enum ra_verdict_status)v,
							.radar_ok = ok & 1, .lidar_ok = ok & 2, .progress = (uint8_t)((det * 9 + ok) % 101),
							.have_angles = rs != RA_RESULT_NONE, .pitch_deg = 1.5, .roll_deg = -0.25,
							.detail = (uint8_t)det, .counter = (uint8_t)(counter++ & 0x0f),
							.result_state = (enum ra_result_validity)rs};
						emit(&s);
					}
	for (unsigned a = 0; a < sizeof angles / sizeof angles[0]; a++)
		for (int have = 0; have < 2; have++) {
			struct ra_status_frame s = {.state = RA_STATE_DONE, .verdict = RA_VERDICT_PASS, .progress = 100,
						    .have_angles = have, .pitch_deg = angles[a][0], .roll_deg = angles[a][1],
						    .counter = (uint8_t)(counter++ & 0x0f)};
			emit(&s);
		}
	return 0;
}
