/* SPDX-License-Identifier: Apache-2.0 */
/* util/hmac_sha256 against RFC 4231's test cases 1 to 7 (test case 5's
 * output truncated to 128 bits, as the RFC gives it), and the
 * constant-time comparison. */
#include "harness.h"

#include "util/hmac_sha256.h"

#include <string.h>

/* hex digits, or "aa*131": RFC 4231's 131-byte key of 0xaa */
static size_t unhex(const char *h, uint8_t *out)
{
	size_t n = 0;
	if (!strcmp(h, "aa*131")) {
		memset(out, 0xaa, 131);
		return 131;
	}
	for (; h[0] && h[1]; h += 2) {
		unsigned v;
		sscanf(h, "%2x", &v);
		out[n++] = (uint8_t)v;
	}
	return n;
}

int main(void)
{
	static const struct {
		const char *key, *data, *mac;
	} v[] = {
		{"0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b0b", "4869205468657265",
		 "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"},
		{"4a656665", "7768617420646f2079612077616e7420666f72206e6f7468696e673f",
		 "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"},
		{"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa",
		 "dddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddd",
		 "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe"},
		{"0102030405060708090a0b0c0d0e0f10111213141516171819",
		 "cdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcdcd",
		 "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b"},
		{"0c0c0c0c0c0c0c0c0c0c0c0c0c0c0c0c0c0c0c0c", "546573742057697468205472756e636174696f6e",
		 "a3b6167473100ee06e0c796c2955552b"},
		{"aa*131",
		 "54657374205573696e67204c6172676572205468616e20426c6f636b2d53697a65204b6579202d2048617368204b6579204669727374",
		 "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54"},
		{"aa*131",
		 "5468697320697320612074657374207573696e672061206c6172676572207468616e20626c6f636b2d73697a65206b657920616e642061"
		 "206c6172676572207468616e20626c6f636b2d73697a6520646174612e20546865206b6579206e6565647320746f206265206861736865"
		 "64206265666f7265206265696e6720757365642062792074686520484d414320616c676f726974686d2e",
		 "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2"},
	};
	for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
		uint8_t key[200], data[200], want[32], got[32];
		size_t kl = unhex(v[i].key, key), dl = unhex(v[i].data, data), wl = unhex(v[i].mac, want);
		ra_hmac_sha256(key, kl, data, dl, got);
		CHECK(!memcmp(got, want, wl), "RFC 4231 test case %zu (key %zu bytes, data %zu bytes)", i + 1, kl, dl);
	}
	/* a one-bit change of the key or the message changes the MAC */
	uint8_t k[4] = {1, 2, 3, 4}, m[3] = {9, 8, 7}, a[32], b[32];
	ra_hmac_sha256(k, sizeof k, m, sizeof m, a);
	k[3] ^= 1;
	ra_hmac_sha256(k, sizeof k, m, sizeof m, b);
	CHECK(memcmp(a, b, 32), "a key's bit changes the MAC");
	CHECK(ra_hmac_equal(a, a, 32) == 1, "equal");
	b[0] = a[0];
	memcpy(b, a, 31);
	b[31] = a[31] ^ 0x80;
	CHECK(ra_hmac_equal(a, b, 32) == 0, "the last bit differs");
	return t_finish();
}
