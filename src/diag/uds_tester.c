/* SPDX-License-Identifier: Apache-2.0 */
/* The tester's side of the UDS services (diag/uds_tester.h): the client's
 * timing and the services radalignd serves, over a caller's transport. */
#include "diag/uds_tester.h"

#include "diag/uds.h"
#include "util/bytes.h"
#include "util/hmac_sha256.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define SEED_MAX 64

void ra_tester_init(struct ra_tester *t, const struct ra_tester_io *io)
{
	memset(t, 0, sizeof *t);
	t->io = *io;
	t->tm = (struct ra_tester_timing){.p2_ms = 1000, .p2star_ms = RA_UDS_P2STAR_MS, .busy_retries = 5,
					  .busy_delay_ms = 200, .tester_present_s = 2.0, .poll_ms = 500,
					  .run_timeout_s = 900, .sensor_wait_s = 60};
}

static int ms_left(struct ra_tester *t, double deadline)
{
	double left = (deadline - t->io.now(t->io.ctx)) * 1e3;
	return left <= 0 ? 0 : (int)ceil(left);
}

/* The final answer to a request sent: waits P2, then P2* after each 0x78.
 * 1 for "0x21: send again", the length, or -errno. */
static int await(struct ra_tester *t, uint8_t sid, uint8_t *resp, size_t cap)
{
	double deadline = t->io.now(t->io.ctx) + t->tm.p2_ms / 1e3;
	for (;;) {
		int left = ms_left(t, deadline);
		if (!left)
			return -ETIMEDOUT;
		int n = t->io.recv(t->io.ctx, resp, cap, left);
		if (n == -EAGAIN || n == -EINTR)
			continue;
		if (n <= 0)
			return n ? n : -EBADMSG;
		if (resp[0] == (uint8_t)(sid + 0x40))
			return n + 1; /* 1 is taken: the length is n, below */
		if (n < 3 || resp[0] != 0x7F || resp[1] != sid)
			continue; /* someone else's answer (a late one, or to 3E 80) */
		if (resp[2] == RA_UDS_PENDING) {
			t->n_pending++;
			deadline = t->io.now(t->io.ctx) + t->tm.p2star_ms / 1e3;
			continue;
		}
		t->nrc = resp[2];
		t->nrc_sid = sid;
		if (resp[2] == RA_UDS_NRC_BUSY_REPEAT_REQUEST)
			t->n_busy++;
		return -EREMOTEIO;
	}
}

int ra_tester_request(struct ra_tester *t, const uint8_t *req, size_t n, uint8_t *resp, size_t cap)
{
	if (!n || n > RA_TESTER_MAX_MSG || !cap)
		return -EINVAL;
	for (int attempt = 0;; attempt++) {
		int rc = t->io.send(t->io.ctx, req, n);
		if (rc)
			return rc;
		rc = await(t, req[0], resp, cap);
		if (rc > 0)
			return rc - 1;
		if (rc == -EREMOTEIO && t->nrc == RA_UDS_NRC_BUSY_REPEAT_REQUEST && attempt < t->tm.busy_retries) {
			t->io.sleep_ms(t->io.ctx, t->tm.busy_delay_ms);
			continue;
		}
		return rc;
	}
}

void ra_tester_keepalive(struct ra_tester *t)
{
	double now = t->io.now(t->io.ctx);
	if (!t->keepalive || now - t->last_tp < t->tm.tester_present_s)
		return;
	static const uint8_t tp[2] = {0x3E, 0x80}; /* suppressPosRspMsgIndicationBit: no answer */
	t->io.send(t->io.ctx, tp, sizeof tp);
	t->last_tp = now;
}

static bool has_subfunction(uint8_t sid)
{
	return sid == 0x10 || sid == 0x19 || sid == 0x27 || sid == 0x31 || sid == 0x3E;
}

/* A request whose positive response echoes `echo` bytes of the request
 * after the SID (the sub-function, a DID, a routine id): the length, with
 * -EBADMSG for a short or wrong echo. */
static int ask(struct ra_tester *t, const uint8_t *req, size_t n, size_t echo)
{
	int m = ra_tester_request(t, req, n, t->buf, sizeof t->buf);
	if (m < 0)
		return m;
	if ((size_t)m < 1 + echo)
		return -EBADMSG;
	for (size_t k = 0; k < echo; k++) /* a sub-function comes back with bit 7 clear */
		if (t->buf[1 + k] != (k == 0 && has_subfunction(req[0]) ? req[1] & 0x7F : req[1 + k]))
			return -EBADMSG;
	return m;
}

int ra_tester_session(struct ra_tester *t, uint8_t session)
{
	uint8_t req[2] = {0x10, session};
	int m = ask(t, req, sizeof req, 1);
	if (m < 0)
		return m;
	if (m >= 6) { /* P2*server_max in 10 ms units: the pending answers' spacing is the server's */
		int p2star = ra_get_be16(t->buf + 4) * 10;
		if (p2star > t->tm.p2star_ms)
			t->tm.p2star_ms = p2star;
	}
	t->keepalive = session != RA_UDS_SESSION_DEFAULT;
	t->last_tp = t->io.now(t->io.ctx);
	if (session == RA_UDS_SESSION_DEFAULT)
		t->unlocked = false; /* ISO 14229-1: a session change locks the server again */
	return 0;
}

int ra_tester_unlock(struct ra_tester *t)
{
	if (!t->key)
		return -ENOKEY;
	static const uint8_t seed_req[2] = {0x27, 0x01};
	int m = ask(t, seed_req, sizeof seed_req, 1);
	if (m < 0)
		return m;
	size_t slen = (size_t)m - 2;
	if (!slen || slen > SEED_MAX)
		return -EBADMSG;
	uint8_t seed[SEED_MAX], req[2 + 32] = {0x27, 0x02};
	memcpy(seed, t->buf + 2, slen);
	bool zero = true;
	for (size_t k = 0; k < slen; k++)
		zero = zero && !seed[k];
	if (!zero) {
		ra_hmac_sha256(t->key, t->key_len, seed, slen, req + 2);
		m = ask(t, req, sizeof req, 1);
		explicit_bzero(req, sizeof req);
		if (m < 0)
			return m;
	}
	t->unlocked = true;
	return 0;
}

static double angle(const uint8_t *p)
{
	uint16_t v = ra_get_be16(p);
	return v == 0x7FFF || v == RA_UDS_NA_I16 ? NAN : (int16_t)v / 100.0;
}

static double sigma(const uint8_t *p)
{
	uint16_t v = ra_get_be16(p);
	return v == RA_UDS_NA_U16 ? NAN : v / 100.0;
}

int ra_tester_results(struct ra_tester *t, struct ra_tester_record *rec)
{
	static const uint8_t req[4] = {0x31, 0x03, 0xF0, 0xA1};
	int m = ask(t, req, sizeof req, 3);
	if (m < 0)
		return m;
	if (m < 4 + RA_UDS_ROUTINE_RECORD_LEN)
		return -EBADMSG;
	const uint8_t *r = t->buf + 4;
	*rec = (struct ra_tester_record){.state = r[0], .progress = r[1], .detail = r[2], .verdict = r[3],
					 .pitch_deg = angle(r + 4), .roll_deg = angle(r + 6),
					 .pitch_sigma_deg = sigma(r + 8), .roll_sigma_deg = sigma(r + 10)};
	return 0;
}

/* One DID's record (at least len bytes) into t->buf + 3. */
static int read_did(struct ra_tester *t, uint16_t did, size_t len)
{
	uint8_t req[3] = {0x22, (uint8_t)(did >> 8), (uint8_t)did};
	int m = ask(t, req, sizeof req, 2);
	if (m < 0)
		return m;
	return (size_t)m < 3 + len ? -EBADMSG : 0;
}

int ra_tester_read_state(struct ra_tester *t, struct ra_tester_state *st)
{
	int rc = read_did(t, RA_UDS_DID_STATE, RA_UDS_STATE_DID_LEN);
	if (rc)
		return rc;
	const uint8_t *r = t->buf + 3;
	*st = (struct ra_tester_state){r[0], r[1], r[2], r[3], r[4], r[5]};
	return 0;
}

static double centi_u16(const uint8_t *p, double scale)
{
	unsigned v = ra_get_be16(p);
	return v == RA_UDS_NA_U16 ? NAN : v / scale;
}

int ra_tester_read_guidance(struct ra_tester *t, struct ra_tester_guidance *g)
{
	memset(g, 0, sizeof *g);
	int rc = read_did(t, RA_UDS_DID_GUIDANCE, RA_UDS_GUIDANCE_DID_LEN);
	if (rc)
		return rc;
	const uint8_t *r = t->buf + 3;
	unsigned az = ra_get_be16(r + 15);
	*g = (struct ra_tester_guidance){.valid = r[0] & 1, .next = r[0] & 2, .hold = r[0] & 4, .enough = r[0] & 8,
					 .floor_known = r[0] & 16, .poses = ra_get_be16(r + 1), .pairs = ra_get_be16(r + 3),
					 .pairs_needed = ra_get_be16(r + 5), .pitch_sigma_deg = centi_u16(r + 7, 100),
					 .roll_sigma_deg = centi_u16(r + 9, 100), .goal_sigma_deg = centi_u16(r + 11, 100),
					 .range_m = centi_u16(r + 13, 100),
					 .azimuth_deg = az == RA_UDS_NA_I16 ? NAN : (int16_t)az / 10.0,
					 .height_m = centi_u16(r + 17, 100), .more_poses = ra_get_be16(r + 19)};
	return 0;
}

static double signed_16(const uint8_t *p, double scale)
{
	unsigned v = ra_get_be16(p);
	return v == RA_UDS_NA_I16 ? NAN : (int16_t)v / scale;
}

int ra_tester_read_adjust(struct ra_tester *t, struct ra_tester_adjust *a)
{
	memset(a, 0, sizeof *a);
	int rc = read_did(t, RA_UDS_DID_ADJUST, RA_UDS_ADJUST_DID_LEN);
	if (rc)
		return rc;
	const uint8_t *r = t->buf + 3;
	*a = (struct ra_tester_adjust){.valid = r[0] != 0xFF, .status = r[0], .pitch_deg = signed_16(r + 1, 100),
				       .pitch_sigma_deg = centi_u16(r + 3, 100), .yaw_change_deg = signed_16(r + 5, 100),
				       .yaw_sigma_deg = centi_u16(r + 7, 100), .elevation_deg = signed_16(r + 9, 100),
				       .held_s = ra_get_be16(r + 11) / 10.0, .pairs = r[13],
				       .range_m = centi_u16(r + 14, 100), .height_m = centi_u16(r + 16, 100),
				       .vertical_turns = signed_16(r + 18, 10), .horizontal_turns = signed_16(r + 20, 10)};
	return 0;
}

int ra_tester_read_yaw(struct ra_tester *t, struct ra_tester_yaw *y)
{
	y->verdict = 0xFF, y->yaw_deg = y->sigma_deg = NAN;
	int rc = read_did(t, RA_UDS_DID_YAW, RA_UDS_YAW_DID_LEN);
	if (rc)
		return rc;
	const uint8_t *r = t->buf + 3;
	*y = (struct ra_tester_yaw){.verdict = r[0], .yaw_deg = signed_16(r + 1, 100), .sigma_deg = centi_u16(r + 3, 100)};
	return 0;
}

int ra_tester_read_result(struct ra_tester *t, struct ra_tester_result *res)
{
	int rc = read_did(t, RA_UDS_DID_RESULT, RA_UDS_RESULT_DID_LEN);
	if (rc)
		return rc;
	const uint8_t *r = t->buf + 3;
	*res = (struct ra_tester_result){.verdict = r[0], .pitch_deg = angle(r + 1), .roll_deg = angle(r + 3),
					 .pitch_sigma_deg = sigma(r + 5), .roll_sigma_deg = sigma(r + 7),
					 .n_poses = ra_get_be16(r + 9), .n_ground = ra_get_be16(r + 11),
					 .time = ra_get_be32(r + 13), .validity = r[17]};
	return 0;
}

/* Unlock first when a key is given and the server is not known unlocked. */
static int guarded(struct ra_tester *t, const uint8_t *req, size_t n, size_t echo)
{
	if (t->key && !t->unlocked) {
		int rc = ra_tester_unlock(t);
		if (rc)
			return rc;
	}
	int m = ask(t, req, n, echo);
	return m < 0 ? m : 0;
}

int ra_tester_start(struct ra_tester *t, uint8_t mode)
{
	uint8_t req[5] = {0x31, 0x01, 0xF0, 0xA1, mode};
	return guarded(t, req, sizeof req, 3);
}

int ra_tester_stop(struct ra_tester *t)
{
	static const uint8_t req[4] = {0x31, 0x02, 0xF0, 0xA1};
	return guarded(t, req, sizeof req, 3);
}

int ra_tester_clear(struct ra_tester *t)
{
	static const uint8_t req[4] = {0x14, 0xFF, 0xFF, 0xFF};
	return guarded(t, req, sizeof req, 0);
}

int ra_tester_dtcs(struct ra_tester *t, struct ra_tester_dtc *d, size_t max)
{
	static const uint8_t req[3] = {0x19, 0x02, 0xFF};
	int m = ask(t, req, sizeof req, 1);
	if (m < 0)
		return m;
	if (m < 3 || (m - 3) % 4)
		return -EBADMSG;
	size_t n = 0;
	for (const uint8_t *p = t->buf + 3; p < t->buf + m && n < max; p += 4)
		d[n++] = (struct ra_tester_dtc){.code = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2], .status = p[3]};
	return (int)n;
}

int ra_tester_exit_status(const struct ra_tester_record *rec)
{
	if (rec->state != RA_ROUTINE_COMPLETED)
		return 4;
	switch (rec->verdict) {
	case 0x00:
		return 0;
	case 0x01:
		return 1;
	case 0x02:
		return 3;
	default:
		return 4;
	}
}

/* Sleeps ms in steps that keep TesterPresent going; false once cancelled. */
static bool wait_ms(struct ra_tester *t, int ms)
{
	while (ms > 0 && !(t->cancel && *t->cancel)) {
		int step = ms < 100 ? ms : 100;
		t->io.sleep_ms(t->io.ctx, step);
		ms -= step;
		ra_tester_keepalive(t);
	}
	return !(t->cancel && *t->cancel);
}

static void report(ra_tester_progress_fn fn, void *ctx, enum ra_tester_phase ph, const struct ra_tester_record *rec,
		   const struct ra_tester_state *st, double elapsed)
{
	if (!fn)
		return;
	struct ra_tester_progress p = {.phase = ph, .elapsed_s = elapsed};
	if (rec)
		p.rec = *rec;
	if (st)
		p.st = *st;
	fn(ctx, &p);
}

/* Before a start: both sensors streaming (DID 0xA102 byte 5), or the wait
 * is over (the start then says why it cannot run). */
static int await_sensors(struct ra_tester *t, ra_tester_progress_fn fn, void *ctx)
{
	double t0 = t->io.now(t->io.ctx);
	for (;;) {
		struct ra_tester_state st;
		int rc = ra_tester_read_state(t, &st);
		if (rc)
			return rc;
		double el = t->io.now(t->io.ctx) - t0;
		if ((st.sensors & 3) == 3 || el >= t->tm.sensor_wait_s)
			return 0;
		report(fn, ctx, RA_TESTER_WAIT_SENSORS, NULL, &st, el);
		if (!wait_ms(t, t->tm.poll_ms))
			return -ECANCELED;
	}
}

/* Polls the running routine until it is no longer running. */
static int poll_routine(struct ra_tester *t, ra_tester_progress_fn fn, void *ctx, struct ra_tester_record *rec)
{
	double t0 = t->io.now(t->io.ctx);
	for (;;) {
		struct ra_tester_state st;
		int rc = ra_tester_results(t, rec);
		if (!rc)
			rc = ra_tester_read_state(t, &st);
		if (rc)
			return rc;
		struct ra_tester_progress p = {.phase = RA_TESTER_RUNNING, .rec = *rec, .st = st};
		/* while poses are collected (the guidance) or the radar adjusted (its
		 * reading); a daemon without the DID refuses it (0x31): the routine
		 * goes on without */
		if (st.daemon_state == 1 && (rc = ra_tester_read_guidance(t, &p.guide))) {
			if (rc != -EREMOTEIO)
				return rc;
			memset(&p.guide, 0, sizeof p.guide);
		}
		if (st.daemon_state == 6 && (rc = ra_tester_read_adjust(t, &p.adj))) {
			if (rc != -EREMOTEIO)
				return rc;
			memset(&p.adj, 0, sizeof p.adj);
		}
		double el = t->io.now(t->io.ctx) - t0;
		p.elapsed_s = el;
		if (fn)
			fn(ctx, &p);
		if (rec->state != RA_ROUTINE_RUNNING)
			return 0;
		if (el >= t->tm.run_timeout_s)
			return -ETIME;
		if (!wait_ms(t, t->tm.poll_ms)) {
			report(fn, ctx, RA_TESTER_STOPPING, rec, &st, el);
			ra_tester_stop(t);
			return -ECANCELED;
		}
	}
}

int ra_tester_run(struct ra_tester *t, uint8_t mode, ra_tester_progress_fn fn, void *ctx,
		  struct ra_tester_record *rec, struct ra_tester_result *res)
{
	memset(rec, 0, sizeof *rec);
	memset(res, 0, sizeof *res);
	res->verdict = 0xFF;
	int rc = ra_tester_session(t, RA_UDS_SESSION_EXTENDED);
	if (!rc && mode != RA_ROUTINE_SELFTEST)
		rc = await_sensors(t, fn, ctx);
	if (!rc)
		rc = ra_tester_start(t, mode);
	if (!rc)
		rc = poll_routine(t, fn, ctx, rec);
	if (!rc && rec->state == RA_ROUTINE_COMPLETED)
		rc = ra_tester_read_result(t, res);
	return rc;
}

/* An unsigned big-endian number of n bytes (1-8). */
static uint64_t be_n(const uint8_t *p, size_t n)
{
	uint64_t v = 0;
	while (n--)
		v = v << 8 | *p++;
	return v;
}

/* 78 04 lfid maxNumberOfBlockLength[lfid] dfi fileSizeParameterLength[2]
 * fileSizeUncompressed[fsl] fileSizeCompressed[fsl] */
static int parse_file_response(const uint8_t *r, size_t m, struct ra_tester_file *f)
{
	if (m < 3 || r[1] != 0x04)
		return -EBADMSG;
	size_t lfid = r[2], at = 3 + lfid;
	if (!lfid || lfid > 8 || m < at + 3)
		return -EBADMSG;
	uint64_t block = be_n(r + 3, lfid);
	f->dfi = r[at];
	size_t fsl = ra_get_be16(r + at + 1);
	at += 3;
	if (!fsl || fsl > 8 || m < at + 2 * fsl)
		return -EBADMSG;
	f->size = be_n(r + at, fsl);
	if (block < 3) /* the SID and the counter, and at least a byte of data */
		return -EBADMSG;
	f->max_block = block > RA_TESTER_MAX_MSG ? RA_TESTER_MAX_MSG : (size_t)block;
	return f->dfi ? -ENOTSUP : 0; /* no compression or encryption is known here */
}

int ra_tester_file_open(struct ra_tester *t, const char *name, struct ra_tester_file *f)
{
	size_t len = strlen(name);
	uint8_t req[5 + 255];
	if (!len || len > 255)
		return -EINVAL;
	req[0] = 0x38;
	req[1] = 0x04; /* readFile */
	ra_put_be16(req + 2, (uint16_t)len);
	memcpy(req + 4, name, len);
	req[4 + len] = 0x00; /* dataFormatIdentifier: neither compressed nor encrypted */
	int m = ra_tester_request(t, req, 5 + len, t->buf, sizeof t->buf);
	if (m < 0)
		return m;
	memset(f, 0, sizeof *f);
	return parse_file_response(t->buf, (size_t)m, f);
}

int ra_tester_file_read(struct ra_tester *t, const struct ra_tester_file *f, uint8_t *buf, size_t cap)
{
	if (f->size > cap)
		return -EFBIG;
	uint64_t got = 0;
	uint8_t counter = 1;
	while (got < f->size) {
		uint8_t req[2] = {0x36, counter};
		int m = ask(t, req, sizeof req, 1);
		if (m < 0)
			return m;
		size_t n = (size_t)m - 2;
		if (!n || n > f->max_block - 2 || n > f->size - got)
			return -EPROTO;
		memcpy(buf + got, t->buf + 2, n);
		got += n;
		counter = (uint8_t)(counter + 1); /* 0xFF wraps to 0x00 (ISO 14229-1 14.5) */
		ra_tester_keepalive(t);
	}
	static const uint8_t exit_req[1] = {0x37};
	int m = ask(t, exit_req, sizeof exit_req, 0);
	return m < 0 ? m : 0;
}

/* ISO 14229-1:2013 table A.1, the codes a tester meets; the sentences say
 * what each means at the workshop. */
static const struct {
	uint8_t nrc;
	const char *name, *sentence;
} nrcs[] = {
	{0x10, "generalReject", "the ECU rejected the request without a reason"},
	{0x11, "serviceNotSupported", "this ECU does not support the service (its software may be older)"},
	{0x12, "subFunctionNotSupported", "this ECU does not support that sub-function"},
	{0x13, "incorrectMessageLengthOrInvalidFormat", "the request had a wrong length or format"},
	{0x14, "responseTooLong", "the answer would be too long for the transport"},
	{0x21, "busyRepeatRequest", "the ECU stayed busy with another request; try again"},
	{0x22, "conditionsNotCorrect",
	 "the ECU cannot do this now (a sensor is not streaming, a routine is already running, or a drive "
	 "has no stored calibration to start from)"},
	{0x24, "requestSequenceError", "out of order: e.g. results before any start, or a stop when nothing runs"},
	{0x25, "noResponseFromSubnetComponent", "a component behind the ECU did not answer"},
	{0x26, "failurePreventsExecutionOfRequestedAction", "a fault in the ECU prevents this"},
	{0x31, "requestOutOfRange", "the ECU does not know that identifier, mode, file or DTC group"},
	{0x33, "securityAccessDenied", "the ECU must be unlocked (SecurityAccess) first"},
	{0x35, "invalidKey", "the key was wrong: check the key file"},
	{0x36, "exceededNumberOfAttempts", "too many wrong keys: the ECU is locked for a while"},
	{0x37, "requiredTimeDelayNotExpired", "the ECU's delay after a wrong key has not expired: wait, then retry"},
	{0x70, "uploadDownloadNotAccepted", "the ECU refused the file transfer"},
	{0x71, "transferDataSuspended", "the ECU suspended the file transfer"},
	{0x72, "generalProgrammingFailure", "the ECU's storage failed"},
	{0x73, "wrongBlockSequenceCounter", "a file transfer block came out of sequence"},
	{0x78, "requestCorrectlyReceived-ResponsePending", "the ECU is still working on it"},
	{0x7E, "subFunctionNotSupportedInActiveSession", "not in this diagnostic session"},
	{0x7F, "serviceNotSupportedInActiveSession", "not in this diagnostic session (the extended session is needed)"},
};

static int nrc_index(uint8_t nrc)
{
	for (size_t k = 0; k < sizeof nrcs / sizeof nrcs[0]; k++)
		if (nrcs[k].nrc == nrc)
			return (int)k;
	return -1;
}

const char *ra_tester_nrc_name(uint8_t nrc)
{
	int k = nrc_index(nrc);
	return k < 0 ? (nrc >= 0x38 && nrc <= 0x4F ? "reservedByExtendedDataLinkSecurityDocument" : "ISOSAEReserved")
		     : nrcs[k].name;
}

const char *ra_tester_nrc_sentence(uint8_t nrc)
{
	int k = nrc_index(nrc);
	return k < 0 ? "a negative response this tester does not know" : nrcs[k].sentence;
}

const char *ra_tester_routine_state_text(uint8_t s)
{
	static const char *const n[] = {"not started", "running", "completed", "aborted", "failed"};
	return s < 5 ? n[s] : "unknown";
}

const char *ra_tester_daemon_state_text(uint8_t s)
{
	static const char *const n[] = {"idle", "collecting target poses", "solving", "driving", "done", "fault", "adjusting"};
	return s < 7 ? n[s] : "unknown";
}

const char *ra_tester_verdict_text(uint8_t v)
{
	static const char *const n[] = {"PASS", "FAIL", "INCONCLUSIVE"};
	return v < 3 ? n[v] : "none";
}

const char *ra_tester_detail_text(uint8_t d)
{
	return d && d < RA_DETAIL_COUNT ? ra_detail_text((enum ra_detail)d) : "";
}

const char *ra_tester_mode_text(uint8_t m)
{
	static const char *const n[] = {"none", "workshop", "drive", "self-test", "adjust"};
	return m < 5 ? n[m] : "unknown";
}

const char *ra_tester_guidance(const struct ra_tester_state *st)
{
	if (!(st->sensors & 1) && !(st->sensors & 2))
		return "no radar and no LiDAR data: check the sensors' connections";
	if (!(st->sensors & 1))
		return "no radar data: check the radar's CAN connection";
	if (!(st->sensors & 2))
		return "no LiDAR data: check the LiDAR's Ethernet connection";
	switch (st->daemon_state) {
	case 1:
		return "place the target at the next pose and hold it still until the progress moves on";
	case 2:
		return "enough poses: solving, keep the vehicle still";
	case 3:
		return "now drive straight on level road";
	default:
		return "";
	}
}

void ra_tester_correction(double pitch_deg, double roll_deg, char *buf, size_t len)
{
	if (!isfinite(pitch_deg) || !isfinite(roll_deg)) {
		snprintf(buf, len, "no correction: the angles are not available");
		return;
	}
	/* pitch > 0: the boresight below the horizon; roll > 0 raised the
	 * left side (radalign check's words, src/job/verdict.c) */
	snprintf(buf, len,
		 "turn the radar %s by %.2f deg (pitch %+.2f to 0) and roll it %s by %.2f deg, seen from behind it "
		 "looking along its boresight (roll %+.2f to 0)",
		 pitch_deg > 0 ? "up" : "down", fabs(pitch_deg), pitch_deg, roll_deg > 0 ? "counter-clockwise" : "clockwise",
		 fabs(roll_deg), roll_deg);
}
