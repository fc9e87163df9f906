/* SPDX-License-Identifier: Apache-2.0 */
/* The live guidance against the simulator's fixed design: over sessions of
 * synthetic rests (tests/tools/guided.h) with random mountings, the poses
 * each needs to reach the σ the fixed 17 × 2 grid reaches with its 34, and
 * to reach the configured goal. usage: bench_guidance [SESSIONS] [-v] */
#include "guided.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int cmp(const void *a, const void *b)
{
	unsigned x = *(const unsigned *)a, y = *(const unsigned *)b;
	return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
	unsigned sessions = argc > 1 ? (unsigned)atoi(argv[1]) : 20;
	bool verbose = argc > 2 && strcmp(argv[2], "-v") == 0;
	if (sessions < 1 || sessions > 1000)
		sessions = 20;
	unsigned *g34 = calloc(sessions, sizeof *g34), *ggoal = calloc(sessions, sizeof *ggoal),
		 *dgoal = calloc(sessions, sizeof *dgoal);
	double goal = 0;
	unsigned fewer = 0;
	for (unsigned i = 0; i < sessions; i++) {
		struct guided_session s;
		guided_setup(i + 1, &s);
		goal = s.o.goal_sigma_deg;
		double grid[GUIDED_MAX], gs[GUIDED_MAX];
		guided_run(&s, false, 17, 2, 0, 34, grid);
		g34[i] = guided_run(&s, true, 0, 0, grid[33], 34, gs);
		fewer += g34[i] < 34;
		ggoal[i] = guided_run(&s, true, 0, 0, goal, GUIDED_MAX, NULL);
		/* the design grown to as many heights × 2 as the goal needs */
		dgoal[i] = GUIDED_MAX + 1;
		for (unsigned h = 17; h <= GUIDED_MAX / 2 && dgoal[i] > GUIDED_MAX; h += 4) {
			double d[GUIDED_MAX];
			guided_run(&s, false, h, 2, 0, 2 * h, d);
			if (d[2 * h - 1] <= goal)
				dgoal[i] = 2 * h;
		}
		if (verbose) {
			printf("session %u: grid σ after 34 %.3f; guided after 5/10/20/34:", i + 1, grid[33]);
			for (unsigned k = 0; k < 34; k++)
				if (k == 4 || k == 9 || k == 19 || k == 33)
					printf(" %.3f", k < g34[i] && k < 34 ? gs[k] : NAN);
			printf("; grid after 5/10/20: %.3f %.3f %.3f\n", grid[4], grid[9], grid[19]);
		}
	}
	qsort(g34, sessions, sizeof *g34, cmp);
	qsort(ggoal, sessions, sizeof *ggoal, cmp);
	qsort(dgoal, sessions, sizeof *dgoal, cmp);
	printf("guidance: %u sessions; to the σ of the fixed 17 x 2 grid (34 poses): guided median %u, min %u, max %u "
	       "poses; fewer than 34 in %u of %u\n",
	       sessions, g34[sessions / 2], g34[0], g34[sessions - 1], fewer, sessions);
	printf("guidance: to the goal sigma %.2f deg: guided median %u (max %u), the fixed design grown (H x 2) median %u "
	       "(max %u) poses (%u = not reached)\n",
	       goal, ggoal[sessions / 2], ggoal[sessions - 1], dgoal[sessions / 2], dgoal[sessions - 1], GUIDED_MAX + 1);
	free(g34), free(ggoal), free(dgoal);
	return 0;
}
