/* SPDX-License-Identifier: Apache-2.0 */
/* DTC numbers and the ISO 14229-1 Annex D status byte. The numbers are
 * 3-byte ISO 14229-1 DTCs: an SAE J2012 code in the high two bytes (C = 01,
 * U = 11 in the top bits) and a J2012 failure type byte. The codes are in the
 * manufacturer-controlled ranges (C1xxx, U1xxx); one base code for the
 * alignment check with the failure type telling what went wrong. */
#include "diag/dtc.h"

#include <errno.h>
#include <stdio.h>

static const struct {
	uint32_t code;
	const char *name;
} dtcs[RA_DTC_COUNT] = {
	[RA_DTC_MISALIGNED] = {0x5A1078, "radar misaligned"},            /* 78 alignment or adjustment incorrect */
	[RA_DTC_NOT_CALIBRATED] = {0x5A1054, "radar not calibrated"},    /* 54 missing calibration */
	[RA_DTC_TARGET_NOT_SEEN] = {0x5A1097, "calibration target not seen"}, /* 97 operation obstructed or blocked */
	[RA_DTC_LIDAR_MISSING] = {0xDA1287, "LiDAR data missing"},       /* 87 missing message */
	[RA_DTC_RADAR_MISSING] = {0xDA1187, "radar data missing"},       /* 87 missing message */
};

uint32_t ra_dtc_code(enum ra_dtc d)
{
	return (unsigned)d < RA_DTC_COUNT ? dtcs[d].code : 0;
}

const char *ra_dtc_name(enum ra_dtc d)
{
	return (unsigned)d < RA_DTC_COUNT ? dtcs[d].name : "unknown DTC";
}

int ra_dtc_find(uint32_t code)
{
	for (int i = 0; i < RA_DTC_COUNT; i++)
		if (dtcs[i].code == code)
			return i;
	return -ENOENT;
}

char *ra_dtc_format(uint32_t code, char buf[9])
{
	static const char sys[4] = {'P', 'C', 'B', 'U'};
	unsigned hi = (code >> 8) & 0xFFFF;
	snprintf(buf, 9, "%c%u%03X-%02X", sys[hi >> 14], (hi >> 12) & 3, hi & 0xFFF, code & 0xFF);
	return buf;
}

void ra_dtc_report(uint8_t *status, bool failed)
{
	uint8_t s = *status & (uint8_t)~(RA_DTC_TNCTOC | RA_DTC_TNCSLC);
	if (failed)
		s |= RA_DTC_TF | RA_DTC_TFTOC | RA_DTC_TFSLC | RA_DTC_PDTC | RA_DTC_CDTC;
	else
		s &= (uint8_t)~RA_DTC_TF;
	*status = s & RA_DTC_AVAILABILITY_MASK;
}

void ra_dtc_new_cycle(uint8_t *status)
{
	uint8_t s = *status;
	/* a cycle that ran the test and never failed it ends the pending state */
	if (!(s & (RA_DTC_TNCTOC | RA_DTC_TFTOC)))
		s &= (uint8_t)~RA_DTC_PDTC;
	s &= (uint8_t)~RA_DTC_TFTOC;
	s |= RA_DTC_TNCTOC;
	*status = s & RA_DTC_AVAILABILITY_MASK;
}

void ra_dtc_clear(uint8_t *status)
{
	*status = RA_DTC_TNCSLC | RA_DTC_TNCTOC;
}

unsigned ra_dtc_count_matching(const uint8_t *status, uint8_t mask)
{
	unsigned n = 0;
	for (int i = 0; i < RA_DTC_COUNT; i++)
		if (status[i] & mask & RA_DTC_AVAILABILITY_MASK)
			n++;
	return n;
}

int ra_dtc_records(const uint8_t *status, uint8_t mask, bool match_all, uint8_t *out, size_t cap)
{
	size_t n = 0;
	for (int i = 0; i < RA_DTC_COUNT; i++) {
		if (!match_all && !(status[i] & mask & RA_DTC_AVAILABILITY_MASK))
			continue;
		if (n + 4 > cap)
			return -ENOSPC;
		out[n++] = (uint8_t)(dtcs[i].code >> 16);
		out[n++] = (uint8_t)(dtcs[i].code >> 8);
		out[n++] = (uint8_t)dtcs[i].code;
		out[n++] = status[i] & RA_DTC_AVAILABILITY_MASK;
	}
	return (int)n;
}
