/* SPDX-License-Identifier: Apache-2.0 */
/* Radar CAN layouts: which messages carry a cycle's header, its detections
 * and their auxiliary data, and where each value sits. The decoder and the
 * encoder are driven by these tables only, so a radar is added by describing
 * its messages (ra_radar_layout_from_json), with no code change. */
#ifndef RADALIGN_RADAR_LAYOUT_H
#define RADALIGN_RADAR_LAYOUT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/can_signal.h"

/* Values a detection can carry. */
enum ra_det_field {
	RA_F_RANGE,      /* m */
	RA_F_AZIMUTH,    /* rad after unit conversion, positive to the left */
	RA_F_X,          /* m, forward (Cartesian layouts) */
	RA_F_Y,          /* m, left */
	RA_F_RCS,        /* dBm² */
	RA_F_RANGE_RATE, /* m/s, positive receding */
	RA_F_VX,         /* m/s */
	RA_F_VY,
	RA_F_STATUS,     /* dynamic property / track status */
	RA_F_QUALITY,    /* validity level / false-alarm class / probability of existence */
	RA_F_INVALID,    /* invalid-state code */
	RA_NFIELDS
};

const char *ra_det_field_name(enum ra_det_field f);

#define RA_LAYOUT_MAX_AUX 4
#define RA_LAYOUT_MAX_COUNT 2   /* header count signals that add up (near + far) */
#define RA_LAYOUT_MAX_OTHER 16
#define RA_LAYOUT_NAME_MAX 48

/* A detection-carrying message: one per detection (a single ID repeated, the
 * detection's key in a signal) or one per slot (an ID range, key = id − first). */
struct ra_layout_msg {
	uint32_t id_first, id_last; /* for sensor 0 */
	uint8_t min_len;            /* shortest acceptable DLC (computed from the signals) */
	struct ra_can_signal key;   /* len 0: key is id − id_first */
	struct ra_can_signal field[RA_NFIELDS];
	/* grouped auxiliary data (Delphi ESR 0x540): key = group·stride + slot;
	 * slot k's fields sit slot_bits·k above the ones given */
	struct ra_can_signal group;
	uint8_t slots, stride, slot_bits;
};

enum ra_count_mode {
	RA_COUNT_HEADER, /* the header says how many detection messages follow */
	RA_COUNT_FIXED,  /* every slot of the ID range is sent each cycle */
};

struct ra_radar_layout {
	char name[RA_LAYOUT_NAME_MAX];
	uint32_t id_stride_per_sensor; /* IDs += stride × sensor id (0x10 for Continental) */
	bool cartesian;                /* detections carry x/y, range/azimuth are derived */
	double azimuth_scale;          /* radians per unit of the azimuth signal; negative when
					* the radar counts azimuth positive to the right */
	enum ra_count_mode count_mode;
	uint32_t header_id;
	uint8_t header_min_len;
	struct ra_can_signal count[RA_LAYOUT_MAX_COUNT];
	struct ra_can_signal counter;  /* cycle counter; len 0: counted locally */
	struct ra_layout_msg det;
	unsigned n_aux;
	struct ra_layout_msg aux[RA_LAYOUT_MAX_AUX];
	/* keep a detection only if this field's value is not one of these */
	int keep_field;                /* -1: keep all */
	unsigned n_drop;
	double drop_values[4];
	/* messages of the radar that are not part of the list (state, version) */
	unsigned n_other;
	uint32_t other_ids[RA_LAYOUT_MAX_OTHER];
};

/* The shipped layouts, by name; their one table is src/sensor/radar_layouts.c
 * (a layout added there is known to every message, help text and test).
 * NULL when unknown. */
const struct ra_radar_layout *ra_radar_layout_builtin(const char *name);
const char *ra_radar_layout_builtin_name(unsigned i); /* NULL past the end */

/* The shipped names joined by ", " ("srr208, ars408-clusters, ...") into buf,
 * for messages and help texts. Returns the length the whole list needs (as
 * snprintf: the text is cut short when that is >= cap). */
size_t ra_radar_layout_builtin_list(char *buf, size_t cap);

/* The signal that carries field f (enum ra_field): in the detection message,
 * else the first auxiliary message that has it; one of len 0 when none does. */
const struct ra_can_signal *ra_radar_layout_field(const struct ra_radar_layout *l, int f);

/* The step of each measured quantity as the layout encodes it (signal
 * factor; azimuth in rad), 0 where the layout does not carry it: range,
 * azimuth and RCS, and x/y for a Cartesian layout (the coarser of the two). */
void ra_radar_layout_steps(const struct ra_radar_layout *l, double *range_m, double *azimuth_rad, double *rcs_db,
			   double *xy_m);

/* Check a layout and fill in its derived values (min_len). -EINVAL with a
 * reason in err. */
int ra_radar_layout_finish(struct ra_radar_layout *l, char *err, size_t errlen);

/* A layout from its JSON description (the format is in the README). On
 * error: -EINVAL and "PATH: reason" in err, e.g.
 * "detection.fields.range: bad signal '15|13@2+'". */
int ra_radar_layout_from_json(const char *json, struct ra_radar_layout *l, char *err, size_t errlen);

#endif
