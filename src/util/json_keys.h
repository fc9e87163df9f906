/* SPDX-License-Identifier: Apache-2.0 */
/* A JSON object's keys from a table: the numbers with their ranges (and a
 * unit scale), the other keys the caller reads itself. One validator, so the
 * configuration, the scenario and the target refuse alike, each message
 * naming the JSON path ("session.heights: 0 is out of range [1, 64]"). */
#ifndef RADALIGN_UTIL_JSON_KEYS_H
#define RADALIGN_UTIL_JSON_KEYS_H

#include <stddef.h>

struct cJSON;

struct ra_json_num {
	const char *key;
	double *dst;
	double lo, hi; /* the value as written must lie in [lo, hi] */
	double scale;  /* stored = value · scale: 1, or RA_DEG for degrees in and radians kept */
};

/* j must be an object each of whose keys is in nums or in extra (a NULL-
 * terminated list, may be NULL; the caller reads those). Every number is
 * checked and stored. -EINVAL with "PATH: expected an object",
 * "PATH.KEY: unknown key", "PATH.KEY: expected a number" or
 * "PATH.KEY: V is out of range [LO, HI]" in err; the first refusal in the
 * document's order wins, and nothing after it is stored. */
int ra_json_numbers(const struct cJSON *j, const char *path, const struct ra_json_num *nums, size_t n,
		    const char *const *extra, char *err, size_t errlen);

/* j must be a list of n numbers, each within ±lim, into v. -EINVAL with
 * "PATH: expected a list of N numbers" or "PATH[I]: expected a number
 * within ±LIM". */
int ra_json_vec(const struct cJSON *j, const char *path, double *v, int n, double lim, char *err, size_t errlen);

/* The keys listed (a NULL-terminated list) that j holds as numbers must
 * be integers: -EINVAL with "PATH.KEY: expected an integer, not V" for
 * the first that is not. For counts, ports and ids, which a fraction
 * would otherwise truncate without a word. */
int ra_json_integers(const struct cJSON *j, const char *path, const char *const *keys, char *err, size_t errlen);

/* "PATH: what" into err; returns -EINVAL, for a caller's own refusals. */
int ra_json_bad(char *err, size_t errlen, const char *path, const char *what);

#endif
