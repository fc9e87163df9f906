/* SPDX-License-Identifier: Apache-2.0 */
/* Radar CAN decoding and encoding, driven by a layout (radar_layout.h):
 * frames in, one detection list per radar cycle out, and the mirror image.
 * Pure: no I/O, no allocation; all state in caller-owned structs. */
#ifndef RADALIGN_RADAR_H
#define RADALIGN_RADAR_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/can_source.h"
#include "radalign/radar_layout.h"

#define RA_RADAR_MAX_DET 256 /* detections per cycle; keys are 0..255 */

struct ra_detection {
	uint32_t key;               /* cluster / object / track id, or slot */
	uint32_t has;               /* bit f set: v[f] holds a value */
	double v[RA_NFIELDS];       /* SI units: m, rad, dBm², m/s; codes as numbers */
};

struct ra_radar_cycle {
	int64_t t_ns;      /* time of the cycle's header frame */
	uint32_t counter;  /* the radar's cycle counter (or counted locally) */
	uint32_t expected; /* detection messages announced (or slots) */
	uint32_t received; /* detection messages seen */
	uint32_t n;        /* detections kept (after the layout's keep rule) */
	uint32_t aux[RA_LAYOUT_MAX_AUX]; /* auxiliary messages matched, per aux message */
	bool complete;     /* received == expected */
	struct ra_detection det[RA_RADAR_MAX_DET];
};

/* Why a frame was not used; each counted in ra_radar_stats. */
enum ra_radar_reject {
	RA_REJ_UNKNOWN_ID,   /* not a message of this layout */
	RA_REJ_SHORT,        /* DLC too small for the message's signals */
	RA_REJ_FRAME_TYPE,   /* RTR or extended-ID frame where a classic data frame was expected */
	RA_REJ_NO_HEADER,    /* list data before any header */
	RA_REJ_TOO_MANY,     /* more detection messages than the header announced */
	RA_REJ_DUPLICATE,    /* a key seen twice in one cycle */
	RA_REJ_BAD_KEY,      /* key ≥ RA_RADAR_MAX_DET */
	RA_REJ_UNMATCHED,    /* auxiliary data for a detection not in this cycle */
	RA_REJ_FD,           /* a CAN FD frame: no shipped layout is FD, so none is decoded */
	RA_REJ_ERROR_FRAME,  /* a bus error frame: counted, never decoded */
	RA_NREJECT
};

const char *ra_radar_reject_name(enum ra_radar_reject r);

struct ra_radar_stats {
	uint64_t frames, headers, detections, aux, other;
	uint64_t cycles, incomplete_cycles, dropped_detections;
	uint64_t rejected[RA_NREJECT];
};

/* A layout bound to a sensor: IDs shifted by the sensor's offset. */
struct ra_radar_codec {
	struct ra_radar_layout lay;
	uint32_t id_offset;
};

int ra_radar_codec_init(struct ra_radar_codec *c, const struct ra_radar_layout *l, unsigned sensor_id,
			char *err, size_t errlen);

struct ra_radar_decoder {
	struct ra_radar_codec codec;
	bool in_cycle;
	uint32_t local_counter;
	int16_t slot_of_key[RA_RADAR_MAX_DET]; /* index into cur.det, -1 none, -2 dropped */
	struct ra_radar_cycle cur;
	struct ra_radar_stats stats;
	enum ra_radar_reject last_reject;
};

/* The identifiers the radar sends (for a kernel receive filter): header,
 * detection list, auxiliary messages. Their count (at most cap). */
size_t ra_radar_codec_ids(const struct ra_radar_codec *c, uint32_t *ids, size_t cap);

int ra_radar_decoder_init(struct ra_radar_decoder *d, const struct ra_radar_layout *l, unsigned sensor_id,
			  char *err, size_t errlen);

/* A new stream: the cycle in progress forgotten (the layout and the
 * counts kept), as ra_radar_decoder_init left it. */
void ra_radar_decoder_reset(struct ra_radar_decoder *d);

/* Feed one frame. 1: a cycle finished and was copied to *out; 0: frame
 * used or ignored (a non-list message of the radar); -EBADMSG: frame
 * rejected, d->last_reject says why (and it is counted). */
int ra_radar_decode(struct ra_radar_decoder *d, const struct ra_can_frame *f, struct ra_radar_cycle *out);

/* End of stream: the cycle in progress, if any (1), else 0. */
int ra_radar_flush(struct ra_radar_decoder *d, struct ra_radar_cycle *out);

/* The frames a radar would send for cycle c: header, detections, auxiliary
 * messages, each stamped c->t_ns. Returns the frame count, -ENOSPC when max
 * is too small, -ERANGE when a value does not fit its signal. */
int ra_radar_encode(const struct ra_radar_codec *codec, const struct ra_radar_cycle *c,
		    struct ra_can_frame *frames, size_t max);

/* Fill the derived values of a detection: x/y from range/azimuth or the
 * reverse, range rate from vx/vy. */
void ra_detection_derive(struct ra_detection *d);

#endif
