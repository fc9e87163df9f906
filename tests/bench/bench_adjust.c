/* SPDX-License-Identifier: Apache-2.0 */
/* The live adjustment, loops a technician needs: a radar pitched 1.5–5°
 * (either way) is adjusted with the reading of job/adjust.c until it says
 * done, turning the vertical screw as told, or by a fixed turn in the told
 * direction, as without the live reading; each turn lands with a scale
 * error (15%), some slop (0.1°) and a little yaw (0.1°). usage:
 * bench_adjust [SESSIONS] */
#include "adjust_sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LOOPS 60

/* loops until done, or MAX_LOOPS + 1; *final: the true pitch then */
static unsigned run(unsigned seed, bool fixed, double *final, double *p0)
{
	struct adjust_sim s;
	struct ra_adjust_ref ref;
	struct ra_adjust_opts o;
	struct ra_adjust a;
	struct ra_adjust_reading r;
	struct ra_rng rng;
	ra_rng_seed(&rng, seed * 977u + 3);
	ra_adjust_opts_default(&o);
	double sign = ra_rng_uniform(&rng) < 0.5 ? -1 : 1;
	*p0 = sign * (1.5 + 3.5 * ra_rng_uniform(&rng));
	adjust_sim_setup(&s, *p0, 0.6 * ra_rng_uniform(&rng) - 0.3, 0);
	o.azimuth_step_rad = s.az_step;
	adjust_sim_ref(&s, 0.1, &ref);
	double h;
	ra_adjust_place(&ref, &o, 4.0, &h);
	s.x[0] = 6.2, s.x[1] = 0, s.x[2] = h - s.lidar_height_m;
	ra_adjust_init(&a, &ref, &o);
	unsigned loops = 0;
	for (;;) {
		adjust_sim_feed(&s, &a, 1.0, &rng);
		ra_adjust_read(&a, s.t, &r);
		while (r.status == RA_ADJUST_IN_TOLERANCE) { /* hold still and watch */
			adjust_sim_feed(&s, &a, 0.5, &rng);
			ra_adjust_read(&a, s.t, &r);
		}
		if (r.status == RA_ADJUST_DONE || loops > MAX_LOOPS)
			break;
		double dp = 0, dy = 0;
		if (isfinite(r.pitch_deg) && fabs(r.pitch_deg) + o.k_sigma * r.pitch_sigma_deg > o.tolerance_deg) {
			double want = fixed ? copysign(o.deg_per_turn_vertical, r.pitch_deg) : r.pitch_deg;
			dp = -want * (1 + 0.15 * ra_rng_normal(&rng)) + 0.1 * ra_rng_normal(&rng);
			dy = 0.1 * ra_rng_normal(&rng);
		} else if (isfinite(r.yaw_change_deg)) {
			double want = fixed ? copysign(o.deg_per_turn_horizontal, r.yaw_change_deg) : r.yaw_change_deg;
			dy = -want * (1 + 0.15 * ra_rng_normal(&rng)) + 0.1 * ra_rng_normal(&rng);
		}
		adjust_sim_turn(&s, dp, dy);
		loops++;
	}
	*final = adjust_sim_pitch(&s);
	return loops;
}

static int cmp(const void *a, const void *b)
{
	unsigned x = *(const unsigned *)a, y = *(const unsigned *)b;
	return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
	unsigned n = argc > 1 ? (unsigned)atoi(argv[1]) : 50;
	if (n < 1 || n > 10000)
		n = 50;
	unsigned *lv = calloc(n, sizeof *lv), *lf = calloc(n, sizeof *lf), out_live = 0, out_fixed = 0;
	double sum_live = 0, sum_fixed = 0, worst = 0;
	for (unsigned i = 0; i < n; i++) {
		double fin, p0;
		lv[i] = run(i + 1, false, &fin, &p0);
		out_live += fabs(fin) > 1.0;
		worst = fmax(worst, fabs(fin));
		sum_live += lv[i];
		lf[i] = run(i + 1, true, &fin, &p0);
		out_fixed += fabs(fin) > 1.0;
		sum_fixed += lf[i];
	}
	qsort(lv, n, sizeof *lv, cmp);
	qsort(lf, n, sizeof *lf, cmp);
	printf("adjust: %u sessions (pitch 1.5-5 deg either way; turns 15%% off, 0.1 deg slop): live reading "
	       "%.1f loops mean, median %u, max %u; fixed %.1f-deg turns %.1f mean, median %u, max %u; ratio %.2f\n",
	       n, sum_live / n, lv[n / 2], lv[n - 1], 0.5, sum_fixed / n, lf[n / 2], lf[n - 1], sum_fixed / sum_live);
	printf("adjust: done with the true pitch outside +-1 deg: live %u, fixed %u of %u; worst true |pitch| at done "
	       "(live) %.2f deg\n", out_live, out_fixed, n, worst);
	free(lv), free(lf);
	return 0;
}
