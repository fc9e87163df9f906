/* SPDX-License-Identifier: Apache-2.0 */
/* The calibration's rotation R = Rz(θz)·Ry(θy)·Rx(θx) (DESIGN.md conventions):
 * a 3D-sensor point maps to the radar frame as x_r = R·x_s + p. */
#ifndef RADALIGN_ROTATION_H
#define RADALIGN_ROTATION_H

/* R and its partial derivatives with respect to θz, θy, θx (radians).
 * d may be NULL; otherwise d[0..2] are dR/dθz, dR/dθy, dR/dθx. Row-major 3×3. */
struct ra_rot {
	double r[9];
	double d[3][9];
};

void ra_rot_build(double tz, double ty, double tx, struct ra_rot *out);

/* An angle in (−π, π]. */
double ra_angle_wrap(double a);

/* The canonical Euler angles of the same rotation: θz, θx in (−π, π] and
 * θy in [−π/2, π/2] ((θz, θy, θx) and (θz+π, π−θy, θx+π) are one rotation).
 * t[0..2] = θz, θy, θx, in place; non-finite angles are left as they are. */
void ra_euler_canonical(double *t);

/* a - ref wrapped into (−π, π]: an angle's deviation from a reference, so a
 * spread across ±π stays continuous. */
static inline double ra_angle_diff(double a, double ref)
{
	return ra_angle_wrap(a - ref);
}

/* y = M·x and y = Mᵀ·x for a row-major 3×3 M (inline: on every item's path). */
static inline void ra_mat3_apply(const double *m, const double *x, double *y)
{
	for (int i = 0; i < 3; i++)
		y[i] = m[i * 3] * x[0] + m[i * 3 + 1] * x[1] + m[i * 3 + 2] * x[2];
}

static inline void ra_mat3_apply_t(const double *m, const double *x, double *y)
{
	for (int i = 0; i < 3; i++)
		y[i] = m[i] * x[0] + m[3 + i] * x[1] + m[6 + i] * x[2];
}

#endif
