/* SPDX-License-Identifier: Apache-2.0 */
/* SHA-256 (FIPS 180-4), for the report's hash of the configuration file:
 * the workshop's record names the exact bytes the check ran with. */
#ifndef RADALIGN_UTIL_SHA256_H
#define RADALIGN_UTIL_SHA256_H

#include <stddef.h>
#include <stdint.h>

struct ra_sha256 {
	uint32_t h[8];
	uint64_t bytes;      /* message length so far */
	unsigned char blk[64];
	size_t fill;         /* bytes waiting in blk */
};

void ra_sha256_init(struct ra_sha256 *s);
void ra_sha256_update(struct ra_sha256 *s, const void *data, size_t n);
void ra_sha256_final(struct ra_sha256 *s, unsigned char digest[32]);

/* The digest of n bytes as 64 lower-case hex digits and a NUL. */
void ra_sha256_hex(const void *data, size_t n, char hex[65]);

#endif
