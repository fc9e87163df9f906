/* SPDX-License-Identifier: Apache-2.0 */
/* report.html's bootstrap histograms over a robust range: one run degrees
 * away from the rest is counted at the edge ("1 run below …"), not drawn,
 * so the axis keeps the spread of the other runs; and report.json counts the
 * rejected runs. The header (escaped on the page, null where not known in
 * report.json), the MAN baseline for comparison only (no status, no σ), the
 * histograms of the verdict's quantities with 1-2-5 ticks. The report is
 * written from a hand-made check result. */
#include "harness.h"
#include "simcorr.h"

#include "output/report.h"
#include "output/run_set.h"
#include "util/rng.h"

#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define DEG (M_PI / 180.0)
#define RUNS 60

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	fseek(f, 0, SEEK_END);
	long n = ftell(f);
	fseek(f, 0, SEEK_SET);
	char *b = malloc((size_t)n + 1);
	if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
		free(b);
		b = NULL;
	}
	fclose(f);
	if (b)
		b[n] = 0;
	return b;
}

/* The first x tick label of the plot titled title (the lower end of its axis). */
static double first_tick(const char *html, const char *title, const char **svg_end, const char **svg)
{
	const char *p = strstr(html, title);
	*svg = p;
	*svg_end = p ? strstr(p, "</svg>") : NULL;
	if (!p)
		return NAN;
	const char *t = strstr(p, "text-anchor='middle' font-family='sans-serif'>");
	return t ? atof(strchr(t, '>') + 1) : NAN;
}

static bool exists(const char *dir, const char *name)
{
	char p[400];
	snprintf(p, sizeof p, "%s/%s", dir, name);
	return access(p, F_OK) == 0;
}

/* A run that stopped short: report.json has no verdict but the reason, the
 * message (escaped on the page), the next step and what was seen; the page
 * says NO RESULT where the verdict would be, and no verdict's word. */
static void short_run(struct ra_check_result *full, const char *dir)
{
	static struct ra_check_result r;
	r = *full;
	static struct ra_check_outcome o;
	o.stopped = RA_CHECK_TOO_FEW_POSES;
	snprintf(o.message, sizeof o.message, "only 3 target poses <x> were registered");
	ra_check_seen(NULL, NULL, &o.seen);
	o.seen.poses = 3, o.seen.revolutions = 812, o.seen.radar_cycles = 1500, o.seen.drive_revolutions = 0;
	o.seen.range_min_m = 2.5, o.seen.range_max_m = 4.25;
	r.outcome = &o;
	snprintf(r.header.run_id, sizeof r.header.run_id, "%s", "00112233445566778899aabbccddeeff");
	char err[256] = "", path[300];
	CHECK(ra_report_write(&r, dir, err, sizeof err) == 0, "short report written: %s", err);
	snprintf(path, sizeof path, "%s/report.json", dir);
	char *js = slurp(path);
	cJSON *root = js ? cJSON_Parse(js) : NULL, *seen = root ? cJSON_GetObjectItem(root, "seen") : NULL;
	CHECK(root && !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(root, "result")), "none") &&
	      !cJSON_GetObjectItem(root, "verdict") && !cJSON_GetObjectItem(root, "calibration") &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(root, "reason")), "too_few_poses") &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(root, "message")), o.message) &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(root, "next_step")), ra_check_fail_next(o.stopped)) &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(root, "run_id")), r.header.run_id),
	      "short report.json: result none, the reason, no verdict");
	CHECK(seen && cJSON_GetObjectItem(seen, "target_poses")->valuedouble == 3 &&
	      cJSON_GetObjectItem(seen, "radar_cycles")->valuedouble == 1500 &&
	      cJSON_GetObjectItem(seen, "range_max_m")->valuedouble == 4.25 &&
	      cJSON_IsNull(cJSON_GetObjectItem(seen, "drive_from")), "short report.json: seen");
	cJSON_Delete(root);
	free(js);
	snprintf(path, sizeof path, "%s/report.html", dir);
	char *h = slurp(path);
	const char *v = h ? strstr(h, "id='verdict'") : NULL, *end = v ? strstr(v, "</div>") : NULL;
	CHECK(v && end && strstr(v, "<p class='v'>NO RESULT</p>") < end &&
	      strstr(v, "only 3 target poses &lt;x&gt; were registered") < end && strstr(v, "id='next'") < end,
	      "short report.html: NO RESULT and the reason in the verdict's box");
	CHECK(h && !strstr(h, "PASS") && !strstr(h, "FAIL") && !strstr(h, "INCONCLUSIVE") && !strstr(h, "<svg") &&
	      strstr(h, "<meta name='radalign-run-id' content='00112233445566778899aabbccddeeff'>") &&
	      strstr(h, "<td>2.50&ndash;4.25 m</td>"), "short report.html: no verdict word, no figures; the run id, the ranges");
	free(h);
	/* each reason has its name and next step */
	for (int w = RA_CHECK_TOO_FEW_POSES; w <= RA_CHECK_CANCELED; w++)
		CHECK(strcmp(ra_check_fail_name(w), "stopped") && strlen(ra_check_fail_next(w)) > 20, "reason %d named", w);
}

/* ra_run_set_begin removes the set's three files (report.json too when it is
 * the only one) and leaves other files alone; run ids are 32 hex digits,
 * fresh each time. */
static void run_set(const char *dir)
{
	char err[256], p[400], a[RA_RUN_ID_LEN + 1], b[RA_RUN_ID_LEN + 1];
	snprintf(p, sizeof p, "%s/notes.txt", dir);
	FILE *f = fopen(p, "w");
	if (f)
		fclose(f);
	snprintf(p, sizeof p, "%s/correspondences.csv", dir);
	f = fopen(p, "w");
	if (f)
		fclose(f);
	CHECK(exists(dir, "report.json") && exists(dir, "report.html"), "a set to remove");
	CHECK(ra_run_set_begin(dir, err, sizeof err) == 0, "run set begun: %s", err);
	CHECK(!exists(dir, "report.json") && !exists(dir, "report.html") && !exists(dir, "correspondences.csv") &&
	      exists(dir, "notes.txt"), "the set removed, other files kept");
	CHECK(ra_run_set_begin(dir, err, sizeof err) == 0, "nothing to remove: %s", err);
	snprintf(p, sizeof p, "%s/report.json", dir);
	CHECK(mkdir(p, 0700) == 0 && ra_run_set_begin(dir, err, sizeof err) < 0 && strstr(err, "report.json"),
	      "a report.json that cannot be removed stops the run: %s", err);
	rmdir(p);
	CHECK(ra_run_id_new(a, err, sizeof err) == 0 && ra_run_id_new(b, err, sizeof err) == 0 &&
	      strlen(a) == RA_RUN_ID_LEN && strspn(a, "0123456789abcdef") == RA_RUN_ID_LEN && strcmp(a, b),
	      "run ids %s, %s", a, b);
}

/* A check's result on the correspondences c: both steps solved from the
 * truth, the 2D baseline step 1's, no MAN baseline. */
static void solved_result(struct ra_check_result *r, struct ra_corr *c, size_t n, const struct sim_opts *so)
{
	struct ra_calib_options o;
	ra_calib_options_default(&o);
	r->config = "test.json", r->can = "radar.log", r->lidar = "lidar.pcap";
	r->corr = c, r->n = n;
	CHECK(ra_step1_solve(c, n, NULL, &o, so->truth, &r->s1) == 0, "step 1");
	CHECK(ra_step2_solve(c, n, NULL, &o, &r->s1, &r->s2) == 0, "step 2");
	ra_final_calibration(&r->s1, &r->s2, r->calib);
	r->b2d = r->s1;
	r->man_rc = -1;
}

/* The RCS figure's step-2 polyline (the second curve) of dir/report.html,
 * copied into out; empty when absent. */
static void rcs_curve_of(const char *dir, char *out, size_t len, char *para, size_t plen)
{
	char path[300];
	out[0] = para[0] = 0;
	snprintf(path, sizeof path, "%s/report.html", dir);
	char *h = slurp(path);
	const char *f = h ? strstr(h, "RCS against elevation") : NULL;
	const char *p1 = f ? strstr(f, "<polyline") : NULL, *p2 = p1 ? strstr(p1 + 1, "<polyline") : NULL;
	const char *e = p2 ? strstr(p2, "/>") : NULL;
	if (e)
		snprintf(out, len, "%.*s", (int)(e - p2), p2);
	const char *c = h ? strstr(h, "RCS curve after step 2:") : NULL, *ce = c ? strstr(c, "</p>") : NULL;
	if (ce)
		snprintf(para, plen, "%.*s", (int)(ce - c), c);
	free(h);
}

/* report.html draws step 2's curve as fitted: with the quartic term c4 when
 * the data kept it (it drew c0 + c2·ψ² only), its step-2 points less the
 * azimuth term c_φ·φ² when that was kept, and names both terms. */
static void rcs_figure_terms(void)
{
	enum { N = 30 };
	static struct ra_corr c[N];
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	ra_rng_seed(&rng, 5);
	sim_generate(&so, &rng, c, N);
	static struct ra_check_result r;
	solved_result(&r, c, N, &so);
	char dir[] = "/tmp/radalign-test-rcsfig-XXXXXX", err[256] = "", plain[4096], kept[4096], unkept[4096];
	char pp[512], pk[512], pu[512], cmd[300];
	CHECK(mkdtemp(dir) != NULL, "temporary directory");
	CHECK(ra_report_write(&r, dir, err, sizeof err) == 0, "report written: %s", err);
	rcs_curve_of(dir, plain, sizeof plain, pp, sizeof pp);
	r.s2.curve[2] = -0.001, r.s2.curve[3] = 1.5; /* fitted values the data did not keep: not drawn */
	CHECK(ra_report_write(&r, dir, err, sizeof err) == 0, "report written: %s", err);
	rcs_curve_of(dir, unkept, sizeof unkept, pu, sizeof pu);
	r.rcs_psi4 = r.rcs_azimuth = true;
	CHECK(ra_report_write(&r, dir, err, sizeof err) == 0, "report written: %s", err);
	rcs_curve_of(dir, kept, sizeof kept, pk, sizeof pk);
	CHECK(plain[0] && !strcmp(plain, unkept), "terms not kept: the curve c0 + c2*psi^2 as before");
	CHECK(kept[0] && strcmp(kept, plain), "a kept c4: the step-2 curve drawn with it");
	CHECK(!strstr(pu, "&phi;") && strstr(pk, "&phi;&sup2;") && strstr(pk, "&#8308;"),
	      "the paragraph names c_phi and c4 when kept: '%s'", pk);
	snprintf(cmd, sizeof cmd, "%s/report.html", dir);
	char *h = slurp(cmd);
	CHECK(h && strstr(h, "after step 2, less c&phi;&middot;&phi;&sup2;"), "the step-2 points' legend says the azimuth term is taken off");
	free(h);
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	if (system(cmd))
		fprintf(stderr, "could not remove %s\n", dir);
}

int main(void)
{
	rcs_figure_terms();
	enum { N = 40 };
	static struct ra_corr c[N];
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.02;
	so.az_sigma_deg = 0.2;
	so.rcs_sigma = 0.5;
	ra_rng_seed(&rng, 3);
	sim_generate(&so, &rng, c, N);

	static struct ra_check_result r;
	solved_result(&r, c, N, &so);

	/* the runs: θy within ±0.3° of the estimate, one at −3° (a degenerate resample) */
	r.samples = calloc(RUNS * RA_BOOT_SAMPLE_LEN, sizeof(double));
	r.boot_rejected = calloc(RUNS, 1);
	double scratch[RUNS];
	CHECK(r.samples && r.boot_rejected, "memory");
	if (!r.samples || !r.boot_rejected)
		return t_finish();
	for (unsigned i = 0; i < RUNS; i++) {
		double *row = r.samples + i * RA_BOOT_SAMPLE_LEN;
		memcpy(row, r.s1.calib, sizeof(double) * RA_NCALIB);
		row[RA_NCALIB + RA_S2_PZ] = r.s2.calib[RA_PZ] + 0.001 * ra_rng_normal(&rng);
		row[RA_NCALIB + RA_S2_TY] = r.s2.calib[RA_TY] + 0.1 * DEG * ra_rng_normal(&rng);
		row[RA_NCALIB + RA_S2_TX] = r.s2.calib[RA_TX] + 0.1 * DEG * ra_rng_normal(&rng);
		row[RA_NCALIB + RA_S2_C0] = r.s2.curve[0];
		row[RA_NCALIB + RA_S2_C2] = r.s2.curve[1];
		for (unsigned k = 0; k < 6; k++)
			if (k != RA_PZ && k != RA_TY && k != RA_TX)
				row[k] += (k < 3 ? 0.001 : 0.05 * DEG) * ra_rng_normal(&rng);
	}
	double ty = r.s2.calib[RA_TY];
	r.samples[7 * RA_BOOT_SAMPLE_LEN + RA_NCALIB + RA_S2_TY] = ty - 3.0 * DEG;
	r.boot.runs = RUNS;
	r.boot.used = RUNS;
	r.boot.step2[RA_S2_TY].mean = ty; /* a two-step bootstrap */
	CHECK(ra_bootstrap_reject(r.samples, RA_BOOT_OUTLIER_K, r.boot_rejected, scratch, &r.boot) == 1 &&
	      r.boot_rejected[7], "the run at -3 deg rejected: %u", r.boot.rejected);
	memcpy(r.cov6, r.boot.cov6, sizeof r.cov6);

	/* the header as the CLI fills it; text with markup in it, escaped on the page */
	r.header = (struct ra_check_header){.vehicle = "WVWZZZ1JZXW000001", .radar_part = "SRR208 <21>",
					    .radar_serial = NULL, .operator_name = "A & B", .time_s = 1767225600};
	snprintf(r.header.config_sha256, sizeof r.header.config_sha256, "%064d", 7);
	/* the MAN baseline, run, and each run's pitch and roll as the job gives them */
	r.man_rc = 0;
	r.verdict.pitch_deg = 0.3, r.verdict.roll_deg = -0.1, r.verdict.pitch_sigma_deg = 0.1, r.verdict.roll_sigma_deg = 0.1;
	r.verdict_man = r.verdict;
	r.verdict_man.pitch_deg = -3.85, r.verdict_man.pitch_sigma_deg = 0, r.verdict_man.status = RA_VERDICT_FAIL;
	r.boot_pitch_roll = calloc(2 * RUNS, sizeof(double));
	CHECK(r.boot_pitch_roll != NULL, "memory");
	for (unsigned i = 0; r.boot_pitch_roll && i < RUNS; i++)
		r.boot_pitch_roll[2 * i] = (0.3 + 0.1 * ra_rng_normal(&rng)) * DEG,
		r.boot_pitch_roll[2 * i + 1] = (-0.1 + 0.1 * ra_rng_normal(&rng)) * DEG;

	char dir[] = "/tmp/radalign-test-report-XXXXXX", err[256] = "", path[300];
	CHECK(mkdtemp(dir) != NULL, "temporary directory");
	CHECK(ra_report_write(&r, dir, err, sizeof err) == 0, "report written: %s", err);
	snprintf(path, sizeof path, "%s/report.html", dir);
	char *html = slurp(path);
	CHECK(html != NULL, "report.html read");
	if (html) {
		const char *svg, *end;
		double lo = first_tick(html, "Bootstrap: theta_y after step 2", &end, &svg);
		/* the axis starts within the spread of the runs, not at the outlier */
		CHECK(isfinite(lo) && lo > ty / DEG - 1.0, "the step-2 histogram starts at %g deg (theta_y %.3f, outlier %.3f)",
		      lo, ty / DEG, ty / DEG - 3.0);
		const char *below = svg ? strstr(svg, "data-side='below' data-count='1'") : NULL;
		CHECK(below && below < end && strstr(below, "1 run below"), "the outlier counted at the lower edge");
		/* and the step-1 histogram, without an outlier, shows everything */
		const char *svg1, *end1;
		first_tick(html, "Bootstrap: theta_y after step 1", &end1, &svg1);
		const char *b1 = svg1 ? strstr(svg1, "class='beyond'") : NULL;
		CHECK(svg1 && (!b1 || b1 > end1), "nothing beyond the step-1 histogram's range");
		CHECK(strstr(html, "id='fim'") && strstr(html, "id='methods'"), "the FIM box and the methods table");
		/* the header, escaped, and a print style sheet for A4 */
		CHECK(strstr(html, "<b>Vehicle</b> <span class='val'>WVWZZZ1JZXW000001</span>") &&
		      strstr(html, "<span class='val'>SRR208 &lt;21&gt;</span>") && strstr(html, "<span class='val'>A &amp; B</span>") &&
		      strstr(html, "<b>Date (UTC)</b> <span class='val'>2026-01-01T00:00:00Z</span>") &&
		      strstr(html, "<b>Radar serial</b> <span class='val'>&ndash;</span>"), "the header in report.html");
		CHECK(strstr(html, "@media print{@page{size:A4") && strstr(html, "id='header'") < strstr(html, "id='verdict'"),
		      "a print style sheet, the header above the verdict");
		/* the MAN baseline: greyed, no σ, no verdict word in its row */
		const char *man = strstr(html, "data-method='man'"), *man_end = man ? strstr(man, "</tr>") : NULL;
		CHECK(man && man_end && strstr(man, "class='baseline'") < man_end && strstr(man, "no &sigma;") < man_end &&
		      (!strstr(man, "FAIL") || strstr(man, "FAIL") > man_end) && !strstr(man, "&plusmn;0.00") &&
		      strstr(man, "-3.85&deg;") < man_end, "the MAN row for comparison only");
		/* the verdict's quantities: pitch and roll, then p_z, theta_y and theta_x after each step */
		static const char *const figs[] = {"Bootstrap: radar pitch against the ground",
						   "Bootstrap: radar roll against the ground", "Bootstrap: p_z after step 1",
						   "Bootstrap: p_z after step 2", "Bootstrap: theta_x after step 1",
						   "Bootstrap: theta_x after step 2"};
		for (size_t k = 0; k < sizeof figs / sizeof figs[0]; k++)
			CHECK(strstr(html, figs[k]), "figure %s", figs[k]);
		/* the pitch histogram's x ticks at 0.1 degree steps (the runs spread 0.1 degrees) */
		const char *ps, *pe;
		double t0 = first_tick(html, "Bootstrap: radar pitch against the ground", &pe, &ps);
		CHECK(isfinite(t0) && fabs(t0 * 10 - round(t0 * 10)) < 1e-9, "the pitch axis starts at a 1-2-5 tick: %g", t0);
		free(html);
	}
	snprintf(path, sizeof path, "%s/report.json", dir);
	char *js = slurp(path);
	cJSON *root = js ? cJSON_Parse(js) : NULL;
	cJSON *hd = root ? cJSON_GetObjectItem(root, "header") : NULL;
	CHECK(root && cJSON_GetObjectItem(root, "schema_version")->valuedouble == 3 &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(root, "result")), "verdict") &&
	      cJSON_GetObjectItem(root, "verdict") && !cJSON_GetObjectItem(root, "reason"),
	      "schema_version 3, result verdict");
	CHECK(hd && !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(hd, "vehicle")), "WVWZZZ1JZXW000001") &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(hd, "operator")), "A & B") &&
	      cJSON_IsNull(cJSON_GetObjectItem(hd, "radar_serial")) &&
	      !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(hd, "time_utc")), "2026-01-01T00:00:00Z") &&
	      strlen(cJSON_GetStringValue(cJSON_GetObjectItem(hd, "config_sha256"))) == 64, "report.json's header");
	cJSON *bm = root ? cJSON_GetObjectItem(root, "baseline_man") : NULL;
	CHECK(bm && !cJSON_GetObjectItem(bm, "status") && !cJSON_GetObjectItem(bm, "pitch_sigma_deg") &&
	      fabs(cJSON_GetObjectItem(bm, "pitch_deg")->valuedouble + 3.85) < 1e-9 &&
	      !cJSON_GetObjectItem(root, "verdict_man_baseline"), "baseline_man: pitch and roll, no status, no sigma");
	cJSON *bt = root ? cJSON_GetObjectItem(root, "bootstrap") : NULL;
	cJSON *rr = bt ? cJSON_GetObjectItem(bt, "rejected_runs") : NULL;
	CHECK(bt && cJSON_GetObjectItem(bt, "rejected")->valuedouble == 1 && cJSON_GetArraySize(rr) == 1 &&
	      cJSON_GetArrayItem(rr, 0)->valuedouble == 7 && cJSON_GetObjectItem(bt, "used")->valuedouble == RUNS - 1,
	      "report.json: bootstrap rejected 1 (run 7), used %d", RUNS - 1);
	cJSON_Delete(root);
	free(js);
	short_run(&r, dir);
	run_set(dir);
	snprintf(path, sizeof path, "rm -rf %s", dir);
	if (system(path))
		fprintf(stderr, "could not remove %s\n", dir);
	free(r.samples);
	free(r.boot_rejected);
	free(r.boot_pitch_roll);
	return t_finish();
}
