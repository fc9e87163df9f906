/* SPDX-License-Identifier: Apache-2.0 */
/* gen_status_frames: every state of the CAN status frame, encoded by the
 * daemon's own encoder (diag/status_frame.c), one line each:
 *   HEX state verdict radar_ok lidar_ok progress have pitch roll detail counter result_state
 * with the angles as given (nan for NaN, "-" without have), so that a
 * decoder that knows only the DBC (tests/cli/test_status_dbc.py, cantools)
 * can check it reads back what was meant.
 * --yaw: the yaw frame from every kind of stored result as the tester sees
 * it (struct ra_uds_status: DID 0xA105's fields), one line each:
 *   HEX have_result validity has_yaw yaw_status yaw sigma counter
 * --state DIR [--config FILE]: the two frames radalignd sends at its start
 * over that state directory (its routine loads DIR/result.json, the worker's
 * view, ra_view_frames), "status HEX" and "yaw HEX"; DIR's dtc.json is
 * rewritten, as the daemon's start does.
 * usage: gen_status_frames [--yaw | --state DIR [--config FILE]] */
#include "daemon/routine.h"
#include "daemon/worker.h"
#include "diag/status_frame.h"
#include "diag/uds.h"
#include "util/clock.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static void emit_yaw(const struct ra_uds_status *st, unsigned counter)
{
	struct ra_yaw_frame y;
	ra_yaw_frame_from_status(st, &y);
	y.counter = (uint8_t)(counter & 0x0f);
	uint8_t d[RA_STATUS_FRAME_LEN];
	ra_yaw_frame_encode(&y, d);
	for (int k = 0; k < RA_STATUS_FRAME_LEN; k++)
		printf("%02x", d[k]);
	printf(" %d %d %d %d %.17g %.17g %u\n", st->have_result, (int)st->validity, st->has_yaw, (int)st->yaw_status,
	       st->yaw_deg, st->yaw_sigma_deg, y.counter);
}

/* the yaw and its sigma: ordinary, rounding, saturation, a sigma beyond the
 * uint16, NaN (not measured) */
static const double yaws[][2] = {
	{1.25, 0.04}, {-2.994, 0.035}, {0.0, 0.0}, {-0.005, 0.005}, {327.67, 655.34}, {-1000.0, 1000.0}, {NAN, NAN},
};

static int all_yaw(void)
{
	unsigned counter = 0;
	for (int have = 0; have < 2; have++)
		for (int val = 0; val <= RA_RESULT_NONE; val++)
			for (int hy = 0; hy < 2; hy++)
				for (int v = 0; v < RA_VERDICT_COUNT; v++)
					for (unsigned a = 0; a < sizeof yaws / sizeof yaws[0]; a++) {
						struct ra_uds_status st = {.have_result = have,
									   .validity = (enum ra_result_validity)val,
									   .has_yaw = hy,
									   .yaw_status = (enum ra_verdict_status)v,
									   .yaw_deg = yaws[a][0],
									   .yaw_sigma_deg = yaws[a][1]};
						emit_yaw(&st, counter++);
					}
	return 0;
}

/* What radalignd sends over the state directory dir at its start. */
static int from_state(const char *dir, const char *config)
{
	static struct ra_config cfg; /* large: not on the stack */
	static struct ra_routine rt;
	struct ra_worker w;
	char err[600];
	ra_config_default(&cfg);
	if (config && ra_config_read_file(config, &cfg, err, sizeof err)) {
		fprintf(stderr, "gen_status_frames: %s\n", err);
		return 2;
	}
	double now = ra_mono_s();
	if (ra_routine_init(&rt, &cfg, dir, now, err, sizeof err) || ra_worker_init(&w, &rt, 0.05, 16)) {
		fprintf(stderr, "gen_status_frames: %s: %s\n", dir, err);
		return 2;
	}
	struct ra_view v;
	ra_worker_view(&w, &v);
	uint8_t st[RA_STATUS_FRAME_LEN], yaw[RA_STATUS_FRAME_LEN];
	ra_view_frames(&v, now, 0, st, yaw);
	for (int f = 0; f < 2; f++) {
		printf("%s ", f ? "yaw" : "status");
		for (int k = 0; k < RA_STATUS_FRAME_LEN; k++)
			printf("%02x", (f ? yaw : st)[k]);
		printf("\n");
	}
	ra_worker_free(&w);
	ra_routine_free(&rt);
	return 0;
}

int main(int argc, char **argv)
{
	if (argc == 2 && !strcmp(argv[1], "--yaw"))
		return all_yaw();
	if ((argc == 3 || argc == 5) && !strcmp(argv[1], "--state") && (argc == 3 || !strcmp(argv[3], "--config")))
		return from_state(argv[2], argc == 5 ? argv[4] : NULL);
	if (argc != 1) {
		fprintf(stderr, "usage: gen_status_frames [--yaw | --state DIR [--config FILE]]\n");
		return 2;
	}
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
