/* SPDX-License-Identifier: Apache-2.0 */
/* Velodyne HDL-32E and VLP-16: the 1206-byte data packet, the 512-byte
 * position packet, and a streaming decoder that turns data packets into
 * points and marks where each revolution begins.
 *
 * The decoder is pure: bytes in, points out, no I/O and no allocation. Its
 * state is a caller-owned struct of fixed size; points go into a caller
 * buffer of RA_VELO_MAX_POINTS. A bad packet is rejected whole, counted under
 * its reason in the decoder's stats, and leaves the state as it was.
 *
 * Frame and units (those of VeloView and PCL): azimuth α clockwise from +y in
 * the sensor's horizontal plane, elevation ω; x = r cosω sinα,
 * y = r cosω cosα, z = r sinω, metres. */
#ifndef RADALIGN_VELODYNE_H
#define RADALIGN_VELODYNE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define RA_VELO_PACKET_LEN 1206
#define RA_VELO_POSITION_LEN 512
#define RA_VELO_BLOCKS 12
#define RA_VELO_CHANNELS 32 /* returns per block: 32 lasers, or 2 × 16 on the VLP-16 */
#define RA_VELO_MAX_POINTS (RA_VELO_BLOCKS * RA_VELO_CHANNELS)
#define RA_VELO_MAX_LASERS 32
#define RA_VELO_BLOCK_FLAG 0xeeffu /* bytes FF EE on the wire */
#define RA_VELO_AZIMUTH_UNITS 36000 /* azimuths are in 0.01° */
#define RA_VELO_DATA_PORT 2368
#define RA_VELO_POSITION_PORT 8308
#define RA_VELO_DISTANCE_LSB_M 0.002
#define RA_VELO_US_PER_HOUR 3600000000u

enum ra_velo_model {
	RA_VELO_MODEL_AUTO = 0, /* from the packets: timing and the product byte */
	RA_VELO_HDL32E,
	RA_VELO_VLP16,
};

/* Factory bytes 1204 (return mode) and 1205 (product). */
enum {
	RA_VELO_RET_STRONGEST = 0x37,
	RA_VELO_RET_LAST = 0x38,
	RA_VELO_RET_DUAL = 0x39,
	RA_VELO_PRODUCT_HDL32E = 0x21,
	RA_VELO_PRODUCT_VLP16 = 0x22,
};

struct ra_velo_point {
	double time_us;     /* µs since the top of the hour: packet timestamp + firing offset */
	float x, y, z;      /* m */
	float distance;     /* m, with the calibration's distance correction */
	float azimuth;      /* deg [0, 360): this laser's interpolated azimuth, before rotCorrection */
	uint8_t intensity;
	uint8_t ring;       /* laser 0..31 (HDL-32E) or 0..15 (VLP-16) */
	uint8_t ret;        /* RA_VELO_RET_STRONGEST or RA_VELO_RET_LAST; in dual mode the
			     * first block of a pair is the last return, the second the
			     * strongest (VLP-16 manual; taken to hold for the HDL-32E) */
	uint8_t block;      /* block 0..11 of its packet */
};

/* What one decoded packet held, besides its points. */
struct ra_velo_packet_info {
	uint32_t timestamp_us;
	enum ra_velo_model model;
	uint8_t return_mode, product;
	uint16_t n_points;
	/* bit i: block i begins a new revolution (its azimuth is below the
	 * previous block's, in this packet or the one before; VeloView's rule,
	 * on the raw values, so 36000 still belongs to the old revolution) */
	uint16_t new_revolution;
	uint16_t azimuth[RA_VELO_BLOCKS];            /* block azimuths as sent, 0.01°, ≤ 36000 */
	uint16_t block_start[RA_VELO_BLOCKS + 1];    /* first point of each block; [12] = n_points */
};

/* Bad packets, by reason; each rejected packet is counted once, under the
 * first check it fails (in the order below). */
struct ra_velo_stats {
	uint64_t packets;       /* decoded */
	uint64_t points;        /* delivered */
	uint64_t no_returns;    /* raw distance 0 (nothing within range): dropped */
	uint64_t revolutions;   /* revolution starts seen (new_revolution bits) */
	uint64_t bad_length;    /* not 1206 bytes */
	uint64_t unknown_product;   /* auto model and a product byte that is neither 0x21 nor 0x22 */
	uint64_t bad_return_mode;   /* byte 1204 not 0x37/0x38/0x39 */
	uint64_t bad_flag;      /* a block not starting FF EE */
	uint64_t bad_azimuth;   /* a block azimuth above 36000 (36000 itself occurs in
				 * real captures at the wrap and is taken as 0°) */
	/* auto model only (see ra_velo_decoder.autodet): */
	uint64_t model_pending;     /* refused while the evidence was not enough to decide */
	uint64_t model_conflict;    /* refused: the evidence disagreed (see the note) */
	uint64_t product_mismatch;  /* decoded, but the product byte names the other model */
};

/* The auto model's decision, kept across packets. Evidence per packet: the
 * block azimuth step (a block is 46.08 µs on the HDL-32E, 110.592 µs on the
 * VLP-16, so at 5–20 Hz the HDL's step is 0.083–0.33° and the VLP's
 * 0.20–0.80°: below 0.19° only the HDL, above 0.35° only the VLP), the
 * packet period from consecutive device timestamps (552.96 µs HDL-32E,
 * 1327.1 µs VLP-16; half in dual return) and the product byte (0x21, 0x22;
 * 0 from early firmware, no evidence; the 2014 VLP-16 sample says 0x21).
 * The model is fixed once two of the three agree and none disagrees, or
 * when step and period agree against the byte (decoded, counted as
 * product_mismatch, said in the note). Step against period, or the byte
 * against the only timing evidence, refuses every packet (model_conflict)
 * with the reason in the note. Until then a packet is decoded with the one
 * evidence present, or refused (model_pending) if none or if it
 * contradicts the byte. */
struct ra_velo_autodet {
	enum ra_velo_model fixed;   /* RA_VELO_MODEL_AUTO until decided */
	bool refused;
	bool have_prev;
	uint32_t prev_timestamp_us;
	char note[224];             /* the evidence and the decision, or why refused */
};

/* Per-laser calibration, VeloView's fields (its XML's cm converted to m). */
struct ra_velo_laser_calib {
	double vert_deg;          /* vertCorrection: elevation */
	double rot_deg;           /* rotCorrection: subtracted from the azimuth */
	double dist_m;            /* distCorrection: added to the distance */
	double dist_x_m, dist_y_m;  /* distCorrectionX/Y: read, not applied (HDL-64 only) */
	double vert_offset_m;     /* vertOffsetCorrection */
	double horiz_offset_m;    /* horizOffsetCorrection */
	double focal_distance_m, focal_slope; /* read, not applied (intensity correction) */
};

struct ra_velo_calib {
	unsigned n_lasers;        /* entries 0..n_lasers-1 are valid */
	double dist_lsb_m;        /* distance unit (distLSB_) */
	struct ra_velo_laser_calib laser[RA_VELO_MAX_LASERS];
};

/* Per-laser constants the decoder precomputes from a calibration. */
struct ra_velo_geom {
	double cos_vert, sin_vert, cos_rot, sin_rot;
	double dist_m, vert_offset_m, horiz_offset_m;
};

/* The decoder's state and its tables (by model: index 0, AUTO, unused).
 * Everything a point needs but its raw bytes and the block's azimuth is
 * precomputed here, so the packet path has no trig and no division. */
struct ra_velo_decoder {
	enum ra_velo_model model;       /* forced, or RA_VELO_MODEL_AUTO */
	double dist_lsb_m[3];           /* by model */
	struct ra_velo_geom geom[3][RA_VELO_CHANNELS]; /* by model, by channel (its laser's) */
	bool plain[3];                  /* by model: no rotational or offset correction in the calibration */
	double fire_us[3][2][RA_VELO_BLOCKS][RA_VELO_CHANNELS]; /* by model, dual: ra_velo_firing_offset_us */
	double vlp_frac[RA_VELO_CHANNELS]; /* VLP-16 channel k's share of the step to the next firing */
	bool have_prev;
	uint16_t prev_azimuth;          /* last block's azimuth, across packets */
	struct ra_velo_autodet autodet; /* model AUTO only */
	struct ra_velo_stats stats;
};

/* model: RA_VELO_MODEL_AUTO decides from the packets (struct
 * ra_velo_autodet); a forced model ignores the product byte (the 2014
 * VLP-16 sample says 0x21). Built-in vertical tables, no other correction. */
void ra_velo_decoder_init(struct ra_velo_decoder *d, enum ra_velo_model model);
/* Use calibration c for model m (for both models if m is AUTO). -EINVAL if
 * c has fewer lasers than the model or a value is out of range. */
int ra_velo_decoder_set_calib(struct ra_velo_decoder *d, enum ra_velo_model m,
			      const struct ra_velo_calib *c);
/* Forget the previous azimuth (a new stream): the next packet starts no revolution. */
void ra_velo_decoder_reset(struct ra_velo_decoder *d);
/* A new stream from a sensor not yet seen: the reset, and the auto model
 * decides again (as ra_velo_decoder_init left it; the calibration and the
 * counts kept). */
void ra_velo_decoder_restart(struct ra_velo_decoder *d);

/* Decode one data packet into pts[0..cap) (cap ≥ RA_VELO_MAX_POINTS) in
 * block order, channel 0..31 within a block, returns with raw distance 0
 * dropped. Returns the number of points, or -EMSGSIZE (length), -EPROTONOSUPPORT
 * (product or return mode), -EBADMSG (flag or azimuth), -ENOBUFS (cap), and in
 * auto model -EAGAIN (not decided yet) or -EPROTO (the evidence disagrees:
 * d->autodet.note says how).
 *
 * Each laser's azimuth is the block's, advanced by its firing time: with Δ
 * the rotation to the next firing in the packet (the last firing reuses the
 * one before), HDL-32E laser k is at A + round(Δ·k·1.152/46.08) in whole
 * 0.01° (ties to even), VLP-16 channel k at A + Δ·(⌊k/16⌋·55.296 +
 * (k mod 16)·2.304)/110.592, not rounded. These reproduce VeloView's golden
 * outputs (PROTOCOLS.md §3.1). */
int ra_velo_decode(struct ra_velo_decoder *d, const uint8_t *buf, size_t len,
		   struct ra_velo_point *pts, size_t cap, struct ra_velo_packet_info *info);

/* The data packet's fields, undecoded: what the encoder writes. */
struct ra_velo_block {
	uint16_t azimuth;                   /* 0.01°, ≤ 36000 */
	uint16_t distance[RA_VELO_CHANNELS]; /* units of the distance LSB (2 mm), 0 = no return */
	uint8_t intensity[RA_VELO_CHANNELS];
};

struct ra_velo_raw {
	struct ra_velo_block block[RA_VELO_BLOCKS];
	uint32_t timestamp_us;  /* < RA_VELO_US_PER_HOUR */
	uint8_t return_mode, product;
};

/* Write r as a 1206-byte packet into buf. Returns RA_VELO_PACKET_LEN,
 * -ENOBUFS (cap) or -EINVAL (an azimuth above 36000 or a timestamp past
 * the hour). */
int ra_velo_encode(const struct ra_velo_raw *r, uint8_t *buf, size_t cap);
/* Read a packet's fields: -EMSGSIZE, -EBADMSG (flag or azimuth) or 0. */
int ra_velo_parse_raw(const uint8_t *buf, size_t len, struct ra_velo_raw *r);
/* Distance in metres to raw units, rounded; 0 (no return) for ≤ 0, NaN or
 * beyond the 16-bit range. */
uint16_t ra_velo_distance_raw(double metres);

/* The model's geometry without calibration, for a simulator. */
unsigned ra_velo_lasers(enum ra_velo_model m);                /* 32 or 16; 0 for AUTO */
unsigned ra_velo_ring(enum ra_velo_model m, unsigned channel); /* laser of channel 0..31 */
double ra_velo_elevation_deg(enum ra_velo_model m, unsigned laser);
/* Time from the packet timestamp to the firing of (block, channel), µs. */
double ra_velo_firing_offset_us(enum ra_velo_model m, bool dual, unsigned block, unsigned channel);
/* Nominal time between data packets, µs (HDL-32E 552.96; VLP-16 1327.104, half in dual mode). */
double ra_velo_packet_period_us(enum ra_velo_model m, bool dual);
const char *ra_velo_model_name(enum ra_velo_model m); /* "hdl32e", "vlp16", "auto" */
int ra_velo_model_parse(const char *s, enum ra_velo_model *m); /* 0 or -EINVAL */
const char *ra_velo_return_name(uint8_t mode); /* "strongest", "last", "dual" or "unknown" */

/* Position packet (UDP 8308): device timestamp and the NMEA sentence. */
struct ra_velo_position {
	uint32_t timestamp_us;  /* byte 198 */
	uint8_t pps;            /* byte 202: PPS status (VLP-16; 0 on the HDL-32E) */
	char nmea[128];         /* from byte 206, up to the first NUL, CR, LF or
				 * non-printable byte; "" without GPS */
};
/* -EMSGSIZE (not 512 bytes) or 0. */
int ra_velo_parse_position(const uint8_t *buf, size_t len, struct ra_velo_position *p);

/* Packet loss from the device timestamps: the nominal period is learnt as
 * the smallest positive gap seen (the product byte cannot be trusted to give
 * it), and a gap of n periods means n-1 packets were lost. */
struct ra_velo_gap {
	bool have;
	uint32_t last_us;
	uint32_t period_us;   /* 0 until two packets were seen */
	uint64_t lost;        /* estimated, cumulative */
	uint64_t reordered;   /* repeated or backwards timestamps */
};
/* Feed one data packet's timestamp; returns the packets estimated lost just before it. */
uint64_t ra_velo_gap_update(struct ra_velo_gap *g, uint32_t timestamp_us);
/* The timestamp of a buffer that looks like a data packet (1206 bytes,
 * first block flag FF EE): 0 and *ts, or -EINVAL. */
int ra_velo_data_timestamp(const uint8_t *buf, size_t len, uint32_t *ts);

/* Calibration: the built-in table of model m, or a VeloView XML file
 * (boost_serialization DB: distLSB_ and points_/item/px with id_,
 * rotCorrection_, vertCorrection_, distCorrection_, ...). Laser ids ≥ 32
 * are ignored (VeloView files list 64); ids 0..n-1 must all be present.
 * The XML readers allocate (a file buffer); they are not on the packet path.
 * On error: a negative errno and a message "NAME: ..." in err. */
void ra_velo_calib_default(struct ra_velo_calib *c, enum ra_velo_model m);
int ra_velo_calib_parse_xml(const char *buf, size_t len, const char *name,
			    struct ra_velo_calib *c, char *err, size_t errlen);
int ra_velo_calib_read_xml(const char *path, struct ra_velo_calib *c, char *err, size_t errlen);

#endif
