/* SPDX-License-Identifier: Apache-2.0 */
/* The service's diagnostic trouble codes and their ISO 14229-1 status byte
 * (Annex D). Pure: the caller owns the status bytes and persists them. */
#ifndef RADALIGN_DTC_H
#define RADALIGN_DTC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

enum ra_dtc {
	RA_DTC_MISALIGNED,      /* C1A10-78: pitch or roll outside the tolerance */
	RA_DTC_NOT_CALIBRATED,  /* C1A10-54: no valid radar-LiDAR calibration stored */
	RA_DTC_TARGET_NOT_SEEN, /* C1A10-97: the workshop routine never saw the target */
	RA_DTC_LIDAR_MISSING,   /* U1A12-87: no LiDAR packets */
	RA_DTC_RADAR_MISSING,   /* U1A11-87: no radar CAN messages */
	RA_DTC_COUNT
};

/* statusOfDTC bits (ISO 14229-1 D.2) */
#define RA_DTC_TF 0x01      /* testFailed */
#define RA_DTC_TFTOC 0x02   /* testFailedThisOperationCycle */
#define RA_DTC_PDTC 0x04    /* pendingDTC */
#define RA_DTC_CDTC 0x08    /* confirmedDTC */
#define RA_DTC_TNCSLC 0x10  /* testNotCompletedSinceLastClear */
#define RA_DTC_TFSLC 0x20   /* testFailedSinceLastClear */
#define RA_DTC_TNCTOC 0x40  /* testNotCompletedThisOperationCycle */
#define RA_DTC_WIR 0x80     /* warningIndicatorRequested: not supported */

/* The bits this server maintains (DTCStatusAvailabilityMask): all but WIR. */
#define RA_DTC_AVAILABILITY_MASK 0x7F
/* ClearDiagnosticInformation's group for every DTC */
#define RA_DTC_GROUP_ALL 0xFFFFFFu
/* DTCFormatIdentifier of 0x19 0x01: ISO_14229-1_DTCFormat (3-byte DTCs:
 * two bytes of SAE J2012 code and a failure type byte) */
#define RA_DTC_FORMAT_ISO14229 0x01

/* The 3-byte DTC number (high, middle, low = failure type byte). */
uint32_t ra_dtc_code(enum ra_dtc d);
/* What it means, e.g. "radar misaligned". */
const char *ra_dtc_name(enum ra_dtc d);
/* The DTC with that 3-byte number, or -ENOENT. */
int ra_dtc_find(uint32_t code);
/* A 3-byte number as a technician reads it: "C1A10-78". buf needs 9 bytes;
 * returns buf. */
char *ra_dtc_format(uint32_t code, char buf[9]);

/* One test result this operation cycle. A failure sets testFailed,
 * testFailedThisOperationCycle, testFailedSinceLastClear, pendingDTC and
 * confirmedDTC (this server confirms after one failed cycle: the routine is
 * its own debounce, a failed check is not a transient); a pass clears
 * testFailed. Either clears both testNotCompleted bits. */
void ra_dtc_report(uint8_t *status, bool failed);
/* At the start of an operation cycle (daemon start): pendingDTC falls when
 * the last cycle completed the test without a failure; the this-cycle bits
 * restart (testFailedThisOperationCycle 0, testNotCompletedThisOperationCycle
 * 1). confirmedDTC has no ageing: it stays until a clear. */
void ra_dtc_new_cycle(uint8_t *status);
/* After ClearDiagnosticInformation: 0x50 (testNotCompletedSinceLastClear |
 * testNotCompletedThisOperationCycle). */
void ra_dtc_clear(uint8_t *status);

/* Of status[RA_DTC_COUNT]: how many DTCs match mask (a DTC matches when
 * (status & RA_DTC_AVAILABILITY_MASK & mask) != 0, ISO 14229-1 0x19). */
unsigned ra_dtc_count_matching(const uint8_t *status, uint8_t mask);
/* Their DTCAndStatusRecords (3 bytes of number, 1 of status) into out;
 * all DTCs when match_all. Returns the bytes written, or -ENOSPC. */
int ra_dtc_records(const uint8_t *status, uint8_t mask, bool match_all, uint8_t *out, size_t cap);

#endif
