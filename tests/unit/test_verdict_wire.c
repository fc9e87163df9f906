/* SPDX-License-Identifier: Apache-2.0 */
/* The verdict and the daemon state in every encoding they leave the program
 * in, against what is documented for each: the UDS byte (README's routine
 * record and DID 0xA100: 0 PASS, 1 FAIL, 2 INCONCLUSIVE, 0xFF none), the
 * status frame's signals as systemd/radalign-status.dbc lays them out and
 * names them (parsed here: start bit, length, VAL_ table) and the number
 * result.json stores (0, 1, 2; a result.json of the old code still loads).
 * Each goes there and back, and the tables here have one row per enum value
 * (static_assert), so a verdict added to the enum and to one encoding only
 * fails here. */
#include "harness.h"

#include "diag/daemon_state.h"
#include "diag/status_frame.h"
#include "diag/uds.h"
#include "output/state_store.h"
#include "radalign/verdict.h"
#include "util/file.h"

#include <assert.h>
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define DBC "systemd/radalign-status.dbc"

/* the documented encodings, one row per verdict */
static const struct {
	enum ra_verdict_status v;
	const char *name; /* ra_verdict_name, and the DBC's value name ignoring case */
	uint8_t uds;
	int stored;       /* result.json's number; -1: never stored */
} doc[] = {
	{RA_VERDICT_PASS, "PASS", 0x00, 0},
	{RA_VERDICT_FAIL, "FAIL", 0x01, 1},
	{RA_VERDICT_INCONCLUSIVE, "INCONCLUSIVE", 0x02, 2},
	{RA_VERDICT_NONE, "NONE", 0xFF, -1},
};
static_assert(sizeof doc / sizeof doc[0] == RA_VERDICT_COUNT, "a verdict without its documented encodings");

#define MAX_VALS 32

/* One signal of the DBC: its place in the frame and its value table. */
struct signal {
	unsigned start, len;
	int n;
	unsigned val[MAX_VALS];
	char name[MAX_VALS][64];
};

/* " SG_ Name : start|len@1+ ..." (little-endian, unsigned), and
 * "VAL_ id Name v "text" ... ;" */
static bool dbc_signal(const char *dbc, const char *sig, struct signal *s)
{
	memset(s, 0, sizeof *s);
	char key[80];
	snprintf(key, sizeof key, " SG_ %s : ", sig);
	const char *p = strstr(dbc, key);
	char order = 0, sign = 0;
	if (!p || sscanf(p + strlen(key), "%u|%u@%c%c", &s->start, &s->len, &order, &sign) != 4 || order != '1' ||
	    sign != '+')
		return false;
	snprintf(key, sizeof key, " %s ", sig);
	for (p = strstr(dbc, "VAL_ "); p; p = strstr(p + 1, "VAL_ ")) {
		const char *eol = strchr(p, '\n'), *k = strstr(p, key);
		if (k && (!eol || k < eol))
			break;
	}
	if (!p)
		return false;
	p = strstr(p, key) + strlen(key);
	for (;;) {
		unsigned v;
		int used = 0;
		while (*p == ' ')
			p++;
		if (*p == ';')
			return true;
		if (s->n == MAX_VALS || sscanf(p, "%u \"%63[^\"]\"%n", &v, s->name[s->n], &used) != 2 || !used)
			return false;
		s->val[s->n++] = v;
		p += used;
	}
}

static const char *dbc_name(const struct signal *s, unsigned v)
{
	for (int k = 0; k < s->n; k++)
		if (s->val[k] == v)
			return s->name[k];
	return NULL;
}

/* the signal's raw value in an 8-byte frame, the DBC's way (Intel order) */
static unsigned frame_bits(const uint8_t d[RA_STATUS_FRAME_LEN], const struct signal *s)
{
	uint64_t x = 0;
	for (int k = RA_STATUS_FRAME_LEN - 1; k >= 0; k--)
		x = x << 8 | d[k];
	return (unsigned)(x >> s->start) & ((1u << s->len) - 1);
}

static void test_names(void)
{
	for (int k = 0; k < RA_VERDICT_COUNT; k++)
		CHECK(doc[k].v == (enum ra_verdict_status)k && !strcmp(ra_verdict_name(doc[k].v), doc[k].name),
		      "verdict %d is %s (%s)", k, doc[k].name, ra_verdict_name((enum ra_verdict_status)k));
	CHECK(!strcmp(ra_verdict_name(RA_VERDICT_COUNT), "unknown"), "beyond the enum");
}

static void test_uds(void)
{
	struct ra_uds_status st;
	struct ra_uds_server srv;
	for (int k = 0; k < RA_VERDICT_COUNT; k++) {
		enum ra_verdict_status back = RA_VERDICT_COUNT;
		CHECK(ra_verdict_uds_byte(doc[k].v) == doc[k].uds, "%s: UDS byte 0x%02X", doc[k].name,
		      ra_verdict_uds_byte(doc[k].v));
		CHECK(ra_verdict_from_uds_byte(doc[k].uds, &back) == 0 && back == doc[k].v, "%s: back from 0x%02X",
		      doc[k].name, doc[k].uds);
		/* as the server sends it: DID 0xA100's byte 0, the routine record's byte 3 */
		memset(&st, 0, sizeof st);
		st.have_result = doc[k].v != RA_VERDICT_NONE;
		st.verdict = doc[k].v;
		ra_uds_init(&srv, NULL, &st, 5, "x");
		uint8_t did[RA_UDS_RESULT_DID_LEN], rec[RA_UDS_ROUTINE_RECORD_LEN];
		int n = ra_uds_did_read(&srv, RA_UDS_DID_RESULT, did, sizeof did);
		ra_uds_routine_record(&st, rec);
		CHECK(n == RA_UDS_RESULT_DID_LEN && did[0] == doc[k].uds && rec[3] == doc[k].uds,
		      "%s: DID 0xA100 byte 0 0x%02X, record byte 3 0x%02X", doc[k].name, did[0], rec[3]);
	}
	int bytes = 0;
	for (int b = 0; b < 256; b++) {
		enum ra_verdict_status v;
		bytes += ra_verdict_from_uds_byte((uint8_t)b, &v) == 0;
	}
	CHECK(bytes == RA_VERDICT_COUNT, "%d UDS bytes are verdicts, one per verdict", bytes);
	CHECK(ra_verdict_uds_byte(RA_VERDICT_COUNT) == 0xFF && ra_verdict_uds_byte((enum ra_verdict_status)200) == 0xFF,
	      "not a verdict: sent as none");
	/* a result whose verdict is NONE, or a verdict without a result: none */
	memset(&st, 0, sizeof st);
	st.verdict = RA_VERDICT_PASS;
	uint8_t rec[RA_UDS_ROUTINE_RECORD_LEN];
	ra_uds_routine_record(&st, rec);
	CHECK(rec[3] == 0xFF, "no result: none, whatever the verdict field says");
	/* the DID's last byte is the validity; the routine record shows a
	 * verdict only for a current result (a previous one is not this run's) */
	static const struct {
		bool have;
		enum ra_result_validity v;
		uint8_t did_last, did_verdict, rec_verdict;
	} vs[] = {{true, RA_RESULT_CURRENT, 0x00, 0x00, 0x00},
		  {true, RA_RESULT_PREVIOUS, 0x01, 0x00, 0xFF},
		  {false, RA_RESULT_CURRENT, 0xFF, 0xFF, 0xFF}};
	for (size_t k = 0; k < sizeof vs / sizeof vs[0]; k++) {
		memset(&st, 0, sizeof st);
		st.have_result = vs[k].have;
		st.validity = vs[k].v;
		st.verdict = RA_VERDICT_PASS;
		st.pitch_deg = 0.5;
		ra_uds_init(&srv, NULL, &st, 5, "x");
		uint8_t did[RA_UDS_RESULT_DID_LEN];
		int n = ra_uds_did_read(&srv, RA_UDS_DID_RESULT, did, sizeof did);
		ra_uds_routine_record(&st, rec);
		CHECK(n == 18 && did[17] == vs[k].did_last && did[0] == vs[k].did_verdict && rec[3] == vs[k].rec_verdict &&
			      (rec[4] == 0x80 && rec[5] == 0x00) == (vs[k].rec_verdict == 0xFF),
		      "validity %zu: DID byte 17 0x%02X, verdict 0x%02X, record verdict 0x%02X pitch %02X%02X", k, did[17],
		      did[0], rec[3], rec[4], rec[5]);
	}
}

static void test_frame_verdict(const struct signal *sig)
{
	CHECK(sig->n == RA_VERDICT_COUNT, "the DBC's Verdict table has %d values, the enum %d", sig->n, RA_VERDICT_COUNT);
	CHECK((1u << sig->len) >= (unsigned)RA_VERDICT_COUNT, "%u bits hold every verdict", sig->len);
	for (int k = 0; k < RA_VERDICT_COUNT; k++) {
		unsigned f = ra_verdict_frame_value(doc[k].v);
		const char *name = dbc_name(sig, f);
		CHECK(name && !strcasecmp(name, doc[k].name), "%s: frame value %u is \"%s\" in the DBC", doc[k].name, f,
		      name ? name : "(absent)");
		enum ra_verdict_status back = RA_VERDICT_COUNT;
		CHECK(ra_verdict_from_frame_value(f, &back) == 0 && back == doc[k].v, "%s: back from %u", doc[k].name, f);
		/* in a frame, where the DBC says, and decoded again */
		struct ra_status_frame s = {.state = RA_STATE_DONE, .verdict = doc[k].v}, d;
		uint8_t out[RA_STATUS_FRAME_LEN];
		ra_status_frame_encode(&s, out);
		CHECK(frame_bits(out, sig) == f, "%s: the frame's Verdict bits are %u", doc[k].name, frame_bits(out, sig));
		CHECK(ra_status_frame_decode(out, sizeof out, &d) == 0 && d.verdict == doc[k].v, "%s: decoded",
		      doc[k].name);
	}
	int vals = 0;
	for (unsigned f = 0; f < 1u << sig->len; f++) {
		enum ra_verdict_status v;
		if (ra_verdict_from_frame_value(f, &v) == 0) {
			vals++;
			CHECK(dbc_name(sig, f) != NULL, "frame value %u decodes but the DBC does not name it", f);
		}
	}
	CHECK(vals == sig->n, "%d frame values are verdicts, the DBC names %d", vals, sig->n);
	CHECK(ra_verdict_frame_value(RA_VERDICT_COUNT) == ra_verdict_frame_value(RA_VERDICT_NONE),
	      "not a verdict: sent as none");
}

static void test_frame_state(const struct signal *sig)
{
	CHECK(sig->n == RA_STATE_COUNT, "the DBC's State table has %d values, the enum %d", sig->n, RA_STATE_COUNT);
	for (unsigned s = 0; s < 1u << sig->len; s++) {
		struct ra_status_frame f = {.state = (enum ra_daemon_state)s, .verdict = RA_VERDICT_NONE}, d;
		uint8_t out[RA_STATUS_FRAME_LEN];
		ra_status_frame_encode(&f, out);
		bool known = s < RA_STATE_COUNT;
		CHECK(frame_bits(out, sig) == s, "state %u: the frame's State bits are %u", s, frame_bits(out, sig));
		CHECK((ra_status_frame_decode(out, sizeof out, &d) == 0) == known && (!known || d.state == s),
		      "state %u: decoded only when it is one", s);
		CHECK((dbc_name(sig, s) != NULL) == known, "state %u: named in the DBC only when it is one", s);
	}
}

/* ResultState (bits 60-61): the DBC's values are the enum's, where the DBC
 * says, decoded again; the value beyond "none" is refused */
static void test_frame_result_state(const struct signal *sig)
{
	static const char *const names[] = {"current", "previous result, re-check running or interrupted", "none"};
	CHECK(sig->start == 60 && sig->len == 2, "ResultState at 60|2: %u|%u", sig->start, sig->len);
	CHECK(sig->n == 3, "the DBC's ResultState table has %d values", sig->n);
	for (unsigned v = 0; v < 4; v++) {
		struct ra_status_frame f = {.state = RA_STATE_DONE, .verdict = RA_VERDICT_NONE,
					    .result_state = (enum ra_result_validity)v, .counter = 9}, d;
		uint8_t out[RA_STATUS_FRAME_LEN];
		ra_status_frame_encode(&f, out);
		unsigned want = v > RA_RESULT_NONE ? RA_RESULT_NONE : v;
		CHECK(frame_bits(out, sig) == want, "result state %u: the frame's bits are %u", v, frame_bits(out, sig));
		CHECK(ra_status_frame_decode(out, sizeof out, &d) == 0 && d.result_state == want && d.counter == 9,
		      "result state %u: decoded", v);
		const char *name = dbc_name(sig, v);
		CHECK(v < 3 ? name && !strcmp(name, names[v]) : !name, "result state %u: \"%s\" in the DBC", v,
		      name ? name : "(absent)");
		out[7] = (uint8_t)(out[7] | 0x30);
		CHECK(ra_status_frame_decode(out, sizeof out, &d) == -EINVAL, "result state 3 is refused");
	}
}

static void test_frame(void)
{
	char err[300];
	char *dbc = ra_read_file_alloc(DBC, 1 << 16, NULL, err, sizeof err);
	CHECK(dbc != NULL, "%s", err);
	if (!dbc)
		return;
	struct signal verdict, state, rs;
	CHECK(dbc_signal(dbc, "Verdict", &verdict), "the DBC's Verdict signal and value table parse");
	CHECK(dbc_signal(dbc, "State", &state), "the DBC's State signal and value table parse");
	CHECK(dbc_signal(dbc, "ResultState", &rs), "the DBC's ResultState signal and value table parse");
	test_frame_verdict(&verdict);
	test_frame_state(&state);
	test_frame_result_state(&rs);
	free(dbc);
}

/* result.json as the code before the one verdict enum wrote it (commit
 * c042651's ra_store_format_result), with the verdict's number left open */
static const char old_result[] =
	"{\"schema_version\": 1, \"mode\": 1, \"verdict\": %d, \"detail\": 0,\n"
	" \"pitch_deg\": 4.8712345678901237, \"roll_deg\": -0.80000000000000004, "
	"\"pitch_sigma_deg\": 0.27000000000000002, \"roll_sigma_deg\": 0.089999999999999997,\n"
	" \"tolerance_deg\": 1, \"n_poses\": 12, \"n_ground\": 1180, \"time\": 1797000000,\n"
	" \"correction\": \"turn the radar down by 4.9 deg\",\n"
	" \"calibration\": [-0.25, -0.14999999999999999, -0.049999999999999989, 0.050000000000000044, "
	"0.15000000000000002, 0.25],\n"
	" \"covariance\": [0, 9.9999999999999995e-07, 1.9999999999999999e-06, 3.0000000000000001e-06, "
	"3.9999999999999998e-06, 4.9999999999999996e-06, 6.0000000000000002e-06, 0, 9.9999999999999995e-07, "
	"1.9999999999999999e-06, 3.0000000000000001e-06, 3.9999999999999998e-06, 4.9999999999999996e-06, "
	"6.0000000000000002e-06, 0, 9.9999999999999995e-07, 1.9999999999999999e-06, 3.0000000000000001e-06, "
	"3.9999999999999998e-06, 4.9999999999999996e-06, 6.0000000000000002e-06, 0, 9.9999999999999995e-07, "
	"1.9999999999999999e-06, 3.0000000000000001e-06, 3.9999999999999998e-06, 4.9999999999999996e-06, "
	"6.0000000000000002e-06, 0, 9.9999999999999995e-07, 1.9999999999999999e-06, 3.0000000000000001e-06, "
	"3.9999999999999998e-06, 4.9999999999999996e-06, 6.0000000000000002e-06, 0]}\n";

static void test_store(void)
{
	char text[4096], err[300];
	for (int k = 0; k < RA_VERDICT_COUNT; k++) {
		struct ra_stored_result r;
		int stored = doc[k].stored < 0 ? (int)doc[k].v : doc[k].stored;
		snprintf(text, sizeof text, old_result, stored);
		int rc = ra_store_parse_result(text, &r, err, sizeof err);
		if (doc[k].stored < 0) {
			CHECK(rc == -EINVAL && strstr(err, "verdict"), "%s is never stored: refused (%s)", doc[k].name, err);
			continue;
		}
		CHECK(rc == 0 && r.verdict == doc[k].v && r.n_ground == 1180, "old result.json, verdict %d: %s (%s)",
		      stored, rc ? "refused" : ra_verdict_name(r.verdict), rc ? err : "");
		/* written again: the same text, byte for byte */
		char again[4096];
		CHECK(ra_store_format_result(&r, again, sizeof again) > 0 && !strcmp(again, text),
		      "%s is written as the old code wrote it:\n%s", doc[k].name, again);
		CHECK(r.validity == RA_RESULT_CURRENT, "an old result.json loads as current");
		/* previous: one more key, read back as previous */
		r.validity = RA_RESULT_PREVIOUS;
		struct ra_stored_result b;
		CHECK(ra_store_format_result(&r, again, sizeof again) > 0 && strstr(again, "\"validity\": \"previous\"") &&
			      ra_store_parse_result(again, &b, err, sizeof err) == 0 && b.validity == RA_RESULT_PREVIOUS &&
			      b.verdict == r.verdict,
		      "%s previous: round trip (%s)", doc[k].name, err);
	}
	struct ra_stored_result b;
	snprintf(text, sizeof text, old_result, 0);
	char *end = strrchr(text, '}');
	snprintf(end, sizeof text - (size_t)(end - text), ", \"validity\": \"stale\"}\n");
	CHECK(ra_store_parse_result(text, &b, err, sizeof err) == -EINVAL && strstr(err, "validity"),
	      "an unknown validity is refused: %s", err);
}

int main(void)
{
	test_names();
	test_uds();
	test_frame();
	test_store();
	return t_finish();
}
