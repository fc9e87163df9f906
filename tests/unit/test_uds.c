/* SPDX-License-Identifier: Apache-2.0 */
/* The UDS server engine byte for byte: every service and sub-function, every
 * negative response path, sessions and S3 on a fake clock, functional
 * addressing, the suppress-positive-response bit, pending requests (0x78),
 * multi-DID reads, the fixed-point encodings against hand-computed values,
 * the DTC status byte through operation cycles, and the ISO-TP driver's
 * argument checks (the host kernel has no CAN; real ISO-TP is the VM tier). */
#include "harness.h"

#include "diag/dtc.h"
#include "radalign/isotp.h"
#include "diag/daemon_state.h"
#include "diag/uds.h"
#include "util/hmac_sha256.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* ---- a fake daemon ---- */
static struct fake {
	int start_rc, stop_rc, clear_rc;
	int starts, stops, clears;
	uint8_t mode;
	uint32_t group;
} fk;

static int fk_start(void *ctx, uint8_t mode)
{
	struct fake *f = ctx;
	f->starts++;
	f->mode = mode;
	return f->start_rc;
}

static int fk_stop(void *ctx)
{
	struct fake *f = ctx;
	f->stops++;
	return f->stop_rc;
}

static int fk_clear(void *ctx, uint32_t group)
{
	struct fake *f = ctx;
	f->clears++;
	f->group = group;
	return f->clear_rc;
}

/* the random source and the files of 0x38 */
static struct fake_io {
	int random_rc, open_rc;
	uint8_t next_random;       /* seeds count up from here */
	const uint8_t *file;       /* served for either name */
	size_t file_len;
	char opened[32];
	int opens, closes;
	const uint8_t *closed;
} fio;

static int fk_random(void *ctx, uint8_t *buf, size_t n)
{
	(void)ctx;
	for (size_t i = 0; i < n; i++)
		buf[i] = fio.next_random++;
	return fio.random_rc;
}

static int fk_open(void *ctx, const char *name, const uint8_t **data, size_t *len)
{
	(void)ctx;
	fio.opens++;
	snprintf(fio.opened, sizeof fio.opened, "%s", name);
	if (fio.open_rc)
		return fio.open_rc;
	*data = fio.file;
	*len = fio.file_len;
	return 0;
}

static void fk_close(void *ctx, const uint8_t *data)
{
	(void)ctx;
	fio.closes++;
	fio.closed = data;
}

static const struct ra_uds_ops fk_ops = {.routine_start = fk_start, .routine_stop = fk_stop, .clear_dtcs = fk_clear,
					 .random = fk_random, .file_open = fk_open, .file_close = fk_close, .ctx = &fk};

static struct ra_uds_server srv;
static struct ra_uds_status st;
static uint8_t resp[8192];
static size_t rlen;

static size_t unhex(const char *hex, uint8_t *out)
{
	size_t n = 0;
	unsigned b;
	int used;
	while (sscanf(hex, " %2x%n", &b, &used) == 1) {
		out[n++] = (uint8_t)b;
		hex += used;
	}
	return n;
}

static const char *tohex(const uint8_t *p, size_t n)
{
	static char buf[3 * 600 + 1];
	size_t k = 0;
	for (size_t i = 0; i < n && i < 600; i++)
		k += (size_t)snprintf(buf + k, sizeof buf - k, "%s%02X", i ? " " : "", p[i]);
	buf[k] = 0;
	return n ? buf : "(nothing)";
}

static size_t send_req(bool functional, double now, const char *hex, size_t cap)
{
	uint8_t req[4096];
	size_t n = unhex(hex, req);
	memset(resp, 0xEE, sizeof resp);
	rlen = ra_uds_handle(&srv, req, n, functional, now, resp, cap);
	return rlen;
}

/* The request gets exactly the expected response ("" for none). */
#define EXPECT_CAP(func, now, reqhex, resphex, cap)                                                            \
	do {                                                                                                   \
		uint8_t want_[4096];                                                                           \
		size_t wn_ = unhex(resphex, want_);                                                            \
		send_req(func, now, reqhex, cap);                                                              \
		CHECK(rlen == wn_ && !memcmp(resp, want_, wn_), "%s%s -> %s, want %s", (func) ? "functional " : "", \
		      reqhex, tohex(resp, rlen), wn_ ? resphex : "(nothing)");                                  \
	} while (0)
#define EXPECT(func, now, reqhex, resphex) EXPECT_CAP(func, now, reqhex, resphex, sizeof resp)
#define PHYS false
#define FUNC true

static void reset(void)
{
	memset(&fk, 0, sizeof fk);
	memset(&fio, 0, sizeof fio);
	memset(&st, 0, sizeof st);
	for (int i = 0; i < RA_DTC_COUNT; i++)
		ra_dtc_clear(&st.dtc_status[i]);
	ra_uds_init(&srv, &fk_ops, &st, 5.0, "radalign 0.1.0");
}

static void extended(double now)
{
	EXPECT(PHYS, now, "10 03", "50 03 00 32 01 F4");
}

static void test_session_control(void)
{
	reset();
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "starts in the default session");
	EXPECT(PHYS, 0, "22 F1 86", "62 F1 86 01");
	/* P2 50 ms in 1 ms, P2* 5000 ms in 10 ms */
	EXPECT(PHYS, 0, "10 01", "50 01 00 32 01 F4");
	EXPECT(PHYS, 0, "10 03", "50 03 00 32 01 F4");
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "extended");
	EXPECT(PHYS, 0, "22 F1 86", "62 F1 86 03");
	EXPECT(PHYS, 0, "10", "7F 10 13");
	EXPECT(PHYS, 0, "10 02", "7F 10 12");   /* programming: not here */
	EXPECT(PHYS, 0, "10 04", "7F 10 12");
	EXPECT(PHYS, 0, "10 7F", "7F 10 12");
	EXPECT(PHYS, 0, "10 03 00", "7F 10 13");
	EXPECT(PHYS, 0, "10 01 00", "7F 10 13");
	EXPECT(PHYS, 0, "10 81", "");           /* suppressed, still switched */
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "10 81 switched to default");
	EXPECT(PHYS, 0, "10 82", "7F 10 12");   /* the bit does not hide a negative response */
	EXPECT(FUNC, 0, "10 02", "");           /* 0x12 is quiet on functional */
	EXPECT(FUNC, 0, "10 03 00", "7F 10 13"); /* 0x13 is not */
	EXPECT(FUNC, 0, "10 03", "50 03 00 32 01 F4");
	EXPECT(FUNC, 0, "10 81", "");
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "functional 10 81");
}

static void test_tester_present(void)
{
	reset();
	EXPECT(PHYS, 0, "3E 00", "7E 00");
	EXPECT(PHYS, 0, "3E 80", "");
	EXPECT(PHYS, 0, "3E 01", "7F 3E 12");
	EXPECT(PHYS, 0, "3E 81", "7F 3E 12");
	EXPECT(PHYS, 0, "3E", "7F 3E 13");
	EXPECT(PHYS, 0, "3E 00 00", "7F 3E 13");
	EXPECT(FUNC, 0, "3E 00", "7E 00");
	EXPECT(FUNC, 0, "3E 80", "");
	EXPECT(FUNC, 0, "3E 01", "");
	EXPECT(FUNC, 0, "3E", "7F 3E 13");
}

static void test_unknown_services(void)
{
	reset();
	EXPECT(PHYS, 0, "11 01", "7F 11 11");   /* ECUReset: not supported */
	EXPECT(PHYS, 0, "27 01", "7F 27 7F");   /* SecurityAccess: the extended session only */
	EXPECT(PHYS, 0, "38 04 00 01 61 00", "7F 38 7F");
	EXPECT(PHYS, 0, "2E A1 00 00", "7F 2E 11");
	EXPECT(PHYS, 0, "85", "7F 85 11");
	EXPECT(PHYS, 0, "00", "7F 00 11");
	EXPECT(PHYS, 0, "7F 22 11", "7F 7F 11");
	EXPECT(FUNC, 0, "11 01", "");
	EXPECT(FUNC, 0, "AA", "");
	EXPECT(PHYS, 0, "", "");                 /* nothing to answer */
	/* a buffer too small for even a negative response gets nothing */
	EXPECT_CAP(PHYS, 0, "11 01", "", 2);
	EXPECT_CAP(PHYS, 0, "11 01", "7F 11 11", 3);
	EXPECT_CAP(PHYS, 0, "3E 00", "", 0);
	EXPECT_CAP(PHYS, 0, "3E 00", "7E 00", 2);
	EXPECT_CAP(PHYS, 0, "3E 00", "", 1);               /* too long, and no room to say so */
	EXPECT_CAP(PHYS, 0, "10 03", "7F 10 14", 5);        /* 6 bytes do not fit in 5 */
}

static void test_s3(void)
{
	reset();
	CHECK(ra_uds_next_deadline(&srv) < 0, "no deadline in the default session");
	extended(100.0);
	CHECK_NEAR(ra_uds_next_deadline(&srv), 105.0, 1e-9, "S3 deadline");
	EXPECT(PHYS, 104.9, "3E 00", "7E 00");
	CHECK_NEAR(ra_uds_next_deadline(&srv), 109.9, 1e-9, "TesterPresent restarts S3");
	EXPECT(FUNC, 109.0, "3E 80", "");
	CHECK_NEAR(ra_uds_next_deadline(&srv), 114.0, 1e-9, "a functional TesterPresent too");
	ra_uds_tick(&srv, 113.99);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "still extended before S3");
	EXPECT(PHYS, 110.0, "22 A1 02", "62 A1 02 00 00 00 00 00 00"); /* any request restarts it */
	ra_uds_tick(&srv, 114.99);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "S3 from the last request");
	ra_uds_tick(&srv, 115.0);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "S3 expired: default");
	CHECK(ra_uds_next_deadline(&srv) < 0, "no deadline after S3");
	/* handle ticks by itself: a late request finds the default session */
	extended(200.0);
	EXPECT(PHYS, 205.5, "31 03 F0 A1", "7F 31 7F");
	/* an unknown service is still a request and restarts S3 */
	extended(300.0);
	EXPECT(PHYS, 304.0, "11 01", "7F 11 11");
	ra_uds_tick(&srv, 308.0);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "any request restarts S3");
	/* a non-positive timeout falls back to 5 s */
	ra_uds_init(&srv, &fk_ops, &st, 0, "x");
	extended(0);
	CHECK_NEAR(ra_uds_next_deadline(&srv), 5.0, 1e-9, "default S3 5 s");
	/* a custom one */
	ra_uds_init(&srv, &fk_ops, &st, 2.0, "x");
	extended(0);
	ra_uds_tick(&srv, 1.99);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "S3 2 s: not yet");
	ra_uds_tick(&srv, 2.0);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "S3 2 s");
}

static void test_routine(void)
{
	reset();
	/* default session: the whole service is unavailable, before any other check */
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 7F");
	EXPECT(PHYS, 0, "31", "7F 31 7F");
	EXPECT(PHYS, 0, "31 03 F0 A1", "7F 31 7F");
	EXPECT(FUNC, 0, "31 01 F0 A1 01", "");
	CHECK(fk.starts == 0, "nothing started in the default session");

	extended(0);
	EXPECT(PHYS, 0, "31", "7F 31 13");
	EXPECT(PHYS, 0, "31 04 F0 A1", "7F 31 12");
	EXPECT(PHYS, 0, "31 00 F0 A1", "7F 31 12");
	EXPECT(PHYS, 0, "31 01 F0", "7F 31 13");
	EXPECT(PHYS, 0, "31 01 12 34 01", "7F 31 31");
	EXPECT(PHYS, 0, "31 03 F0 A2", "7F 31 31");
	EXPECT(FUNC, 0, "31 01 12 34 01", "");
	EXPECT(FUNC, 0, "31 05 F0 A1", "");
	EXPECT(PHYS, 0, "31 01 F0 A1", "7F 31 13");       /* no mode */
	EXPECT(PHYS, 0, "31 01 F0 A1 01 00", "7F 31 13");
	EXPECT(PHYS, 0, "31 02 F0 A1 00", "7F 31 13");
	EXPECT(PHYS, 0, "31 03 F0 A1 00", "7F 31 13");
	/* results and stop before a start */
	EXPECT(PHYS, 0, "31 03 F0 A1", "7F 31 24");
	EXPECT(PHYS, 0, "31 02 F0 A1", "7F 31 24");
	EXPECT(FUNC, 0, "31 03 F0 A1", "7F 31 24");
	/* modes */
	EXPECT(PHYS, 0, "31 01 F0 A1 00", "7F 31 31");
	EXPECT(PHYS, 0, "31 01 F0 A1 05", "7F 31 31"); /* 4: the adjustment */
	EXPECT(PHYS, 0, "31 01 F0 A1 FF", "7F 31 31");
	CHECK(fk.starts == 0, "refused starts never reach the daemon");
	/* the daemon refuses */
	fk.start_rc = RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 22");
	EXPECT(FUNC, 0, "31 01 F0 A1 01", "7F 31 22");
	fk.start_rc = -5; /* not an answer: general reject, not success */
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 10");
	fk.start_rc = 0x05;
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 10");
	fk.start_rc = 0;
	fk.starts = 0;
	for (uint8_t m = RA_ROUTINE_WORKSHOP; m <= RA_ROUTINE_SELFTEST; m++) {
		char req[32];
		snprintf(req, sizeof req, "31 01 F0 A1 %02X", m);
		EXPECT(PHYS, 0, req, "71 01 F0 A1");
		CHECK(fk.mode == m, "mode %u passed on", m);
	}
	CHECK(fk.starts == 3, "three starts");
	st.routine_state = RA_ROUTINE_RUNNING;
	st.routine_mode = RA_ROUTINE_WORKSHOP;
	st.progress_pct = 40;
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 24"); /* already running */
	EXPECT(PHYS, 0, "31 03 F0 A1", "71 03 F0 A1 01 28 00 FF 80 00 80 00 FF FF FF FF");
	EXPECT(PHYS, 0, "31 83 F0 A1", "");           /* suppress bit on results */
	/* stop */
	fk.stop_rc = RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	EXPECT(PHYS, 0, "31 02 F0 A1", "7F 31 22");
	fk.stop_rc = 0;
	EXPECT(PHYS, 0, "31 02 F0 A1", "71 02 F0 A1");
	CHECK(fk.stops == 2, "stops reached the daemon");
	st.routine_state = RA_ROUTINE_ABORTED;
	st.detail = RA_DETAIL_STOPPED;
	EXPECT(PHYS, 0, "31 02 F0 A1", "7F 31 24");   /* not running */
	EXPECT(PHYS, 0, "31 03 F0 A1", "71 03 F0 A1 03 28 0A FF 80 00 80 00 FF FF FF FF");
	/* the suppress bit: the start happens, the answer does not */
	fk.starts = 0;
	EXPECT(PHYS, 0, "31 81 F0 A1 02", "");
	CHECK(fk.starts == 1 && fk.mode == 2, "31 81 started");
	EXPECT(PHYS, 0, "31 81 F0 A1 09", "7F 31 31"); /* negative answers stay */
	EXPECT(PHYS, 0, "31 81 12 34 01", "7F 31 31");
	EXPECT(FUNC, 0, "31 81 F0 A1 01", "");
	/* a finished routine with a result: the record byte by byte */
	st.routine_state = RA_ROUTINE_COMPLETED;
	st.progress_pct = 100;
	st.detail = RA_DETAIL_NONE;
	st.have_result = true;
	st.verdict = RA_VERDICT_FAIL;
	st.pitch_deg = 4.87;
	st.roll_deg = -0.84;
	st.pitch_sigma_deg = 0.27;
	st.roll_sigma_deg = 0.09;
	/* 487 = 0x01E7, -84 = 0xFFAC, 27 = 0x1B, 9 */
	EXPECT(PHYS, 0, "31 03 F0 A1", "71 03 F0 A1 02 64 00 01 01 E7 FF AC 00 1B 00 09");
	/* 0x31 after going back to the default session */
	EXPECT(PHYS, 0, "10 01", "50 01 00 32 01 F4");
	EXPECT(PHYS, 0, "31 03 F0 A1", "7F 31 7F");
	/* no routine hooks: conditions not correct */
	ra_uds_init(&srv, NULL, &st, 5, "x");
	extended(0);
	st.routine_state = RA_ROUTINE_NOT_STARTED;
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 22");
	st.routine_state = RA_ROUTINE_RUNNING;
	EXPECT(PHYS, 0, "31 02 F0 A1", "7F 31 22");
}

static void test_fixed_point(void)
{
	reset();
	uint8_t rec[RA_UDS_ROUTINE_RECORD_LEN];
	st.have_result = true;
	st.verdict = RA_VERDICT_PASS;
	/* rounding half away from zero, clamping, NaN and negative σ */
	st.pitch_deg = 4.875;      /* 487.5 -> 488 = 0x01E8 */
	st.roll_deg = -0.125;      /* -12.5 -> -13 = 0xFFF3 */
	st.pitch_sigma_deg = 700;  /* 70000 -> 65534 = 0xFFFE */
	st.roll_sigma_deg = -1;    /* n/a */
	ra_uds_routine_record(&st, rec);
	CHECK(!memcmp(rec + 4, "\x01\xE8\xFF\xF3\xFF\xFE\xFF\xFF", 8), "record %s", tohex(rec, sizeof rec));
	st.pitch_deg = 400;        /* 40000 -> 32767 */
	st.roll_deg = -400;        /* -40000 -> -32767 (0x8000 is n/a) */
	st.pitch_sigma_deg = NAN;
	st.roll_sigma_deg = 0.004; /* 0.4 -> 0 */
	ra_uds_routine_record(&st, rec);
	CHECK(!memcmp(rec + 4, "\x7F\xFF\x80\x01\xFF\xFF\x00\x00", 8), "clamped %s", tohex(rec, sizeof rec));
	st.pitch_deg = NAN;
	st.roll_deg = INFINITY;
	ra_uds_routine_record(&st, rec);
	CHECK(!memcmp(rec + 4, "\x80\x00\x80\x00", 4), "NaN, inf: n/a %s", tohex(rec, sizeof rec));
	st.pitch_deg = 1e300;
	st.roll_deg = -1e300;
	ra_uds_routine_record(&st, rec);
	CHECK(!memcmp(rec + 4, "\x7F\xFF\x80\x01", 4), "huge clamped %s", tohex(rec, sizeof rec));

	/* the calibration DID: p in 0.1 mm, θ in 0.001° as int32 */
	st.calib[0] = 1.2345;      /* 12345 = 0x00003039 */
	st.calib[1] = -0.5;        /* -5000 = 0xFFFFEC78 */
	st.calib[2] = 0.3001;      /* 3001 = 0x00000BB9 */
	st.calib[3] = 1.5 * DEG;   /* 1500 = 0x000005DC */
	st.calib[4] = -0.25 * DEG; /* -250 = 0xFFFFFF06 */
	st.calib[5] = 90 * DEG;    /* 90000 = 0x00015F90 */
	EXPECT(PHYS, 0, "22 A1 01",
	       "62 A1 01 00 00 30 39 FF FF EC 78 00 00 0B B9 00 00 05 DC FF FF FF 06 00 01 5F 90");
	st.calib[0] = NAN;
	st.calib[1] = 1e9;         /* clamped to 0x7FFFFFFE */
	st.calib[2] = -1e9;        /* clamped to 0x80000000 */
	st.calib[3] = -180 * DEG;  /* -180000 = 0xFFFD40E0 */
	st.calib[4] = 0;
	st.calib[5] = 1e-7;        /* 0.0000057° -> 0 */
	EXPECT(PHYS, 0, "22 A1 01",
	       "62 A1 01 7F FF FF FF 7F FF FF FE 80 00 00 00 FF FD 40 E0 00 00 00 00 00 00 00 00");
}

static void test_read_data(void)
{
	reset();
	EXPECT(PHYS, 0, "22", "7F 22 13");
	EXPECT(PHYS, 0, "22 A1", "7F 22 13");
	EXPECT(PHYS, 0, "22 A1 00 F1", "7F 22 13");
	EXPECT(FUNC, 0, "22 A1", "7F 22 13");
	EXPECT(PHYS, 0, "22 12 34", "7F 22 31");
	EXPECT(PHYS, 0, "22 A1 06", "7F 22 31"); /* A103-A105: guidance, adjustment, yaw */
	EXPECT(PHYS, 0, "22 12 34 56 78", "7F 22 31");
	EXPECT(FUNC, 0, "22 12 34", "");
	/* more DIDs than allowed in one request */
	char big[3 * 2 * (RA_UDS_MAX_DIDS + 1) + 4] = "22";
	for (int i = 0; i <= RA_UDS_MAX_DIDS; i++)
		strcat(big, " F1 86");
	EXPECT(PHYS, 0, big, "7F 22 13");
	big[strlen(big) - 6] = 0; /* exactly the maximum */
	send_req(PHYS, 0, big, sizeof resp);
	CHECK(rlen == 1 + 3 * RA_UDS_MAX_DIDS && resp[0] == 0x62, "%d DIDs: %zu bytes", RA_UDS_MAX_DIDS, rlen);

	/* each DID byte by byte */
	st.daemon_state = RA_STATE_DRIVING;
	st.routine_state = RA_ROUTINE_RUNNING;
	st.routine_mode = RA_ROUTINE_DRIVE_ONLY;
	st.progress_pct = 42;
	st.detail = RA_DETAIL_NO_GROUND;
	st.radar_ok = true;
	EXPECT(PHYS, 0, "22 A1 02", "62 A1 02 03 01 02 2A 06 01");
	st.radar_ok = false;
	st.lidar_ok = true;
	EXPECT(PHYS, 0, "22 A1 02", "62 A1 02 03 01 02 2A 06 02");
	st.radar_ok = true;
	EXPECT(PHYS, 0, "22 A1 02", "62 A1 02 03 01 02 2A 06 03");
	/* no result yet: verdict and angles not available, counts as they are */
	st.n_poses = 34;
	st.n_ground = 120;
	EXPECT(PHYS, 0, "22 A1 00", "62 A1 00 FF 80 00 80 00 FF FF FF FF 00 22 00 78 00 00 00 00 FF");
	st.have_result = true;
	st.verdict = RA_VERDICT_INCONCLUSIVE;
	st.pitch_deg = -1.23;      /* -123 = 0xFF85 */
	st.roll_deg = 0.5;         /* 50 = 0x0032 */
	st.pitch_sigma_deg = 0.6;  /* 60 = 0x003C */
	st.roll_sigma_deg = 0.125; /* 12.5 -> 13 = 0x000D */
	st.result_time = 1700000000; /* 0x6553F100 */
	EXPECT(PHYS, 0, "22 A1 00", "62 A1 00 02 FF 85 00 32 00 3C 00 0D 00 22 00 78 65 53 F1 00 00");
	/* a routine started since: the same result, flagged previous in the last byte */
	st.validity = RA_RESULT_PREVIOUS;
	EXPECT(PHYS, 0, "22 A1 00", "62 A1 00 02 FF 85 00 32 00 3C 00 0D 00 22 00 78 65 53 F1 00 01");
	st.validity = RA_RESULT_CURRENT;
	/* the software version, as ASCII */
	EXPECT(PHYS, 0, "22 F1 95", "62 F1 95 72 61 64 61 6C 69 67 6E 20 30 2E 31 2E 30");
	/* several in one request, in the order asked, repeats included */
	EXPECT(PHYS, 0, "22 A1 02 F1 86 A1 02", "62 A1 02 03 01 02 2A 06 03 F1 86 01 A1 02 03 01 02 2A 06 03");
	send_req(PHYS, 0, "22 A1 00 A1 01 A1 02 F1 86 F1 95", sizeof resp);
	CHECK(rlen == 1 + 5 * 2 + RA_UDS_RESULT_DID_LEN + RA_UDS_CALIBRATION_DID_LEN + RA_UDS_STATE_DID_LEN + 1 + 14,
	      "every DID at once: %zu bytes", rlen);
	CHECK(resp[1] == 0xA1 && resp[2] == 0x00 && resp[3 + 18] == 0xA1 && resp[3 + 18 + 1] == 0x01, "DIDs in order");
	/* an unknown DID among known ones is left out */
	EXPECT(PHYS, 0, "22 12 34 F1 86", "62 F1 86 01");
	EXPECT(FUNC, 0, "22 12 34 F1 86", "62 F1 86 01");
	/* a response that does not fit: responseTooLong */
	EXPECT_CAP(PHYS, 0, "22 A1 01", "7F 22 14", 20);
	EXPECT_CAP(PHYS, 0, "22 F1 86", "62 F1 86 01", 4);
	EXPECT_CAP(PHYS, 0, "22 F1 86", "7F 22 14", 3);
	/* the encoder directly */
	uint8_t out[64];
	CHECK(ra_uds_did_read(&srv, 0x1234, out, sizeof out) == -ENOENT, "unknown DID");
	CHECK(ra_uds_did_read(&srv, RA_UDS_DID_RESULT, out, 17) == -ENOSPC, "too small");
	CHECK(ra_uds_did_read(&srv, RA_UDS_DID_RESULT, out, 18) == RA_UDS_RESULT_DID_LEN, "result length");
	CHECK(ra_uds_did_read(&srv, RA_UDS_DID_CALIBRATION, out, 64) == RA_UDS_CALIBRATION_DID_LEN, "calibration length");
	CHECK(ra_uds_did_read(&srv, RA_UDS_DID_STATE, out, 64) == RA_UDS_STATE_DID_LEN, "state length");
	/* a long version is cut at RA_UDS_SW_VERSION_MAX */
	char longv[100];
	memset(longv, 'v', sizeof longv - 1);
	longv[sizeof longv - 1] = 0;
	ra_uds_init(&srv, &fk_ops, &st, 5, longv);
	CHECK(ra_uds_did_read(&srv, RA_UDS_DID_SW_VERSION, out, 64) == RA_UDS_SW_VERSION_MAX, "version cut");
	ra_uds_init(&srv, &fk_ops, &st, 5, NULL);
	EXPECT(PHYS, 0, "22 F1 95", "62 F1 95");
}

static void set_dtcs(void)
{
	/* misaligned failed this cycle; not calibrated never tested; target
	 * seen (passed); LiDAR failed; radar never tested */
	for (int i = 0; i < RA_DTC_COUNT; i++)
		ra_dtc_clear(&st.dtc_status[i]);
	ra_dtc_report(&st.dtc_status[RA_DTC_MISALIGNED], true);
	ra_dtc_report(&st.dtc_status[RA_DTC_TARGET_NOT_SEEN], false);
	ra_dtc_report(&st.dtc_status[RA_DTC_LIDAR_MISSING], true);
}

static void test_read_dtcs(void)
{
	reset();
	set_dtcs();
	/* statuses: 2F 50 00 2F 50 */
	EXPECT(PHYS, 0, "19 01 08", "59 01 7F 01 00 02");
	EXPECT(PHYS, 0, "19 01 FF", "59 01 7F 01 00 04");
	EXPECT(PHYS, 0, "19 01 40", "59 01 7F 01 00 02");
	EXPECT(PHYS, 0, "19 01 80", "59 01 7F 01 00 00"); /* WIR: not supported */
	EXPECT(PHYS, 0, "19 01 00", "59 01 7F 01 00 00");
	EXPECT(PHYS, 0, "19 02 08", "59 02 7F 5A 10 78 2F DA 12 87 2F");
	EXPECT(PHYS, 0, "19 02 50", "59 02 7F 5A 10 54 50 DA 11 87 50");
	EXPECT(PHYS, 0, "19 02 80", "59 02 7F");
	EXPECT(PHYS, 0, "19 02 FF", "59 02 7F 5A 10 78 2F 5A 10 54 50 DA 12 87 2F DA 11 87 50");
	/* every supported DTC, matching or not */
	EXPECT(PHYS, 0, "19 0A", "59 0A 7F 5A 10 78 2F 5A 10 54 50 5A 10 97 00 DA 12 87 2F DA 11 87 50");
	EXPECT(PHYS, 0, "19", "7F 19 13");
	EXPECT(PHYS, 0, "19 01", "7F 19 13");
	EXPECT(PHYS, 0, "19 02", "7F 19 13");
	EXPECT(PHYS, 0, "19 02 08 00", "7F 19 13");
	EXPECT(PHYS, 0, "19 0A 00", "7F 19 13");
	EXPECT(PHYS, 0, "19 03", "7F 19 12");
	EXPECT(PHYS, 0, "19 06 5A 10 78 01", "7F 19 12");
	EXPECT(FUNC, 0, "19 03", "");
	EXPECT(FUNC, 0, "19 02 08", "59 02 7F 5A 10 78 2F DA 12 87 2F");
	EXPECT(PHYS, 0, "19 82 08", "");   /* suppress bit honoured */
	EXPECT(PHYS, 0, "19 8A 00", "7F 19 13");
	EXPECT_CAP(PHYS, 0, "19 0A", "7F 19 14", 10);
	EXPECT_CAP(PHYS, 0, "19 02 08", "59 02 7F 5A 10 78 2F DA 12 87 2F", 11);
	EXPECT_CAP(PHYS, 0, "19 02 08", "7F 19 14", 10);
	/* the same in the extended session */
	extended(0);
	EXPECT(PHYS, 0, "19 01 08", "59 01 7F 01 00 02");
}

static void test_clear_dtcs(void)
{
	reset();
	set_dtcs();
	EXPECT(PHYS, 0, "14", "7F 14 13");
	EXPECT(PHYS, 0, "14 FF FF", "7F 14 13");
	EXPECT(PHYS, 0, "14 FF FF FF 00", "7F 14 13");
	EXPECT(PHYS, 0, "14 12 34 56", "7F 14 31");
	EXPECT(PHYS, 0, "14 C0 00 00", "7F 14 31"); /* a functional group we do not have */
	EXPECT(FUNC, 0, "14 12 34 56", "");
	CHECK(fk.clears == 0, "refused clears never reach the daemon");
	/* the daemon refuses: nothing changes */
	fk.clear_rc = RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	EXPECT(PHYS, 0, "14 FF FF FF", "7F 14 22");
	CHECK(st.dtc_status[RA_DTC_MISALIGNED] == 0x2F, "unchanged after a refusal");
	/* one DTC */
	fk.clear_rc = 0;
	EXPECT(PHYS, 0, "14 5A 10 78", "54");
	CHECK(fk.group == 0x5A1078, "group passed on: %06X", fk.group);
	CHECK(st.dtc_status[RA_DTC_MISALIGNED] == 0x50 && st.dtc_status[RA_DTC_LIDAR_MISSING] == 0x2F, "one cleared");
	/* all, functionally (a tester clearing the whole vehicle) */
	EXPECT(FUNC, 0, "14 FF FF FF", "54");
	CHECK(fk.group == RA_DTC_GROUP_ALL, "all");
	int all50 = 1;
	for (int i = 0; i < RA_DTC_COUNT; i++)
		all50 &= st.dtc_status[i] == 0x50;
	CHECK(all50, "all cleared to 0x50");
	EXPECT(PHYS, 0, "19 02 2F", "59 02 7F");
	/* no hook: the engine's copy is cleared */
	ra_uds_init(&srv, NULL, &st, 5, "x");
	set_dtcs();
	EXPECT(PHYS, 0, "14 FF FF FF", "54");
	CHECK(st.dtc_status[RA_DTC_LIDAR_MISSING] == 0x50, "cleared without a hook");
}

static void test_pending(void)
{
	reset();
	set_dtcs();
	uint8_t out[16];
	CHECK(ra_uds_complete(&srv, 0, 0, out, sizeof out) == 0, "complete with nothing pending");
	CHECK(ra_uds_poll(&srv, 0, out, sizeof out) == 0, "poll with nothing pending");
	extended(10.0);
	/* a clear the daemon finishes later */
	fk.clear_rc = RA_UDS_PENDING;
	EXPECT(PHYS, 10.0, "14 FF FF FF", "7F 14 78");
	CHECK(ra_uds_pending(&srv), "pending");
	CHECK(st.dtc_status[RA_DTC_MISALIGNED] == 0x2F, "not cleared before the daemon says so");
	CHECK_NEAR(ra_uds_next_deadline(&srv), 10.0 + RA_UDS_PENDING_REPEAT_S, 1e-9, "0x78 repeat deadline");
	/* others wait; TesterPresent is served */
	EXPECT(PHYS, 10.1, "22 F1 86", "7F 22 21");
	EXPECT(PHYS, 10.1, "14 FF FF FF", "7F 14 21");
	EXPECT(FUNC, 10.1, "11 01", "7F 11 21");
	EXPECT(PHYS, 10.2, "3E 00", "7E 00");
	EXPECT(FUNC, 10.2, "3E 80", "");
	CHECK(fk.clears == 1, "one clear");
	/* 0x78 again before P2* runs out */
	CHECK(ra_uds_poll(&srv, 13.9, out, sizeof out) == 0, "no repeat yet");
	size_t n = ra_uds_poll(&srv, 14.0, out, sizeof out);
	CHECK(n == 3 && out[0] == 0x7F && out[1] == 0x14 && out[2] == 0x78, "repeated 0x78: %s", tohex(out, n));
	CHECK_NEAR(ra_uds_next_deadline(&srv), 18.0, 1e-9, "next repeat");
	/* S3 does not run out while the request waits */
	ra_uds_tick(&srv, 30.0);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "no S3 while pending");
	/* the daemon asks for more time */
	n = ra_uds_complete(&srv, RA_UDS_PENDING, 30.0, out, sizeof out);
	CHECK(n == 3 && out[2] == 0x78 && ra_uds_pending(&srv), "complete(0x78) keeps waiting");
	n = ra_uds_complete(&srv, 0, 31.0, out, sizeof out);
	CHECK(n == 1 && out[0] == 0x54, "final positive: %s", tohex(out, n));
	CHECK(!ra_uds_pending(&srv), "done");
	CHECK(st.dtc_status[RA_DTC_MISALIGNED] == 0x50 && st.dtc_status[RA_DTC_LIDAR_MISSING] == 0x50, "cleared now");
	CHECK(ra_uds_complete(&srv, 0, 31.0, out, sizeof out) == 0, "nothing pending any more");
	CHECK_NEAR(ra_uds_next_deadline(&srv), 36.0, 1e-9, "S3 restarts at the final answer");
	ra_uds_tick(&srv, 35.9);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_EXTENDED, "S3 from the final answer");
	ra_uds_tick(&srv, 36.0);
	CHECK(ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "then S3");

	/* a pending clear that fails */
	set_dtcs();
	EXPECT(PHYS, 40.0, "14 5A 10 78", "7F 14 78");
	n = ra_uds_complete(&srv, RA_UDS_NRC_CONDITIONS_NOT_CORRECT, 40.5, out, sizeof out);
	CHECK(n == 3 && out[0] == 0x7F && out[1] == 0x14 && out[2] == 0x22, "final NRC: %s", tohex(out, n));
	CHECK(st.dtc_status[RA_DTC_MISALIGNED] == 0x2F, "a failed clear clears nothing");
	EXPECT(PHYS, 41.0, "14 5A 10 78", "7F 14 78");
	n = ra_uds_complete(&srv, -EIO, 41.5, out, sizeof out);
	CHECK(n == 3 && out[2] == 0x10, "a bogus rc: general reject");
	/* functional: the 0x78 and the final answer still go out */
	EXPECT(FUNC, 42.0, "14 FF FF FF", "7F 14 78");
	n = ra_uds_complete(&srv, 0, 42.5, out, sizeof out);
	CHECK(n == 1 && out[0] == 0x54, "functional pending clear completes");

	/* a pending start with the suppress bit: after 0x78 the positive goes out */
	extended(50.0);
	fk.start_rc = RA_UDS_PENDING;
	EXPECT(PHYS, 50.0, "31 81 F0 A1 01", "7F 31 78");
	n = ra_uds_complete(&srv, 0, 50.5, out, sizeof out);
	CHECK(n == 4 && !memcmp(out, "\x71\x01\xF0\xA1", 4), "final start response: %s", tohex(out, n));
	/* and a pending stop */
	st.routine_state = RA_ROUTINE_RUNNING;
	fk.stop_rc = RA_UDS_PENDING;
	EXPECT(PHYS, 51.0, "31 02 F0 A1", "7F 31 78");
	n = ra_uds_complete(&srv, 0, 51.2, out, sizeof out);
	CHECK(n == 4 && !memcmp(out, "\x71\x02\xF0\xA1", 4), "final stop response: %s", tohex(out, n));
	/* a final answer that does not fit the buffer is not cut */
	fk.stop_rc = RA_UDS_PENDING;
	EXPECT(PHYS, 52.0, "31 02 F0 A1", "7F 31 78");
	CHECK(ra_uds_complete(&srv, 0, 52.1, out, 3) == 0 && !ra_uds_pending(&srv), "too small for the final");
}

static void test_dtc_status(void)
{
	uint8_t s = 0xFF;
	ra_dtc_clear(&s);
	CHECK(s == 0x50, "clear: 0x50, got %02X", s);
	ra_dtc_new_cycle(&s);
	CHECK(s == 0x50, "new cycle after clear: %02X", s);
	ra_dtc_report(&s, false);
	CHECK(s == 0x00, "passed: %02X", s);
	ra_dtc_report(&s, true);
	/* TF TFTOC PDTC CDTC TFSLC */
	CHECK(s == 0x2F, "failed: %02X", s);
	ra_dtc_report(&s, false);
	CHECK(s == 0x2E, "passed after a failure this cycle: %02X", s);
	ra_dtc_new_cycle(&s);
	/* failed last cycle: pending stays; TFTOC falls, TNCTOC rises */
	CHECK(s == 0x6C, "new cycle after a failing one: %02X", s);
	ra_dtc_new_cycle(&s);
	/* the last cycle never ran the test: pending stays */
	CHECK(s == 0x6C, "new cycle after an untested one: %02X", s);
	ra_dtc_report(&s, false);
	CHECK(s == 0x2C, "passed: %02X", s);
	ra_dtc_new_cycle(&s);
	/* a whole cycle passed: no longer pending; confirmed has no ageing */
	CHECK(s == 0x68, "new cycle after a passing one: %02X", s);
	ra_dtc_report(&s, true);
	CHECK(s == 0x2F, "failed again: %02X", s);
	ra_dtc_new_cycle(&s);
	CHECK(s == 0x6D, "testFailed survives the cycle: %02X", s);
	s = 0xFF;
	ra_dtc_report(&s, true);
	CHECK(s == 0x2F, "WIR never set: %02X", s);

	/* numbers, names, the display form */
	char buf[9];
	static const char *const want[RA_DTC_COUNT] = {"C1A10-78", "C1A10-54", "C1A10-97", "U1A12-87", "U1A11-87"};
	for (int i = 0; i < RA_DTC_COUNT; i++) {
		uint32_t c = ra_dtc_code((enum ra_dtc)i);
		CHECK(c && c <= 0xFFFFFF, "code %06X", c);
		CHECK(ra_dtc_find(c) == i, "find %06X", c);
		CHECK(!strcmp(ra_dtc_format(c, buf), want[i]), "format %06X: %s", c, buf);
		CHECK(ra_dtc_name((enum ra_dtc)i) && strlen(ra_dtc_name((enum ra_dtc)i)) > 3, "name");
		for (int j = 0; j < i; j++)
			CHECK(ra_dtc_code((enum ra_dtc)j) != c, "codes differ");
	}
	CHECK(ra_dtc_find(0x123456) == -ENOENT, "find unknown");
	CHECK(ra_dtc_code(RA_DTC_COUNT) == 0, "code out of range");
	CHECK(!strcmp(ra_dtc_format(0x012345, buf), "P0123-45"), "P code: %s", buf);
	CHECK(!strcmp(ra_dtc_format(0xBFFFFF, buf), "B3FFF-FF"), "B code: %s", buf);
	uint8_t stat[RA_DTC_COUNT] = {0x2F, 0x50, 0x00, 0x2F, 0x50}, out[32];
	CHECK(ra_dtc_count_matching(stat, 0x01) == 2, "count TF");
	CHECK(ra_dtc_records(stat, 0x01, false, out, 7) == -ENOSPC, "records no room");
	CHECK(ra_dtc_records(stat, 0x01, false, out, 8) == 8, "records");
	CHECK(ra_dtc_records(stat, 0, true, out, sizeof out) == 4 * RA_DTC_COUNT, "all records");
	CHECK(ra_dtc_records(stat, 0, false, out, 0) == 0, "none match");

	for (int d = 0; d < RA_DETAIL_COUNT; d++) {
		const char *t = ra_detail_text((enum ra_detail)d);
		CHECK(t && *t, "detail %d text", d);
		for (int e = 0; e < d; e++)
			CHECK(strcmp(t, ra_detail_text((enum ra_detail)e)), "detail texts differ");
	}
	CHECK(!strcmp(ra_detail_text(RA_DETAIL_TARGET_ENERGY_LOW), "target energy too low"), "energy text");
	CHECK(!strcmp(ra_detail_text(RA_DETAIL_COUNT), "unknown detail"), "unknown detail");
}

/* The ISO-TP driver's checks that need no kernel CAN: bad ids and options
 * are refused before any socket; on a kernel without CAN the socket call
 * says so. */
static void test_isotp_args(void)
{
	struct ra_uds_transport t;
	struct ra_isotp_opts o;
	ra_isotp_opts_default(&o);
	CHECK(o.padding == 0xCC && o.block_size == 0 && o.stmin == 0, "defaults");
	o.rx_id = 0x7B0;
	o.tx_id = 0x7B8;
	struct ra_isotp_opts bad = o;
	bad.rx_id = 0x800;
	CHECK(ra_isotp_open(&t, "vcan0", &bad) == -EINVAL && t.fd == -1, "11-bit id > 0x7FF");
	bad = o;
	bad.tx_id = bad.rx_id;
	CHECK(ra_isotp_open(&t, "vcan0", &bad) == -EINVAL, "rx == tx");
	bad = o;
	bad.rx_id = 0x20000000u | RA_ISOTP_EFF;
	CHECK(ra_isotp_open(&t, "vcan0", &bad) == -EINVAL, "29-bit id too large");
	bad = o;
	bad.padding = 0x100;
	CHECK(ra_isotp_open(&t, "vcan0", &bad) == -EINVAL, "padding byte");
	bad = o;
	bad.stmin = 0x80;
	CHECK(ra_isotp_open(&t, "vcan0", &bad) == -EINVAL, "reserved STmin");
	bad.stmin = 0xF9;
	int rc = ra_isotp_open(&t, "nosuchcan7", &bad);
	/* here: no CAN in the kernel; on a CAN kernel: no such interface */
	CHECK(rc == -EAFNOSUPPORT || rc == -ENODEV, "open without CAN: %d", rc);
	CHECK(t.fd == -1 && t.ops && !strcmp(t.ops->name, "isotp"), "closed state after failure");
	t.ops->close(&t);
	uint8_t b[8];
	CHECK(t.ops->recv(&t, b, sizeof b) == -EBADF && t.ops->send(&t, b, 1) == -EBADF, "closed transport");
	CHECK(ra_isotp_open(&t, "an-interface-name-too-long", &o) == -EINVAL, "long name");
	CHECK(ra_isotp_open(&t, "vcan0", NULL) == -EINVAL, "no options");
}


/* ---- identification DIDs ---- */
static void test_ident(void)
{
	reset();
	EXPECT(PHYS, 0, "22 F1 90", "7F 22 31"); /* not configured: not supported */
	EXPECT(PHYS, 0, "22 F1 87", "7F 22 31");
	ra_uds_set_ident(&srv, "WVWZZZ1KZAW000001", "4G0907561", "SN-42", "0.1.0");
	/* W V W Z Z Z 1 K Z A W 0 0 0 0 0 1 */
	EXPECT(PHYS, 0, "22 F1 90", "62 F1 90 57 56 57 5A 5A 5A 31 4B 5A 41 57 30 30 30 30 30 31");
	EXPECT(PHYS, 0, "22 F1 87", "62 F1 87 34 47 30 39 30 37 35 36 31");
	EXPECT(PHYS, 0, "22 F1 8C", "62 F1 8C 53 4E 2D 34 32");
	EXPECT(PHYS, 0, "22 F1 89", "62 F1 89 30 2E 31 2E 30");
	/* 0xF195 is the README's "radalign 0.1.0" */
	EXPECT(PHYS, 0, "22 F1 95", "62 F1 95 72 61 64 61 6C 69 67 6E 20 30 2E 31 2E 30");
	EXPECT(PHYS, 0, "22 F1 8C F1 89", "62 F1 8C 53 4E 2D 34 32 F1 89 30 2E 31 2E 30");
	/* a VIN that is not 17 characters is none; an empty part number too */
	ra_uds_set_ident(&srv, "WVWZZZ1KZAW00000", "", NULL, "0.1.0");
	EXPECT(PHYS, 0, "22 F1 90", "7F 22 31");
	EXPECT(PHYS, 0, "22 F1 87", "7F 22 31");
	EXPECT(PHYS, 0, "22 F1 8C", "7F 22 31");
	EXPECT(PHYS, 0, "22 F1 90 F1 89", "62 F1 89 30 2E 31 2E 30"); /* the unsupported one left out */
	/* a part number as long as the config allows (63) is sent whole */
	char part[100];
	memset(part, 'P', 63);
	part[63] = 0;
	ra_uds_set_ident(&srv, NULL, part, NULL, NULL);
	uint8_t out[100];
	CHECK(ra_uds_did_read(&srv, RA_UDS_DID_PART, out, sizeof out) == 63, "63-byte part number");
}

/* ---- SecurityAccess ---- */
static const uint8_t secret[] = "a key file's bytes\n";

/* the key for the seed in the last response (67 01 seed) */
static void key_for_seed(char hex[3 * 34 + 1])
{
	uint8_t k[32];
	ra_hmac_sha256(secret, sizeof secret - 1, resp + 2, RA_UDS_SEED_LEN, k);
	int n = sprintf(hex, "27 02");
	for (int i = 0; i < 32; i++)
		n += sprintf(hex + n, " %02X", k[i]);
}

static bool unlock(double now)
{
	char key[3 * 34 + 1];
	send_req(PHYS, now, "27 01", sizeof resp);
	if (rlen != 2 + RA_UDS_SEED_LEN || resp[0] != 0x67)
		return false;
	key_for_seed(key);
	send_req(PHYS, now, key, sizeof resp);
	return rlen == 2 && resp[0] == 0x67 && resp[1] == 0x02;
}

static const char zero_seed[] = "67 01 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00";
static const char bad_key[] = "27 02 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 "
			      "00 00 00 00 00";

static void test_security_off(void)
{
	reset();
	extended(0);
	/* no key: nothing is locked, the seed says so with zeros */
	EXPECT(PHYS, 0, "27 01", zero_seed);
	EXPECT(PHYS, 0, bad_key, "7F 27 24");
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "71 01 F0 A1");
	EXPECT(PHYS, 0, "14 FF FF FF", "54");
	CHECK(ra_uds_set_security(&srv, secret, 0, RA_UDS_SEC_ROUTINE) == -EINVAL, "an empty secret is refused");
	uint8_t big[RA_UDS_SECRET_MAX + 1] = {0};
	CHECK(ra_uds_set_security(&srv, big, sizeof big, RA_UDS_SEC_ROUTINE) == -EINVAL, "a secret too long is refused");
	CHECK(!srv.sec.enabled, "still off");
}

static void test_security_unlock(void)
{
	reset();
	CHECK(ra_uds_set_security(&srv, secret, sizeof secret - 1, RA_UDS_SEC_ROUTINE | RA_UDS_SEC_CLEAR) == 0, "on");
	EXPECT(PHYS, 0, "27 01", "7F 27 7F"); /* default session */
	extended(0);
	/* locked: the guarded services 0x33, the rest as before */
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "7F 31 33");
	EXPECT(PHYS, 0, "31 02 F0 A1", "7F 31 33");
	EXPECT(PHYS, 0, "31 03 F0 A1", "7F 31 24");
	EXPECT(PHYS, 0, "14 FF FF FF", "7F 14 33");
	EXPECT(PHYS, 0, "14 FF FF", "7F 14 33"); /* the service's security before its length */
	EXPECT(PHYS, 0, "19 01 FF", "59 01 7F 01 00 05");
	CHECK(fk.starts == 0 && fk.clears == 0, "nothing reached the daemon");
	/* formats */
	EXPECT(PHYS, 0, "27", "7F 27 13");
	EXPECT(PHYS, 0, "27 01 00", "7F 27 13");
	EXPECT(PHYS, 0, "27 03", "7F 27 12");
	EXPECT(PHYS, 0, "27 02 00", "7F 27 13");
	EXPECT(PHYS, 0, bad_key, "7F 27 24"); /* no seed asked for */
	/* the seed from the random source, the key HMAC-SHA-256 over it */
	EXPECT(PHYS, 0, "27 01", "67 01 00 01 02 03 04 05 06 07 08 09 0A 0B 0C 0D 0E 0F");
	EXPECT(PHYS, 0, "27 01", "67 01 10 11 12 13 14 15 16 17 18 19 1A 1B 1C 1D 1E 1F"); /* a fresh one */
	char key[3 * 34 + 1];
	key_for_seed(key);
	EXPECT(PHYS, 0, key, "67 02");
	EXPECT(PHYS, 0, key, "7F 27 24"); /* a seed answers once */
	EXPECT(PHYS, 0, "27 01", zero_seed); /* unlocked */
	EXPECT(PHYS, 0, "31 01 F0 A1 01", "71 01 F0 A1");
	EXPECT(PHYS, 0, "14 FF FF FF", "54");
	CHECK(fk.starts == 1 && fk.clears == 1, "the daemon did both");
	/* a functional request is never unlocked, and never unlocks */
	EXPECT(FUNC, 0, "14 FF FF FF", "7F 14 33");
	EXPECT(FUNC, 0, "27 01", "");
	EXPECT(FUNC, 0, "27 02", "");
	CHECK(fk.clears == 1, "the functional clear did nothing");
	/* the unlock ends with the session: a session transition */
	EXPECT(PHYS, 1, "10 03", "50 03 00 32 01 F4");
	EXPECT(PHYS, 1, "14 FF FF FF", "7F 14 33");
	/* ... and S3 */
	CHECK(unlock(2), "unlocked again");
	EXPECT(PHYS, 2, "14 FF FF FF", "54");
	EXPECT(PHYS, 7.5, "10 03", "50 03 00 32 01 F4");
	EXPECT(PHYS, 7.5, "14 FF FF FF", "7F 14 33");
	/* the random source failing: no seed */
	fio.random_rc = -EIO;
	EXPECT(PHYS, 8, "27 01", "7F 27 22");
	EXPECT(PHYS, 8, bad_key, "7F 27 24");
	fio.random_rc = 0;
	/* only the routine guarded: a clear is open */
	ra_uds_set_security(&srv, secret, sizeof secret - 1, RA_UDS_SEC_ROUTINE);
	EXPECT(PHYS, 8, "14 FF FF FF", "54");
	EXPECT(PHYS, 8, "31 01 F0 A1 01", "7F 31 33");
}

static void test_security_attempts(void)
{
	reset();
	ra_uds_set_security(&srv, secret, sizeof secret - 1, RA_UDS_SEC_ROUTINE);
	extended(0);
	EXPECT(PHYS, 0, "27 01", "67 01 00 01 02 03 04 05 06 07 08 09 0A 0B 0C 0D 0E 0F");
	EXPECT(PHYS, 0, bad_key, "7F 27 35");
	EXPECT(PHYS, 0, bad_key, "7F 27 24");
	send_req(PHYS, 1, "27 01", sizeof resp);
	EXPECT(PHYS, 1, bad_key, "7F 27 35");
	send_req(PHYS, 2, "27 01", sizeof resp);
	EXPECT(PHYS, 2, bad_key, "7F 27 36"); /* the third */
	EXPECT(PHYS, 2, "27 01", "7F 27 37");
	EXPECT(PHYS, 3, bad_key, "7F 27 37");
	/* a new session does not end the delay */
	EXPECT(PHYS, 4, "10 03", "50 03 00 32 01 F4");
	EXPECT(PHYS, 8, "3E 00", "7E 00");
	EXPECT(PHYS, 11.9, "27 01", "7F 27 37");
	/* 10 s after the third: a seed again, and a fresh count */
	send_req(PHYS, 12.0, "27 01", sizeof resp);
	CHECK(rlen == 18 && resp[0] == 0x67, "a seed after the delay: %s", tohex(resp, rlen));
	EXPECT(PHYS, 12.0, bad_key, "7F 27 35");
	CHECK(unlock(12.5), "the right key after the delay");
	EXPECT(PHYS, 12.5, "31 01 F0 A1 01", "71 01 F0 A1");
	/* a success resets the count */
	EXPECT(PHYS, 13, "10 03", "50 03 00 32 01 F4");
	for (int i = 0; i < 2; i++) {
		send_req(PHYS, 13, "27 01", sizeof resp);
		EXPECT(PHYS, 13, bad_key, "7F 27 35");
	}
	/* a wrong key one bit off the right one */
	send_req(PHYS, 13, "27 01", sizeof resp);
	char key[3 * 34 + 1];
	key_for_seed(key);
	key[strlen(key) - 1] ^= 1;
	EXPECT(PHYS, 13, key, "7F 27 36");
}

/* ---- RequestFileTransfer, TransferData, RequestTransferExit ---- */
static uint8_t file[RA_UDS_XFER_BLOCK * 258 + 100];

/* "38 04 00 LL <name> 00" */
static const char *rft(const char *name, unsigned dfi)
{
	static char buf[600];
	size_t n = strlen(name);
	int k = sprintf(buf, "38 04 %02zX %02zX", n >> 8, n & 0xFF);
	for (size_t i = 0; i < n; i++)
		k += sprintf(buf + k, " %02X", (unsigned char)name[i]);
	sprintf(buf + k, " %02X", dfi);
	return buf;
}

/* TransferData with this counter: the block's bytes are file[off..off+len) */
static bool block(double now, unsigned counter, size_t off, size_t len)
{
	char req[16];
	sprintf(req, "36 %02X", counter);
	send_req(PHYS, now, req, sizeof resp);
	return rlen == 2 + len && resp[0] == 0x76 && resp[1] == counter && !memcmp(resp + 2, file + off, len);
}

static void test_file_transfer_basics(void)
{
	reset();
	for (size_t i = 0; i < sizeof file; i++)
		file[i] = (uint8_t)(i * 7 + (i >> 9));
	fio.file = file;
	fio.file_len = 10000;
	EXPECT(PHYS, 0, rft("report.json", 0), "7F 38 7F");
	extended(0);
	EXPECT(FUNC, 0, "38 04 00 01 61 00", ""); /* never on the functional id */
	EXPECT(FUNC, 0, "36 01", "");
	EXPECT(FUNC, 0, "37", "");
	/* formats, names, modes */
	EXPECT(PHYS, 0, "38", "7F 38 13");
	EXPECT(PHYS, 0, "38 04 00 0B", "7F 38 13");
	EXPECT(PHYS, 0, "38 04 00 0B 72 65 70 6F 72 74 2E 6A 73 6F 6E", "7F 38 13"); /* no dataFormatIdentifier */
	EXPECT(PHYS, 0, "38 04 00 0C 72 65 70 6F 72 74 2E 6A 73 6F 6E 00", "7F 38 13");
	EXPECT(PHYS, 0, "38 01 00 01 61 00", "7F 38 31"); /* addFile */
	EXPECT(PHYS, 0, "38 05 00 01 61 00", "7F 38 31"); /* readDir */
	EXPECT(PHYS, 0, rft("report.txt", 0), "7F 38 31");
	EXPECT(PHYS, 0, rft("../report.json", 0), "7F 38 31");
	EXPECT(PHYS, 0, rft("/report.json", 0), "7F 38 31");
	EXPECT(PHYS, 0, rft("reports/report.json", 0), "7F 38 31");
	EXPECT(PHYS, 0, rft("report.json ", 0), "7F 38 31");
	EXPECT(PHYS, 0, rft("report.json", 0x11), "7F 38 31"); /* compressed, encrypted */
	CHECK(fio.opens == 0, "nothing opened for a name not served");
	EXPECT(PHYS, 0, "36 01", "7F 36 24");
	EXPECT(PHYS, 0, "37", "7F 37 24");
	/* the hook refuses */
	fio.open_rc = RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	EXPECT(PHYS, 0, rft("report.html", 0), "7F 38 22");
	CHECK(fio.opens == 1 && !strcmp(fio.opened, "report.html"), "asked for report.html");
	fio.open_rc = 0;
	/* too large: refused, the snapshot given back */
	fio.file_len = RA_UDS_FILE_MAX + 1;
	EXPECT(PHYS, 0, rft("report.json", 0), "7F 38 70");
	CHECK(fio.closes == 1 && fio.closed == file, "the oversized snapshot released");
	fio.file_len = 10000; /* 0x2710 */
	EXPECT(PHYS, 0, rft("report.json", 0), "78 04 02 0F FF 00 00 04 00 00 27 10 00 00 27 10");
	CHECK(!strcmp(fio.opened, "report.json"), "asked for report.json");
	EXPECT(PHYS, 0, rft("report.json", 0), "7F 38 22"); /* one at a time */
	EXPECT(PHYS, 0, "36", "7F 36 13");
	EXPECT(PHYS, 0, "36 01 00", "7F 36 13");
	EXPECT(PHYS, 0, "36 00", "7F 36 73");
	EXPECT(PHYS, 0, "36 02", "7F 36 73");
	CHECK(block(0, 0x01, 0, RA_UDS_XFER_BLOCK), "block 1: %s", tohex(resp, rlen < 8 ? rlen : 8));
	CHECK(rlen == RA_UDS_XFER_MAX_BLOCK_LEN, "a whole block is maxNumberOfBlockLength, %zu", rlen);
	CHECK(block(0, 0x01, 0, RA_UDS_XFER_BLOCK), "block 1 repeated");
	EXPECT(PHYS, 0, "36 03", "7F 36 73");
	EXPECT(PHYS, 0, "36 00", "7F 36 73");
	/* a buffer too small: 0x14 and the block not consumed */
	EXPECT_CAP(PHYS, 0, "36 02", "7F 36 14", 100);
	CHECK(block(0, 0x02, RA_UDS_XFER_BLOCK, RA_UDS_XFER_BLOCK), "block 2");
	CHECK(block(0, 0x03, 2 * RA_UDS_XFER_BLOCK, 10000 - 2 * RA_UDS_XFER_BLOCK), "block 3, the rest");
	CHECK(block(0, 0x03, 2 * RA_UDS_XFER_BLOCK, 10000 - 2 * RA_UDS_XFER_BLOCK), "block 3 repeated");
	EXPECT(PHYS, 0, "36 04", "7F 36 24"); /* all sent */
	CHECK(fio.closes == 1, "held until the exit");
	EXPECT(PHYS, 0, "37 00", "77"); /* a transferRequestParameterRecord is ignored */
	CHECK(fio.closes == 2 && fio.closed == file, "released at the exit");
	EXPECT(PHYS, 0, "37", "7F 37 24");
	EXPECT(PHYS, 0, "36 01", "7F 36 24");
	/* an empty file: nothing to transfer, the exit at once */
	fio.file_len = 0;
	EXPECT(PHYS, 0, rft("report.html", 0), "78 04 02 0F FF 00 00 04 00 00 00 00 00 00 00 00");
	EXPECT(PHYS, 0, "36 01", "7F 36 24");
	EXPECT(PHYS, 0, "37", "77");
}

static void test_file_transfer_ends(void)
{
	reset();
	fio.file = file;
	fio.file_len = 5000;
	extended(0);
	/* a tester that gives up early exits early */
	send_req(PHYS, 0, rft("report.json", 0), sizeof resp);
	CHECK(block(0, 0x01, 0, RA_UDS_XFER_BLOCK), "block 1");
	EXPECT(PHYS, 0, "37", "77");
	CHECK(fio.closes == 1, "released");
	/* a session transition ends the transfer */
	send_req(PHYS, 0, rft("report.json", 0), sizeof resp);
	extended(0);
	CHECK(fio.closes == 2, "released by 10 03");
	EXPECT(PHYS, 0, "36 01", "7F 36 24");
	/* ... and S3 */
	send_req(PHYS, 1, rft("report.json", 0), sizeof resp);
	ra_uds_tick(&srv, 6.5);
	CHECK(fio.closes == 3 && ra_uds_session(&srv) == RA_UDS_SESSION_DEFAULT, "released by S3");
	/* ... and the shutdown */
	extended(7);
	send_req(PHYS, 7, rft("report.json", 0), sizeof resp);
	ra_uds_fini(&srv);
	CHECK(fio.closes == 4, "released by ra_uds_fini");
	ra_uds_fini(&srv);
	CHECK(fio.closes == 4, "once");
}

/* the counter wraps 0xFF -> 0x00 and the file arrives whole, byte for byte */
static void test_file_transfer_wrap(void)
{
	reset();
	fio.file = file;
	fio.file_len = sizeof file; /* 259 blocks */
	extended(0);
	send_req(PHYS, 0, rft("report.html", 0), sizeof resp);
	CHECK(rlen == 16 && resp[0] == 0x78, "started: %s", tohex(resp, rlen));
	size_t off = 0, blocks = 0;
	bool ok = true;
	unsigned counter = 1;
	while (off < sizeof file) {
		size_t k = sizeof file - off < RA_UDS_XFER_BLOCK ? sizeof file - off : RA_UDS_XFER_BLOCK;
		if (counter == 0x00 && blocks == 255) {
			EXPECT(PHYS, 0, "36 01", "7F 36 73"); /* after 0xFF comes 0x00, not 0x01 */
		}
		ok &= block(0, counter, off, k);
		off += k;
		blocks++;
		counter = (counter + 1) & 0xFF;
	}
	CHECK(ok && blocks == 259, "%zu blocks, each the file's bytes in order", blocks);
	CHECK(counter == 0x04, "the counter wrapped: next %02X", counter);
	EXPECT(PHYS, 0, "36 04", "7F 36 24");
	EXPECT(PHYS, 0, "37", "77");
}

int main(void)
{
	test_session_control();
	test_tester_present();
	test_unknown_services();
	test_s3();
	test_routine();
	test_fixed_point();
	test_read_data();
	test_read_dtcs();
	test_clear_dtcs();
	test_pending();
	test_dtc_status();
	test_isotp_args();
	test_ident();
	test_security_off();
	test_security_unlock();
	test_security_attempts();
	test_file_transfer_basics();
	test_file_transfer_ends();
	test_file_transfer_wrap();
	return t_finish();
}
