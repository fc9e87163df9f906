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
