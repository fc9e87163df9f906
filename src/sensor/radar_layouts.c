/* SPDX-License-Identifier: Apache-2.0 */
/* The shipped radar layouts, from ../shared/research/PROTOCOLS.md (section 1).
 * Signals are written as in a DBC: start|len@order±, factor, offset. */
#include "radalign/radar_layout.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define MOT(st, ln, f, o) {.start = (st), .len = (ln), .intel = false, .is_signed = false, .factor = (f), .offset = (o)}
#define MOTS(st, ln, f, o) {.start = (st), .len = (ln), .intel = false, .is_signed = true, .factor = (f), .offset = (o)}
#define INT(st, ln, f, o) {.start = (st), .len = (ln), .intel = true, .is_signed = false, .factor = (f), .offset = (o)}
#include "util/units.h"

/* Continental SRR208 / SRR20X (the paper's radar): polar clusters. */
static const struct ra_radar_layout srr208 = {
	.name = "srr208",
	.id_stride_per_sensor = 0x10,
	.azimuth_scale = RA_DEG,
	.count_mode = RA_COUNT_HEADER,
	.header_id = 0x70B,
	.count = {INT(0, 8, 1, 0)},
	.counter = INT(8, 2, 1, 0),
	.det = {
		.id_first = 0x70C, .id_last = 0x70C,
		.key = INT(0, 8, 1, 0),
		.field = {
			[RA_F_RCS] = INT(8, 8, 0.5, -50),
			[RA_F_RANGE] = INT(16, 8, 0.2, 0),
			[RA_F_AZIMUTH] = INT(24, 7, 2, -90),
			[RA_F_RANGE_RATE] = MOT(34, 11, 0.05, -35),
		},
	},
	.keep_field = -1,
	.n_other = 2,
	.other_ids = {0x60A, 0x60B},
};

/* Continental ARS408-21 cluster list (RadarCfg OutputType 2). */
static const struct ra_radar_layout ars408_clusters = {
	.name = "ars408-clusters",
	.id_stride_per_sensor = 0x10,
	.cartesian = true,
	.azimuth_scale = 1.0,
	.count_mode = RA_COUNT_HEADER,
	.header_id = 0x600,
	.count = {MOT(7, 8, 1, 0), MOT(15, 8, 1, 0)},
	.counter = MOT(23, 16, 1, 0),
	.det = {
		.id_first = 0x701, .id_last = 0x701,
		.key = MOT(7, 8, 1, 0),
		.field = {
			[RA_F_X] = MOT(15, 13, 0.2, -500),
			[RA_F_Y] = MOT(17, 10, 0.2, -102.3),
			[RA_F_VX] = MOT(39, 10, 0.25, -128),
			[RA_F_VY] = MOT(45, 9, 0.25, -64),
			[RA_F_STATUS] = MOT(50, 3, 1, 0),
			[RA_F_RCS] = MOT(63, 8, 0.5, -64),
		},
	},
	.n_aux = 1,
	.aux = {{
		.id_first = 0x702, .id_last = 0x702,
		.key = MOT(7, 8, 1, 0),
		.field = {
			[RA_F_QUALITY] = MOT(26, 3, 1, 0),
			[RA_F_INVALID] = MOT(39, 5, 1, 0),
		},
	}},
	.keep_field = -1,
	.n_other = 9,
	.other_ids = {0x200, 0x201, 0x202, 0x203, 0x204, 0x300, 0x301, 0x700, 0x008},
};

/* Continental ARS408-21 object list (RadarCfg OutputType 1). */
static const struct ra_radar_layout ars408_objects = {
	.name = "ars408-objects",
	.id_stride_per_sensor = 0x10,
	.cartesian = true,
	.azimuth_scale = 1.0,
	.count_mode = RA_COUNT_HEADER,
	.header_id = 0x60A,
	.count = {MOT(7, 8, 1, 0)},
	.counter = MOT(15, 16, 1, 0),
	.det = {
		.id_first = 0x60B, .id_last = 0x60B,
		.key = MOT(7, 8, 1, 0),
		.field = {
			[RA_F_X] = MOT(15, 13, 0.2, -500),
			[RA_F_Y] = MOT(18, 11, 0.2, -204.6),
			[RA_F_VX] = MOT(39, 10, 0.25, -128),
			[RA_F_VY] = MOT(45, 9, 0.25, -64),
			[RA_F_STATUS] = MOT(50, 3, 1, 0),
			[RA_F_RCS] = MOT(63, 8, 0.5, -64),
		},
	},
	.n_aux = 3,
	.aux = {
		{.id_first = 0x60C, .id_last = 0x60C, .key = MOT(7, 8, 1, 0),
		 .field = {[RA_F_QUALITY] = MOT(55, 3, 1, 0)}},
		{.id_first = 0x60D, .id_last = 0x60D, .key = MOT(7, 8, 1, 0)},
		{.id_first = 0x60E, .id_last = 0x60E, .key = MOT(7, 8, 1, 0)},
	},
	.keep_field = -1,
	.n_other = 9,
	.other_ids = {0x200, 0x201, 0x202, 0x203, 0x204, 0x300, 0x301, 0x700, 0x008},
};

/* Delphi ESR: 64 track slots 0x500–0x53F every scan, track power in 0x540
 * (7 tracks per group; power in dB with a −10 dB offset, as Apollo reads it).
 * CAN_TX_TRACK_ANGLE is positive to the right of boresight: openpilot's
 * Volvo ESR interface flips it for a left-positive lateral offset (yRel =
 * −r·sin a), as its Ford MRR code does for CAN_DET_AZIMUTH; Apollo uses the
 * angle as sent, in a pipeline never checked for the lateral sign. Our
 * azimuth is left-positive, so the scale is negative ("azimuth_positive":
 * "right" in a layout file). */
static const struct ra_radar_layout esr = {
	.name = "esr",
	.azimuth_scale = -RA_DEG,
	.count_mode = RA_COUNT_FIXED,
	.header_id = 0x4E0,
	.counter = MOT(31, 16, 1, 0),
	.det = {
		.id_first = 0x500, .id_last = 0x53F,
		.field = {
			[RA_F_RANGE] = MOT(18, 11, 0.1, 0),
			[RA_F_AZIMUTH] = MOTS(12, 10, 0.1, 0),
			[RA_F_RANGE_RATE] = MOTS(53, 14, 0.01, 0),
			[RA_F_STATUS] = MOT(15, 3, 1, 0),
		},
	},
	.n_aux = 1,
	.aux = {{
		.id_first = 0x540, .id_last = 0x540,
		.group = INT(0, 4, 1, 0), .slots = 7, .stride = 7, .slot_bits = 8,
		.field = {[RA_F_RCS] = INT(8, 5, 1, -10)},
	}},
	.keep_field = RA_F_STATUS,
	.n_drop = 1,
	.drop_values = {0},
	.n_other = 10,
	.other_ids = {0x4E1, 0x4E2, 0x4E3, 0x4F0, 0x4F1, 0x5F2, 0x5F3, 0x5F4, 0x5E4, 0x5E8},
};

/* Delphi/Aptiv MRR (Ford CADS): 64 detection slots 0x120–0x15F.
 * CAN_DET_AZIMUTH is positive to the right (openpilot's Ford radar
 * interface: yRel = −sin(azimuth)·dist, "left is positive"): negative scale. */
static const struct ra_radar_layout mrr = {
	.name = "mrr",
	.azimuth_scale = -1.0,
	.count_mode = RA_COUNT_FIXED,
	.header_id = 0x170,
	.counter = MOT(31, 16, 1, 0),
	.det = {
		.id_first = 0x120, .id_last = 0x15F,
		.field = {
			[RA_F_RANGE] = MOT(31, 14, 0.015625, 0),
			[RA_F_AZIMUTH] = MOT(47, 14, 0.0003834, -3.1416),
			[RA_F_RANGE_RATE] = MOT(15, 14, 0.015625, -128),
			[RA_F_RCS] = MOT(7, 7, 1, -64),
			[RA_F_QUALITY] = MOT(0, 1, 1, 0),
		},
	},
	.keep_field = RA_F_QUALITY,
	.n_drop = 1,
	.drop_values = {0},
	.n_other = 5,
	.other_ids = {0x171, 0x172, 0x173, 0x174, 0x175},
};

static const struct ra_radar_layout *const builtin[] = {&srr208, &ars408_clusters, &ars408_objects, &esr, &mrr};

const struct ra_radar_layout *ra_radar_layout_builtin(const char *name)
{
	for (unsigned i = 0; i < sizeof builtin / sizeof builtin[0]; i++)
		if (!strcmp(builtin[i]->name, name))
			return builtin[i];
	return NULL;
}

const char *ra_radar_layout_builtin_name(unsigned i)
{
	return i < sizeof builtin / sizeof builtin[0] ? builtin[i]->name : NULL;
}

size_t ra_radar_layout_builtin_list(char *buf, size_t cap)
{
	size_t n = 0;
	if (cap)
		buf[0] = 0;
	for (unsigned i = 0; i < sizeof builtin / sizeof builtin[0]; i++) {
		int w = snprintf(n < cap ? buf + n : NULL, n < cap ? cap - n : 0, "%s%s", i ? ", " : "", builtin[i]->name);
		n += (size_t)w;
	}
	return n;
}

const struct ra_can_signal *ra_radar_layout_field(const struct ra_radar_layout *l, int f)
{
	const struct ra_can_signal *sg = &l->det.field[f];
	for (unsigned a = 0; !sg->len && a < l->n_aux; a++)
		sg = &l->aux[a].field[f];
	return sg;
}

static double field_step(const struct ra_radar_layout *l, int f)
{
	const struct ra_can_signal *sg = ra_radar_layout_field(l, f);
	return sg->len ? fabs(sg->factor) : 0.0;
}

void ra_radar_layout_steps(const struct ra_radar_layout *l, double *range_m, double *azimuth_rad, double *rcs_db,
			   double *xy_m)
{
	*range_m = field_step(l, RA_F_RANGE);
	*azimuth_rad = field_step(l, RA_F_AZIMUTH) * fabs(l->azimuth_scale);
	*rcs_db = field_step(l, RA_F_RCS);
	*xy_m = l->cartesian ? fmax(field_step(l, RA_F_X), field_step(l, RA_F_Y)) : 0.0;
}
