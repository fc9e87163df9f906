/* SPDX-License-Identifier: Apache-2.0 */
#include "radalign/target.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util/json_keys.h"

void ra_target_default(struct ra_target *t)
{
	t->height_m = 0.65;
	t->base_m = 0.75;
	t->triangle_offset_x = 0.05;
	t->triangle_center_z = 0.0;
	t->reflector_edge_m = 0.32;
	/* 4 × 5 squares of 6.5 cm: 3 × 4 inner corners, the smallest grid
	 * OpenCV's chessboard detector takes with some margin, with squares as
	 * large as fit the triangle so it is still found at 7 m. An odd sum of
	 * rows and columns makes the board look different turned by 180°, so the
	 * detector can tell which way up it is from the colours. */
	t->pattern_rows = 4;
	t->pattern_cols = 5;
	t->square_m = 0.065;
	t->stand_radius_m = 0.02;
	t->stand_rcs_dbsm = -10.0;
}

void ra_target_triangle(const struct ra_target *t, double v[3][3])
{
	/* centroid a third of the height above the base */
	double zc = t->triangle_center_z, x = t->triangle_offset_x;
	v[0][0] = x, v[0][1] = 0.0, v[0][2] = zc + 2.0 * t->height_m / 3.0;
	v[1][0] = x, v[1][1] = t->base_m / 2.0, v[1][2] = zc - t->height_m / 3.0;
	v[2][0] = x, v[2][1] = -t->base_m / 2.0, v[2][2] = zc - t->height_m / 3.0;
}

/* The target's keys and their ranges (util/json_keys.h): the same refusals as
 * the rest of the configuration ("target.height_m: 5 is out of range [0.1, 3]"). */
int ra_target_from_json(const cJSON *j, const char *where, struct ra_target *t, char *err, size_t len)
{
	double rows = t->pattern_rows, cols = t->pattern_cols;
	const struct ra_json_num k[] = {{"height_m", &t->height_m, 0.1, 3, 1},
					{"base_m", &t->base_m, 0.1, 3, 1},
					{"triangle_offset_x", &t->triangle_offset_x, -1, 1, 1},
					{"triangle_center_z", &t->triangle_center_z, -2, 2, 1},
					{"reflector_edge_m", &t->reflector_edge_m, 0.02, 2, 1},
					{"pattern_rows", &rows, 2, 32, 1},
					{"pattern_cols", &cols, 2, 32, 1},
					{"square_m", &t->square_m, 0.01, 1, 1},
					{"stand_radius_m", &t->stand_radius_m, 0.001, 0.5, 1},
					{"stand_rcs_dbsm", &t->stand_rcs_dbsm, -60, 40, 1}};
	static const char *const whole[] = {"pattern_rows", "pattern_cols", NULL};
	int rc = ra_json_numbers(j, where, k, sizeof k / sizeof k[0], NULL, err, len);
	if (!rc)
		rc = ra_json_integers(j, where, whole, err, len);
	if (rc)
		return rc;
	t->pattern_rows = (unsigned)rows;
	t->pattern_cols = (unsigned)cols;
	/* the pattern must fit inside the triangle: its top corners lie on the sides */
	double half_w = t->pattern_cols * t->square_m / 2.0, half_h = t->pattern_rows * t->square_m / 2.0;
	double top = half_h + t->height_m / 3.0; /* from the base up to the pattern's top edge */
	double width_at_top = t->base_m * (1.0 - top / t->height_m);
	if (top >= t->height_m || half_w > width_at_top / 2.0) {
		snprintf(err, len, "%s: a %ux%u pattern of %g m squares does not fit the %g x %g m triangle", where,
			 t->pattern_rows, t->pattern_cols, t->square_m, t->base_m, t->height_m);
		return -EINVAL;
	}
	return 0;
}
