/* SPDX-License-Identifier: Apache-2.0 */
/* libFuzzer target: the correspondence CSV parser must reject or accept any
 * input cleanly, and what it accepts must be finite and well-formed. */
#include "radalign/corr_csv.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct ra_corr_set s;
	char err[256];
	int rc = ra_corr_parse((const char *)data, size, "fuzz", &s, err, sizeof err);
	if (rc == 0) {
		for (size_t i = 0; i < s.n; i++) {
			const struct ra_corr *c = &s.items[i];
			if (!(c->range_m > 0) || !isfinite(c->azimuth_rad) || !isfinite(c->rcs_dbsm) ||
			    !isfinite(c->x[0]) || !isfinite(c->x[1]) || !isfinite(c->x[2]) || c->range_var < 0)
				abort();
		}
		ra_corr_set_free(&s);
	} else if (s.items || s.n || err[0] == 0) {
		abort(); /* a failure must leave nothing behind and say why */
	}
	return 0;
}
