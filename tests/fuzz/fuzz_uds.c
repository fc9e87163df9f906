/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: the UDS server engine fed a sequence of requests,
 * physical and functional, with the daemon's answers, the clock, the
 * response buffer's size and the status all taken from the input. Every
 * response must fit its buffer and be either the request's positive
 * response (SID + 0x40) or a 3-byte negative response naming the SID.
 *
 * Input: 40 bytes of status, then records [flags][cap][len][len bytes]:
 *   flags bit 0 functional, bits 1-2 what the ops answer (0, 0x22, pending,
 *   a bogus value), bit 3 complete the pending request instead of sending,
 *   bit 4 poll, bits 5-7 seconds that pass before the record.
 * SecurityAccess is on when status byte 39 is odd (its secret the status
 * bytes, what it guards from byte 38); 0x38's file is a static buffer of
 * status byte 37 x 97 bytes. Every snapshot handed out must come back once,
 * at the latest by ra_uds_fini. */
#include "diag/uds.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int answer;

static int op_start(void *ctx, uint8_t mode)
{
	(void)ctx;
	(void)mode;
	return answer;
}

static int op_stop(void *ctx)
{
	(void)ctx;
	return answer;
}

static int op_clear(void *ctx, uint32_t group)
{
	(void)ctx;
	(void)group;
	return answer;
}

static uint8_t file[255 * 97];
static size_t file_len;
static int held; /* snapshots out */

static int op_random(void *ctx, uint8_t *buf, size_t n)
{
	(void)ctx;
	memset(buf, 0x5A, n);
	return answer == RA_UDS_NRC_CONDITIONS_NOT_CORRECT ? -5 : 0;
}

static int op_open(void *ctx, const char *name, const uint8_t **data, size_t *len)
{
	(void)ctx;
	if (strcmp(name, "report.json") && strcmp(name, "report.html"))
		abort(); /* the engine passes only the names it serves */
	if (answer)
		return answer;
	if (held)
		abort(); /* one transfer at a time */
	held++;
	*data = file;
	*len = file_len;
	return 0;
}

static void op_close(void *ctx, const uint8_t *data)
{
	(void)ctx;
	if (data != file || held != 1)
		abort();
	held--;
}

static double pick_double(const uint8_t *p)
{
	/* raw bit patterns half the time (NaN, inf, huge), plain values else */
	if (p[0] & 1) {
		double d;
		memcpy(&d, p, sizeof d);
		return d;
	}
	return ((int16_t)(p[1] << 8 | p[2])) / 100.0;
}

static void check(const uint8_t *resp, size_t len, size_t cap, uint8_t sid)
{
	if (len > cap || len > RA_UDS_MAX_MSG)
		abort();
	if (!len)
		return;
	if (resp[0] == 0x7F) {
		if (len != 3 || resp[1] != sid || resp[2] < 0x10)
			abort();
	} else if (resp[0] != (uint8_t)(sid + 0x40)) {
		abort();
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static uint8_t resp[RA_UDS_MAX_MSG + 16];
	static const int answers[4] = {0, RA_UDS_NRC_CONDITIONS_NOT_CORRECT, RA_UDS_PENDING, -7};
	if (size < 40)
		return 0;
	struct ra_uds_status st;
	memset(&st, 0, sizeof st);
	st.daemon_state = data[0];
	st.routine_state = data[1] % 6;
	st.routine_mode = data[2];
	st.progress_pct = data[3];
	st.detail = data[4];
	st.have_result = data[5] & 1;
	st.radar_ok = data[5] & 2;
	st.lidar_ok = data[5] & 4;
	st.verdict = (enum ra_verdict_status)data[6]; /* out of range too: sent as none */
	st.pitch_deg = pick_double(data + 7);
	st.roll_deg = pick_double(data + 15);
	st.pitch_sigma_deg = pick_double(data + 23);
	st.roll_sigma_deg = pick_double(data + 8);
	for (int i = 0; i < 6; i++)
		st.calib[i] = pick_double(data + 9 + 3 * i);
	st.n_poses = (uint16_t)(data[31] << 8 | data[32]);
	st.n_ground = data[33];
	st.result_time = (uint32_t)data[34] << 24 | data[35];
	for (int i = 0; i < RA_DTC_COUNT; i++)
		st.dtc_status[i] = data[35 + i];

	struct ra_uds_ops ops = {.routine_start = op_start, .routine_stop = op_stop, .clear_dtcs = op_clear,
				 .random = op_random, .file_open = op_open, .file_close = op_close};
	struct ra_uds_server s;
	ra_uds_init(&s, &ops, &st, 5.0, "fuzz 1.0");
	ra_uds_set_ident(&s, "WVWZZZ1KZAW000001", "part", "serial", "1.0");
	if (data[39] & 1)
		ra_uds_set_security(&s, data, 16, data[38]);
	file_len = (size_t)data[37] * 97;
	held = 0;
	double now = 0;
	size_t off = 40;
	while (off + 3 <= size) {
		uint8_t flags = data[off], capb = data[off + 1];
		size_t n = data[off + 2];
		off += 3;
		if (n > size - off)
			n = size - off;
		const uint8_t *req = data + off;
		off += n;
		now += flags >> 5;
		answer = answers[(flags >> 1) & 3];
		/* small buffers often, the whole message size sometimes */
		size_t cap = capb == 0xFF ? sizeof resp : capb;
		uint8_t sid = s.pending_sid;
		size_t len;
		if (flags & 8) {
			bool was = ra_uds_pending(&s);
			len = ra_uds_complete(&s, answer, now, resp, cap);
			if (!was && len)
				abort();
		} else if (flags & 16) {
			len = ra_uds_poll(&s, now, resp, cap);
			if (len && (!ra_uds_pending(&s) || resp[2] != RA_UDS_PENDING))
				abort();
		} else {
			sid = n ? req[0] : 0;
			len = ra_uds_handle(&s, req, n, flags & 1, now, resp, cap);
			if (!n && len)
				abort();
		}
		check(resp, len, cap, sid);
		double d = ra_uds_next_deadline(&s);
		if (d >= 0 && !(d >= now - 1e9))
			abort();
		if (ra_uds_session(&s) != RA_UDS_SESSION_DEFAULT && ra_uds_session(&s) != RA_UDS_SESSION_EXTENDED)
			abort();
	}
	ra_uds_fini(&s);
	if (held)
		abort(); /* a snapshot never given back */
	return 0;
}
