/* SPDX-License-Identifier: Apache-2.0 */
/* The UDS (ISO 14229-1) diagnostic server engine: sessions, S3,
 * TesterPresent, ReadDataByIdentifier, the alignment routine, DTCs,
 * SecurityAccess (seed and key) and the report's upload by
 * RequestFileTransfer, TransferData and RequestTransferExit.
 * Pure: bytes in, bytes out, no I/O and no clock of its own (`now` is passed
 * in, seconds on any monotonic scale), no allocation. The transport
 * (ISO-TP, isotp.h) and the daemon's state (diag/daemon_state.h) live
 * outside; the daemon refreshes struct ra_uds_status before each request
 * and acts through ra_uds_ops. */
#ifndef RADALIGN_UDS_H
#define RADALIGN_UDS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "diag/dtc.h"
#include "radalign/verdict.h"

/* Why the routine stopped short or what it is waiting for. */
enum ra_detail {
	RA_DETAIL_NONE = 0,
	RA_DETAIL_TARGET_ENERGY_LOW,
	RA_DETAIL_INTERFERING_OBJECT,
	RA_DETAIL_NOT_IDENTIFIABLE,
	RA_DETAIL_CORRECTION_TOO_LARGE,
	RA_DETAIL_TOO_FEW_POSES,
	RA_DETAIL_NO_GROUND,
	RA_DETAIL_NOT_CONVERGED,
	RA_DETAIL_RADAR_MISSING,
	RA_DETAIL_LIDAR_MISSING,
	RA_DETAIL_STOPPED,
	RA_DETAIL_STORAGE,
	RA_DETAIL_COUNT
};
const char *ra_detail_text(enum ra_detail d); /* "target energy too low", ... */

enum ra_routine_mode { RA_ROUTINE_WORKSHOP = 1, RA_ROUTINE_DRIVE_ONLY = 2, RA_ROUTINE_SELFTEST = 3, RA_ROUTINE_ADJUST = 4 };
enum ra_routine_state {
	RA_ROUTINE_NOT_STARTED = 0,
	RA_ROUTINE_RUNNING = 1,
	RA_ROUTINE_COMPLETED = 2,
	RA_ROUTINE_ABORTED = 3,
	RA_ROUTINE_FAILED = 4
};

/* The verdict byte of the result DID and the routine's result record:
 * 0x00 PASS, 0x01 FAIL, 0x02 INCONCLUSIVE, 0xFF none (no result yet); a
 * value outside the enum reads as none. */
uint8_t ra_verdict_uds_byte(enum ra_verdict_status v);
/* DID 0xA100's last byte: 0x00 current, 0x01 previous result (a re-check
 * is running or was interrupted), 0xFF no result. */
uint8_t ra_validity_uds_byte(bool have_result, enum ra_result_validity v);
/* The inverse: 0, or -EINVAL for a byte that is no verdict's. */
int ra_verdict_from_uds_byte(uint8_t b, enum ra_verdict_status *v);

/* Identifiers. The routine is in the system-supplier range (0xF000-0xFEFF),
 * the DIDs in the vehicle-manufacturer range (0x0100-0xA5FF) plus two
 * standard ones. */
#define RA_UDS_RID_ALIGNMENT 0xF0A1      /* radar alignment check */
#define RA_UDS_DID_RESULT 0xA100         /* last result, 18 bytes (its validity last) */
#define RA_UDS_DID_CALIBRATION 0xA101    /* calibration, 24 bytes */
#define RA_UDS_DID_STATE 0xA102          /* state and progress, 6 bytes */
#define RA_UDS_DID_GUIDANCE 0xA103       /* the workshop routine's guidance, 21 bytes */
#define RA_UDS_DID_ADJUST 0xA104         /* the live adjustment's reading, 22 bytes */
#define RA_UDS_DID_YAW 0xA105            /* the stored result's yaw against the thrust line, 5 bytes */
#define RA_UDS_DID_ACTIVE_SESSION 0xF186 /* ActiveDiagnosticSessionDataIdentifier, 1 byte */
#define RA_UDS_DID_SW_VERSION 0xF195     /* systemSupplierECUSoftwareVersionNumber, ASCII */
#define RA_UDS_DID_PART 0xF187           /* vehicleManufacturerSparePartNumber: vehicle.radar_part */
#define RA_UDS_DID_SW_NUMBER 0xF189      /* vehicleManufacturerECUSoftwareVersionNumber: the version */
#define RA_UDS_DID_SERIAL 0xF18C         /* ECUSerialNumber: vehicle.radar_serial */
#define RA_UDS_DID_VIN 0xF190            /* VINDataIdentifier: vehicle.vin, 17 bytes */

#define RA_UDS_SESSION_DEFAULT 0x01
#define RA_UDS_SESSION_EXTENDED 0x03

/* Negative response codes used (ISO 14229-1 A.1) */
#define RA_UDS_NRC_GENERAL_REJECT 0x10
#define RA_UDS_NRC_SERVICE_NOT_SUPPORTED 0x11
#define RA_UDS_NRC_SUBFUNCTION_NOT_SUPPORTED 0x12
#define RA_UDS_NRC_INCORRECT_LENGTH 0x13
#define RA_UDS_NRC_RESPONSE_TOO_LONG 0x14
#define RA_UDS_NRC_BUSY_REPEAT_REQUEST 0x21
#define RA_UDS_NRC_CONDITIONS_NOT_CORRECT 0x22
#define RA_UDS_NRC_REQUEST_SEQUENCE_ERROR 0x24
#define RA_UDS_NRC_REQUEST_OUT_OF_RANGE 0x31
#define RA_UDS_NRC_SECURITY_ACCESS_DENIED 0x33
#define RA_UDS_NRC_INVALID_KEY 0x35
#define RA_UDS_NRC_EXCEEDED_ATTEMPTS 0x36
#define RA_UDS_NRC_DELAY_NOT_EXPIRED 0x37
#define RA_UDS_NRC_UPLOAD_NOT_ACCEPTED 0x70 /* uploadDownloadNotAccepted */
#define RA_UDS_NRC_WRONG_BLOCK_COUNTER 0x73 /* wrongBlockSequenceCounter */
#define RA_UDS_PENDING 0x78 /* requestCorrectlyReceived-ResponsePending */
#define RA_UDS_NRC_SUBFUNCTION_NOT_IN_SESSION 0x7E
#define RA_UDS_NRC_SERVICE_NOT_IN_SESSION 0x7F

#define RA_UDS_MAX_MSG 4095        /* the largest classic ISO-TP message */
#define RA_UDS_MAX_DIDS 16         /* per ReadDataByIdentifier request; more is 0x13 */
#define RA_UDS_SW_VERSION_MAX 32   /* bytes of 0xF195 */
#define RA_UDS_P2_MS 50            /* P2server_max announced by 0x10 */
#define RA_UDS_P2STAR_MS 5000      /* P2*server_max announced by 0x10 */
/* A pending request repeats 0x78 this often (well inside P2*) */
#define RA_UDS_PENDING_REPEAT_S 4.0

#define RA_UDS_RESULT_DID_LEN 18
#define RA_UDS_CALIBRATION_DID_LEN 24
#define RA_UDS_STATE_DID_LEN 6
#define RA_UDS_GUIDANCE_DID_LEN 21
#define RA_UDS_ADJUST_DID_LEN 22
#define RA_UDS_YAW_DID_LEN 5
#define RA_UDS_ROUTINE_RECORD_LEN 12 /* routineStatusRecord of requestRoutineResults */
#define RA_UDS_IDENT_MAX 63        /* bytes of 0xF187, 0xF189, 0xF18C */

/* SecurityAccess 0x27, level 1 (requestSeed 0x01, sendKey 0x02): the key is
 * HMAC-SHA-256(the key file's bytes, the seed). */
#define RA_UDS_SEED_LEN 16
#define RA_UDS_KEY_LEN 32
#define RA_UDS_SECRET_MAX 256       /* bytes of the key file at most */
#define RA_UDS_MAX_ATTEMPTS 3       /* failed keys before the delay (the last is 0x36) */
#define RA_UDS_DELAY_S 10.0         /* requiredTimeDelay after them */
/* what SecurityAccess guards (struct ra_uds_security.required) */
#define RA_UDS_SEC_ROUTINE 0x01     /* 0x31 startRoutine and stopRoutine */
#define RA_UDS_SEC_CLEAR 0x02       /* 0x14 ClearDiagnosticInformation */

/* RequestFileTransfer 0x38: readFile only, of these names. A block of
 * TransferData carries RA_UDS_XFER_BLOCK bytes: the response, SID and
 * counter included, is maxNumberOfBlockLength (0x0FFF, the ISO-TP limit). */
#define RA_UDS_MOOP_READ_FILE 0x04
#define RA_UDS_XFER_MAX_BLOCK_LEN 0x0FFF
#define RA_UDS_XFER_BLOCK (RA_UDS_XFER_MAX_BLOCK_LEN - 2)
#define RA_UDS_FILE_MAX (4u << 20)  /* a larger file is 0x70 */

/* Fixed-point "not available" values (a NaN, or no result yet). The int16
 * angles' is the status frame's too (RA_STATUS_NO_ANGLE, -32768), so one
 * code means "not available" on either path. */
#define RA_UDS_NA_I16 0x8000
#define RA_UDS_NA_U16 0xFFFF
#define RA_UDS_NA_I32 0x7FFFFFFF

/* The workshop routine's live guidance (DID 0xA103, README "UDS"). */
struct ra_uds_guidance {
	bool valid;                 /* a workshop routine collecting poses */
	bool next, hold, enough, floor_known;
	uint16_t poses, pairs, pairs_needed, more_poses; /* pairs: of the rest being held */
	double pitch_sigma_deg, roll_sigma_deg, goal_sigma_deg; /* NAN/INFINITY: not yet */
	double range_m, azimuth_deg, height_m;                   /* the next pose */
};

/* The live adjustment's reading (DID 0xA104, README "UDS"). */
struct ra_uds_adjust {
	bool valid;                 /* an adjustment running */
	uint8_t status;             /* enum ra_adjust_status (radalign/adjust.h) */
	unsigned pairs;
	double pitch_deg, pitch_sigma_deg, yaw_change_deg, yaw_sigma_deg, elevation_deg, held_s;
	double range_m, height_m;   /* where the target goes (height NAN: the floor not seen yet) */
	double vertical_turns, horizontal_turns; /* signed: > 0 clockwise; 0 nothing to turn */
};

struct ra_uds_status {          /* the daemon's view; the daemon refreshes it before each request */
	uint8_t daemon_state;       /* enum ra_daemon_state (diag/daemon_state.h), as sent */
	uint8_t routine_state, routine_mode, progress_pct, detail;
	bool have_result;
	enum ra_verdict_status verdict; /* sent as ra_verdict_uds_byte; none without a result */
	enum ra_result_validity validity; /* of the stored result (with have_result) */
	double pitch_deg, roll_deg, pitch_sigma_deg, roll_sigma_deg;
	double calib[6];            /* p_x p_y p_z in m, theta_z theta_y theta_x in rad */
	uint16_t n_poses, n_ground;
	uint32_t result_time;       /* unix seconds of the result */
	bool radar_ok, lidar_ok;    /* sensors streaming now */
	uint8_t dtc_status[RA_DTC_COUNT];
	struct ra_uds_guidance guide;
	struct ra_uds_adjust adjust;
	/* the stored result's yaw (DID 0xA105): has_yaw false for a layout
	 * without a radial velocity; NAN angles when not measured */
	bool has_yaw;
	enum ra_verdict_status yaw_status;
	double yaw_deg, yaw_sigma_deg;
};

struct ra_uds_ops {
	/* 0 accepted, a positive NRC to refuse (e.g. 0x22), or RA_UDS_PENDING
	 * when the final answer comes later through ra_uds_complete. Any NULL
	 * hook: routine_start/stop answer 0x22; clear_dtcs clears the status
	 * bytes in struct ra_uds_status only. */
	int (*routine_start)(void *ctx, uint8_t mode);
	int (*routine_stop)(void *ctx);
	/* group: RA_DTC_GROUP_ALL or one DTC's number. The daemon persists the
	 * cleared status; may return RA_UDS_PENDING. */
	int (*clear_dtcs)(void *ctx, uint32_t group);
	/* 0x27 requestSeed: n random bytes into buf; 0 or -errno (NULL or an
	 * error: 0x22). */
	int (*random)(void *ctx, uint8_t *buf, size_t n);
	/* 0x38 readFile of name (the engine has checked it is one it serves):
	 * a snapshot of the file's bytes in *data (the hook's memory, at most
	 * RA_UDS_FILE_MAX bytes, kept until file_close), its length in *len; 0,
	 * or an NRC (0x22 no such file yet, 0x70 too large or unreadable).
	 * NULL: 0x22. */
	int (*file_open)(void *ctx, const char *name, const uint8_t **data, size_t *len);
	void (*file_close)(void *ctx, const uint8_t *data);
	void *ctx;
};

/* SecurityAccess: off (every service open, a seed of zeros) until
 * ra_uds_set_security gives it a key. */
struct ra_uds_security {
	bool enabled;
	unsigned required;          /* RA_UDS_SEC_* */
	uint8_t secret[RA_UDS_SECRET_MAX];
	size_t secret_len;
	bool unlocked;              /* until the session ends (0x10, S3) */
	bool seed_out;              /* a seed was sent: the next sendKey answers it */
	uint8_t seed[RA_UDS_SEED_LEN];
	unsigned failed;            /* invalid keys in a row */
	double delay_until;         /* after RA_UDS_MAX_ATTEMPTS of them (the `now` scale) */
};

/* The upload under way (0x38 to 0x37). */
struct ra_uds_xfer {
	bool active;
	const uint8_t *data;        /* the hook's snapshot */
	size_t len, pos;            /* pos: bytes sent so far */
	uint8_t counter;            /* blockSequenceCounter of the last block sent */
	bool sent;                  /* a block has gone out */
	size_t last_off, last_len;  /* that block, for a repeat of its counter */
};

struct ra_uds_server {
	struct ra_uds_ops ops;
	struct ra_uds_status *st;
	double s3_timeout_s;
	char sw_version[RA_UDS_SW_VERSION_MAX + 1];
	/* identification (ra_uds_set_ident): "" leaves the DID unsupported */
	char vin[18], part[RA_UDS_IDENT_MAX + 1], serial[RA_UDS_IDENT_MAX + 1], sw_number[RA_UDS_IDENT_MAX + 1];
	struct ra_uds_security sec;
	struct ra_uds_xfer xfer;
	double now;                 /* the request's time, for its handler */
	uint8_t session;
	double last_activity;       /* S3 runs from here */
	/* the request waiting for ra_uds_complete */
	bool pending;
	uint8_t pending_sid;
	uint32_t pending_group;     /* 0x14: the group to clear once it succeeds */
	uint8_t pending_pos[8];     /* its positive response, built when it came */
	uint8_t pending_pos_len;
	double pending_last_78;     /* when the last 0x78 went out */
};

void ra_uds_init(struct ra_uds_server *s, const struct ra_uds_ops *ops, struct ra_uds_status *st, double s3_timeout_s,
		 const char *sw_version);

/* The identification DIDs' values (NULL or "": that DID is not supported):
 * 0xF190 the VIN (17 characters, else left unsupported), 0xF187 the part
 * number, 0xF18C the serial number, 0xF189 the software version number. */
void ra_uds_set_ident(struct ra_uds_server *s, const char *vin, const char *part, const char *serial,
		      const char *sw_number);
/* SecurityAccess on with this secret (1..RA_UDS_SECRET_MAX bytes; copied),
 * guarding the services in `required` (RA_UDS_SEC_*). -EINVAL otherwise. */
int ra_uds_set_security(struct ra_uds_server *s, const uint8_t *secret, size_t len, unsigned required);
/* The upload's snapshot back to the hook, if one is held (at shutdown). */
void ra_uds_fini(struct ra_uds_server *s);

/* One request (physical, or functional when `functional`); writes the
 * response into resp (at most min(cap, RA_UDS_MAX_MSG) bytes) and returns
 * its length, 0 for no response. Send the response on the physical channel
 * also for a functional request (ISO 15765-2: functional is single-frame,
 * requests only). While a request is pending, TesterPresent is served and
 * every other request gets 0x21 busyRepeatRequest. */
size_t ra_uds_handle(struct ra_uds_server *s, const uint8_t *req, size_t n, bool functional, double now, uint8_t *resp,
		     size_t cap);

/* The pending request's final answer: rc 0 (its positive response, sent even
 * when the request asked to suppress it: a 0x78 went out), or an NRC.
 * RA_UDS_PENDING repeats 0x78 and keeps waiting; anything that is not an NRC
 * becomes 0x10 generalReject. 0 when nothing is pending. */
size_t ra_uds_complete(struct ra_uds_server *s, int rc, double now, uint8_t *resp, size_t cap);
bool ra_uds_pending(const struct ra_uds_server *s);

/* S3: back to the default session after s3_timeout_s without a request in a
 * non-default session (the session, its security unlock and an upload end;
 * a running routine keeps running). ra_uds_handle ticks first by itself. */
void ra_uds_tick(struct ra_uds_server *s, double now);

/* ra_uds_tick, and while a request is pending a repeated 0x78 into resp
 * every RA_UDS_PENDING_REPEAT_S (returns its length; 0 for nothing to send). */
size_t ra_uds_poll(struct ra_uds_server *s, double now, uint8_t *resp, size_t cap);

/* When ra_uds_poll next has something to do (S3 expiry or a 0x78 repeat), on
 * the `now` scale; -1 for never (default session, nothing pending). */
double ra_uds_next_deadline(const struct ra_uds_server *s);

uint8_t ra_uds_session(const struct ra_uds_server *s);

/* The encoders behind 0x22 and 0x31 0x03, usable for logs and tests.
 * ra_uds_did_read: the DID's data record (without the DID) into out; its
 * length, -ENOENT for an unknown DID, -ENOSPC when cap is too small. */
int ra_uds_did_read(const struct ra_uds_server *s, uint16_t did, uint8_t *out, size_t cap);
/* The routineStatusRecord of requestRoutineResults (RA_UDS_ROUTINE_RECORD_LEN
 * bytes): the routine's state, progress and detail, and the verdict and
 * angles only when the stored result is current, i.e. the last run's; a run
 * that failed or was stopped reports its detail with no verdict (0xFF) and
 * "not available" angles, never the result it set out to replace. */
void ra_uds_routine_record(const struct ra_uds_status *st, uint8_t out[RA_UDS_ROUTINE_RECORD_LEN]);

#endif
