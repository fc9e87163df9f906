/* SPDX-License-Identifier: Apache-2.0 */
/* A minimal test harness: CHECK counts, and the program ends with
 * "N passed, N failed" for tests/run.sh to add up. */
#ifndef RADALIGN_TEST_HARNESS_H
#define RADALIGN_TEST_HARNESS_H

#include <math.h>
#include <stdio.h>

extern int t_passed, t_failed;

/* Where a test writes its files: T_TMP "name", inside the build directory
 * of this very build (the Makefile gives T_TMP_DIR: O/tests/unit/), so the
 * plain, ASan and TSan runs of one test, which may run at once, never share
 * a file, and nothing is written into the source tree. */
#ifndef T_TMP_DIR
#define T_TMP_DIR "build/tests/unit/"
#endif
#define T_TMP_NAME "t-"
#define T_TMP T_TMP_DIR T_TMP_NAME

#define CHECK(cond, ...)                                                   \
	do {                                                               \
		if (cond) {                                                \
			t_passed++;                                        \
		} else {                                                   \
			t_failed++;                                        \
			fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); \
			fprintf(stderr, __VA_ARGS__);                      \
			fputc('\n', stderr);                               \
		}                                                          \
	} while (0)

#define CHECK_NEAR(a, b, tol, what)                                        \
	CHECK(fabs((double)(a) - (double)(b)) <= (tol), "%s: %.12g vs %.12g (tol %.3g)", what, \
	      (double)(a), (double)(b), (double)(tol))

/* Print the totals and return the exit status. */
int t_finish(void);

#endif
