/* SPDX-License-Identifier: Apache-2.0 */
/* A VeloView calibration XML file read whole, then parsed by the sensor
 * wing's ra_velo_calib_parse_xml (which does no I/O). Not on a packet
 * path: read once, when the decoder is set up. */
#include "radalign/velodyne.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/file.h"

/* VeloView's files are some 50 KB (64 lasers listed); 16 MiB is not one. */
#define MAX_XML_BYTES (16u << 20)

int ra_velo_calib_read_xml(const char *path, struct ra_velo_calib *c, char *err, size_t errlen)
{
	char why[320];
	size_t n;
	char *buf = ra_read_file_alloc(path, MAX_XML_BYTES - 1, &n, why, sizeof why);
	if (!buf) {
		int e = errno;
		if (e == EFBIG)
			snprintf(err, errlen, "%s: larger than %u bytes", path, MAX_XML_BYTES - 1);
		else if (e == ENOMEM)
			snprintf(err, errlen, "%s: out of memory", path);
		else
			snprintf(err, errlen, "%s: cannot open: %s", path, strerror(e));
		return -e;
	}
	int rc = ra_velo_calib_parse_xml(buf, n, path, c, err, errlen);
	free(buf);
	return rc;
}
