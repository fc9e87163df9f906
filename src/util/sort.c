/* SPDX-License-Identifier: Apache-2.0 */
#include "util/sort.h"

int ra_cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}
