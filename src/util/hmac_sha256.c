/* SPDX-License-Identifier: Apache-2.0 */
/* HMAC-SHA-256: H((K0 ^ opad) || H((K0 ^ ipad) || msg)), K0 the key padded
 * with zeros to the block (or its digest, when longer). */
#include "util/hmac_sha256.h"
#include "util/sha256.h"

#include <string.h>

#define BLOCK 64

void ra_hmac_sha256(const uint8_t *key, size_t klen, const uint8_t *msg, size_t mlen, uint8_t out[32])
{
	uint8_t k0[BLOCK] = {0}, pad[BLOCK], inner[32];
	struct ra_sha256 s;
	if (klen > BLOCK) {
		ra_sha256_init(&s);
		ra_sha256_update(&s, key, klen);
		ra_sha256_final(&s, k0);
	} else if (klen) {
		memcpy(k0, key, klen);
	}
	for (int i = 0; i < BLOCK; i++)
		pad[i] = k0[i] ^ 0x36;
	ra_sha256_init(&s);
	ra_sha256_update(&s, pad, BLOCK);
	if (mlen)
		ra_sha256_update(&s, msg, mlen);
	ra_sha256_final(&s, inner);
	for (int i = 0; i < BLOCK; i++)
		pad[i] = k0[i] ^ 0x5c;
	ra_sha256_init(&s);
	ra_sha256_update(&s, pad, BLOCK);
	ra_sha256_update(&s, inner, sizeof inner);
	ra_sha256_final(&s, out);
	/* the key's traces off the stack */
	memset(k0, 0, sizeof k0);
	memset(pad, 0, sizeof pad);
	__asm__ __volatile__("" : : "r"(k0), "r"(pad) : "memory");
}

int ra_hmac_equal(const uint8_t *a, const uint8_t *b, size_t n)
{
	volatile uint8_t d = 0;
	for (size_t i = 0; i < n; i++)
		d |= a[i] ^ b[i];
	return d == 0;
}
