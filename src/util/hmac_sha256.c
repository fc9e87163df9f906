/* SPDX-License-Identifier: Apache-2.0 */
/* HMAC-SHA-256 (RFC 2104): H((K ^ opad) || H((K ^ ipad) || m)), K the key
 * padded with zeros to the block (64 bytes), or its digest when longer. */
#include "util/hmac.h"

#include "util/sha256.h"

#include <string.h>

#define BLOCK 64

void ra_hmac_sha256(const uint8_t *key, size_t klen, const uint8_t *msg, size_t mlen, uint8_t out[32])
{
	uint8_t k[BLOCK] = {0}, pad[BLOCK], inner[32];
	struct ra_sha256 s;
	if (klen > BLOCK) {
		ra_sha256_init(&s);
		ra_sha256_update(&s, key, klen);
		ra_sha256_final(&s, k);
	} else if (klen) {
		memcpy(k, key, klen);
	}
	for (int i = 0; i < BLOCK; i++)
		pad[i] = k[i] ^ 0x36;
	ra_sha256_init(&s);
	ra_sha256_update(&s, pad, BLOCK);
	if (mlen)
		ra_sha256_update(&s, msg, mlen);
	ra_sha256_final(&s, inner);
	for (int i = 0; i < BLOCK; i++)
		pad[i] = k[i] ^ 0x5c;
	ra_sha256_init(&s);
	ra_sha256_update(&s, pad, BLOCK);
	ra_sha256_update(&s, inner, sizeof inner);
	ra_sha256_final(&s, out);
	/* the secret's traces off the stack (a plain memset before return may
	 * be optimised away) */
	explicit_bzero(k, sizeof k);
	explicit_bzero(pad, sizeof pad);
	explicit_bzero(inner, sizeof inner);
}
