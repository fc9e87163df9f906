/* SPDX-License-Identifier: Apache-2.0 */
/* Velodyne data and position packets. The layout and the timing constants
 * are the HDL-32E and VLP-16 manuals' (see PROTOCOLS.md §2); the per-laser
 * azimuth interpolation is the one VeloView's golden outputs require. */
#include "radalign/velodyne.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <threads.h>

#include "util/bytes.h"

/* HDL-32E: 32 lasers 1.152 µs apart, one firing every 46.08 µs (one block).
 * VLP-16: 16 lasers 2.304 µs apart, a sequence every 55.296 µs, two
 * sequences per block (110.592 µs). */
#define HDL_LASER_US 1.152
#define HDL_FIRING_US 46.08
#define VLP_LASER_US 2.304
#define VLP_SEQUENCE_US 55.296
#define VLP_FIRING_US 110.592
#define CENTIDEG_RAD (M_PI / 18000.0)

static const double hdl32_vert[32] = {
	-30.67, -9.33, -29.33, -8.00, -28.00, -6.67, -26.67, -5.33,
	-25.33, -4.00, -24.00, -2.67, -22.67, -1.33, -21.33, 0.00,
	-20.00, 1.33, -18.67, 2.67, -17.33, 4.00, -16.00, 5.33,
	-14.67, 6.67, -13.33, 8.00, -12.00, 9.33, -10.67, 10.67};
static const double vlp16_vert[16] = {
	-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};

/* cos and sin of every 0.01°: HDL-32E laser azimuths are whole hundredths,
 * so a table lookup is exact, and it is the decoder's hot path. Static and
 * filled once, so decoders stay small and nothing is allocated. */
static double trig[RA_VELO_AZIMUTH_UNITS][2];
static once_flag trig_once = ONCE_FLAG_INIT;

/* HDL-32E laser k fires k·1.152 µs into a 46.08 µs firing, k/40 of the way
 * to the next block: its azimuth is the block's + round(step·k/40) in whole
 * 0.01°, ties to even (VeloView's golden frame 8 point 1 has a tie that must
 * go down). Tabled for the steps a spinning sensor gives (0.64° a block is
 * 38 Hz; 5–20 Hz is 0.08–0.33°), computed for any other. */
#define HDL_STEP_TAB 64
static uint16_t hdl_off[HDL_STEP_TAB][RA_VELO_CHANNELS];

static unsigned hdl_offset(unsigned step, unsigned k)
{
	unsigned q = step * k, ai = q / 40, rem = q % 40;
	return ai + (2 * rem > 40 || (2 * rem == 40 && (ai & 1)));
}

static void trig_fill(void)
{
	for (int i = 0; i < RA_VELO_AZIMUTH_UNITS; i++) {
		trig[i][0] = cos(i * CENTIDEG_RAD);
		trig[i][1] = sin(i * CENTIDEG_RAD);
	}
	for (unsigned st = 0; st < HDL_STEP_TAB; st++)
		for (unsigned k = 0; k < RA_VELO_CHANNELS; k++)
			hdl_off[st][k] = (uint16_t)hdl_offset(st, k);
}

unsigned ra_velo_lasers(enum ra_velo_model m)
{
	return m == RA_VELO_HDL32E ? 32 : m == RA_VELO_VLP16 ? 16 : 0;
}

unsigned ra_velo_ring(enum ra_velo_model m, unsigned channel)
{
	return m == RA_VELO_VLP16 ? channel % 16 : channel;
}

double ra_velo_elevation_deg(enum ra_velo_model m, unsigned laser)
{
	if (m == RA_VELO_HDL32E && laser < 32)
		return hdl32_vert[laser];
	if (m == RA_VELO_VLP16 && laser < 16)
		return vlp16_vert[laser];
	return NAN;
}

double ra_velo_firing_offset_us(enum ra_velo_model m, bool dual, unsigned block, unsigned channel)
{
	/* dual return: the two blocks of a pair come from one firing */
	unsigned firing = dual ? block / 2 : block;
	if (m == RA_VELO_VLP16)
		return firing * VLP_FIRING_US + (channel / 16) * VLP_SEQUENCE_US + (channel % 16) * VLP_LASER_US;
	return firing * HDL_FIRING_US + channel * HDL_LASER_US;
}

double ra_velo_packet_period_us(enum ra_velo_model m, bool dual)
{
	double firing = m == RA_VELO_VLP16 ? VLP_FIRING_US : HDL_FIRING_US;
	return firing * (dual ? RA_VELO_BLOCKS / 2 : RA_VELO_BLOCKS);
}

const char *ra_velo_model_name(enum ra_velo_model m)
{
	return m == RA_VELO_HDL32E ? "hdl32e" : m == RA_VELO_VLP16 ? "vlp16" : "auto";
}

int ra_velo_model_parse(const char *s, enum ra_velo_model *m)
{
	if (!s)
		return -EINVAL;
	if (!strcmp(s, "hdl32e"))
		*m = RA_VELO_HDL32E;
	else if (!strcmp(s, "vlp16"))
		*m = RA_VELO_VLP16;
	else if (!strcmp(s, "auto"))
		*m = RA_VELO_MODEL_AUTO;
	else
		return -EINVAL;
	return 0;
}

const char *ra_velo_return_name(uint8_t mode)
{
	switch (mode) {
	case RA_VELO_RET_STRONGEST: return "strongest";
	case RA_VELO_RET_LAST: return "last";
	case RA_VELO_RET_DUAL: return "dual";
	default: return "unknown";
	}
}

void ra_velo_calib_default(struct ra_velo_calib *c, enum ra_velo_model m)
{
	memset(c, 0, sizeof *c);
	c->dist_lsb_m = RA_VELO_DISTANCE_LSB_M;
	c->n_lasers = ra_velo_lasers(m);
	for (unsigned k = 0; k < c->n_lasers; k++)
		c->laser[k].vert_deg = ra_velo_elevation_deg(m, k);
}

static int calib_valid(const struct ra_velo_calib *c, unsigned lasers)
{
	if (c->n_lasers < lasers || c->n_lasers > RA_VELO_MAX_LASERS)
		return 0;
	if (!(c->dist_lsb_m > 0 && c->dist_lsb_m <= 1))
		return 0;
	for (unsigned k = 0; k < lasers; k++) {
		const struct ra_velo_laser_calib *l = &c->laser[k];
		if (!(fabs(l->vert_deg) <= 90 && fabs(l->rot_deg) <= 360 && fabs(l->dist_m) <= 10 &&
		      fabs(l->vert_offset_m) <= 10 && fabs(l->horiz_offset_m) <= 10))
			return 0;
	}
	return 1;
}

/* Channel k's constants from laser ra_velo_ring(m, k)'s calibration. plain:
 * no rotational or offset correction, where every term emit_full adds for
 * them is an exact zero, so emit_plain gives the same point to the bit. */
static void geom_from(struct ra_velo_decoder *d, enum ra_velo_model m, const struct ra_velo_calib *c)
{
	d->dist_lsb_m[m] = c->dist_lsb_m;
	d->plain[m] = true;
	for (unsigned k = 0; k < RA_VELO_CHANNELS; k++) {
		const struct ra_velo_laser_calib *l = &c->laser[ra_velo_ring(m, k)];
		struct ra_velo_geom *g = &d->geom[m][k];
		g->cos_vert = cos(l->vert_deg * (M_PI / 180));
		g->sin_vert = sin(l->vert_deg * (M_PI / 180));
		g->cos_rot = cos(l->rot_deg * (M_PI / 180));
		g->sin_rot = sin(l->rot_deg * (M_PI / 180));
		g->dist_m = l->dist_m;
		g->vert_offset_m = l->vert_offset_m;
		g->horiz_offset_m = l->horiz_offset_m;
		d->plain[m] &= l->rot_deg == 0 && l->vert_offset_m == 0 && l->horiz_offset_m == 0;
	}
}

/* The tables that depend on the model's timing only. */
static void timing_tables(struct ra_velo_decoder *d)
{
	for (enum ra_velo_model m = RA_VELO_HDL32E; m <= RA_VELO_VLP16; m++)
		for (int dual = 0; dual < 2; dual++)
			for (unsigned i = 0; i < RA_VELO_BLOCKS; i++)
				for (unsigned k = 0; k < RA_VELO_CHANNELS; k++)
					d->fire_us[m][dual][i][k] = ra_velo_firing_offset_us(m, dual, i, k);
	for (unsigned k = 0; k < RA_VELO_CHANNELS; k++)
		d->vlp_frac[k] = ((k / 16) * VLP_SEQUENCE_US + (k % 16) * VLP_LASER_US) / VLP_FIRING_US;
}

void ra_velo_decoder_init(struct ra_velo_decoder *d, enum ra_velo_model model)
{
	struct ra_velo_calib c;
	call_once(&trig_once, trig_fill);
	memset(d, 0, sizeof *d);
	d->model = model;
	for (enum ra_velo_model m = RA_VELO_HDL32E; m <= RA_VELO_VLP16; m++) {
		ra_velo_calib_default(&c, m);
		geom_from(d, m, &c);
	}
	timing_tables(d);
}

int ra_velo_decoder_set_calib(struct ra_velo_decoder *d, enum ra_velo_model m,
			      const struct ra_velo_calib *c)
{
	int used = 0;
	for (enum ra_velo_model k = RA_VELO_HDL32E; k <= RA_VELO_VLP16; k++) {
		if ((m == RA_VELO_MODEL_AUTO || m == k) && calib_valid(c, ra_velo_lasers(k))) {
			geom_from(d, k, c);
			used++;
		}
	}
	return used ? 0 : -EINVAL;
}

void ra_velo_decoder_reset(struct ra_velo_decoder *d)
{
	d->have_prev = false;
	d->prev_azimuth = 0;
	d->autodet.have_prev = false; /* a decided model stays: one sensor per stream */
}

void ra_velo_decoder_restart(struct ra_velo_decoder *d)
{
	ra_velo_decoder_reset(d);
	memset(&d->autodet, 0, sizeof d->autodet);
	d->autodet.fixed = RA_VELO_MODEL_AUTO;
}

/* Auto model evidence (struct ra_velo_autodet). Thresholds: 5–20 Hz with a
 * 5% margin; a period within 3% of a model's. */
#define STEP_ONLY_HDL_DEG 0.19
#define STEP_ONLY_VLP_DEG 0.35
#define PERIOD_TOLERANCE 0.03

static enum ra_velo_model step_says(const uint16_t *az, bool dual, double *step_deg)
{
	const int step = dual ? 2 : 1, n = (RA_VELO_BLOCKS - 1) / step;
	unsigned sum = 0;
	for (int i = 0; i + step < RA_VELO_BLOCKS; i += step)
		sum += (unsigned)(az[i + step] + RA_VELO_AZIMUTH_UNITS - az[i]) % RA_VELO_AZIMUTH_UNITS;
	*step_deg = sum / (100.0 * n);
	if (*step_deg > 0 && *step_deg < STEP_ONLY_HDL_DEG)
		return RA_VELO_HDL32E;
	return *step_deg > STEP_ONLY_VLP_DEG && *step_deg < 5 ? RA_VELO_VLP16 : RA_VELO_MODEL_AUTO;
}

static enum ra_velo_model period_says(struct ra_velo_autodet *a, uint32_t ts, bool dual, double *period_us)
{
	bool had = a->have_prev;
	uint32_t prev = a->prev_timestamp_us;
	a->have_prev = true;
	a->prev_timestamp_us = ts;
	*period_us = 0;
	if (!had)
		return RA_VELO_MODEL_AUTO;
	*period_us = (double)((ts + RA_VELO_US_PER_HOUR - prev) % RA_VELO_US_PER_HOUR);
	for (enum ra_velo_model m = RA_VELO_HDL32E; m <= RA_VELO_VLP16; m++) {
		double want = ra_velo_packet_period_us(m, dual);
		if (fabs(*period_us - want) <= PERIOD_TOLERANCE * want)
			return m;
	}
	return RA_VELO_MODEL_AUTO; /* a lost packet, or neither */
}

static int auto_refuse(struct ra_velo_decoder *d)
{
	d->autodet.refused = true;
	d->stats.model_conflict++;
	return -EPROTO;
}

/* The byte against the timing: step and period together outvote it (early
 * VLP-16 firmware writes 0x21); one timing evidence alone does not. */
static int auto_byte_disagrees(struct ra_velo_decoder *d, enum ra_velo_model b, enum ra_velo_model s,
			       enum ra_velo_model r, uint8_t product, double step, double period)
{
	struct ra_velo_autodet *a = &d->autodet;
	enum ra_velo_model t = s ? s : r;
	if (s && r) {
		snprintf(a->note, sizeof a->note,
			 "decoded as %s: block azimuth step %.3f deg and packet period %.1f us say %s, the product byte "
			 "0x%02X says %s (early VLP-16 firmware writes 0x21)",
			 ra_velo_model_name(t), step, period, ra_velo_model_name(t), product, ra_velo_model_name(b));
		a->fixed = t;
		d->stats.product_mismatch++;
		return 0;
	}
	if (r) {
		snprintf(a->note, sizeof a->note,
			 "refused: the product byte 0x%02X says %s, the packet period %.1f us says %s (block azimuth "
			 "step %.3f deg fits both): set lidar.model",
			 product, ra_velo_model_name(b), period, ra_velo_model_name(r), step);
		return auto_refuse(d);
	}
	d->stats.model_pending++; /* the next packet brings the period */
	return -EAGAIN;
}

static int auto_model(struct ra_velo_decoder *d, const uint16_t *az, bool dual, uint8_t product, uint32_t ts,
		      enum ra_velo_model *m)
{
	struct ra_velo_autodet *a = &d->autodet;
	double step, period;
	enum ra_velo_model s = step_says(az, dual, &step), r = period_says(a, ts, dual, &period);
	enum ra_velo_model b = product == RA_VELO_PRODUCT_HDL32E  ? RA_VELO_HDL32E
			       : product == RA_VELO_PRODUCT_VLP16 ? RA_VELO_VLP16
								  : RA_VELO_MODEL_AUTO;
	if (a->refused)
		return auto_refuse(d);
	if (a->fixed) {
		if (b && b != a->fixed)
			d->stats.product_mismatch++;
		*m = a->fixed;
		return 0;
	}
	if (s && r && s != r) {
		snprintf(a->note, sizeof a->note,
			 "refused: the block azimuth step %.3f deg says %s, the packet period %.1f us says %s: set "
			 "lidar.model",
			 step, ra_velo_model_name(s), period, ra_velo_model_name(r));
		return auto_refuse(d);
	}
	enum ra_velo_model t = s ? s : r;
	if (b && t && b != t) {
		int rc = auto_byte_disagrees(d, b, s, r, product, step, period);
		*m = a->fixed;
		return rc;
	}
	enum ra_velo_model e = b ? b : t;
	if (!e) {
		d->stats.model_pending++;
		return -EAGAIN;
	}
	if ((b == e) + (s == e) + (r == e) >= 2) {
		a->fixed = e;
		snprintf(a->note, sizeof a->note, "%s: product byte 0x%02X, block azimuth step %.3f deg%s", ra_velo_model_name(e),
			 product, step, r ? ", packet period as the model's" : "");
	}
	*m = e;
	return 0;
}

/* cos and sin of an azimuth in 0.01° that need not be whole: the table at
 * the whole part, rotated by the remainder (< 0.01°, so two Taylor terms
 * are exact to double precision). */
static inline void trig_at(double a, double *c, double *s)
{
	int i = (int)a;
	double e = (a - i) * CENTIDEG_RAD, ce = 1 - 0.5 * e * e, se = e - e * e * e / 6;
	if (i >= RA_VELO_AZIMUTH_UNITS)
		i -= RA_VELO_AZIMUTH_UNITS;
	*c = trig[i][0] * ce - trig[i][1] * se;
	*s = trig[i][1] * ce + trig[i][0] * se;
}

/* One point with the calibration's corrections (VeloView's model): the
 * azimuth less the laser's rotational correction, the offsets. */
static inline void emit_full(struct ra_velo_point *p, const struct ra_velo_geom *g, double r, double ca, double sa)
{
	double c = ca * g->cos_rot + sa * g->sin_rot, s = sa * g->cos_rot - ca * g->sin_rot;
	double xy = r * g->cos_vert - g->vert_offset_m * g->sin_vert;
	p->x = (float)(xy * s - g->horiz_offset_m * c);
	p->y = (float)(xy * c + g->horiz_offset_m * s);
	p->z = (float)(r * g->sin_vert + g->vert_offset_m * g->cos_vert);
}

/* The same without those corrections (struct ra_velo_decoder.plain). */
static inline void emit_plain(struct ra_velo_point *p, const struct ra_velo_geom *g, double r, double ca, double sa)
{
	double xy = r * g->cos_vert;
	p->x = (float)(xy * sa);
	p->y = (float)(xy * ca);
	p->z = (float)(r * g->sin_vert);
}

/* What the points of one block share. */
struct block_ctx {
	const uint8_t *b;          /* its first return */
	unsigned az, step;         /* azimuth and the rotation to the next firing, 0.01° */
	const struct ra_velo_geom *geom;
	const double *fire_us;     /* the channels' firing offsets */
	double ts, lsb;
	uint8_t ret, block;
};

/* One block's returns into p (its first free point), the empty ones (raw
 * distance 0) dropped. Every channel is written and the count advanced by
 * whether it had a return: no branch to mispredict, and p has room for the
 * whole packet (ra_velo_decode's cap). Returns the points kept. The
 * always-inline bodies are specialised by model and plain at their four
 * call sites. */
static inline __attribute__((always_inline)) unsigned block_points(const struct block_ctx *x, struct ra_velo_point *p,
								   enum ra_velo_model m, bool plain,
								   const double *vlp_frac)
{
	const uint8_t *b = x->b;
	uint16_t off[RA_VELO_CHANNELS];
	const uint16_t *o = off;
	if (m == RA_VELO_HDL32E) {
		if (x->step < HDL_STEP_TAB)
			o = hdl_off[x->step];
		else
			for (unsigned k = 0; k < RA_VELO_CHANNELS; k++)
				off[k] = (uint16_t)hdl_offset(x->step, k);
	}
	unsigned n = 0;
	for (unsigned k = 0; k < RA_VELO_CHANNELS; k++, b += 3) {
		const unsigned raw = ra_get_le16(b);
		struct ra_velo_point *q = &p[n];
		double ca, sa, a;
		if (m == RA_VELO_HDL32E) {
			unsigned ai = x->az + o[k];
			ai -= ai >= RA_VELO_AZIMUTH_UNITS ? RA_VELO_AZIMUTH_UNITS : 0;
			ca = trig[ai][0];
			sa = trig[ai][1];
			a = ai;
		} else {
			a = x->az + x->step * vlp_frac[k];
			if (a >= RA_VELO_AZIMUTH_UNITS)
				a -= RA_VELO_AZIMUTH_UNITS;
			trig_at(a, &ca, &sa);
		}
		const struct ra_velo_geom *g = &x->geom[k];
		double r = raw * x->lsb + g->dist_m;
		if (plain)
			emit_plain(q, g, r, ca, sa);
		else
			emit_full(q, g, r, ca, sa);
		q->distance = (float)r;
		q->azimuth = (float)(a * 0.01); /* the same float as a / 100 (checked for every 0.01°) */
		q->time_us = x->ts + x->fire_us[k];
		q->intensity = b[2];
		q->ring = (uint8_t)(m == RA_VELO_VLP16 ? k % 16 : k);
		q->ret = x->ret;
		q->block = x->block;
		n += raw != 0;
	}
	return n;
}

static unsigned hdl_plain(const struct block_ctx *x, struct ra_velo_point *p)
{
	return block_points(x, p, RA_VELO_HDL32E, true, NULL);
}

static unsigned hdl_full(const struct block_ctx *x, struct ra_velo_point *p)
{
	return block_points(x, p, RA_VELO_HDL32E, false, NULL);
}

static unsigned vlp_plain(const struct block_ctx *x, struct ra_velo_point *p, const double *frac)
{
	return block_points(x, p, RA_VELO_VLP16, true, frac);
}

static unsigned vlp_full(const struct block_ctx *x, struct ra_velo_point *p, const double *frac)
{
	return block_points(x, p, RA_VELO_VLP16, false, frac);
}

int ra_velo_decode(struct ra_velo_decoder *d, const uint8_t *buf, size_t len,
		   struct ra_velo_point *pts, size_t cap, struct ra_velo_packet_info *info)
{
	if (cap < RA_VELO_MAX_POINTS)
		return -ENOBUFS;
	if (len != RA_VELO_PACKET_LEN) {
		d->stats.bad_length++;
		return -EMSGSIZE;
	}
	uint8_t mode = buf[1204], product = buf[1205];
	enum ra_velo_model m = d->model;
	/* both factory bytes 0: early firmware that states neither; it has
	 * single return only, so strongest */
	const bool no_factory = mode == 0 && product == 0;
	if (m == RA_VELO_MODEL_AUTO && product != RA_VELO_PRODUCT_HDL32E && product != RA_VELO_PRODUCT_VLP16 &&
	    !no_factory) {
		d->stats.unknown_product++;
		return -EPROTONOSUPPORT;
	}
	if (no_factory)
		mode = RA_VELO_RET_STRONGEST;
	if (mode != RA_VELO_RET_STRONGEST && mode != RA_VELO_RET_LAST && mode != RA_VELO_RET_DUAL) {
		d->stats.bad_return_mode++;
		return -EPROTONOSUPPORT;
	}
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		if (ra_get_le16(buf + 100 * i) != RA_VELO_BLOCK_FLAG) {
			d->stats.bad_flag++;
			return -EBADMSG;
		}
	}
	uint16_t az[RA_VELO_BLOCKS];
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		az[i] = ra_get_le16(buf + 100 * i + 2);
		if (az[i] > RA_VELO_AZIMUTH_UNITS) { /* 36000 does occur: it is 0° */
			d->stats.bad_azimuth++;
			return -EBADMSG;
		}
	}

	const bool dual = mode == RA_VELO_RET_DUAL;
	if (d->model == RA_VELO_MODEL_AUTO) {
		int rc = auto_model(d, az, dual, product, ra_get_le32(buf + 1200), &m);
		if (rc)
			return rc;
	}
	/* The packet is good from here on: update the state. */
	const int step = dual ? 2 : 1;
	/* rotation between this firing and the next; the last firing of the
	 * packet reuses the one before it */
	unsigned delta[RA_VELO_BLOCKS];
	for (int i = 0; i < RA_VELO_BLOCKS; i++)
		delta[i] = i + step < RA_VELO_BLOCKS
				   ? (unsigned)(az[i + step] + RA_VELO_AZIMUTH_UNITS - az[i]) % RA_VELO_AZIMUTH_UNITS
				   : delta[i - step];

	info->timestamp_us = ra_get_le32(buf + 1200);
	info->model = m;
	info->return_mode = mode;
	info->product = product;
	info->new_revolution = 0;
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		if (d->have_prev && az[i] < d->prev_azimuth) {
			info->new_revolution |= (uint16_t)(1u << i);
			d->stats.revolutions++;
		}
		d->have_prev = true;
		d->prev_azimuth = az[i];
		info->azimuth[i] = az[i];
	}

	struct block_ctx x = {.geom = d->geom[m], .ts = info->timestamp_us, .lsb = d->dist_lsb_m[m]};
	const bool plain = d->plain[m];
	unsigned n = 0;
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		x.b = buf + 100 * i + 4;
		x.az = az[i];
		x.step = delta[i];
		x.fire_us = d->fire_us[m][dual][i];
		x.ret = dual ? (i % 2 ? RA_VELO_RET_STRONGEST : RA_VELO_RET_LAST) : mode;
		x.block = (uint8_t)i;
		info->block_start[i] = (uint16_t)n;
		if (m == RA_VELO_HDL32E)
			n += plain ? hdl_plain(&x, pts + n) : hdl_full(&x, pts + n);
		else
			n += plain ? vlp_plain(&x, pts + n, d->vlp_frac) : vlp_full(&x, pts + n, d->vlp_frac);
	}
	const unsigned zeros = RA_VELO_MAX_POINTS - n;
	info->block_start[RA_VELO_BLOCKS] = (uint16_t)n;
	info->n_points = (uint16_t)n;
	d->stats.packets++;
	d->stats.points += n;
	d->stats.no_returns += zeros;
	return (int)n;
}

int ra_velo_parse_raw(const uint8_t *buf, size_t len, struct ra_velo_raw *r)
{
	if (len != RA_VELO_PACKET_LEN)
		return -EMSGSIZE;
	memset(r, 0, sizeof *r); /* padding too: callers compare whole structs */
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		const uint8_t *b = buf + 100 * i;
		struct ra_velo_block *o = &r->block[i];
		if (ra_get_le16(b) != RA_VELO_BLOCK_FLAG)
			return -EBADMSG;
		o->azimuth = ra_get_le16(b + 2);
		if (o->azimuth > RA_VELO_AZIMUTH_UNITS)
			return -EBADMSG;
		for (int k = 0; k < RA_VELO_CHANNELS; k++) {
			o->distance[k] = ra_get_le16(b + 4 + 3 * k);
			o->intensity[k] = b[6 + 3 * k];
		}
	}
	r->timestamp_us = ra_get_le32(buf + 1200);
	r->return_mode = buf[1204];
	r->product = buf[1205];
	return 0;
}

int ra_velo_encode(const struct ra_velo_raw *r, uint8_t *buf, size_t cap)
{
	if (cap < RA_VELO_PACKET_LEN)
		return -ENOBUFS;
	if (r->timestamp_us >= RA_VELO_US_PER_HOUR)
		return -EINVAL;
	for (int i = 0; i < RA_VELO_BLOCKS; i++)
		if (r->block[i].azimuth > RA_VELO_AZIMUTH_UNITS)
			return -EINVAL;
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		uint8_t *b = buf + 100 * i;
		const struct ra_velo_block *o = &r->block[i];
		ra_put_le16(b, RA_VELO_BLOCK_FLAG);
		ra_put_le16(b + 2, o->azimuth);
		for (int k = 0; k < RA_VELO_CHANNELS; k++) {
			ra_put_le16(b + 4 + 3 * k, o->distance[k]);
			b[6 + 3 * k] = o->intensity[k];
		}
	}
	ra_put_le32(buf + 1200, r->timestamp_us);
	buf[1204] = r->return_mode;
	buf[1205] = r->product;
	return RA_VELO_PACKET_LEN;
}

uint16_t ra_velo_distance_raw(double metres)
{
	if (!(metres > 0))
		return 0;
	double v = metres / RA_VELO_DISTANCE_LSB_M + 0.5;
	return v < 65536 ? (uint16_t)v : 0;
}

int ra_velo_parse_position(const uint8_t *buf, size_t len, struct ra_velo_position *p)
{
	if (len != RA_VELO_POSITION_LEN)
		return -EMSGSIZE;
	p->timestamp_us = ra_get_le32(buf + 198);
	p->pps = buf[202];
	size_t n = 0;
	while (n < sizeof p->nmea - 1 && 206 + n < len && buf[206 + n] >= 0x20 && buf[206 + n] < 0x7f) {
		p->nmea[n] = (char)buf[206 + n];
		n++;
	}
	p->nmea[n] = 0;
	return 0;
}

int ra_velo_data_timestamp(const uint8_t *buf, size_t len, uint32_t *ts)
{
	if (len != RA_VELO_PACKET_LEN || ra_get_le16(buf) != RA_VELO_BLOCK_FLAG)
		return -EINVAL;
	*ts = ra_get_le32(buf + 1200);
	return 0;
}

/* Gaps shorter than any supported model's packet period (HDL-32E dual,
 * 276 µs) are anomalies, not a period to learn; a jump back of more than a
 * second is a clock reset, not a late packet. */
#define GAP_MIN_PERIOD_US 200u
#define GAP_RESYNC_US 1000000u

uint64_t ra_velo_gap_update(struct ra_velo_gap *g, uint32_t ts)
{
	if (!g->have) {
		g->have = true;
		g->last_us = ts;
		return 0;
	}
	/* timestamps count µs since the top of the hour: differences wrap there */
	uint64_t gap = ((uint64_t)ts + RA_VELO_US_PER_HOUR - g->last_us) % RA_VELO_US_PER_HOUR;
	if (gap > RA_VELO_US_PER_HOUR / 2) {
		g->reordered++;
		if (RA_VELO_US_PER_HOUR - gap > GAP_RESYNC_US)
			g->last_us = ts;
		return 0;
	}
	if (gap < GAP_MIN_PERIOD_US) {
		g->reordered++;
		return 0;
	}
	g->last_us = ts;
	if (!g->period_us || gap < g->period_us)
		g->period_us = (uint32_t)gap;
	uint64_t periods = (gap + g->period_us / 2) / g->period_us;
	uint64_t lost = periods > 1 ? periods - 1 : 0;
	g->lost += lost;
	return lost;
}
