/* SPDX-License-Identifier: Apache-2.0 */
#include "util/json_keys.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

int ra_json_bad(char *err, size_t errlen, const char *path, const char *what)
{
	snprintf(err, errlen, "%s: %s", path, what);
	return -EINVAL;
}

static bool listed(const char *const *extra, const char *key)
{
	for (const char *const *e = extra; e && *e; e++)
		if (!strcmp(*e, key))
			return true;
	return false;
}

int ra_json_numbers(const cJSON *j, const char *path, const struct ra_json_num *nums, size_t n,
		    const char *const *extra, char *err, size_t errlen)
{
	if (!cJSON_IsObject(j))
		return ra_json_bad(err, errlen, path, "expected an object");
	for (const cJSON *k = j->child; k; k = k->next) {
		size_t i;
		for (i = 0; i < n && strcmp(nums[i].key, k->string); i++)
			;
		if (i == n) {
			if (listed(extra, k->string))
				continue;
			snprintf(err, errlen, "%s.%s: unknown key", path, k->string);
			return -EINVAL;
		}
		if (!cJSON_IsNumber(k)) {
			snprintf(err, errlen, "%s.%s: expected a number", path, k->string);
			return -EINVAL;
		}
		double v = k->valuedouble;
		if (!(v >= nums[i].lo && v <= nums[i].hi)) {
			snprintf(err, errlen, "%s.%s: %g is out of range [%g, %g]", path, k->string, v, nums[i].lo, nums[i].hi);
			return -EINVAL;
		}
		*nums[i].dst = v * nums[i].scale;
	}
	return 0;
}

int ra_json_integers(const cJSON *j, const char *path, const char *const *keys, char *err, size_t errlen)
{
	for (const char *const *k = keys; *k; k++) {
		const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, *k);
		if (cJSON_IsNumber(v) && v->valuedouble != floor(v->valuedouble)) {
			snprintf(err, errlen, "%s.%s: expected an integer, not %g", path, *k, v->valuedouble);
			return -EINVAL;
		}
	}
	return 0;
}

int ra_json_vec(const cJSON *j, const char *path, double *v, int n, double lim, char *err, size_t errlen)
{
	if (!cJSON_IsArray(j) || cJSON_GetArraySize(j) != n) {
		snprintf(err, errlen, "%s: expected a list of %d numbers", path, n);
		return -EINVAL;
	}
	for (int i = 0; i < n; i++) {
		const cJSON *x = cJSON_GetArrayItem(j, i);
		if (!cJSON_IsNumber(x) || fabs(x->valuedouble) > lim) {
			snprintf(err, errlen, "%s[%d]: expected a number within ±%g", path, i, lim);
			return -EINVAL;
		}
		v[i] = x->valuedouble;
	}
	return 0;
}
