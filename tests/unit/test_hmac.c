/* SPDX-License-Identifier: Apache-2.0 */
/* util/hmac: HMAC-SHA-256 against RFC 4231's test cases 1-7 (case 5 is
 * compared on its 128 truncated bits, as the RFC gives it), a key of
 * exactly one block, and the empty key and message. */
#include "harness.h"

#include "util/hmac.h"

#include <string.h>

static void hex_of(const uint8_t *d, size_t n, char *hex)
{
	for (size_t i = 0; i < n; i++)
		snprintf(hex + 2 * i, 3, "%02x", d[i]);
}

static void check_case(const char *what, const uint8_t *key, size_t klen, const void *msg, size_t mlen, const char *want)
{
	uint8_t out[32];
	char hex[65];
	ra_hmac_sha256(key, klen, msg, mlen, out);
	hex_of(out, 32, hex);
	CHECK(!strncmp(hex, want, strlen(want)), "%s: %s, want %s", what, hex, want);
}

int main(void)
{
	uint8_t k[131], m[50];
	memset(k, 0x0b, 20);
	check_case("RFC 4231 case 1", k, 20, "Hi There", 8,
		   "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
	check_case("RFC 4231 case 2", (const uint8_t *)"Jefe", 4, "what do ya want for nothing?", 28,
		   "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
	memset(k, 0xaa, 20);
	memset(m, 0xdd, 50);
	check_case("RFC 4231 case 3", k, 20, m, 50, "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe");
	for (int i = 0; i < 25; i++)
		k[i] = (uint8_t)(i + 1);
	memset(m, 0xcd, 50);
	check_case("RFC 4231 case 4", k, 25, m, 50, "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b");
	memset(k, 0x0c, 20);
	check_case("RFC 4231 case 5 (128 bits)", k, 20, "Test With Truncation", 20, "a3b6167473100ee06e0c796c2955552b");
	memset(k, 0xaa, 131);
	const char *m6 = "Test Using Larger Than Block-Size Key - Hash Key First";
	check_case("RFC 4231 case 6", k, 131, m6, strlen(m6),
		   "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
	const char *m7 = "This is a test using a larger than block-size key and a larger than block-size data. "
			 "The key needs to be hashed before being used by the HMAC algorithm.";
	check_case("RFC 4231 case 7", k, 131, m7, strlen(m7),
		   "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2");
	/* a key of exactly the block (64 bytes) is used as it is, not hashed;
	 * 65 bytes is hashed (values from Python's hmac module) */
	check_case("64-byte key", k, 64, "abc", 3, "2f8cff867f2668ca93d3c5b03ba9f816746742eda349b3bc4bb35aa27816754c");
	check_case("65-byte key", k, 65, "abc", 3, "102ebc7ceb9dff09e5a77413a3cd67382908ece255487006eb0e1e1b801f9ce6");
	check_case("empty key and message", k, 0, "", 0, "b613679a0814d9ec772f95d778c35fc5ff1697c493715653c6c712144292c5ad");
	return t_finish();
}
