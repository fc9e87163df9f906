/* SPDX-License-Identifier: Apache-2.0 */
/* HMAC-SHA-256 (RFC 2104, FIPS 198-1) over util/sha256: the key of UDS
 * SecurityAccess (radalignd's and radalign tester's), computed over the
 * seed with the bytes of the shared key file as the HMAC key. */
#ifndef RADALIGN_UTIL_HMAC_SHA256_H
#define RADALIGN_UTIL_HMAC_SHA256_H

#include <stddef.h>
#include <stdint.h>

/* out := HMAC-SHA-256(key[0..klen), msg[0..mlen)); a key longer than the
 * 64-byte block is hashed first, as RFC 2104 has it. */
void ra_hmac_sha256(const uint8_t *key, size_t klen, const uint8_t *msg, size_t mlen, uint8_t out[32]);

/* 1 when a and b (n bytes each) are equal, in time independent of where
 * they differ (a key compared byte by byte would tell an attacker how much
 * of it was right). */
int ra_hmac_equal(const uint8_t *a, const uint8_t *b, size_t n);

#endif
