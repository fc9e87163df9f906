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

