/* SPDX-License-Identifier: Apache-2.0 */
/* The UDS server engine: request dispatch in the order of ISO 14229-1's
 * general server response behaviour (service supported, supported in the
 * session, minimum length, sub-function supported, supported in the session,
 * then each service's own checks), negative responses, functional-address
 * and suppressPosRspMsgIndicationBit rules, sessions and S3, and requests
 * answered later (0x78). The data records are in uds_data.c. */
#include "diag/uds.h"
#include "util/bytes.h"
#include "util/hmac_sha256.h"

#include <errno.h>
#include <string.h>

#define SPR_BIT 0x80
#define SID_NEGATIVE 0x7F
#define POSITIVE(sid) ((uint8_t)((sid) + 0x40))

/* sessions a service or sub-function is available in */
#define IN_DEFAULT 0x01
#define IN_EXTENDED 0x02
#define IN_ALL (IN_DEFAULT | IN_EXTENDED)

/* the positive response being built; full = it did not fit */
struct reply {
	uint8_t *buf;
	size_t cap, len;
	bool full;
};

static void put(struct reply *r, const void *p, size_t n)
{
	if (r->full || n > r->cap - r->len) {
		r->full = true;
		return;
	}
	memcpy(r->buf + r->len, p, n);
	r->len += n;
}

static void put8(struct reply *r, unsigned v)
{
	uint8_t b = (uint8_t)v;
	put(r, &b, 1);
}

static void put16(struct reply *r, unsigned v)
{
	uint8_t b[2];
	ra_put_be16(b, (uint16_t)v);
	put(r, b, 2);
}

static unsigned session_bit(uint8_t session)
{
	return session == RA_UDS_SESSION_EXTENDED ? IN_EXTENDED : IN_DEFAULT;
}

/* What an ops hook may answer: 0, RA_UDS_PENDING or an NRC; anything else is
 * a daemon bug the tester should see as a general reject, not as success. */
static int ops_answer(int rc)
{
	if (rc == 0 || rc == RA_UDS_PENDING)
		return rc;
	if (rc < RA_UDS_NRC_GENERAL_REJECT || rc > 0xFF)
		return RA_UDS_NRC_GENERAL_REJECT;
	return rc;
}

static void apply_clear(struct ra_uds_server *s, uint32_t group)
{
	for (int i = 0; i < RA_DTC_COUNT; i++)
		if (group == RA_DTC_GROUP_ALL || ra_dtc_code((enum ra_dtc)i) == group)
			ra_dtc_clear(&s->st->dtc_status[i]);
}

/* ---- the services: 0 with r filled, an NRC, or RA_UDS_PENDING with r
 * holding the positive response to send once it completes ---- */

/* The upload's snapshot back to its owner. */
static void xfer_end(struct ra_uds_server *s)
{
	if (s->xfer.active && s->ops.file_close)
		s->ops.file_close(s->ops.ctx, s->xfer.data);
	memset(&s->xfer, 0, sizeof s->xfer);
}

/* A session ends (a transition, S3): what it granted goes with it (ISO
 * 14229-1: security is locked again on every session transition); the
 * failed-attempt count and its delay stay, so a new session is no way
 * around them. */
static void session_end(struct ra_uds_server *s)
{
	s->sec.unlocked = false;
	s->sec.seed_out = false;
	xfer_end(s);
}

static int session_control(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	if (n != 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	session_end(s);
	s->session = req[1] & 0x7F;
	put8(r, POSITIVE(req[0]));
	put8(r, s->session);
	/* sessionParameterRecord: P2 in 1 ms, P2* in 10 ms (ISO 14229-1:2013) */
	put16(r, RA_UDS_P2_MS);
	put16(r, RA_UDS_P2STAR_MS / 10);
	return 0;
}

static int tester_present(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	(void)s;
	if (n != 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	put8(r, POSITIVE(req[0]));
	put8(r, 0x00);
	return 0;
}

static int read_data(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	if (n < 3 || (n - 1) % 2 || (n - 1) / 2 > RA_UDS_MAX_DIDS)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	put8(r, POSITIVE(req[0]));
	unsigned known = 0;
	for (size_t i = 1; i < n; i += 2) {
		uint16_t did = (uint16_t)(req[i] << 8 | req[i + 1]);
		uint8_t data[64];
		int len = ra_uds_did_read(s, did, data, sizeof data);
		/* ISO 14229-1: unsupported DIDs are left out; 0x31 only when none is */
		if (len < 0)
			continue;
		known++;
		put16(r, did);
		put(r, data, (size_t)len);
	}
	if (!known)
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	return r->full ? RA_UDS_NRC_RESPONSE_TOO_LONG : 0;
}

static int routine_control(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	if (n < 4)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	unsigned type = req[1] & 0x7F, rid = (unsigned)req[2] << 8 | req[3];
	if (rid != RA_UDS_RID_ALIGNMENT)
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	uint8_t state = s->st->routine_state;
	int rc;
	put8(r, POSITIVE(req[0]));
	put8(r, type);
	put16(r, rid);
	switch (type) {
	case 0x01: /* startRoutine: routineControlOptionRecord = the mode */
		if (n != 5)
			return RA_UDS_NRC_INCORRECT_LENGTH;
		/* a second start would silently throw the running one's data away */
		if (state == RA_ROUTINE_RUNNING)
			return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
		if (req[4] < RA_ROUTINE_WORKSHOP || req[4] > RA_ROUTINE_ADJUST)
			return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
		rc = s->ops.routine_start ? s->ops.routine_start(s->ops.ctx, req[4]) : RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
		return ops_answer(rc);
	case 0x02: /* stopRoutine */
		if (n != 4)
			return RA_UDS_NRC_INCORRECT_LENGTH;
		if (state != RA_ROUTINE_RUNNING)
			return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
		rc = s->ops.routine_stop ? s->ops.routine_stop(s->ops.ctx) : RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
		return ops_answer(rc);
	default: { /* 0x03 requestRoutineResults */
		if (n != 4)
			return RA_UDS_NRC_INCORRECT_LENGTH;
		if (state == RA_ROUTINE_NOT_STARTED)
			return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
		uint8_t rec[RA_UDS_ROUTINE_RECORD_LEN];
		ra_uds_routine_record(s->st, rec);
		put(r, rec, sizeof rec);
		return r->full ? RA_UDS_NRC_RESPONSE_TOO_LONG : 0;
	}
	}
}

static int read_dtc_info(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	unsigned type = req[1] & 0x7F;
	if (n != (type == 0x0A ? 2u : 3u))
		return RA_UDS_NRC_INCORRECT_LENGTH;
	const uint8_t *status = s->st->dtc_status;
	put8(r, POSITIVE(req[0]));
	put8(r, type);
	put8(r, RA_DTC_AVAILABILITY_MASK);
	if (type == 0x01) { /* reportNumberOfDTCByStatusMask */
		put8(r, RA_DTC_FORMAT_ISO14229);
		put16(r, ra_dtc_count_matching(status, req[2]));
	} else { /* 0x02 reportDTCByStatusMask, 0x0A reportSupportedDTC */
		int len = r->full ? -1 : ra_dtc_records(status, type == 0x02 ? req[2] : 0, type == 0x0A, r->buf + r->len,
							     r->cap - r->len);
		if (len < 0)
			r->full = true;
		else
			r->len += (size_t)len;
	}
	return r->full ? RA_UDS_NRC_RESPONSE_TOO_LONG : 0;
}

static int clear_dtcs(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	if (n != 4)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	uint32_t group = (uint32_t)req[1] << 16 | (uint32_t)req[2] << 8 | req[3];
	if (group != RA_DTC_GROUP_ALL && ra_dtc_find(group) < 0)
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	put8(r, POSITIVE(req[0]));
	int rc = s->ops.clear_dtcs ? ops_answer(s->ops.clear_dtcs(s->ops.ctx, group)) : 0;
	/* the daemon clears its own copy; clearing this one too lets a read
	 * straight after show it before the daemon's next refresh */
	if (rc == 0)
		apply_clear(s, group);
	else if (rc == RA_UDS_PENDING)
		s->pending_group = group;
	return rc;
}


/* ---- SecurityAccess 0x27 ---- */

static bool delay_running(const struct ra_uds_server *s)
{
	return s->sec.failed >= RA_UDS_MAX_ATTEMPTS && s->now < s->sec.delay_until;
}

/* requestSeed: 16 fresh random bytes; zeros when already unlocked (or when
 * security is off: nothing to unlock), as ISO 14229-1 has it. */
static int request_seed(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	struct ra_uds_security *c = &s->sec;
	if (n != 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	if (delay_running(s))
		return RA_UDS_NRC_DELAY_NOT_EXPIRED;
	uint8_t seed[RA_UDS_SEED_LEN] = {0};
	if (c->enabled && !c->unlocked) {
		if (!s->ops.random || s->ops.random(s->ops.ctx, seed, sizeof seed))
			return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
		memcpy(c->seed, seed, sizeof seed);
		c->seed_out = true;
	}
	put8(r, POSITIVE(req[0]));
	put8(r, req[1] & 0x7F);
	put(r, seed, sizeof seed);
	return 0;
}

/* sendKey: HMAC-SHA-256(secret, seed), compared in constant time. The seed
 * answers one key only, right or wrong. */
static int send_key(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	struct ra_uds_security *c = &s->sec;
	if (n != 2 + RA_UDS_KEY_LEN)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	if (delay_running(s))
		return RA_UDS_NRC_DELAY_NOT_EXPIRED;
	if (!c->seed_out)
		return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
	c->seed_out = false;
	uint8_t want[32];
	ra_hmac_sha256(c->secret, c->secret_len, c->seed, sizeof c->seed, want);
	bool ok = ra_hmac_equal(want, req + 2, RA_UDS_KEY_LEN);
	memset(want, 0, sizeof want);
	if (!ok) {
		if (c->failed >= RA_UDS_MAX_ATTEMPTS)
			c->failed = 0; /* the delay has run out: a fresh count */
		if (++c->failed < RA_UDS_MAX_ATTEMPTS)
			return RA_UDS_NRC_INVALID_KEY;
		c->delay_until = s->now + RA_UDS_DELAY_S;
		return RA_UDS_NRC_EXCEEDED_ATTEMPTS;
	}
	c->failed = 0;
	c->unlocked = true;
	put8(r, POSITIVE(req[0]));
	put8(r, req[1] & 0x7F);
	return 0;
}

static int security_access(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	return (req[1] & 0x7F) == 0x01 ? request_seed(s, req, n, r) : send_key(s, req, n, r);
}

/* ---- RequestFileTransfer 0x38, TransferData 0x36, RequestTransferExit 0x37 ---- */

/* The names served: the latest routine's report, nothing else (no path). */
static const char *const served_files[] = {"report.json", "report.html"};

static const char *served_name(const uint8_t *p, size_t n)
{
	for (size_t i = 0; i < sizeof served_files / sizeof served_files[0]; i++)
		if (strlen(served_files[i]) == n && !memcmp(served_files[i], p, n))
			return served_files[i];
	return NULL;
}

/* readFile: 38 04 LL LL name dataFormatIdentifier. The file is snapshotted
 * here, whole, so a routine that ends during the upload cannot tear it. */
static int file_transfer(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	if (n < 5)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	size_t plen = (size_t)req[2] << 8 | req[3];
	if (req[1] != RA_UDS_MOOP_READ_FILE)
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	if (n != 5 + plen)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	const char *name = served_name(req + 4, plen);
	if (!name || req[4 + plen] != 0x00) /* neither compressed nor encrypted */
		return RA_UDS_NRC_REQUEST_OUT_OF_RANGE;
	if (s->xfer.active)
		return RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	const uint8_t *data = NULL;
	size_t len = 0;
	int rc = s->ops.file_open ? ops_answer(s->ops.file_open(s->ops.ctx, name, &data, &len))
				  : RA_UDS_NRC_CONDITIONS_NOT_CORRECT;
	if (rc == RA_UDS_PENDING)
		rc = RA_UDS_NRC_GENERAL_REJECT; /* the snapshot is taken at once or not at all */
	if (rc)
		return rc;
	s->xfer = (struct ra_uds_xfer){.active = true, .data = data, .len = len};
	if (len > RA_UDS_FILE_MAX) {
		xfer_end(s);
		return RA_UDS_NRC_UPLOAD_NOT_ACCEPTED;
	}
	uint8_t size[4];
	ra_put_be32(size, (uint32_t)len);
	put8(r, POSITIVE(req[0]));
	put8(r, RA_UDS_MOOP_READ_FILE);
	put8(r, 0x02); /* lengthFormatIdentifier: maxNumberOfBlockLength in 2 bytes */
	put16(r, RA_UDS_XFER_MAX_BLOCK_LEN);
	put8(r, 0x00); /* dataFormatIdentifier */
	put16(r, sizeof size); /* fileSizeParameterLength */
	put(r, size, sizeof size); /* fileSizeUncompressed */
	put(r, size, sizeof size); /* fileSizeCompressed: the same, uncompressed */
	if (r->full)
		xfer_end(s);
	return 0;
}

/* Upload: 36 counter -> 76 counter data. The next counter (0xFF wraps to
 * 0x00) gets the next block; a repeat of the last one gets that block again
 * (its response was lost); any other is 0x73. */
static int transfer_data(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	struct ra_uds_xfer *x = &s->xfer;
	if (n != 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	if (!x->active)
		return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
	uint8_t next = (uint8_t)(x->counter + 1);
	if (x->sent && req[1] == x->counter) {
		/* the block again, as it went */
	} else if (req[1] != next) {
		return RA_UDS_NRC_WRONG_BLOCK_COUNTER;
	} else if (x->pos >= x->len) {
		return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR; /* all sent: RequestTransferExit next */
	} else {
		size_t k = x->len - x->pos < RA_UDS_XFER_BLOCK ? x->len - x->pos : RA_UDS_XFER_BLOCK;
		if (2 + k > r->cap)
			return RA_UDS_NRC_RESPONSE_TOO_LONG; /* nothing consumed: the same counter can ask again */
		x->last_off = x->pos, x->last_len = k;
		x->pos += k;
		x->counter = next;
		x->sent = true;
	}
	put8(r, POSITIVE(req[0]));
	put8(r, x->counter);
	put(r, x->data + x->last_off, x->last_len);
	return r->full ? RA_UDS_NRC_RESPONSE_TOO_LONG : 0;
}

/* The upload ends, complete or not (a tester that gives up says so here). */
static int transfer_exit(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	(void)n;
	if (!s->xfer.active)
		return RA_UDS_NRC_REQUEST_SEQUENCE_ERROR;
	xfer_end(s);
	put8(r, POSITIVE(req[0]));
	return 0;
}

/* sec: what SecurityAccess guards it (RA_UDS_SEC_*, 0 nothing) */
struct subfn {
	uint8_t id, sessions;
	unsigned sec;
};

static const struct subfn session_subfns[] = {{0x01, IN_ALL, 0}, {0x03, IN_ALL, 0}};
static const struct subfn tester_subfns[] = {{0x00, IN_ALL, 0}};
static const struct subfn routine_subfns[] = {
	{0x01, IN_EXTENDED, RA_UDS_SEC_ROUTINE}, {0x02, IN_EXTENDED, RA_UDS_SEC_ROUTINE}, {0x03, IN_EXTENDED, 0}};
static const struct subfn dtc_subfns[] = {{0x01, IN_ALL, 0}, {0x02, IN_ALL, 0}, {0x0A, IN_ALL, 0}};
static const struct subfn security_subfns[] = {{0x01, IN_EXTENDED, 0}, {0x02, IN_EXTENDED, 0}};

/* physical: refused on the functional id as not supported (so quietly):
 * a broadcast never unlocks and never opens a transfer */
static const struct service {
	uint8_t sid, sessions;
	const struct subfn *subfns; /* NULL: the service has no sub-function */
	size_t n_subfns;
	int (*handle)(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r);
	unsigned sec;
	bool physical;
} services[] = {
	{0x10, IN_ALL, session_subfns, 2, session_control, 0, false},
	{0x14, IN_ALL, NULL, 0, clear_dtcs, RA_UDS_SEC_CLEAR, false},
	{0x19, IN_ALL, dtc_subfns, 3, read_dtc_info, 0, false},
	{0x22, IN_ALL, NULL, 0, read_data, 0, false},
	{0x27, IN_EXTENDED, security_subfns, 2, security_access, 0, true},
	/* the routine moves the vehicle's sensors into a test: extended only */
	{0x31, IN_EXTENDED, routine_subfns, 3, routine_control, 0, false},
	{0x36, IN_EXTENDED, NULL, 0, transfer_data, 0, true},
	{0x37, IN_EXTENDED, NULL, 0, transfer_exit, 0, true},
	{0x38, IN_EXTENDED, NULL, 0, file_transfer, 0, true},
	{0x3E, IN_ALL, tester_subfns, 1, tester_present, 0, false},
};

/* The NRCs a server does not send to a functional request (ISO 14229-1
 * 7.5: the ECUs that do not have the service stay quiet). */
static bool quiet_when_functional(int nrc)
{
	return nrc == RA_UDS_NRC_SERVICE_NOT_SUPPORTED || nrc == RA_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED ||
	       nrc == RA_UDS_NRC_REQUEST_OUT_OF_RANGE || nrc == RA_UDS_NRC_SUBFUNCTION_NOT_IN_SESSION ||
	       nrc == RA_UDS_NRC_SERVICE_NOT_IN_SESSION;
}

static size_t negative(uint8_t sid, int nrc, uint8_t *resp, size_t cap)
{
	if (cap < 3)
		return 0;
	resp[0] = SID_NEGATIVE;
	resp[1] = sid;
	resp[2] = (uint8_t)nrc;
	return 3;
}

/* 0x33 where SecurityAccess guards `need` and the server is locked; a
 * functional request is never unlocked (the unlock is the physical
 * tester's). */
static bool denied(const struct ra_uds_server *s, unsigned need, bool functional)
{
	if (!need || !s->sec.enabled || !(s->sec.required & need))
		return false;
	return functional || !s->sec.unlocked;
}

/* the checks of ISO 14229-1's general server response behaviour before the
 * handler: 0 or an NRC */
static int check(const struct ra_uds_server *s, const struct service *svc, const uint8_t *req, size_t n,
		 bool functional)
{
	unsigned in = session_bit(s->session);
	if (functional && svc->physical)
		return RA_UDS_NRC_SERVICE_NOT_SUPPORTED;
	if (!(svc->sessions & in))
		return RA_UDS_NRC_SERVICE_NOT_IN_SESSION;
	if (denied(s, svc->sec, functional))
		return RA_UDS_NRC_SECURITY_ACCESS_DENIED;
	if (!svc->subfns)
		return 0;
	if (n < 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	for (size_t i = 0; i < svc->n_subfns; i++) {
		const struct subfn *f = &svc->subfns[i];
		if (f->id != (req[1] & 0x7F))
			continue;
		if (!(f->sessions & in))
			return RA_UDS_NRC_SUBFUNCTION_NOT_IN_SESSION;
		return denied(s, f->sec, functional) ? RA_UDS_NRC_SECURITY_ACCESS_DENIED : 0;
	}
	return RA_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED;
}

void ra_uds_init(struct ra_uds_server *s, const struct ra_uds_ops *ops, struct ra_uds_status *st, double s3_timeout_s,
		 const char *sw_version)
{
	memset(s, 0, sizeof *s);
	if (ops)
		s->ops = *ops;
	s->st = st;
	/* S3server is 5 s in ISO 14229-2; a nonsensical value falls back to it */
	s->s3_timeout_s = s3_timeout_s > 0 ? s3_timeout_s : 5.0;
	if (sw_version) {
		size_t n = strlen(sw_version);
		if (n > RA_UDS_SW_VERSION_MAX)
			n = RA_UDS_SW_VERSION_MAX;
		memcpy(s->sw_version, sw_version, n);
	}
	s->session = RA_UDS_SESSION_DEFAULT;
}

static void copy_ident(char *dst, size_t cap, const char *src)
{
	size_t n = src ? strlen(src) : 0;
	if (n >= cap)
		n = cap - 1;
	if (n)
		memcpy(dst, src, n);
	dst[n] = 0;
}

void ra_uds_set_ident(struct ra_uds_server *s, const char *vin, const char *part, const char *serial,
		      const char *sw_number)
{
	/* a VIN is 17 characters exactly (ISO 3779); any other is none */
	copy_ident(s->vin, sizeof s->vin, vin && strlen(vin) == 17 ? vin : NULL);
	copy_ident(s->part, sizeof s->part, part);
	copy_ident(s->serial, sizeof s->serial, serial);
	copy_ident(s->sw_number, sizeof s->sw_number, sw_number);
}

int ra_uds_set_security(struct ra_uds_server *s, const uint8_t *secret, size_t len, unsigned required)
{
	if (!secret || !len || len > sizeof s->sec.secret)
		return -EINVAL;
	memset(&s->sec, 0, sizeof s->sec);
	memcpy(s->sec.secret, secret, len);
	s->sec.secret_len = len;
	s->sec.required = required & (RA_UDS_SEC_ROUTINE | RA_UDS_SEC_CLEAR);
	s->sec.enabled = true;
	return 0;
}

void ra_uds_fini(struct ra_uds_server *s)
{
	xfer_end(s);
}

void ra_uds_tick(struct ra_uds_server *s, double now)
{
	/* a request in progress counts as activity: S3 waits for its answer */
	if (!s->pending && s->session != RA_UDS_SESSION_DEFAULT && now - s->last_activity >= s->s3_timeout_s) {
		s->session = RA_UDS_SESSION_DEFAULT;
		session_end(s);
	}
}

size_t ra_uds_handle(struct ra_uds_server *s, const uint8_t *req, size_t n, bool functional, double now, uint8_t *resp,
		     size_t cap)
{
	ra_uds_tick(s, now);
	if (!req || !n)
		return 0; /* no SID: nothing a response could refer to */
	if (cap > RA_UDS_MAX_MSG)
		cap = RA_UDS_MAX_MSG;
	uint8_t sid = req[0];
	s->last_activity = now;
	s->now = now;
	/* TesterPresent only keeps the session: harmless while one waits */
	if (s->pending && sid != 0x3E)
		return negative(sid, RA_UDS_NRC_BUSY_REPEAT_REQUEST, resp, cap);

	const struct service *svc = NULL;
	for (size_t i = 0; i < sizeof services / sizeof services[0]; i++)
		if (services[i].sid == sid)
			svc = &services[i];
	struct reply r = {.buf = resp, .cap = cap};
	int rc = svc ? check(s, svc, req, n, functional) : RA_UDS_NRC_SERVICE_NOT_SUPPORTED;
	if (!rc)
		rc = svc->handle(s, req, n, &r);
	if (rc == 0 && r.full)
		rc = RA_UDS_NRC_RESPONSE_TOO_LONG;
	bool spr = svc && svc->subfns && n >= 2 && (req[1] & SPR_BIT);

	if (rc == 0)
		return spr ? 0 : r.len;
	if (rc == RA_UDS_PENDING) {
		/* the positive answer is known now; ra_uds_complete sends it (always:
		 * after a 0x78 the tester waits for a final response, ISO 14229-1) */
		size_t len = r.full || r.len > sizeof s->pending_pos ? 0 : r.len;
		memcpy(s->pending_pos, resp, len);
		s->pending_pos_len = (uint8_t)len;
		s->pending = true;
		s->pending_sid = sid;
		s->pending_last_78 = now;
		return negative(sid, RA_UDS_PENDING, resp, cap);
	}
	if (functional && quiet_when_functional(rc))
		return 0;
	return negative(sid, rc, resp, cap);
}

size_t ra_uds_complete(struct ra_uds_server *s, int rc, double now, uint8_t *resp, size_t cap)
{
	if (!s->pending)
		return 0;
	if (cap > RA_UDS_MAX_MSG)
		cap = RA_UDS_MAX_MSG;
	rc = ops_answer(rc);
	if (rc == RA_UDS_PENDING) {
		s->pending_last_78 = now;
		return negative(s->pending_sid, RA_UDS_PENDING, resp, cap);
	}
	s->pending = false;
	s->last_activity = now;
	if (rc)
		return negative(s->pending_sid, rc, resp, cap);
	if (s->pending_sid == 0x14)
		apply_clear(s, s->pending_group);
	if (s->pending_pos_len > cap)
		return 0;
	memcpy(resp, s->pending_pos, s->pending_pos_len);
	return s->pending_pos_len;
}

bool ra_uds_pending(const struct ra_uds_server *s)
{
	return s->pending;
}

size_t ra_uds_poll(struct ra_uds_server *s, double now, uint8_t *resp, size_t cap)
{
	ra_uds_tick(s, now);
	if (!s->pending || now - s->pending_last_78 < RA_UDS_PENDING_REPEAT_S)
		return 0;
	s->pending_last_78 = now;
	return negative(s->pending_sid, RA_UDS_PENDING, resp, cap);
}

double ra_uds_next_deadline(const struct ra_uds_server *s)
{
	if (s->pending)
		return s->pending_last_78 + RA_UDS_PENDING_REPEAT_S;
	if (s->session != RA_UDS_SESSION_DEFAULT)
		return s->last_activity + s->s3_timeout_s;
	return -1;
}

uint8_t ra_uds_session(const struct ra_uds_server *s)
{
	return s->session;
}
