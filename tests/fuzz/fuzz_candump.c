/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: candump -l lines; what parses must format and parse back
 * to the same frame. */
#include "radalign/candump.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct ra_can_frame f, g;
	enum ra_candump_error why;
	char ifc[16], buf[256];
	if (ra_candump_parse_line((const char *)data, size, &f, ifc, sizeof ifc, &why))
		return 0;
	if (f.len > (f.fd ? 64 : 8))
		abort();
	int n = ra_candump_format(&f, ifc, buf, sizeof buf);
	if (n < 0)
		abort();
	if (ra_candump_parse_line(buf, (size_t)n, &g, NULL, 0, &why) || g.id != f.id || g.len != f.len ||
	    g.t_ns != f.t_ns || memcmp(g.data, f.data, f.len))
		abort();
	return 0;
}
