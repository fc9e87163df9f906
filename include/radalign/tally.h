/* SPDX-License-Identifier: Apache-2.0 */
/* A fixed-size count of keys (CAN ids, UDP ports, source addresses) for
 * the packet paths: no allocation, bounded work. The first RA_TALLY_SLOTS
 * distinct keys are counted exactly; the items of any later new key are
 * only summed in `other`. Enough to say "ids seen most: 0x60A x1,830" when
 * a configuration names the wrong ones. */
#ifndef RADALIGN_TALLY_H
#define RADALIGN_TALLY_H

#include <stddef.h>
#include <stdint.h>

#define RA_TALLY_SLOTS 24

struct ra_tally {
	uint32_t key[RA_TALLY_SLOTS];
	uint64_t n[RA_TALLY_SLOTS];
	uint64_t other;  /* counts of keys that found no slot */
	uint32_t used;   /* slots in use */
};

void ra_tally_add(struct ra_tally *t, uint32_t key);
/* The count of key (0 when it has no slot). */
uint64_t ra_tally_count(const struct ra_tally *t, uint32_t key);
/* The sum of every count, other included. */
uint64_t ra_tally_total(const struct ra_tally *t);
/* Slot indices by count, highest first (ties: the key seen first): at most
 * max of them into order; their number. */
size_t ra_tally_top(const struct ra_tally *t, unsigned *order, size_t max);

#endif
