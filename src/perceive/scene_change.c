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
