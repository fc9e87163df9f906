/* SPDX-License-Identifier: Apache-2.0 */
/* HMAC-SHA-256 (RFC 2104 over FIPS 180-4 SHA-256), for UDS SecurityAccess:
 * the key a tester sends for a seed is HMAC-SHA-256(key file's bytes, seed),
 * computed alike by the tester and the daemon. */
#ifndef RADALIGN_UTIL_HMAC_H
#define RADALIGN_UTIL_HMAC_H

#include <stddef.h>
#include <stdint.h>

/* out := HMAC-SHA-256(key[0..klen), msg[0..mlen)); a key longer than the
 * 64-byte block is hashed first (RFC 2104). */
void ra_hmac_sha256(const uint8_t *key, size_t klen, const uint8_t *msg, size_t mlen, uint8_t out[32]);

#endif
