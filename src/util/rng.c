/* SPDX-License-Identifier: Apache-2.0 */
#include "util/rng.h"

#include <math.h>

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

void ra_rng_seed(struct ra_rng *r, uint64_t seed)
{
	for (int i = 0; i < 4; i++) {
		uint64_t z = (seed += 0x9e3779b97f4a7c15ULL);
		z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
		z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
		r->s[i] = z ^ (z >> 31);
	}
	r->has_spare = 0;
}

uint64_t ra_rng_next(struct ra_rng *r)
{
	uint64_t *s = r->s;
	uint64_t out = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return out;
}

double ra_rng_uniform(struct ra_rng *r) { return (double)(ra_rng_next(r) >> 11) * 0x1.0p-53; }

uint64_t ra_rng_below(struct ra_rng *r, uint64_t n)
{
	/* reject the top partial block so every value is equally likely */
	uint64_t limit = UINT64_MAX - UINT64_MAX % n, x;
	do
		x = ra_rng_next(r);
	while (x >= limit);
	return x % n;
}

double ra_rng_normal(struct ra_rng *r)
{
	if (r->has_spare) {
		r->has_spare = 0;
		return r->spare;
	}
	double u, v, s;
	do {
		u = 2.0 * ra_rng_uniform(r) - 1.0;
		v = 2.0 * ra_rng_uniform(r) - 1.0;
		s = u * u + v * v;
	} while (s >= 1.0 || s == 0.0);
	double k = sqrt(-2.0 * log(s) / s);
	r->spare = v * k;
	r->has_spare = 1;
	return u * k;
}
