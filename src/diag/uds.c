/* SPDX-License-Identifier: Apache-2.0 */
/* The UDS server engine: request dispatch in the order of ISO 14229-1's
 * general server response behaviour (service supported, supported in the
 * session, minimum length, sub-function supported, supported in the session,
 * then each service's own checks), negative responses, functional-address
 * and suppressPosRspMsgIndicationBit rules, sessions and S3, and requests
 * answered later (0x78). The data records are in uds_data.c. */
#include "diag/uds.h"
#include "util/bytes.h"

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

static int session_control(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r)
{
	if (n != 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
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
		if (req[4] < RA_ROUTINE_WORKSHOP || req[4] > RA_ROUTINE_SELFTEST)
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

struct subfn {
	uint8_t id, sessions;
};

static const struct subfn session_subfns[] = {{0x01, IN_ALL}, {0x03, IN_ALL}};
static const struct subfn tester_subfns[] = {{0x00, IN_ALL}};
static const struct subfn routine_subfns[] = {{0x01, IN_EXTENDED}, {0x02, IN_EXTENDED}, {0x03, IN_EXTENDED}};
static const struct subfn dtc_subfns[] = {{0x01, IN_ALL}, {0x02, IN_ALL}, {0x0A, IN_ALL}};

static const struct service {
	uint8_t sid, sessions;
	const struct subfn *subfns; /* NULL: the service has no sub-function */
	size_t n_subfns;
	int (*handle)(struct ra_uds_server *s, const uint8_t *req, size_t n, struct reply *r);
} services[] = {
	{0x10, IN_ALL, session_subfns, 2, session_control},
	{0x14, IN_ALL, NULL, 0, clear_dtcs},
	{0x19, IN_ALL, dtc_subfns, 3, read_dtc_info},
	{0x22, IN_ALL, NULL, 0, read_data},
	/* the routine moves the vehicle's sensors into a test: extended only */
	{0x31, IN_EXTENDED, routine_subfns, 3, routine_control},
	{0x3E, IN_ALL, tester_subfns, 1, tester_present},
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

/* the service's own checks before its handler: 0 or an NRC */
static int check(const struct ra_uds_server *s, const struct service *svc, const uint8_t *req, size_t n)
{
	unsigned in = session_bit(s->session);
	if (!(svc->sessions & in))
		return RA_UDS_NRC_SERVICE_NOT_IN_SESSION;
	if (!svc->subfns)
		return 0;
	if (n < 2)
		return RA_UDS_NRC_INCORRECT_LENGTH;
	for (size_t i = 0; i < svc->n_subfns; i++)
		if (svc->subfns[i].id == (req[1] & 0x7F))
			return svc->subfns[i].sessions & in ? 0 : RA_UDS_NRC_SUBFUNCTION_NOT_IN_SESSION;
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

void ra_uds_tick(struct ra_uds_server *s, double now)
{
	/* a request in progress counts as activity: S3 waits for its answer */
	if (!s->pending && s->session != RA_UDS_SESSION_DEFAULT && now - s->last_activity >= s->s3_timeout_s)
		s->session = RA_UDS_SESSION_DEFAULT;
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
	/* TesterPresent only keeps the session: harmless while one waits */
	if (s->pending && sid != 0x3E)
		return negative(sid, RA_UDS_NRC_BUSY_REPEAT_REQUEST, resp, cap);

	const struct service *svc = NULL;
	for (size_t i = 0; i < sizeof services / sizeof services[0]; i++)
		if (services[i].sid == sid)
			svc = &services[i];
	struct reply r = {.buf = resp, .cap = cap};
	int rc = svc ? check(s, svc, req, n) : RA_UDS_NRC_SERVICE_NOT_SUPPORTED;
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
