/* SPDX-License-Identifier: Apache-2.0 */
/* The static scene's change between revolutions (radalign/scene_change.h). */
#include "radalign/scene_change.h"

#include <math.h>
#include <string.h>

/* Below this many cells seen in both, the share says nothing. */
#define MIN_CELLS 100

void ra_scene_image_build(const struct ra_lidar_pt *pts, size_t n, struct ra_scene_image *img)
{
	memset(img->range_cm, 0, sizeof img->range_cm);
	img->occupied = 0;
	/* single precision and no trigonometry: this runs on every revolution */
	const float rmin2 = (float)(RA_SCENE_MIN_RANGE_M * RA_SCENE_MIN_RANGE_M), rmax2 = 650.0f * 650.0f;
	const float per_deg = RA_SCENE_AZ_BINS / 360.0f;
	for (size_t i = 0; i < n; i++) {
		const struct ra_lidar_pt *p = &pts[i];
		float r2 = p->x * p->x + p->y * p->y + p->z * p->z;
		if (p->ring >= RA_SCENE_RINGS || !(r2 >= rmin2 && r2 < rmax2))
			continue;
		/* the decoder's azimuth is in [0, 360); anything else is folded in */
		float az = p->azimuth_deg;
		if (!(az >= 0.0f && az < 360.0f)) {
			az = fmodf(az, 360.0f);
			if (!(az >= 0.0f))
				az = az + 360.0f >= 0.0f ? az + 360.0f : 0.0f;
		}
		unsigned b = (unsigned)(az * per_deg);
		if (b >= RA_SCENE_AZ_BINS)
			b = RA_SCENE_AZ_BINS - 1;
		uint16_t cm = (uint16_t)(sqrtf(r2) * 100.0f);
		uint16_t *c = &img->range_cm[p->ring * RA_SCENE_AZ_BINS + b];
		if (!*c)
			img->occupied++;
		if (!*c || cm < *c)
			*c = cm;
	}
}

double ra_scene_change(const struct ra_scene_image *a, const struct ra_scene_image *b)
{
	unsigned both = 0, changed = 0;
	for (size_t i = 0; i < RA_SCENE_RINGS * RA_SCENE_AZ_BINS; i++) {
		unsigned ra = a->range_cm[i], rb = b->range_cm[i];
		if (!ra || !rb)
			continue;
		both++;
		unsigned d = ra > rb ? ra - rb : rb - ra;
		/* 10 cm + 2 % of the range, in cm: 10 + r/50 */
		changed += d * 50 > 500 + (ra < rb ? ra : rb);
	}
	return both >= MIN_CELLS ? (double)changed / both : NAN;
}

/* The share of the cells in both that match when b is shifted by s bins. */
static double match_share(const struct ra_scene_image *a, const struct ra_scene_image *b, int s, unsigned *both_out)
{
	unsigned both = 0, same = 0;
	for (unsigned ring = 0; ring < RA_SCENE_RINGS; ring++) {
		const uint16_t *ra = &a->range_cm[ring * RA_SCENE_AZ_BINS], *rb = &b->range_cm[ring * RA_SCENE_AZ_BINS];
		for (int j = 0; j < RA_SCENE_AZ_BINS; j++) {
			unsigned x = ra[j], y = rb[(j + s + RA_SCENE_AZ_BINS) % RA_SCENE_AZ_BINS];
			if (!x || !y)
				continue;
			both++;
			unsigned d = x > y ? x - y : y - x;
			same += d * 50 <= 500 + (x < y ? x : y);
		}
	}
	*both_out = both;
	return both ? (double)same / both : 0.0;
}

double ra_scene_turn(const struct ra_scene_image *a, const struct ra_scene_image *b)
{
	double sc[2 * RA_SCENE_TURN_MAX_BINS + 1];
	int best = 0;
	double lo = 1.0;
	for (int s = -RA_SCENE_TURN_MAX_BINS; s <= RA_SCENE_TURN_MAX_BINS; s++) {
		unsigned both;
		double m = match_share(a, b, s, &both);
		if (both < MIN_CELLS)
			return NAN;
		sc[s + RA_SCENE_TURN_MAX_BINS] = m;
		if (s == -RA_SCENE_TURN_MAX_BINS || m > sc[best + RA_SCENE_TURN_MAX_BINS]) /* the first shift: nothing to compare yet */
			best = s;
		lo = fmin(lo, m);
	}
	double top = sc[best + RA_SCENE_TURN_MAX_BINS];
	/* a scene with nothing but flat ground matches everywhere alike */
	if (top - lo < 0.01 || best == -RA_SCENE_TURN_MAX_BINS || best == RA_SCENE_TURN_MAX_BINS)
		return NAN;
	double m1 = sc[best - 1 + RA_SCENE_TURN_MAX_BINS], p1 = sc[best + 1 + RA_SCENE_TURN_MAX_BINS];
	double den = m1 - 2 * top + p1, frac = den < 0 ? 0.5 * (m1 - p1) / den : 0.0;
	/* b's cell j + s holds what a saw in cell j: the scene moved up in the
	 * (clockwise) laser azimuth, so the sensor turned counter-clockwise */
	return (best + frac) * 360.0 / RA_SCENE_AZ_BINS;
}
