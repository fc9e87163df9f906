/* SPDX-License-Identifier: Apache-2.0 */
/* The fixed-size key count (radalign/tally.h). */
#include "radalign/tally.h"

void ra_tally_add(struct ra_tally *t, uint32_t key)
{
	for (uint32_t i = 0; i < t->used; i++)
		if (t->key[i] == key) {
			t->n[i]++;
			return;
		}
	if (t->used < RA_TALLY_SLOTS) {
		t->key[t->used] = key;
		t->n[t->used++] = 1;
		return;
	}
	t->other++;
}

uint64_t ra_tally_count(const struct ra_tally *t, uint32_t key)
{
	for (uint32_t i = 0; i < t->used; i++)
		if (t->key[i] == key)
			return t->n[i];
	return 0;
}

uint64_t ra_tally_total(const struct ra_tally *t)
{
	uint64_t s = t->other;
	for (uint32_t i = 0; i < t->used; i++)
		s += t->n[i];
	return s;
}

size_t ra_tally_top(const struct ra_tally *t, unsigned *order, size_t max)
{
	size_t k = 0;
	/* insertion by count: at most RA_TALLY_SLOTS entries */
	for (unsigned i = 0; i < t->used; i++) {
		size_t j = k < max ? k : max;
		while (j > 0 && t->n[order[j - 1]] < t->n[i])
			j--;
		if (j >= max)
			continue;
		size_t end = k < max ? k : max - 1;
		for (size_t m = end; m > j; m--)
			order[m] = order[m - 1];
		order[j] = i;
		if (k < max)
			k++;
	}
	return k;
}
