/* SPDX-License-Identifier: Apache-2.0 */
/* diag/uds_tester, the tester's side, against a fake transport on a fake
 * clock that plays the daemon: scripted answers (0x78 pending, 0x21 busy,
 * NRCs, silence), SecurityAccess seed and key, the file transfer with its
 * block counter wrapping, TesterPresent's period, the whole routine driven
 * to its verdict, and the exit status of every outcome. */
#include "harness.h"

#include "diag/uds.h"
#include "diag/uds_tester.h"
#include "util/hmac_sha256.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define QMAX 8

struct fake;
typedef void (*serve_fn)(struct fake *f, const uint8_t *req, size_t n);

struct step {
	const char *req;  /* hex */
	const char *resp; /* hex answers separated by '|', each "+MS:" delayed; "" none */
};

struct fake {
	double now;
	const struct step *steps;
	size_t n_steps, at;
	serve_fn serve; /* instead of steps */
	struct {
		uint8_t b[RA_TESTER_MAX_MSG];
		size_t n;
		int delay_ms;
	} q[QMAX];
	size_t qn;
	unsigned sent, n_tp, mismatches;
	double tp_at[256];
	uint8_t last[RA_TESTER_MAX_MSG];
	size_t last_n;
	/* the fake daemon's */
	int polls, state_reads, starts, stops, unlock_steps, sensors_after;
	uint8_t seed[16];
	uint8_t *file;
	size_t file_len, block;
	uint8_t counter;
	volatile sig_atomic_t *cancel_at_poll;
	int cancel_poll;
};

static size_t unhex(const char *s, uint8_t *out, size_t cap)
{
	size_t n = 0;
	while (*s && *s != '|' && n < cap) {
		if (*s == ' ') {
			s++;
			continue;
		}
		unsigned v;
		sscanf(s, "%2x", &v);
		out[n++] = (uint8_t)v;
		s += 2;
	}
	return n;
}

static void push(struct fake *f, const uint8_t *b, size_t n, int delay_ms)
{
	if (f->qn == QMAX)
		return;
	memcpy(f->q[f->qn].b, b, n);
	f->q[f->qn].n = n;
	f->q[f->qn].delay_ms = delay_ms;
	f->qn++;
}

static void push_hex(struct fake *f, const char *s)
{
	while (*s) {
		int delay = 0;
		if (*s == '+') {
			delay = atoi(s + 1);
			s = strchr(s, ':') + 1;
		}
		uint8_t b[64];
		size_t n = unhex(s, b, sizeof b);
		push(f, b, n, delay);
		s = strchr(s, '|');
		if (!s)
			break;
		s++;
	}
}

static int f_send(void *ctx, const uint8_t *buf, size_t n)
{
	struct fake *f = ctx;
	if (n == 2 && buf[0] == 0x3E && buf[1] == 0x80) {
		if (f->n_tp < 256)
			f->tp_at[f->n_tp] = f->now;
		f->n_tp++;
		return 0;
	}
	f->sent++;
	memcpy(f->last, buf, n);
	f->last_n = n;
	if (f->serve) {
		f->serve(f, buf, n);
		return 0;
	}
	if (f->at >= f->n_steps) {
		f->mismatches++;
		return 0;
	}
	uint8_t want[64];
	size_t wn = unhex(f->steps[f->at].req, want, sizeof want);
	if (wn != n || memcmp(want, buf, n))
		f->mismatches++;
	push_hex(f, f->steps[f->at].resp);
	f->at++;
	return 0;
}

static int f_recv(void *ctx, uint8_t *buf, size_t cap, int timeout_ms)
{
	struct fake *f = ctx;
	if (!f->qn || f->q[0].delay_ms > timeout_ms) {
		f->now += timeout_ms / 1e3;
		if (f->qn)
			f->q[0].delay_ms -= timeout_ms;
		return -ETIMEDOUT;
	}
	f->now += f->q[0].delay_ms / 1e3;
	size_t n = f->q[0].n < cap ? f->q[0].n : cap;
	memcpy(buf, f->q[0].b, n);
	f->qn--;
	memmove(&f->q[0], &f->q[1], f->qn * sizeof f->q[0]);
	return (int)n;
}

static double f_now(void *ctx)
{
	return ((struct fake *)ctx)->now;
}

static void f_sleep(void *ctx, int ms)
{
	((struct fake *)ctx)->now += ms / 1e3;
}

static struct fake F;
static struct ra_tester T;

static void setup(const struct step *steps, size_t n, serve_fn serve)
{
	memset(&F, 0, sizeof F);
	F.now = 100.0;
	F.steps = steps;
	F.n_steps = n;
	F.serve = serve;
	struct ra_tester_io io = {.send = f_send, .recv = f_recv, .now = f_now, .sleep_ms = f_sleep, .ctx = &F};
	ra_tester_init(&T, &io);
}

#define SETUP(steps) setup(steps, sizeof steps / sizeof steps[0], NULL)

static void test_timing(void)
{
	uint8_t r[64];
	static const struct step ok[] = {{"22 F1 86", "62 F1 86 03"}};
	SETUP(ok);
	uint8_t req[3] = {0x22, 0xF1, 0x86};
	int m = ra_tester_request(&T, req, 3, r, sizeof r);
	CHECK(m == 4 && r[3] == 0x03, "plain answer: %d", m);

	static const struct step silent[] = {{"22 F1 86", ""}};
	SETUP(silent);
	m = ra_tester_request(&T, req, 3, r, sizeof r);
	CHECK(m == -ETIMEDOUT, "silence: %d", m);
	CHECK_NEAR(F.now - 100.0, 1.0, 1e-9, "given up after P2 = 1000 ms");

	/* 0x78 at once, then the answer 4 s later, and again: each within P2* */
	static const struct step pending[] = {{"14 FF FF FF", "7F 14 78|+4000:7F 14 78|+4500:54"}};
	SETUP(pending);
	uint8_t clr[4] = {0x14, 0xFF, 0xFF, 0xFF};
	m = ra_tester_request(&T, clr, 4, r, sizeof r);
	CHECK(m == 1 && r[0] == 0x54 && T.n_pending == 2, "pending twice, then 54: %d, %u pending", m, T.n_pending);
	static const struct step pending_lost[] = {{"14 FF FF FF", "7F 14 78|+5200:54"}};
	SETUP(pending_lost);
	m = ra_tester_request(&T, clr, 4, r, sizeof r);
	CHECK(m == -ETIMEDOUT, "0x78 and then nothing within P2* = 5 s: %d", m);
	CHECK_NEAR(F.now - 100.0, 5.0, 1e-9, "given up P2* after the 0x78");

	/* 0x21 twice, then served: three requests, the delay between */
	static const struct step busy[] = {{"22 A1 02", "7F 22 21"}, {"22 A1 02", "7F 22 21"}, {"22 A1 02", "62 A1 02 01 01 01 10 00 03"}};
	SETUP(busy);
	uint8_t st[3] = {0x22, 0xA1, 0x02};
	m = ra_tester_request(&T, st, 3, r, sizeof r);
	CHECK(m == 9 && F.sent == 3 && T.n_busy == 2 && !F.mismatches, "busy twice: %d, %u sent", m, F.sent);
	CHECK_NEAR(F.now - 100.0, 0.4, 1e-9, "two busy delays of 200 ms");
	static const struct step busy_forever[] = {{"22 A1 02", "7F 22 21"}, {"22 A1 02", "7F 22 21"}, {"22 A1 02", "7F 22 21"},
						   {"22 A1 02", "7F 22 21"}, {"22 A1 02", "7F 22 21"}, {"22 A1 02", "7F 22 21"}};
	SETUP(busy_forever);
	m = ra_tester_request(&T, st, 3, r, sizeof r);
	CHECK(m == -EREMOTEIO && T.nrc == 0x21 && F.sent == 6, "busy for good: %d nrc %02X, %u sent", m, T.nrc, F.sent);

	/* an NRC; an answer to another service (a late one) ignored */
	static const struct step nrc[] = {{"22 12 34", "7F 3E 12|7F 22 31"}};
	SETUP(nrc);
	uint8_t unk[3] = {0x22, 0x12, 0x34};
	m = ra_tester_request(&T, unk, 3, r, sizeof r);
	CHECK(m == -EREMOTEIO && T.nrc == 0x31 && T.nrc_sid == 0x22, "NRC 0x31: %d %02X", m, T.nrc);
}

static void test_session_keepalive(void)
{
	static const struct step s[] = {{"10 03", "50 03 00 32 01 F4"}, {"10 01", "50 01 00 32 01 F4"}};
	SETUP(s);
	CHECK(ra_tester_session(&T, 0x03) == 0 && T.keepalive, "extended session");
	for (int i = 0; i < 70; i++) { /* 7 s in 100 ms steps */
		F.now += 0.1;
		ra_tester_keepalive(&T);
	}
	CHECK(F.n_tp == 3, "3E 80 every 2 s over 7 s: %u", F.n_tp);
	for (unsigned k = 1; k < F.n_tp && k < 256; k++)
		CHECK_NEAR(F.tp_at[k] - F.tp_at[k - 1], 2.0, 0.1 + 1e-9, "TesterPresent period");
	CHECK(ra_tester_session(&T, 0x01) == 0 && !T.keepalive, "default session: no TesterPresent");
	static const struct step wrong[] = {{"10 03", "50 01 00 32 01 F4"}};
	SETUP(wrong);
	CHECK(ra_tester_session(&T, 0x03) == -EBADMSG, "an echo of another session");
}

static char hexbuf[200];
static const char *hex(const uint8_t *b, size_t n)
{
	for (size_t i = 0; i < n; i++)
		snprintf(hexbuf + 2 * i, 3, "%02X", b[i]);
	return hexbuf;
}

static void test_security(void)
{
	static const uint8_t keyfile[] = "workshop secret\n";
	uint8_t seed[16], key[32];
	for (int i = 0; i < 16; i++)
		seed[i] = (uint8_t)(0xA0 + i);
	ra_hmac_sha256(keyfile, sizeof keyfile - 1, seed, 16, key);
	char seed_resp[64], key_req[80];
	snprintf(seed_resp, sizeof seed_resp, "6701%s", hex(seed, 16));
	snprintf(key_req, sizeof key_req, "2702%s", hex(key, 32));
	struct step s[] = {{"27 01", seed_resp}, {key_req, "67 02"}, {"31 01 F0 A1 01", "71 01 F0 A1"}};
	SETUP(s);
	T.key = keyfile;
	T.key_len = sizeof keyfile - 1;
	int rc = ra_tester_start(&T, 1);
	CHECK(rc == 0 && F.at == 3 && !F.mismatches, "unlock with HMAC-SHA-256(key, seed), then start: %d, %u mismatches",
	      rc, F.mismatches);
	CHECK(T.unlocked, "unlocked");
	/* unlocked: the stop needs no second exchange */
	static const struct step stop[] = {{"31 02 F0 A1", "71 02 F0 A1"}};
	F.steps = stop, F.n_steps = 1, F.at = 0;
	CHECK(ra_tester_stop(&T) == 0 && !F.mismatches, "stop without unlocking again");

	static const struct step zero[] = {{"27 01", "67 01 00000000000000000000000000000000"}, {"14 FF FF FF", "54"}};
	SETUP(zero);
	T.key = keyfile, T.key_len = 4;
	CHECK(ra_tester_clear(&T) == 0 && !F.mismatches && F.sent == 2, "all-zero seed: already unlocked, no 27 02");

	struct step bad[] = {{"27 01", seed_resp}, {key_req, "7F 27 35"}};
	SETUP(bad);
	T.key = keyfile, T.key_len = sizeof keyfile - 1;
	rc = ra_tester_start(&T, 1);
	CHECK(rc == -EREMOTEIO && T.nrc == 0x35 && F.sent == 2, "invalid key: %d %02X, no start sent", rc, T.nrc);
	static const struct step delay[] = {{"27 01", "7F 27 37"}};
	SETUP(delay);
	T.key = keyfile, T.key_len = 2;
	rc = ra_tester_clear(&T);
	CHECK(rc == -EREMOTEIO && T.nrc == 0x37, "time delay not expired: %02X", T.nrc);

	static const struct step nokey[] = {{"31 01 F0 A1 01", "7F 31 33"}};
	SETUP(nokey);
	rc = ra_tester_start(&T, 1);
	CHECK(rc == -EREMOTEIO && T.nrc == 0x33, "no key: securityAccessDenied: %02X", T.nrc);
	CHECK(ra_tester_unlock(&T) == -ENOKEY, "unlock without a key");
}

static void test_decode(void)
{
	/* the README's example record */
	static const struct step s[] = {{"31 03 F0 A1", "71 03 F0 A1 02 64 00 01 01 E7 FF AC 00 1B 00 09"},
					{"31 03 F0 A1", "71 03 F0 A1 01 20 00 FF 7F FF 7F FF FF FF FF FF"},
					{"31 03 F0 A1", "71 03 F0 A1 02"},
					{"22 A1 00", "62 A1 00 01 01E7 FFAC 001B 0009 0007 0190 65000000 00"},
					{"19 02 FF", "59 02 7F 5A 10 78 2F DA 11 87 50"}};
	SETUP(s);
	struct ra_tester_record r;
	CHECK(ra_tester_results(&T, &r) == 0, "results");
	CHECK(r.state == 2 && r.progress == 100 && r.verdict == 1, "completed FAIL");
	CHECK_NEAR(r.pitch_deg, 4.87, 1e-9, "pitch");
	CHECK_NEAR(r.roll_deg, -0.84, 1e-9, "roll");
	CHECK_NEAR(r.pitch_sigma_deg, 0.27, 1e-9, "sigma pitch");
	CHECK_NEAR(r.roll_sigma_deg, 0.09, 1e-9, "sigma roll");
	CHECK(ra_tester_exit_status(&r) == 1, "FAIL: exit 1");
	CHECK(ra_tester_results(&T, &r) == 0 && isnan(r.pitch_deg) && isnan(r.roll_sigma_deg) && r.state == 1,
	      "running, angles not available");
	CHECK(ra_tester_results(&T, &r) == -EBADMSG, "a short record");
	struct ra_tester_result res;
	CHECK(ra_tester_read_result(&T, &res) == 0 && res.n_poses == 7 && res.n_ground == 400 && res.time == 0x65000000 &&
		      res.validity == 0 && res.verdict == 1,
	      "DID A100: %u poses, %u ground", res.n_poses, res.n_ground);
	struct ra_tester_dtc d[4];
	int n = ra_tester_dtcs(&T, d, 4);
	CHECK(n == 2 && d[0].code == 0x5A1078 && d[0].status == 0x2F && d[1].code == 0xDA1187 && d[1].status == 0x50,
	      "two DTCs: %d", n);
}

static void test_exit_status(void)
{
	struct {
		uint8_t state, verdict;
		int want;
	} c[] = {{2, 0, 0}, {2, 1, 1}, {2, 2, 3}, {2, 0xFF, 4}, {1, 0, 4}, {3, 0xFF, 4}, {4, 0xFF, 4}, {0, 0xFF, 4}, {2, 7, 4}};
	for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
		struct ra_tester_record r = {.state = c[k].state, .verdict = c[k].verdict};
		CHECK(ra_tester_exit_status(&r) == c[k].want, "state %u verdict %u: %d, want %d", c[k].state, c[k].verdict,
		      ra_tester_exit_status(&r), c[k].want);
	}
}

static void test_words(void)
{
	static const uint8_t known[] = {0x10, 0x11, 0x12, 0x13, 0x14, 0x21, 0x22, 0x24, 0x31, 0x33, 0x35, 0x36, 0x37, 0x78, 0x7E, 0x7F};
	for (size_t k = 0; k < sizeof known; k++)
		CHECK(strcmp(ra_tester_nrc_name(known[k]), "ISOSAEReserved") && strlen(ra_tester_nrc_sentence(known[k])) > 10,
		      "NRC %02X has a name and a sentence", known[k]);
	CHECK(!strcmp(ra_tester_nrc_name(0x33), "securityAccessDenied"), "0x33's name");
	CHECK(!strcmp(ra_tester_nrc_name(0x01), "ISOSAEReserved"), "an unknown code");
	char buf[200];
	ra_tester_correction(4.87, -0.84, buf, sizeof buf);
	CHECK(strstr(buf, "turn the radar up by 4.87 deg") && strstr(buf, "roll it clockwise by 0.84 deg"), "%s", buf);
	struct ra_tester_state st = {.daemon_state = 3, .sensors = 3};
	CHECK(strstr(ra_tester_guidance(&st), "drive straight"), "driving: %s", ra_tester_guidance(&st));
	st.sensors = 2;
	CHECK(strstr(ra_tester_guidance(&st), "no radar data"), "radar missing: %s", ra_tester_guidance(&st));
}

/* The fake daemon for the whole routine: sensors stream after a few
 * reads, the routine runs 8 polls, then completes with a PASS. */
static void daemon_serve(struct fake *f, const uint8_t *q, size_t n)
{
	uint8_t r[32];
	if (q[0] == 0x10) {
		push_hex(f, "50 03 00 32 01 F4");
	} else if (q[0] == 0x22 && n == 3 && q[1] == 0xA1 && q[2] == 0x02) {
		f->state_reads++;
		uint8_t running = f->starts && f->polls < 8;
		uint8_t s[] = {0x62, 0xA1, 0x02, running ? (f->polls < 4 ? 1 : 3) : 4, running ? 1 : (f->starts ? 2 : 0), 1,
			       (uint8_t)(f->polls * 12), 0, f->state_reads > f->sensors_after ? 3 : 1};
		push(f, s, sizeof s, 5);
	} else if (q[0] == 0x31 && q[1] == 0x01) {
		f->starts++;
		push_hex(f, (f->state_reads > f->sensors_after) ? "71 01 F0 A1" : "7F 31 22");
	} else if (q[0] == 0x31 && q[1] == 0x02) {
		f->stops++;
		push_hex(f, "71 02 F0 A1");
	} else if (q[0] == 0x31 && q[1] == 0x03) {
		f->polls++;
		if (f->cancel_at_poll && f->polls == f->cancel_poll)
			*f->cancel_at_poll = 1;
		bool done = f->polls > 8;
		uint8_t rec[] = {0x71, 0x03, 0xF0, 0xA1, done ? 2 : 1, done ? 100 : (uint8_t)(f->polls * 12), 0, done ? 0 : 0xFF,
				 0x00, 0x2A, 0xFF, 0xF6, 0x00, 0x0C, 0x00, 0x05};
		memcpy(r, rec, sizeof rec);
		push(f, r, sizeof rec, 5);
	} else if (q[0] == 0x22 && q[1] == 0xA1 && q[2] == 0x00) {
		push_hex(f, "62 A1 00 00 002A FFF6 000C 0005 0009 0190 65000000 00");
	} else {
		uint8_t nrc[3] = {0x7F, q[0], 0x11};
		push(f, nrc, 3, 0);
	}
}

static int progress_calls, progress_waits;
static void on_progress(void *ctx, const struct ra_tester_progress *p)
{
	(void)ctx;
	progress_calls++;
	if (p->phase == RA_TESTER_WAIT_SENSORS)
		progress_waits++;
}

static void test_run(void)
{
	setup(NULL, 0, daemon_serve);
	F.sensors_after = 3;
	struct ra_tester_record rec;
	struct ra_tester_result res;
	progress_calls = progress_waits = 0;
	double t0 = F.now;
	int rc = ra_tester_run(&T, 1, on_progress, NULL, &rec, &res);
	double el = F.now - t0;
	CHECK(rc == 0 && rec.state == 2 && rec.verdict == 0 && ra_tester_exit_status(&rec) == 0, "run: %d state %u verdict %u",
	      rc, rec.state, rec.verdict);
	CHECK(F.starts == 1 && F.polls == 9, "one start after the sensors streamed, 9 polls: %d, %d", F.starts, F.polls);
	CHECK(progress_waits == 3 && progress_calls == 12, "progress: %d waits, %d calls", progress_waits, progress_calls);
	CHECK(res.n_poses == 9 && res.verdict == 0, "the result DID read: %u poses", res.n_poses);
	CHECK_NEAR(F.polls / (el - 3 * 0.5), 2.0, 0.2, "results polled at ~2 Hz");
	CHECK(F.n_tp >= (unsigned)(el / 2.0) - 1 && F.n_tp <= (unsigned)(el / 2.0) + 1, "TesterPresent every 2 s: %u in %.1f s",
	      F.n_tp, el);

	/* Ctrl-C during the run: the routine is stopped */
	volatile sig_atomic_t cancel = 0;
	setup(NULL, 0, daemon_serve);
	T.cancel = &cancel;
	F.cancel_at_poll = &cancel;
	F.cancel_poll = 3;
	rc = ra_tester_run(&T, 1, NULL, NULL, &rec, &res);
	CHECK(rc == -ECANCELED && F.stops == 1 && F.polls == 3, "cancelled: %d, %d stops", rc, F.stops);

	/* the run's time limit */
	setup(NULL, 0, daemon_serve);
	T.tm.run_timeout_s = 1.0;
	rc = ra_tester_run(&T, 1, NULL, NULL, &rec, &res);
	CHECK(rc == -ETIME && ra_tester_exit_status(&rec) == 4, "run timeout: %d", rc);

	/* sensors never stream: the start is tried and refused with 0x22 */
	setup(NULL, 0, daemon_serve);
	F.sensors_after = 1000;
	T.tm.sensor_wait_s = 2.0;
	rc = ra_tester_run(&T, 1, NULL, NULL, &rec, &res);
	CHECK(rc == -EREMOTEIO && T.nrc == 0x22 && F.starts == 1, "no sensors: %d nrc %02X", rc, T.nrc);
}

/* The fake daemon's file service: 38 04 with 2-byte lengths, blocks of
 * f->block bytes (with SID and counter), counting the counter. */
static void file_serve(struct fake *f, const uint8_t *q, size_t n)
{
	if (q[0] == 0x38) {
		size_t len = (size_t)q[2] << 8 | q[3];
		if (q[1] != 0x04 || n != 5 + len || memcmp(q + 4, "report.json", len) || q[4 + len]) {
			uint8_t nrc[3] = {0x7F, 0x38, 0x31};
			push(f, nrc, 3, 0);
			return;
		}
		uint8_t r[] = {0x78, 0x04, 0x02, (uint8_t)(f->block >> 8), (uint8_t)f->block, 0x00, 0x00, 0x04,
			       0, 0, (uint8_t)(f->file_len >> 8), (uint8_t)f->file_len, 0, 0, (uint8_t)(f->file_len >> 8),
			       (uint8_t)f->file_len};
		push(f, r, sizeof r, 2);
		f->counter = 1;
	} else if (q[0] == 0x36) {
		if (q[1] != f->counter) {
			uint8_t nrc[3] = {0x7F, 0x36, 0x73};
			push(f, nrc, 3, 0);
			return;
		}
		size_t off = f->polls * (f->block - 2), k = f->file_len - off < f->block - 2 ? f->file_len - off : f->block - 2;
		uint8_t r[RA_TESTER_MAX_MSG] = {0x76, f->counter};
		memcpy(r + 2, f->file + off, k);
		push(f, r, 2 + k, 1);
		f->polls++;
		f->counter++;
	} else if (q[0] == 0x37) {
		push_hex(f, "77");
	}
}

static void test_file(void)
{
	static uint8_t content[2000], got[2000];
	for (size_t i = 0; i < sizeof content; i++)
		content[i] = (uint8_t)(i * 7 + i / 251);
	setup(NULL, 0, file_serve);
	F.file = content;
	F.file_len = sizeof content;
	F.block = 8; /* 6 bytes a block: 334 blocks, the counter wraps once */
	struct ra_tester_file fi;
	int rc = ra_tester_file_open(&T, "report.json", &fi);
	CHECK(rc == 0 && fi.size == sizeof content && fi.max_block == 8 && fi.dfi == 0, "open: %d size %llu block %zu", rc,
	      (unsigned long long)fi.size, fi.max_block);
	rc = ra_tester_file_read(&T, &fi, got, sizeof got);
	CHECK(rc == 0 && F.polls == 334 && !memcmp(got, content, sizeof content), "read across the counter wrap: %d, %d blocks",
	      rc, F.polls);
	CHECK(F.last_n == 1 && F.last[0] == 0x37, "RequestTransferExit last");
	CHECK(ra_tester_file_read(&T, &fi, got, 100) == -EFBIG, "a buffer too small");

	setup(NULL, 0, file_serve);
	rc = ra_tester_file_open(&T, "report.html", &fi);
	CHECK(rc == -EREMOTEIO && T.nrc == 0x31, "an unknown file: NRC 0x31");
	static const struct step ns[] = {{"38 04 000B 7265706F72742E6A736F6E 00", "7F 38 11"}};
	SETUP(ns);
	rc = ra_tester_file_open(&T, "report.json", &fi);
	CHECK(rc == -EREMOTEIO && T.nrc == 0x11 && !F.mismatches, "not supported: NRC 0x11 (request as sent: %u mismatches)",
	      F.mismatches);
	static const struct step comp[] = {{"38 04 000B 7265706F72742E6A736F6E 00", "78 04 01 40 11 0001 05 03"}};
	SETUP(comp);
	CHECK(ra_tester_file_open(&T, "report.json", &fi) == -ENOTSUP, "a compressed file is refused");
	static const struct step big[] = {{"36 01", "76 01 0102030405060708"}};
	SETUP(big);
	fi = (struct ra_tester_file){.size = 100, .max_block = 8};
	CHECK(ra_tester_file_read(&T, &fi, got, sizeof got) == -EPROTO, "a block longer than announced");
	static const struct step wrongc[] = {{"36 01", "76 02 01"}};
	SETUP(wrongc);
	CHECK(ra_tester_file_read(&T, &fi, got, sizeof got) == -EBADMSG, "a block with another counter");
}

/* DID 0xA103 as the daemon writes it (ra_uds_did_read) and the tester reads it */
static void test_guidance_did(void)
{
	struct ra_uds_status st;
	struct ra_uds_server srv;
	memset(&st, 0, sizeof st);
	memset(&srv, 0, sizeof srv);
	srv.st = &st;
	st.guide = (struct ra_uds_guidance){.valid = true, .next = true, .floor_known = true, .poses = 7, .pairs = 3,
					    .pairs_needed = 8, .more_poses = 12, .pitch_sigma_deg = 0.21,
					    .roll_sigma_deg = 0.13, .goal_sigma_deg = 0.10, .range_m = 4.0,
					    .azimuth_deg = -20.0, .height_m = 1.2};
	uint8_t b[64];
	int n = ra_uds_did_read(&srv, RA_UDS_DID_GUIDANCE, b, sizeof b);
	CHECK(n == RA_UDS_GUIDANCE_DID_LEN, "21 bytes: %d", n);
	CHECK(n == 21 && b[0] == 0x13 && b[13] == 0x01 && b[14] == 0x90 && b[15] == 0xFF && b[16] == 0x38,
	      "flags %02X, range 400 cm, azimuth -200 (0.1 deg)", b[0]);
	char hex[200] = "62 A1 03", *w = hex + strlen(hex);
	for (int k = 0; k < n && k < 21; k++)
		w += sprintf(w, " %02X", b[k]);
	struct step s1[] = {{"22 A1 03", hex}, {"22 A1 03", "7F 22 31"}};
	setup(s1, 2, NULL);
	struct ra_tester_guidance g;
	CHECK(ra_tester_read_guidance(&T, &g) == 0, "read");
	CHECK(g.valid && g.next && !g.hold && !g.enough && g.floor_known && g.poses == 7 && g.pairs == 3 &&
		      g.pairs_needed == 8 && g.more_poses == 12,
	      "flags and counts");
	CHECK_NEAR(g.pitch_sigma_deg, 0.21, 1e-9, "pitch sigma");
	CHECK_NEAR(g.roll_sigma_deg, 0.13, 1e-9, "roll sigma");
	CHECK_NEAR(g.range_m, 4.0, 1e-9, "range");
	CHECK_NEAR(g.azimuth_deg, -20.0, 1e-9, "azimuth");
	CHECK_NEAR(g.height_m, 1.2, 1e-9, "height");
	CHECK(ra_tester_read_guidance(&T, &g) == -EREMOTEIO && T.nrc == 0x31 && !g.valid, "an older daemon: 0x31");
	/* not collecting: valid clear, the σ and the pose not available */
	st.guide.valid = false;
	n = ra_uds_did_read(&srv, RA_UDS_DID_GUIDANCE, b, sizeof b);
	CHECK(n == 21 && b[0] == 0 && b[7] == 0xFF && b[8] == 0xFF && b[13] == 0xFF && b[15] == 0x80,
	      "not collecting: nothing claimed");
	/* collecting, the pose not identifiable yet: σ not available */
	st.guide = (struct ra_uds_guidance){.valid = true, .hold = true, .pairs = 2, .pairs_needed = 8,
					    .pitch_sigma_deg = INFINITY, .roll_sigma_deg = NAN, .goal_sigma_deg = 0.1};
	n = ra_uds_did_read(&srv, RA_UDS_DID_GUIDANCE, b, sizeof b);
	CHECK(n == 21 && b[0] == 0x05 && b[7] == 0xFF && b[9] == 0xFF && b[13] == 0xFF, "hold still, σ not yet");
}

/* DID 0xA104 as the daemon writes it and the tester reads it */
static void test_adjust_did(void)
{
	struct ra_uds_status st;
	struct ra_uds_server srv;
	memset(&st, 0, sizeof st);
	memset(&srv, 0, sizeof srv);
	srv.st = &st;
	st.adjust = (struct ra_uds_adjust){.valid = true, .status = 1, .pairs = 15, .pitch_deg = 2.31,
					   .pitch_sigma_deg = 0.18, .yaw_change_deg = -0.42, .yaw_sigma_deg = 0.45,
					   .elevation_deg = 7.5, .held_s = 0, .range_m = 4.0, .height_m = 0.85,
					   .vertical_turns = 4.6, .horizontal_turns = 0};
	uint8_t b[64];
	int n = ra_uds_did_read(&srv, RA_UDS_DID_ADJUST, b, sizeof b);
	CHECK(n == RA_UDS_ADJUST_DID_LEN && n == 22, "22 bytes: %d", n);
	char hex[200] = "62 A1 04", *w = hex + strlen(hex);
	for (int k = 0; k < n && k < 22; k++)
		w += sprintf(w, " %02X", b[k]);
	struct step s1[] = {{"22 A1 04", hex}};
	setup(s1, 1, NULL);
	struct ra_tester_adjust a;
	CHECK(ra_tester_read_adjust(&T, &a) == 0 && a.valid && a.status == 1 && a.pairs == 15, "read");
	CHECK_NEAR(a.pitch_deg, 2.31, 1e-9, "pitch");
	CHECK_NEAR(a.pitch_sigma_deg, 0.18, 1e-9, "pitch sigma");
	CHECK_NEAR(a.yaw_change_deg, -0.42, 1e-9, "yaw change");
	CHECK_NEAR(a.elevation_deg, 7.5, 1e-9, "elevation");
	CHECK_NEAR(a.height_m, 0.85, 1e-9, "height");
	CHECK_NEAR(a.vertical_turns, 4.6, 1e-9, "vertical turns");
	CHECK(a.horizontal_turns == 0, "no horizontal turn");
	st.adjust.valid = false;
	n = ra_uds_did_read(&srv, RA_UDS_DID_ADJUST, b, sizeof b);
	CHECK(n == 22 && b[0] == 0xFF && b[1] == 0x80 && b[14] == 0xFF, "not adjusting: nothing claimed");
}

/* DID 0xA105: the stored result's yaw, as the daemon writes it and the tester reads it */
static void test_yaw_did(void)
{
	struct ra_uds_status st;
	struct ra_uds_server srv;
	memset(&st, 0, sizeof st);
	memset(&srv, 0, sizeof srv);
	srv.st = &st;
	st.have_result = true, st.has_yaw = true, st.yaw_status = RA_VERDICT_FAIL, st.yaw_deg = 1.3, st.yaw_sigma_deg = 0.04;
	uint8_t b[16];
	int n = ra_uds_did_read(&srv, RA_UDS_DID_YAW, b, sizeof b);
	CHECK(n == RA_UDS_YAW_DID_LEN && b[0] == 0x01 && b[1] == 0x00 && b[2] == 0x82 && b[3] == 0 && b[4] == 4,
	      "FAIL, +1.30, sigma 0.04: %d bytes %02X %02X%02X", n, b[0], b[1], b[2]);
	char hex[64] = "62 A1 05", *w = hex + strlen(hex);
	for (int k = 0; k < n && k < 5; k++)
		w += sprintf(w, " %02X", b[k]);
	st.has_yaw = false;
	uint8_t c[16];
	int m = ra_uds_did_read(&srv, RA_UDS_DID_YAW, c, sizeof c);
	CHECK(m == 5 && c[0] == 0xFE && c[1] == 0x80 && c[3] == 0xFF, "no radial velocity: FE, not available");
	st.have_result = false;
	m = ra_uds_did_read(&srv, RA_UDS_DID_YAW, c, sizeof c);
	CHECK(m == 5 && c[0] == 0xFF, "no result: FF");
	struct step s1[] = {{"22 A1 05", hex}, {"22 A1 05", "7F 22 31"}};
	setup(s1, 2, NULL);
	struct ra_tester_yaw y;
	CHECK(ra_tester_read_yaw(&T, &y) == 0 && y.verdict == 1, "read: %02X", y.verdict);
	CHECK_NEAR(y.yaw_deg, 1.3, 1e-9, "yaw");
	CHECK_NEAR(y.sigma_deg, 0.04, 1e-9, "sigma");
	CHECK(ra_tester_read_yaw(&T, &y) == -EREMOTEIO && y.verdict == 0xFF && isnan(y.yaw_deg), "an older daemon: 0x31");
}

int main(void)
{
	test_timing();
	test_session_keepalive();
	test_security();
	test_decode();
	test_exit_status();
	test_words();
	test_run();
	test_file();
	test_guidance_did();
	test_adjust_did();
	test_yaw_did();
	return t_finish();
}
