/* SPDX-License-Identifier: Apache-2.0 */
/* The tester's side of radalignd's UDS (ISO 14229-1) services, as `radalign
 * tester` uses it: requests with the client's timing (P2, 0x78 pending up
 * to P2*, 0x21 busy repeated), TesterPresent while a session is held,
 * SecurityAccess by HMAC-SHA-256, the alignment routine driven to its end,
 * the DTCs, and a file read by RequestFileTransfer. Pure: the transport and
 * the clock are the caller's (struct ra_tester_io), so the unit tests play
 * the daemon through a fake. No allocation and no printing: the CLI shows
 * what the callbacks and results carry. */
#ifndef RADALIGN_UDS_TESTER_H
#define RADALIGN_UDS_TESTER_H

#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define RA_TESTER_MAX_MSG 4095
#define RA_TESTER_MAX_DTCS 64

struct ra_tester_io {
	/* one whole request: 0, or -errno */
	int (*send)(void *ctx, const uint8_t *buf, size_t n);
	/* one whole message within timeout_ms: its length, -ETIMEDOUT for none,
	 * another -errno for a broken reception */
	int (*recv)(void *ctx, uint8_t *buf, size_t cap, int timeout_ms);
	double (*now)(void *ctx);          /* monotonic seconds */
	void (*sleep_ms)(void *ctx, int ms);
	void *ctx;
};

struct ra_tester_timing {
	int p2_ms;               /* the first answer (final or 0x78) within this: default 1000 */
	int p2star_ms;           /* after each 0x78 the next within this: 5000, or the server's P2* */
	int busy_retries;        /* 0x21 busyRepeatRequest: repeat this many times (default 5) */
	int busy_delay_ms;       /* ... this long apart (default 200) */
	double tester_present_s; /* 3E 80 this often while a non-default session is held (2) */
	int poll_ms;             /* the routine's results polled this often (500: 2 Hz) */
	double run_timeout_s;    /* the routine given up after this long running (900) */
	double sensor_wait_s;    /* before a start: wait this long for both sensors (60) */
};

struct ra_tester {
	struct ra_tester_io io;
	struct ra_tester_timing tm;
	const uint8_t *key;      /* SecurityAccess key file's bytes, or NULL */
	size_t key_len;
	volatile sig_atomic_t *cancel; /* non-zero: stop the routine and return (Ctrl-C), or NULL */
	bool keepalive;          /* a non-default session is held: TesterPresent is due */
	double last_tp;          /* when 3E 80 last went out */
	bool unlocked;
	uint8_t nrc, nrc_sid;    /* the last negative response (-EREMOTEIO) */
	unsigned n_pending, n_busy; /* 0x78 and 0x21 answers seen */
	uint8_t buf[RA_TESTER_MAX_MSG];
};

void ra_tester_init(struct ra_tester *t, const struct ra_tester_io *io);

/* One request and its final answer. The positive response's length (in
 * resp); -ETIMEDOUT no answer within P2 (or P2* after a 0x78); -EREMOTEIO a
 * negative response (t->nrc); -EBADMSG a positive response that is too short
 * or echoes another sub-function; another -errno from the transport.
 * Answers that belong to another service are ignored. */
int ra_tester_request(struct ra_tester *t, const uint8_t *req, size_t n, uint8_t *resp, size_t cap);
/* 3E 80 (no answer) when tester_present_s has passed since the last one and
 * a session is held. */
void ra_tester_keepalive(struct ra_tester *t);

int ra_tester_session(struct ra_tester *t, uint8_t session);
/* SecurityAccess level 1: 27 01 (seed; all zero: already unlocked), 27 02 +
 * HMAC-SHA-256(key, seed). 0, -ENOKEY when no key was given, or as above. */
int ra_tester_unlock(struct ra_tester *t);

/* The routine's result record (31 03 F0 A1) decoded; angles NAN when "not
 * available". */
struct ra_tester_record {
	uint8_t state, progress, detail, verdict;
	double pitch_deg, roll_deg, pitch_sigma_deg, roll_sigma_deg;
};
/* DID 0xA102 */
struct ra_tester_state {
	uint8_t daemon_state, routine_state, mode, progress, detail, sensors;
};
/* DID 0xA103: the workshop routine's guidance (σ NAN when not available) */
struct ra_tester_guidance {
	bool valid, next, hold, enough, floor_known;
	unsigned poses, pairs, pairs_needed, more_poses;
	double pitch_sigma_deg, roll_sigma_deg, goal_sigma_deg;
	double range_m, azimuth_deg, height_m;
};
/* DID 0xA104: the live adjustment's reading (NAN: not available) */
struct ra_tester_adjust {
	bool valid;                /* an adjustment running (or just done) */
	uint8_t status;            /* 0 waiting, 1 live, 2 too flat, 3 in tolerance, 4 done */
	unsigned pairs;
	double pitch_deg, pitch_sigma_deg, yaw_change_deg, yaw_sigma_deg, elevation_deg, held_s;
	double range_m, height_m;
	double vertical_turns, horizontal_turns; /* > 0 clockwise */
};
/* DID 0xA105: the stored result's yaw against the thrust line */
struct ra_tester_yaw {
	uint8_t verdict;           /* 0 PASS, 1 FAIL, 2 INCONCLUSIVE, 0xFE not measured (no radial velocity), 0xFF no result */
	double yaw_deg, sigma_deg; /* NAN: not measured */
};
/* DID 0xA100 */
struct ra_tester_result {
	uint8_t verdict, validity;
	double pitch_deg, roll_deg, pitch_sigma_deg, roll_sigma_deg;
	unsigned n_poses, n_ground;
	uint32_t time;
};
struct ra_tester_dtc {
	uint32_t code;
	uint8_t status;
};

int ra_tester_results(struct ra_tester *t, struct ra_tester_record *rec);
int ra_tester_read_state(struct ra_tester *t, struct ra_tester_state *st);
int ra_tester_read_result(struct ra_tester *t, struct ra_tester_result *res);
/* 0, or -EREMOTEIO with t->nrc 0x31 from a daemon without it */
int ra_tester_read_guidance(struct ra_tester *t, struct ra_tester_guidance *g);
int ra_tester_read_adjust(struct ra_tester *t, struct ra_tester_adjust *a);
int ra_tester_read_yaw(struct ra_tester *t, struct ra_tester_yaw *y);
/* 31 01 F0 A1 mode / 31 02 F0 A1, after unlocking when a key is given */
int ra_tester_start(struct ra_tester *t, uint8_t mode);
int ra_tester_stop(struct ra_tester *t);
/* 19 02 FF: the count (at most max) */
int ra_tester_dtcs(struct ra_tester *t, struct ra_tester_dtc *d, size_t max);
/* 14 FF FF FF, after unlocking when a key is given */
int ra_tester_clear(struct ra_tester *t);

/* What the run shows while it goes. */
enum ra_tester_phase {
	RA_TESTER_WAIT_SENSORS, /* before the start: state.sensors lacks one */
	RA_TESTER_RUNNING,      /* each poll */
	RA_TESTER_STOPPING,     /* cancelled: the stop goes out */
};
struct ra_tester_progress {
	enum ra_tester_phase phase;
	struct ra_tester_record rec;
	struct ra_tester_state st;
	struct ra_tester_guidance guide; /* guide.valid: read while collecting poses */
	struct ra_tester_adjust adj;     /* adj.valid: read while adjusting */
	double elapsed_s;
};
typedef void (*ra_tester_progress_fn)(void *ctx, const struct ra_tester_progress *p);

/* The whole routine: extended session, the sensors awaited (not for the
 * self-test), the start, results polled (with TesterPresent) until the
 * routine is no longer running, then DID 0xA100. 0 with rec (and res when
 * completed: res->verdict 0xFF otherwise); -ECANCELED stopped by t->cancel;
 * -ETIME the run timeout; or a request's error. */
int ra_tester_run(struct ra_tester *t, uint8_t mode, ra_tester_progress_fn fn, void *ctx,
		  struct ra_tester_record *rec, struct ra_tester_result *res);

/* RequestFileTransfer readFile (ISO 14229-1:2013): 38 04 + name; then
 * TransferData from block counter 1 (0xFF wraps to 0x00); then
 * RequestTransferExit. */
struct ra_tester_file {
	uint64_t size;           /* fileSizeUncompressed */
	size_t max_block;        /* maxNumberOfBlockLength (with the SID and counter) */
	uint8_t dfi;             /* dataFormatIdentifier: 0x00 only */
};
int ra_tester_file_open(struct ra_tester *t, const char *name, struct ra_tester_file *f);
/* The file's f->size bytes into buf (cap at least f->size); 0 or -errno
 * (-EPROTO a wrong counter, an empty block or more data than announced). */
int ra_tester_file_read(struct ra_tester *t, const struct ra_tester_file *f, uint8_t *buf, size_t cap);

/* radalign check's exit status for a record: 0 PASS, 1 FAIL, 3
 * INCONCLUSIVE, 4 no result (not completed, or completed with no verdict). */
int ra_tester_exit_status(const struct ra_tester_record *rec);

/* Words. */
const char *ra_tester_nrc_name(uint8_t nrc);      /* "busyRepeatRequest"; "ISOSAEReserved" */
const char *ra_tester_nrc_sentence(uint8_t nrc);  /* what it means for the technician */
const char *ra_tester_routine_state_text(uint8_t s); /* "running" */
const char *ra_tester_daemon_state_text(uint8_t s);  /* "collecting target poses" */
const char *ra_tester_verdict_text(uint8_t v);       /* "PASS", ..., "none" */
const char *ra_tester_detail_text(uint8_t d);        /* the README's detail list; "" for none */
const char *ra_tester_mode_text(uint8_t m);          /* "workshop" */
/* What the technician should do now, from the state: "place the target at
 * the next pose and hold it still", "drive straight on level road". */
const char *ra_tester_guidance(const struct ra_tester_state *st);
/* The correction in words (the wording of radalign check's report). */
void ra_tester_correction(double pitch_deg, double roll_deg, char *buf, size_t len);

#endif
