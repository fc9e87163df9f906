/* SPDX-License-Identifier: Apache-2.0 */
/* report.html: one self-contained page (inline style, SVG plots from
 * svg.h), the verdict first. Every number on it is the job's result from
 * struct ra_check_result; what is computed here is presentation only (the
 * figures' per-correspondence errors and angles, a curve fitted to draw
 * over the step-1 elevations, the histograms' robust ranges in svg.c). */
#include "output/atomic_file.h"
#include "output/report.h"
#include "output/report_parts.h"
#include "output/svg.h"
#include "radalign/model.h"
#include "radalign/version.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "util/units.h"

#define out ra_svg_printf

static const char *verdict_colour(enum ra_verdict_status st)
{
	return st == RA_VERDICT_PASS ? "#1a7f37" : st == RA_VERDICT_FAIL ? "#cf222e" : "#9a6700";
}

/* a run that stopped short: no verdict's colour */
#define NO_RESULT_COLOUR "#57606a"

/* The page's head and style; colour marks the verdict's box. The run id in
 * a meta element: the run set's (output/run_set.h), for a reader to match
 * against report.json's. */
static void page_head(struct ra_svg_buf *b, const char *colour, const char *run_id)
{
	out(b, "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><meta name='radalign-run-id' content='%s'>"
	       "<title>radalign report</title>"
	       "<style>body{font-family:sans-serif;max-width:900px;margin:2em auto;padding:0 1em;color:#222}"
	       "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
	       "th{background:#f3f3f3}.v{font-size:2em;font-weight:bold;color:%s;margin:0.2em 0}"
	       ".box{border:1px solid #ccc;border-left:6px solid #888;padding:0.4em 1em;margin:1em 0}"
	       ".box p{margin:0.4em 0}.verdict{border-left-color:%s}"
	       ".fim-identifiable{border-left-color:#1a7f37}.fim-weak{border-left-color:#9a6700}"
	       ".fim-none{border-left-color:#cf222e}.fim b.t{font-size:1.15em}"
	       ".note{color:#555;font-size:small}#methods th{text-align:left}"
	       ".figs{display:flex;flex-wrap:wrap;gap:12px}.figs figure{margin:0;flex:1 1 360px;max-width:420px;min-width:0}"
	       "svg.plot{display:block;width:100%%;max-width:420px;height:auto}"
	       ".beyond{fill:#8a4b00}"
	       ".hdr{display:grid;grid-template-columns:repeat(auto-fit,minmax(250px,1fr));gap:2px 18px;"
	       "font-size:small;border-bottom:1px solid #ccc;padding-bottom:0.4em}.hdr b{color:#555;font-weight:normal}"
	       ".hdr .hash{word-break:break-all}td.man-note{text-align:left}tr.baseline th,tr.baseline td{color:#888;background:#fafafa}"
	       "@media print{@page{size:A4;margin:12mm}body{max-width:none;margin:0;padding:0;font-size:10pt}"
	       "body{-webkit-print-color-adjust:exact;print-color-adjust:exact}h1{font-size:16pt;margin:0 0 0.3em}"
	       ".box,table,figure{break-inside:avoid}h2{break-after:avoid}.v{font-size:20pt}}"
	       "</style></head><body>\n",
	    run_id, colour, colour);
	out(b, "<h1>Radar alignment check</h1>");
}

/* Text from the command line or the configuration, escaped for the page. */
static void html_text(struct ra_svg_buf *b, const char *t)
{
	for (const char *q = t; *q; q++)
		out(b, "%s", *q == '<' ? "&lt;" : *q == '>' ? "&gt;" : *q == '&' ? "&amp;" : *q == '\'' ? "&#39;"
							  : (char[2]){*q, 0});
}

static void header_item(struct ra_svg_buf *b, const char *id, const char *name, const char *value, const char *cls)
{
	out(b, "<div id='hdr-%s'%s><b>%s</b> <span class='val'>", id, cls, name);
	if (ra_report_field(value))
		html_text(b, value);
	else
		out(b, "&ndash;");
	out(b, "</span></div>");
}

/* The header a workshop files the report by: when, which vehicle and radar,
 * who, with which software and configuration (its SHA-256). */
static void header_block(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_check_header *h = &r->header;
	char utc[32], local[48];
	ra_report_times(h->time_s, utc, local);
	out(b, "<div class='hdr' id='header'>");
	header_item(b, "time-utc", "Date (UTC)", utc, "");
	header_item(b, "time-local", "Date (local)", local, "");
	header_item(b, "vehicle", "Vehicle", h->vehicle, "");
	header_item(b, "operator", "Operator", h->operator_name, "");
	header_item(b, "radar-part", "Radar part", h->radar_part, "");
	header_item(b, "radar-serial", "Radar serial", h->radar_serial, "");
	header_item(b, "software", "Software", "radalign " RA_VERSION, "");
	header_item(b, "config", "Configuration", r->config, "");
	header_item(b, "config-sha256", "SHA-256", h->config_sha256, " class='hash'");
	header_item(b, "run-id", "Run", h->run_id, " class='hash'");
	out(b, "</div>\n");
}

/* One row of the verdict's table: pitch and roll with σ, and the verdict. */
static void method_row(struct ra_svg_buf *b, const char *id, const char *name, const struct ra_verdict *v)
{
	out(b, "<tr data-method='%s'><th>%s</th><td>%+.2f&deg; &plusmn; %.2f&deg;</td><td>%+.2f&deg; &plusmn; "
	       "%.2f&deg;</td><td style='color:%s;font-weight:bold'>%s</td></tr>",
	    id, name, v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg,
	    verdict_colour(v->status), ra_verdict_name(v->status));
}

/* The MAN baseline's row: greyed, for comparison, not a verdict. It has no
 * σ of its own (its calibration's uncertainty is not estimated), so none is
 * shown; what it is worth is how far it lands from this check's result. */
static void baseline_row(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_verdict *m = &r->verdict_man, *v = &r->verdict;
	out(b, "<tr data-method='man' class='baseline'><th>MAN baseline (comparison)</th><td>%+.2f&deg;</td>"
	       "<td>%+.2f&deg;</td><td class='man-note'>not a verdict; no &sigma;: the MAN baseline has none; "
	       "%+.2f&deg; pitch, %+.2f&deg; roll from this check</td></tr>",
	    m->pitch_deg, m->roll_deg, m->pitch_deg - v->pitch_deg, m->roll_deg - v->roll_deg);
}

/* The verdict, with the MAN baseline's result beside it for comparison. */
static void verdict_box(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_verdict *v = &r->verdict;
	out(b, "<div class='box verdict' id='verdict'><p class='v'>%s</p>", ra_verdict_name(v->status));
	out(b, "<p>Pitch <b>%+.2f&deg; &plusmn; %.2f&deg;</b>, roll <b>%+.2f&deg; &plusmn; %.2f&deg;</b> against a tolerance "
	       "of &plusmn;%.1f&deg; (decided at %.0f&sigma;). %s</p><p id='correction'>Correction: %s.</p>",
	    v->pitch_deg, v->pitch_sigma_deg, v->roll_deg, v->roll_sigma_deg, v->tolerance_deg, v->k_sigma, v->advice,
	    v->correction);
	out(b, "<table id='methods'><tr><th>method</th><th>pitch</th><th>roll</th><th>verdict</th></tr>");
	method_row(b, "rcs", "RCS method (this check)", v);
	if (r->man_rc == 0)
		baseline_row(b, r);
	else
		out(b, "<tr data-method='man' class='baseline'><th>MAN baseline (comparison)</th><td colspan='3'>not run: "
		       "fewer than 3 correspondences at the RCS maximum</td></tr>");
	out(b, "</table><p class='note'>MAN baseline: the paper's 2D comparison, only the correspondences near the RCS "
	       "maximum, put at zero elevation, six parameters point to point. Shown for comparison only: the verdict is "
	       "the RCS method's.</p></div>\n");
}

/* A parameter of a FIM in HTML ("&theta;y") and its unit scale. */
static const char *fim_param_html(const struct ra_fim *f, unsigned k, double *scale, const char **unit)
{
	static const char *const html[RA_NCALIB] = {"p_x", "p_y", "p_z", "&theta;z", "&theta;y", "&theta;x", "&Delta;r"};
	unsigned q = f->index[k];
	bool angle = q >= RA_TZ && q <= RA_TX;
	*scale = angle ? 1 / RA_DEG : 1;
	*unit = angle ? "&deg;" : q == RA_FULL_C0 ? " dBm&sup2;" : q >= RA_FULL_C2 ? " dBm&sup2;/deg&sup2;" : " m";
	return q < RA_NCALIB ? html[q] : q == RA_FULL_C0 ? "c0" : q == RA_FULL_C2 ? "c2" : "c&phi;";
}

/* The identifiability verdict, near the top: rank, condition and the
 * parameters the data observe poorly, with their CRLB σ before and after
 * step 2. */
static void ident_box(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_fim *f = &r->f1;
	const char *cls = r->id1 == RA_IDENT_OK ? "identifiable" : r->id1 == RA_IDENT_WEAK ? "weak" : "none";
	out(b, "<div class='box fim fim-%s' id='fim'><p><b class='t'>Identifiability: %s</b> &mdash; step-1 FIM rank "
	       "<span class='rank'>%u</span> of %u, condition number <span class='cond'>%.3g</span>",
	    cls, ra_ident_name(r->id1), f->rank, f->n_params, f->condition);
	if (r->f2.n_params)
		out(b, "; step 2 (RCS): rank %u of %u, condition number %.3g", r->f2.rank, r->f2.n_params, r->f2.condition);
	out(b, ".</p><p>Poorly observed by step 1 (%s):",
	    f->rank < f->n_params ? "in the FIM's null space" : "CRLB &sigma; of at least 0.025 m or 0.5&deg;");
	unsigned listed = 0;
	for (unsigned k = 0; k < f->n_params; k++) {
		double frac, sc;
		if (!ra_report_poorly_observed(f, k, &frac))
			continue;
		const char *unit, *name = fim_param_html(f, k, &sc, &unit);
		double s2 = ra_report_step2_sigma(&r->f2, f->index[k]);
		out(b, "%s <span class='poor'>%s</span> (&sigma; %.3g%s", listed ? "," : "", name, f->crlb_sigma[k] * sc, unit);
		if (isfinite(s2))
			out(b, ", %.3g%s after step 2", s2 * sc, unit);
		out(b, ")");
		listed++;
	}
	if (!listed)
		out(b, " none");
	out(b, ".</p><p>%s</p></div>\n", r->ident_msg);
}

static const char *const param_names[6] = {"p_x [m]", "p_y [m]", "p_z [m]", "&theta;z [&deg;]", "&theta;y [&deg;]",
					   "&theta;x [&deg;]"};

/* The LiDAR's calibration: both steps with their CRLB σ, the final with its σ. */
static void calibration_table(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	double s1sig[6], s2sig[6], sig[6];
	ra_report_step_sigmas(&r->f1, &r->f2, s1sig, s2sig);
	ra_report_final_sigma(r, sig);
	out(b, "<h2>Calibration (LiDAR in the radar frame)</h2><table id='calibration'><tr><th></th><th>step 1</th>"
	       "<th>&sigma; (CRLB)</th><th>step 2</th><th>&sigma; (CRLB)</th><th>final</th><th>&sigma; (%s)</th></tr>",
	    r->boot.used ? "bootstrap" : "CRLB");
	for (int k = 0; k < 6; k++) {
		double sc = k >= 3 ? 1 / RA_DEG : 1;
		bool weak = k == RA_PZ || k == RA_TY || k == RA_TX;
		out(b, "<tr><th>%s</th><td>%.4f</td><td>%.4f</td>", param_names[k], r->s1.calib[k] * sc, s1sig[k] * sc);
		if (weak)
			out(b, "<td>%.4f</td><td>%.4f</td>", r->s2.calib[k] * sc, s2sig[k] * sc);
		else
			out(b, "<td>&ndash;</td><td>&ndash;</td>");
		out(b, "<td>%.4f</td><td>%.4f</td></tr>", r->calib[k] * sc, sig[k] * sc);
	}
	out(b, "</table><p>RCS curve after step 2: %.2f dBm&sup2; %+.4f dBm&sup2;/deg&sup2; &middot; &psi;&sup2;",
	    r->s2.curve[0], r->s2.curve[1]);
	if (r->rcs_azimuth) /* the azimuth and quartic terms only when the data kept them */
		out(b, " %+.5f dBm&sup2;/deg&sup2; &middot; &phi;&sup2;", r->s2.curve[2]);
	if (r->rcs_psi4)
		out(b, " %+.3f dB &middot; (&psi;/10&deg;)&#8308;", r->s2.curve[3]);
	out(b, ". %zu correspondences.</p>", r->n);
}

/* The bootstrap's runs and the ground's revolutions, as the job counted them. */
static void runs_paragraphs(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	if (r->boot.runs)
		out(b, "<p id='bootstrap'>Bootstrap: %u runs, %u used for the &sigma;; %u did not converge, %u rejected as "
		       "outliers (a run with any of its six final parameters more than %.0f robust &sigma; from the median of "
		       "the runs; robust &sigma; = 1.4826 &times; the median absolute deviation). With the rejected runs kept "
		       "the verdict's &sigma; would be pitch %.2f&deg;, roll %.2f&deg;.</p>",
		    r->boot.runs, r->boot.used, r->boot.failed, r->boot.rejected, RA_BOOT_OUTLIER_K,
		    r->mis_all.pitch_sigma / RA_DEG, r->mis_all.roll_sigma / RA_DEG);
	out(b, "<p>Ground: %u of %u drive revolutions used (%u outliers, %u with too little ground), spread %.2f&deg;.</p>",
	    r->ground.used, r->ground.total, r->ground.outliers, r->ground.low_share, r->ground.spread_deg);
}

/* The camera's short section. */
static void camera_html(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_camera_result *c = &r->cam;
	const struct ra_core *k = r->core;
	out(b, "<h2>Camera (in the radar frame)</h2>");
	if (k && k->camera)
		out(b, "<p>%lu frames, the target found in %lu; %llu rest groups, %zu accepted as camera poses; radar "
		       "cycles paired up to %.3f s from a frame.</p>", k->cam_stats.frames, k->cam_stats.found,
		    (unsigned long long)k->cam_reg.stats.groups, c->n, k->cam_reg.stats.max_offset_s);
	if (c->rc) {
		out(b, "<p>Not calibrated: ");
		html_text(b, c->message); /* the message is ours, but keep the page well formed */
		out(b, "</p>");
		return;
	}
	out(b, "<table><tr><th></th><th>final</th><th>&sigma; (CRLB)</th></tr>");
	for (int i = 0; i < 6; i++) {
		double sc = i >= 3 ? 1 / RA_DEG : 1;
		out(b, "<tr><th>%s</th><td>%.4f</td><td>%.4f</td></tr>", param_names[i], c->calib[i] * sc, c->sigma[i] * sc);
	}
	out(b, "</table><p>p_x, p_y, &theta;z from step 1, p_z, &theta;y, &theta;x from step 2. Identifiability: %s. "
	       "The verdict above uses the LiDAR only.</p>", c->ident_msg);
}

/* What the figures draw per correspondence: the reprojection errors of
 * the two steps and the 2D baseline, the elevations after each step, the
 * azimuth, the RCS. Presentation: each calibration is the job's; this only
 * maps the correspondences through them. One allocation (e1), n each. */
struct fig_data {
	size_t n;
	double *e1, *e2, *e3, *el1, *el2, *rcs, *az, *elr;
	double *rcs2; /* the RCS less step 2's azimuth term c_φ·φ² (the RCS when it was not fitted) */
};

static int fig_data_fill(struct fig_data *d, const struct ra_check_result *r)
{
	size_t n = r->n;
	d->n = n;
	d->e1 = calloc(n * 9 + 1, sizeof(double));
	if (!d->e1)
		return -ENOMEM;
	d->e2 = d->e1 + n, d->e3 = d->e2 + n, d->el1 = d->e3 + n, d->el2 = d->el1 + n, d->rcs = d->el2 + n,
	d->az = d->rcs + n, d->elr = d->az + n, d->rcs2 = d->elr + n;
	double cphi = r->rcs_azimuth ? r->s2.curve[2] : 0.0;
	struct ra_rot r1, r2, r3;
	ra_rot_build(r->s1.calib[RA_TZ], r->s1.calib[RA_TY], r->s1.calib[RA_TX], &r1);
	ra_rot_build(r->calib[RA_TZ], r->calib[RA_TY], r->calib[RA_TX], &r2);
	ra_rot_build(r->b2d.calib[RA_TZ], r->b2d.calib[RA_TY], r->b2d.calib[RA_TX], &r3);
	for (size_t i = 0; i < n; i++) {
		double xr[3];
		d->e1[i] = ra_reprojection_error(&r1, r->s1.calib, &r->corr[i]);
		d->e2[i] = ra_reprojection_error(&r2, r->calib, &r->corr[i]);
		d->e3[i] = ra_reprojection_error(&r3, r->b2d.calib, &r->corr[i]);
		ra_transform_point_rot(&r1, r->s1.calib, r->corr[i].x, xr);
		d->el1[i] = ra_elevation_deg(xr);
		ra_transform_point_rot(&r2, r->calib, r->corr[i].x, xr);
		d->el2[i] = ra_elevation_deg(xr);
		d->elr[i] = d->el2[i];
		d->az[i] = atan2(xr[1], xr[0]) / RA_DEG;
		d->rcs[i] = r->corr[i].rcs_dbsm;
		double phi = r->corr[i].azimuth_rad / RA_DEG; /* the reported azimuth, as step 2's term takes it */
		d->rcs2[i] = d->rcs[i] - cphi * phi * phi;
	}
	return 0;
}

/* Least squares y = c0 + c2·x² (the RCS curve's form) over finite pairs:
 * the curve drawn over the step-1 elevations, which the job never fits
 * (its step 2 fits its own, r->s2.curve). Presentation only. */
static void fit_curve(const double *x, const double *y, size_t n, double *c0, double *c2)
{
	double s1 = 0, su = 0, suu = 0, sy_ = 0, suy = 0;
	for (size_t i = 0; i < n; i++) {
		if (!isfinite(x[i]) || !isfinite(y[i]))
			continue;
		double u = x[i] * x[i];
		s1 += 1, su += u, suu += u * u, sy_ += y[i], suy += u * y[i];
	}
	double det = s1 * suu - su * su;
	if (s1 < 2 || fabs(det) < 1e-12) {
		*c0 = s1 ? sy_ / s1 : 0, *c2 = 0;
		return;
	}
	*c2 = (s1 * suy - su * sy_) / det;
	*c0 = (sy_ - *c2 * su) / s1;
}

/* One bootstrap histogram of the runs' values v (m of them), in its unit. */
static void boot_hist(struct ra_svg_buf *b, const char *title, const char *xlabel, const char *label,
		      const char *colour, const double *v, size_t m, const char *unit)
{
	struct ra_svg_series s[1] = {{v, NULL, m, colour, label}};
	ra_svg_histogram(b, &(struct ra_svg_hist){title, xlabel, 30, true, "run", unit}, s, 1);
}

/* The verdict's quantities per bootstrap run, as the job computed them:
 * the radar's pitch and roll against the ground. */
static void verdict_figures(struct ra_svg_buf *b, const struct ra_check_result *r, double *tmp)
{
	size_t m = r->boot.runs;
	if (!r->boot_pitch_roll)
		return;
	for (size_t i = 0; i < m; i++)
		tmp[i] = r->boot_pitch_roll[2 * i] / RA_DEG, tmp[m + i] = r->boot_pitch_roll[2 * i + 1] / RA_DEG;
	boot_hist(b, "Bootstrap: radar pitch against the ground", "pitch [deg]", "pitch", "#6a3d9a", tmp, m, "&#176;");
	boot_hist(b, "Bootstrap: radar roll against the ground", "roll [deg]", "roll", "#b15928", tmp + m, m, "&#176;");
}

/* p_z, θy and θx after each step (the paper's Fig. 11): the parameters
 * step 2 refines, one histogram per step so each keeps its own spread. */
static void fig11_figures(struct ra_svg_buf *b, const struct ra_check_result *r, double *tmp)
{
	static const struct {
		unsigned s1, s2;
		const char *name, *xlabel, *unit;
		double scale;
	} q[3] = {{RA_PZ, RA_S2_PZ, "p_z", "p_z [m]", " m", 1}, {RA_TY, RA_S2_TY, "theta_y", "theta_y [deg]", "&#176;", 1 / RA_DEG},
		  {RA_TX, RA_S2_TX, "theta_x", "theta_x [deg]", "&#176;", 1 / RA_DEG}};
	size_t m = r->boot.runs;
	for (int k = 0; k < 3; k++) {
		char t1[64], t2[64], l1[32], l2[32];
		for (size_t i = 0; i < m; i++) {
			tmp[i] = r->samples[i * RA_BOOT_SAMPLE_LEN + q[k].s1] * q[k].scale;
			tmp[m + i] = r->samples[i * RA_BOOT_SAMPLE_LEN + RA_NCALIB + q[k].s2] * q[k].scale;
		}
		snprintf(t1, sizeof t1, "Bootstrap: %s after step 1", q[k].name);
		snprintf(t2, sizeof t2, "Bootstrap: %s after step 2", q[k].name);
		snprintf(l1, sizeof l1, "%s, step 1", q[k].name);
		snprintf(l2, sizeof l2, "%s, step 2", q[k].name);
		boot_hist(b, t1, q[k].xlabel, l1, "#1f77b4", tmp, m, q[k].unit);
		boot_hist(b, t2, q[k].xlabel, l2, "#d62728", tmp + m, m, q[k].unit);
	}
}

static void bootstrap_figures(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	double *tmp = calloc(2 * (size_t)r->boot.runs, sizeof(double));
	if (!tmp)
		return;
	verdict_figures(b, r, tmp);
	fig11_figures(b, r, tmp);
	free(tmp);
}

/* At most this many revolutions per series in the drive's figure: a long
 * drive is thinned evenly (presentation only; the job used every one). */
#define DRIVE_MAX_POINTS 1500

/* The drive: each revolution's ground normal as the radar's pitch and roll
 * (the job's, through the final calibration) over time, the window the
 * ground was averaged over dashed: the drive the job found in the data (from
 * its first moving revolution to its last), or the one --drive-from gave.
 * Times from the first revolution. */
static void drive_figure(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_core *k = r->core;
	if (!r->drive_pitch_roll || !k || r->n_drive != k->n_ground || !r->n_drive)
		return;
	size_t n = r->n_drive, step = (n + DRIVE_MAX_POINTS - 1) / DRIVE_MAX_POINTS, m = 0;
	double *t = malloc(sizeof(double) * 3 * ((n + step - 1) / step)), t0 = k->ground[0].t;
	if (!t)
		return;
	size_t cap = (n + step - 1) / step;
	double *p = t + cap, *ro = p + cap, lo = INFINITY, hi = -INFINITY;
	for (size_t i = 0; i < n; i += step, m++) {
		t[m] = k->ground[i].t - t0;
		p[m] = r->drive_pitch_roll[2 * i] / RA_DEG, ro[m] = r->drive_pitch_roll[2 * i + 1] / RA_DEG;
		if (isfinite(p[m]) && isfinite(ro[m]))
			lo = fmin(lo, fmin(p[m], ro[m])), hi = fmax(hi, fmax(p[m], ro[m]));
	}
	/* the box's top a third of the span above the data: room for the legend */
	double box[4] = {r->drive_from - t0, r->drive_to - t0, lo, hi + fmax(hi - lo, 0.1) / 3};
	bool window = isfinite(box[0]) && isfinite(box[1]) && isfinite(lo);
	struct ra_svg_series s[2] = {{t, p, m, "#6a3d9a", "pitch"}, {t, ro, m, "#b15928", "roll"}};
	ra_svg_scatter(b, &(struct ra_svg_scatter){.title = "Drive: the ground normal as pitch and roll",
						   .xlabel = r->drive.from_data
								     ? "time from the first revolution [s]; dashed: the drive found"
								     : "time from the first revolution [s]; dashed: the window given",
						   .ylabel = "angle [deg]", .box = window ? box : NULL},
		       s, 2);
	free(t);
}

static void figures(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	struct fig_data d;
	if (fig_data_fill(&d, r))
		return;
	size_t n = d.n;
	out(b, "<h2>Figures</h2><div class='figs'>");
	struct ra_svg_series h[3] = {{d.e1, NULL, n, "#1f77b4", "step 1"}, {d.e2, NULL, n, "#d62728", "step 2"},
				     {d.e3, NULL, n, "#2ca02c", "2D baseline"}};
	ra_svg_histogram(b, &(struct ra_svg_hist){"Reprojection error", "error [m]", 20, true, "correspondence", " m"}, h,
			 3);
	/* step 2's points and curve as its model has them: less the azimuth
	 * term and with the quartic term when the data kept them */
	struct ra_svg_series sc[2] = {
		{d.el1, d.rcs, n, "#1f77b4", "after step 1"},
		{d.el2, d.rcs2, n, "#d62728", r->rcs_azimuth ? "after step 2, less c&phi;&middot;&phi;&sup2;" : "after step 2"}};
	/* after step 1: the curve fitted to the step-1 elevations; after step 2: the one step 2 estimated */
	double c4 = r->rcs_psi4 ? r->s2.curve[3] / pow(RA_C4_REF_DEG, 4) : 0.0;
	double curves[6] = {0, 0, 0, r->s2.curve[0], r->s2.curve[1], c4};
	fit_curve(d.el1, d.rcs, n, &curves[0], &curves[1]);
	ra_svg_scatter(b, &(struct ra_svg_scatter){.title = "RCS against elevation", .xlabel = "elevation [deg]",
						   .ylabel = "RCS [dBm&#178;]", .curves = curves, .ncurves = 2},
		       sc, 2);
	struct ra_svg_series fov[1] = {{d.az, d.elr, n, "#555555", "by RCS; dashed: nominal FoV"}};
	double azmax = r->core ? r->core->cfg.reg.azimuth_max_rad / RA_DEG : 45;
	double box[4] = {-azmax, azmax, -6, 6};
	ra_svg_scatter(b, &(struct ra_svg_scatter){.title = "Target positions in the radar's view",
						   .xlabel = "azimuth [deg]", .ylabel = "elevation [deg]",
						   .color_by = d.rcs, .color_unit = "dBm&#178;", .box = box},
		       fov, 1);
	if (r->samples && r->boot.runs)
		bootstrap_figures(b, r);
	drive_figure(b, r);
	out(b, "</div>");
	free(d.e1);
}

/* The warning when the registration adopted another start (reg_starts.h):
 * the technician must correct calibration.initial. */
static void reg_start_box(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	const struct ra_reg_start *s = r->reg_start;
	if (!s || !s->won)
		return;
	out(b, "<div class='box' id='registration-start' style='border-left-color:#9a6700'><p><b>Warning:</b> ");
	html_text(b, s->note);
	out(b, ".</p><p class='note'>calibration.initial registered %zu target poses; the session was registered again "
	       "from its theta_z turned by each 45&deg; (%u starts), and the estimator ran from the one with the most "
	       "poses. Correct the configuration: the next check should not need this.</p></div>\n",
	    s->poses[0], s->tried);
}

/* A run that stopped short, where the verdict would be: why, and what to
 * do next. */
static void stopped_box(struct ra_svg_buf *b, const struct ra_check_outcome *o)
{
	out(b, "<div class='box verdict' id='verdict' data-reason='%s'><p class='v'>NO RESULT</p>"
	       "<p id='reason'>The check stopped short of a verdict: ", ra_check_fail_name(o->stopped));
	html_text(b, o->message);
	out(b, "</p><p id='next'><b>What to do next:</b> ");
	html_text(b, ra_check_fail_next(o->stopped));
	out(b, "</p><p class='note'>No pitch or roll was measured, and there is no verdict.</p>"
	       "</div>\n");
}

/* What the run saw (every run's report.json has it as `seen`; the page
 * shows it when there is no verdict to show). */
static void seen_table(struct ra_svg_buf *b, const struct ra_check_seen *s)
{
	out(b, "<h2>What the run saw</h2><table id='seen'>");
	out(b, "<tr><th>target poses registered</th><td>%zu</td></tr>", s->poses);
	out(b, "<tr><th>LiDAR revolutions</th><td>%lu (the target found in %lu)</td></tr>", s->revolutions,
	    s->targets_found);
	out(b, "<tr><th>radar cycles</th><td>%lu</td></tr>", s->radar_cycles);
	out(b, "<tr><th>drive revolutions</th><td>%zu</td></tr>", s->drive_revolutions);
	if (s->poses)
		out(b, "<tr><th>the poses' ranges</th><td>%.2f&ndash;%.2f m</td></tr>"
		       "<tr><th>the poses' azimuths</th><td>%+.1f&deg; to %+.1f&deg;</td></tr>",
		    s->range_min_m, s->range_max_m, s->azimuth_min_deg, s->azimuth_max_deg);
	out(b, "</table>\n");
}

/* The page with the verdict: the verdict, identifiability, calibration,
 * the runs, the camera, the figures. */
static void verdict_page(struct ra_svg_buf *b, const struct ra_check_result *r)
{
	verdict_box(b, r);
	ra_report_yaw_html(b, &r->yaw);
	ident_box(b, r);
	calibration_table(b, r);
	runs_paragraphs(b, r);
	if (r->cam.present)
		camera_html(b, r);
	figures(b, r);
}

int ra_report_write_html(const struct ra_check_result *r, const char *dir, char *err, size_t errlen)
{
	struct ra_svg_buf b = {0};
	bool verdict = ra_report_has_verdict(r);
	page_head(&b, verdict ? verdict_colour(r->verdict.status) : NO_RESULT_COLOUR, r->header.run_id);
	header_block(&b, r);
	ra_report_inputs_html(&b, r->core);
	reg_start_box(&b, r);
	if (verdict) {
		verdict_page(&b, r);
	} else {
		stopped_box(&b, r->outcome);
		seen_table(&b, &r->outcome->seen);
	}
	out(&b, "<p style='color:#666;font-size:small'>radalign %s &middot; %s &middot; %s</p></body></html>\n",
	    RA_VERSION, r->can, r->lidar);
	if (b.oom) {
		free(b.p);
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	int rc = ra_write_atomic(dir, "report.html", b.p, b.n, err, errlen);
	free(b.p);
	return rc;
}
