/* SPDX-License-Identifier: Apache-2.0 */
/* Small dense linear algebra, sized for 5–7 parameter problems. Jacobi is
 * chosen for the eigenvalues because it is short, needs no workspace and is
 * accurate for the tiny eigenvalues that decide identifiability. */
#include "radalign/linalg.h"

#include <errno.h>
#include <math.h>
#include <string.h>

int ra_la_cholesky(double *a, unsigned n)
{
	double maxdiag = 0.0;
	for (unsigned i = 0; i < n; i++)
		if (fabs(a[i * n + i]) > maxdiag)
			maxdiag = fabs(a[i * n + i]);
	for (unsigned j = 0; j < n; j++) {
		double d = a[j * n + j];
		for (unsigned k = 0; k < j; k++)
			d -= a[j * n + k] * a[j * n + k];
		/* a pivot lost to rounding means the matrix is singular */
		if (!(d > maxdiag * 1e-15) || !isfinite(d))
			return -EDOM;
		d = sqrt(d);
		a[j * n + j] = d;
		for (unsigned i = j + 1; i < n; i++) {
			double s = a[i * n + j];
			for (unsigned k = 0; k < j; k++)
				s -= a[i * n + k] * a[j * n + k];
			a[i * n + j] = s / d;
		}
	}
	for (unsigned i = 0; i < n; i++)
		for (unsigned j = i + 1; j < n; j++)
			a[i * n + j] = 0.0;
	return 0;
}

void ra_la_cholesky_solve(const double *l, unsigned n, double *b)
{
	for (unsigned i = 0; i < n; i++) {
		double s = b[i];
		for (unsigned k = 0; k < i; k++)
			s -= l[i * n + k] * b[k];
		b[i] = s / l[i * n + i];
	}
	for (unsigned i = n; i-- > 0;) {
		double s = b[i];
		for (unsigned k = i + 1; k < n; k++)
			s -= l[k * n + i] * b[k];
		b[i] = s / l[i * n + i];
	}
}

int ra_la_spd_inverse(const double *a, unsigned n, double *inv)
{
	double l[RA_LA_MAX * RA_LA_MAX];
	if (n == 0 || n > RA_LA_MAX)
		return -EINVAL;
	memcpy(l, a, sizeof(double) * n * n);
	int rc = ra_la_cholesky(l, n);
	if (rc)
		return rc;
	for (unsigned j = 0; j < n; j++) {
		double col[RA_LA_MAX] = {0};
		col[j] = 1.0;
		ra_la_cholesky_solve(l, n, col);
		for (unsigned i = 0; i < n; i++)
			inv[i * n + j] = col[i];
	}
	/* symmetrise: the two triangles differ by rounding only */
	for (unsigned i = 0; i < n; i++)
		for (unsigned j = i + 1; j < n; j++) {
			double m = 0.5 * (inv[i * n + j] + inv[j * n + i]);
			inv[i * n + j] = inv[j * n + i] = m;
		}
	return 0;
}

int ra_la_sym_eigen(const double *a_in, unsigned n, double *vals, double *vecs)
{
	double a[RA_LA_MAX * RA_LA_MAX], v[RA_LA_MAX * RA_LA_MAX];
	if (n == 0 || n > RA_LA_MAX)
		return -EINVAL;
	memcpy(a, a_in, sizeof(double) * n * n);
	memset(v, 0, sizeof v);
	for (unsigned i = 0; i < n; i++)
		v[i * n + i] = 1.0;

	int converged = 0;
	for (int sweep = 0; sweep < 100 && !converged; sweep++) {
		double off = 0.0, total = 0.0;
		for (unsigned i = 0; i < n; i++)
			for (unsigned j = 0; j < n; j++) {
				double x = a[i * n + j] * a[i * n + j];
				total += x;
				if (i != j)
					off += x;
			}
		/* off-diagonal mass down to rounding of the largest entries */
		if (off <= total * 1e-30 || off == 0.0) {
			converged = 1;
			break;
		}
		for (unsigned p = 0; p < n; p++)
			for (unsigned q = p + 1; q < n; q++) {
				double apq = a[p * n + q];
				/* an entry below rounding of both its diagonals is zero */
				if (fabs(apq) <= 1e-18 * (fabs(a[p * n + p]) + fabs(a[q * n + q]))) {
					a[p * n + q] = a[q * n + p] = 0.0;
					continue;
				}
				double theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
				double t = (theta >= 0 ? 1.0 : -1.0) /
					   (fabs(theta) + sqrt(theta * theta + 1.0));
				double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
				for (unsigned k = 0; k < n; k++) {
					double akp = a[k * n + p], akq = a[k * n + q];
					a[k * n + p] = c * akp - s * akq;
					a[k * n + q] = s * akp + c * akq;
				}
				for (unsigned k = 0; k < n; k++) {
					double apk = a[p * n + k], aqk = a[q * n + k];
					a[p * n + k] = c * apk - s * aqk;
					a[q * n + k] = s * apk + c * aqk;
				}
				for (unsigned k = 0; k < n; k++) {
					double vkp = v[k * n + p], vkq = v[k * n + q];
					v[k * n + p] = c * vkp - s * vkq;
					v[k * n + q] = s * vkp + c * vkq;
				}
			}
	}
	if (!converged)
		return -EDOM;

	unsigned order[RA_LA_MAX];
	for (unsigned i = 0; i < n; i++)
		order[i] = i;
	for (unsigned i = 1; i < n; i++)
		for (unsigned j = i; j > 0 && a[order[j] * n + order[j]] > a[order[j - 1] * n + order[j - 1]]; j--) {
			unsigned t = order[j];
			order[j] = order[j - 1];
			order[j - 1] = t;
		}
	for (unsigned i = 0; i < n; i++) {
		vals[i] = a[order[i] * n + order[i]];
		if (vecs)
			for (unsigned k = 0; k < n; k++)
				vecs[k * n + i] = v[k * n + order[i]];
	}
	return 0;
}

void ra_la_matmul(const double *a, const double *b, unsigned n, double *c)
{
	for (unsigned i = 0; i < n; i++)
		for (unsigned j = 0; j < n; j++) {
			double s = 0.0;
			for (unsigned k = 0; k < n; k++)
				s += a[i * n + k] * b[k * n + j];
			c[i * n + j] = s;
		}
}

void ra_la_congruence(const double *a, const double *b, unsigned n, double *c)
{
	double ba[RA_LA_MAX * RA_LA_MAX];
	ra_la_matmul(b, a, n, ba);
	for (unsigned i = 0; i < n; i++)
		for (unsigned j = 0; j < n; j++) {
			double s = 0.0;
			for (unsigned k = 0; k < n; k++)
				s += a[k * n + i] * ba[k * n + j];
			c[i * n + j] = s;
		}
}
