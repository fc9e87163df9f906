/* SPDX-License-Identifier: Apache-2.0 */
/* The workshop report's entry point, and what report.json and report.html
 * both read off the job's result. The output wing presents: it writes
 * files atomically and recomputes nothing the job computed. */
#include "output/report.h"
#include "output/report_parts.h"

#include <math.h>
#include <stdio.h>
#include <time.h>

#include "util/units.h"

void ra_report_final_sigma(const struct ra_check_result *r, double sig[6])
{
	for (int k = 0; k < 6; k++)
		sig[k] = sqrt(r->cov6[k * 7]);
}

void ra_report_step_sigmas(const struct ra_fim *f1, const struct ra_fim *f2, double s1sig[6], double s2sig[6])
{
	for (int k = 0; k < 6; k++)
		s1sig[k] = f1->crlb_sigma[k], s2sig[k] = NAN;
	s2sig[RA_PZ] = f2->crlb_sigma[0], s2sig[RA_TY] = f2->crlb_sigma[1], s2sig[RA_TX] = f2->crlb_sigma[2];
}

double ra_report_step2_sigma(const struct ra_fim *f2, unsigned q)
{
	for (unsigned k = 0; k < f2->n_params; k++)
		if (f2->index[k] == q)
			return f2->crlb_sigma[k];
	return NAN;
}

/* Poorly observed: a step-1 CRLB σ of at least POOR_FRACTION of the limit
 * ra_ident_verdict uses (0.25 m, 5°: so 0.025 m, 0.5°), or, rank-deficient,
 * a share of the null space (as the verdict's message names them). A list
 * for the reader, not a verdict: the identifiability verdict is r->id1. */
#define POOR_FRACTION 0.1
#define LIMIT_M 0.25
#define LIMIT_DEG 5.0
bool ra_report_poorly_observed(const struct ra_fim *f, unsigned k, double *fraction)
{
	unsigned q = f->index[k];
	bool angle = q >= RA_TZ && q <= RA_TX;
	double s = f->crlb_sigma[k];
	*fraction = angle ? s / RA_DEG / LIMIT_DEG : s / LIMIT_M;
	if (f->rank < f->n_params)
		return f->null_weight[k] > 0.05;
	return !isfinite(s) || *fraction >= POOR_FRACTION;
}

void ra_report_times(int64_t t, char utc[32], char local[48])
{
	utc[0] = local[0] = 0;
	if (t <= 0)
		return;
	time_t tt = (time_t)t;
	struct tm tm;
	if (gmtime_r(&tt, &tm))
		strftime(utc, 32, "%Y-%m-%dT%H:%M:%SZ", &tm);
	if (localtime_r(&tt, &tm))
		strftime(local, 48, "%Y-%m-%d %H:%M:%S %z", &tm);
}

const char *ra_report_field(const char *s)
{
	return s && *s ? s : NULL;
}

/* report.json last: it is the run set's commit (output/run_set.h), so a
 * run killed between the two leaves no report.json beside its new HTML. */
int ra_report_write(const struct ra_check_result *r, const char *dir, char *err, size_t errlen)
{
	int rc = ra_report_write_html(r, dir, err, errlen);
	return rc ? rc : ra_report_write_json(r, dir, err, errlen);
}

bool ra_report_has_verdict(const struct ra_check_result *r)
{
	return !r->outcome || r->outcome->stopped == RA_CHECK_OK;
}
