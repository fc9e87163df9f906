/* SPDX-License-Identifier: Apache-2.0 */
#include "radalign/rotation.h"

#include <math.h>

static void mul3(const double *a, const double *b, double *c)
{
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			c[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
}

void ra_rot_build(double tz, double ty, double tx, struct ra_rot *out)
{
	double cz = cos(tz), sz = sin(tz), cy = cos(ty), sy = sin(ty), cx = cos(tx), sx = sin(tx);
	const double rz[9] = {cz, -sz, 0, sz, cz, 0, 0, 0, 1};
	const double ry[9] = {cy, 0, sy, 0, 1, 0, -sy, 0, cy};
	const double rx[9] = {1, 0, 0, 0, cx, -sx, 0, sx, cx};
	const double dz[9] = {-sz, -cz, 0, cz, -sz, 0, 0, 0, 0};
	const double dy[9] = {-sy, 0, cy, 0, 0, 0, -cy, 0, -sy};
	const double dx[9] = {0, 0, 0, 0, -sx, -cx, 0, cx, -sx};
	double t[9];

	mul3(ry, rx, t);
	mul3(rz, t, out->r);
	mul3(dz, t, out->d[0]);
	mul3(dy, rx, t);
	mul3(rz, t, out->d[1]);
	mul3(ry, dx, t);
	mul3(rz, t, out->d[2]);
}


double ra_angle_wrap(double a)
{
	if (!isfinite(a))
		return a;
	double r = fmod(a, 2 * M_PI);
	if (r <= -M_PI)
		r += 2 * M_PI;
	else if (r > M_PI)
		r -= 2 * M_PI;
	return r;
}

void ra_euler_canonical(double *t)
{
	if (!isfinite(t[0]) || !isfinite(t[1]) || !isfinite(t[2]))
		return;
	double ty = ra_angle_wrap(t[1]);
	if (ty > M_PI / 2 || ty < -M_PI / 2) {
		/* the other branch of the same rotation */
		ty = (ty > 0 ? M_PI : -M_PI) - ty;
		t[0] += M_PI;
		t[2] += M_PI;
	}
	t[0] = ra_angle_wrap(t[0]);
	t[1] = ty;
	t[2] = ra_angle_wrap(t[2]);
}
