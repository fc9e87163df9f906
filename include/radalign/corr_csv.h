/* SPDX-License-Identifier: Apache-2.0 */
/* The correspondence CSV that `radalign solve` and `radalign fim` read:
 * a header line naming the columns, then one correspondence per line.
 * Required: range_m, azimuth_deg, rcs_dbsm, x_m, y_m, z_m. Optional:
 * range_var_m2, azimuth_var_deg2, rcs_var_dbsm2, the position covariance
 * cov_xx_m2, cov_xy_m2, cov_xz_m2, cov_yy_m2, cov_yz_m2, cov_zz_m2 (all six
 * or none), sensor (lidar|camera).
 * Other columns are ignored; lines starting with '#' and blank lines too. */
#ifndef RADALIGN_CORR_CSV_H
#define RADALIGN_CORR_CSV_H

#include <stdbool.h>
#include <stddef.h>

#include "radalign/corr.h"

struct ra_corr_set {
	struct ra_corr *items;
	size_t n, cap;
	bool has_range_var, has_azimuth_var, has_rcs_var;
	bool has_x_cov;       /* the six cov_*_m2 columns (the position's covariance) */
};

/* Parse buf[0..len) (name is used in messages). On error returns a negative
 * errno and writes "NAME:LINE: field 'F': reason" into err; out is then
 * empty. The only allocation is out->items (free with ra_corr_set_free). */
int ra_corr_parse(const char *buf, size_t len, const char *name, struct ra_corr_set *out,
		  char *err, size_t errlen);
int ra_corr_read_file(const char *path, struct ra_corr_set *out, char *err, size_t errlen);
void ra_corr_set_free(struct ra_corr_set *s);

/* The header line (with its newline) of the CSV written below. */
#define RA_CORR_CSV_HEADER \
	"range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m,range_var_m2,azimuth_var_deg2,rcs_var_dbsm2," \
	"cov_xx_m2,cov_xy_m2,cov_xz_m2,cov_yy_m2,cov_yz_m2,cov_zz_m2,sensor\n"
/* Bytes a row takes at most. */
#define RA_CORR_CSV_ROW_MAX 320

/* Append n correspondences as rows to buf at *used (cap bytes in all;
 * RA_CORR_CSV_ROW_MAX per row is enough); -ENOSPC when they do not fit. */
int ra_corr_csv_rows(char *buf, size_t *used, size_t cap, const struct ra_corr *c, size_t n);

#endif
