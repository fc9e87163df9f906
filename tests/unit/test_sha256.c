/* SPDX-License-Identifier: Apache-2.0 */
/* util/sha256 against the FIPS 180-2 appendix B examples ("abc", the
 * 448-bit message, a million 'a's) and the empty string, whole and fed in
 * pieces across block boundaries. */
#include "harness.h"

#include "util/sha256.h"

#include <string.h>

static void hex_of(const unsigned char d[32], char hex[65])
{
	for (int i = 0; i < 32; i++)
		snprintf(hex + 2 * i, 3, "%02x", d[i]);
}

int main(void)
{
	static const struct {
		const char *msg, *want;
	} v[] = {
		{"abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"},
		{"", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"},
		{"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq",
		 "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"},
		{"abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu",
		 "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1"},
	};
	char hex[65];
	for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
		ra_sha256_hex(v[i].msg, strlen(v[i].msg), hex);
		CHECK(!strcmp(hex, v[i].want), "sha256(\"%.20s\") = %s, want %s", v[i].msg, hex, v[i].want);
		/* byte by byte: the block boundary met at every offset */
		struct ra_sha256 s;
		unsigned char d[32];
		ra_sha256_init(&s);
		for (size_t k = 0; v[i].msg[k]; k++)
			ra_sha256_update(&s, v[i].msg + k, 1);
		ra_sha256_final(&s, d);
		hex_of(d, hex);
		CHECK(!strcmp(hex, v[i].want), "sha256 byte by byte of \"%.20s\" = %s", v[i].msg, hex);
	}
	/* a million 'a's in chunks of 1000 */
	static char a[1000];
	memset(a, 'a', sizeof a);
	struct ra_sha256 s;
	unsigned char d[32];
	ra_sha256_init(&s);
	for (int i = 0; i < 1000; i++)
		ra_sha256_update(&s, a, sizeof a);
	ra_sha256_final(&s, d);
	hex_of(d, hex);
	CHECK(!strcmp(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"), "a million a: %s", hex);
	/* the padding's two cases: 55 bytes fit one block, 56 need a second */
	memset(a, 'a', 64);
	ra_sha256_hex(a, 55, hex);
	CHECK(!strcmp(hex, "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318"), "55 a: %s", hex);
	ra_sha256_hex(a, 56, hex);
	CHECK(!strcmp(hex, "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a"), "56 a: %s", hex);
	return t_finish();
}
