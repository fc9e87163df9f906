/* SPDX-License-Identifier: Apache-2.0 */
/* Ground averaging. The median normal is a robust centre:
 * revolutions where the vehicle pitched or rolled away from it (or the
 * ground was not flat there) are left out before the mean is taken. */
#include "radalign/ground.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/sort.h"
#include "util/units.h"

void ra_ground_opts_default(struct ra_ground_opts *o)
{
	o->min_share = 0.3;
	o->outlier_deg = 0.5;
}

int ra_ground_average(const struct ra_ground_obs *o, size_t n, double t_from, const struct ra_ground_opts *opt,
		      struct ra_ground_result *out)
{
	memset(out, 0, sizeof *out);
	double *buf = malloc(sizeof(double) * (n + 1) * 2);
	if (!buf)
		return -ENOMEM;
	double *tmp = buf, *ang = buf + n + 1;
	size_t m = 0;
	/* the component-wise median as the centre */
	double med[3];
	for (int k = 0; k < 3; k++) {
		m = 0;
		for (size_t i = 0; i < n; i++)
			if (o[i].t >= t_from && !o[i].target && o[i].share >= opt->min_share)
				tmp[m++] = o[i].n[k];
		if (!m) {
			free(buf);
			return -ENODATA;
		}
		qsort(tmp, m, sizeof *tmp, ra_cmp_double);
		med[k] = tmp[m / 2];
	}
	double l = sqrt(med[0] * med[0] + med[1] * med[1] + med[2] * med[2]);
	for (int k = 0; k < 3; k++)
		med[k] /= l;
	size_t na = 0;
	for (size_t i = 0; i < n; i++) {
		if (o[i].t < t_from || o[i].target)
			continue;
		out->total++;
		if (o[i].share < opt->min_share) {
			out->low_share++;
			continue;
		}
		double c = med[0] * o[i].n[0] + med[1] * o[i].n[1] + med[2] * o[i].n[2];
		ang[na++] = acos(fmin(1.0, c)) / RA_DEG;
	}
	memcpy(tmp, ang, sizeof(double) * na);
	qsort(tmp, na, sizeof *tmp, ra_cmp_double);
	double mad = na ? tmp[na / 2] : 0;
	double lim = fmax(opt->outlier_deg, 3.0 * mad);
	double s[3] = {0}, ss[9] = {0};
	for (size_t i = 0; i < n; i++) {
		if (o[i].t < t_from || o[i].target || o[i].share < opt->min_share)
			continue;
		double c = med[0] * o[i].n[0] + med[1] * o[i].n[1] + med[2] * o[i].n[2];
		if (acos(fmin(1.0, c)) / RA_DEG > lim) {
			out->outliers++;
			continue;
		}
		out->used++;
		for (int a = 0; a < 3; a++) {
			s[a] += o[i].n[a];
			for (int b = 0; b < 3; b++)
				ss[a * 3 + b] += (double)o[i].n[a] * o[i].n[b];
		}
	}
	free(buf);
	if (!out->used)
		return -ENODATA;
	double u = out->used;
	double mean[3] = {s[0] / u, s[1] / u, s[2] / u};
	l = sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]);
	double spread = 0;
	for (int a = 0; a < 3; a++) {
		out->n[a] = mean[a] / l;
		for (int b = 0; b < 3; b++) {
			/* covariance of the mean: the sample covariance over n (floored: a
			 * perfectly flat simulated ground would claim no uncertainty at all) */
			double cv = (ss[a * 3 + b] / u - mean[a] * mean[b]) * (u / fmax(u - 1, 1)) / u;
			out->cov[a * 3 + b] = a == b ? fmax(cv, 1e-10) : cv;
		}
		spread += out->cov[a * 4] * u;
	}
	out->spread_deg = sqrt(spread) / RA_DEG;
	return 0;
}
