/* SPDX-License-Identifier: Apache-2.0 */
/* Readers for the camera's session files. */
#include "radalign/camera_files.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/file.h"

/* The intrinsics are a few lines of JSON. */
#define INTRINSICS_MAX ((1 << 16) - 1)

int ra_camera_intrinsics_read(const char *path, struct ra_camera_intrinsics *K, char *err, size_t len)
{
	char why[320];
	char *text = ra_read_file_alloc(path, INTRINSICS_MAX, NULL, why, sizeof why);
	if (!text) {
		int e = errno;
		snprintf(err, len, "%s: %s", path, strerror(e));
		return -e;
	}
	cJSON *j = cJSON_Parse(text);
	free(text);
	if (!cJSON_IsObject(j)) {
		cJSON_Delete(j);
		snprintf(err, len, "%s: not a JSON object", path);
		return -EINVAL;
	}
	/* OpenCV's names for its five distortion coefficients */
	static const char *const keys[] = {"width", "height", "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
	enum { NKEYS = sizeof keys / sizeof keys[0] };
	double v[NKEYS] = {0};
	int rc = 0;
	for (int i = 0; i < NKEYS && !rc; i++) {
		const cJSON *x = cJSON_GetObjectItemCaseSensitive(j, keys[i]);
		if (!x && i >= 6)
			continue; /* no distortion given: none */
		if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble)) {
			snprintf(err, len, "%s: %s: %s", path, keys[i], x ? "expected a number" : "missing");
			rc = -EINVAL;
		}
		else
			v[i] = x->valuedouble;
	}
	cJSON_Delete(j);
	if (rc)
		return rc;
	if (v[0] < 1 || v[1] < 1 || v[0] > 65535 || v[1] > 65535 || v[0] != floor(v[0]) || v[1] != floor(v[1])) {
		snprintf(err, len, "%s: width, height: expected whole numbers of pixels", path);
		return -EINVAL;
	}
	if (!(v[2] > 0 && v[3] > 0)) {
		snprintf(err, len, "%s: fx, fy: expected positive focal lengths", path);
		return -EINVAL;
	}
	*K = (struct ra_camera_intrinsics){.width = (unsigned)v[0], .height = (unsigned)v[1], .fx = v[2], .fy = v[3],
					   .cx = v[4], .cy = v[5], .k1 = v[6], .k2 = v[7], .p1 = v[8], .p2 = v[9], .k3 = v[10]};
	return 0;
}

int ra_camera_frames_read(const char *path, struct ra_camera_frame *f, size_t max, size_t *n, char *err, size_t len)
{
	FILE *in = fopen(path, "r");
	char line[512];
	unsigned ln = 0;
	int rc = 0;
	*n = 0;
	if (!in) {
		rc = -errno;
		snprintf(err, len, "%s: %s", path, strerror(errno));
		return rc;
	}
	while (!rc && fgets(line, sizeof line, in)) {
		ln++;
		line[strcspn(line, "\r\n")] = 0;
		if (ln == 1) {
			if (strcmp(line, "t,file")) {
				snprintf(err, len, "%s:1: expected the header 't,file'", path);
				rc = -EINVAL;
			}
			continue;
		}
		if (!line[0])
			continue;
		char *comma = strchr(line, ','), *end;
		double t = comma ? strtod(line, &end) : NAN;
		if (!comma || end != comma || !isfinite(t)) {
			snprintf(err, len, "%s:%u: expected 't,file' with t in epoch seconds", path, ln);
			rc = -EINVAL;
		} else if (!comma[1] || strlen(comma + 1) >= sizeof f->file || strchr(comma + 1, '/')) {
			snprintf(err, len, "%s:%u: expected a file name (no directory) under 64 characters", path, ln);
			rc = -EINVAL;
		} else if (*n && t <= f[*n - 1].t) {
			snprintf(err, len, "%s:%u: time %.6f does not rise", path, ln, t);
			rc = -EINVAL;
		} else if (*n == max) {
			snprintf(err, len, "%s:%u: more than %zu frames", path, ln, max);
			rc = -ENOSPC;
		} else {
			f[*n].t = t;
			snprintf(f[*n].file, sizeof f[*n].file, "%s", comma + 1);
			(*n)++;
		}
	}
	if (!rc && ln == 0) {
		snprintf(err, len, "%s: empty", path);
		rc = -EINVAL;
	}
	fclose(in);
	return rc;
}
