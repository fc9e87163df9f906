/* SPDX-License-Identifier: Apache-2.0 */
/* qsort comparators. */
#ifndef RADALIGN_UTIL_SORT_H
#define RADALIGN_UTIL_SORT_H

/* Ascending doubles (NaN compares equal to everything: callers filter it). */
int ra_cmp_double(const void *a, const void *b);

#endif
