/* SPDX-License-Identifier: Apache-2.0 */
/* A small seedable PRNG (xoshiro256**, seeded by splitmix64) so bootstrap
 * runs and simulations are reproducible across machines and libcs. */
#ifndef RADALIGN_RNG_H
#define RADALIGN_RNG_H

#include <stdint.h>

struct ra_rng {
	uint64_t s[4];
	int has_spare;
	double spare;
};

void ra_rng_seed(struct ra_rng *r, uint64_t seed);
uint64_t ra_rng_next(struct ra_rng *r);
double ra_rng_uniform(struct ra_rng *r);             /* [0, 1) */
uint64_t ra_rng_below(struct ra_rng *r, uint64_t n); /* [0, n), unbiased */
double ra_rng_normal(struct ra_rng *r);              /* N(0, 1) */

#endif
