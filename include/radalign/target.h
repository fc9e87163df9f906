/* SPDX-License-Identifier: Apache-2.0 */
/* The calibration target (paper section 2.1): a styrofoam triangle carrying
 * a checkerboard-like pattern, a trihedral corner reflector at a known offset
 * from it, on a thin stand. One description is shared by the simulator and
 * the detectors.
 *
 * Target frame: origin at the reflector's origin (the trihedral's corner);
 * x towards the radar (the reflector's axis, normal to the triangle), z up,
 * y = z × x (to the radar's right as it looks at the target). The triangle lies in the plane
 * x = triangle_offset_x, apex up, its centroid at (triangle_offset_x,
 * 0, triangle_center_z). */
#ifndef RADALIGN_TARGET_H
#define RADALIGN_TARGET_H

#ifdef __cplusplus
extern "C" {
#endif

#include <stddef.h>

struct ra_target {
	double height_m;          /* triangle height, apex to base (0.65) */
	double base_m;            /* triangle base width (0.75) */
	double triangle_offset_x; /* plane of the triangle in the target frame (0.05: in front of the corner) */
	double triangle_center_z; /* centroid height above the reflector origin (0.0) */
	double reflector_edge_m;  /* trihedral hypotenuse l (0.32) */
	/* the pattern: rows × cols squares of square_m (so (rows−1)×(cols−1)
	 * inner corners), centred on the triangle's centroid, inside the triangle */
	unsigned pattern_rows, pattern_cols;
	double square_m;
	double stand_radius_m;    /* the stand's post (0.02) */
	double stand_rcs_dbsm;    /* its radar cross-section (−10: small but not zero) */
};

void ra_target_default(struct ra_target *t);

/* From JSON (an object; missing keys keep their defaults). -EINVAL with
 * "PATH: reason" in err, path prefixed by 'where' (e.g. "target"). */
struct cJSON;
int ra_target_from_json(const struct cJSON *j, const char *where, struct ra_target *t, char *err, size_t errlen);

/* The triangle's corners in the target frame: apex, left base, right base. */
void ra_target_triangle(const struct ra_target *t, double v[3][3]);

#ifdef __cplusplus
}
#endif

#endif
