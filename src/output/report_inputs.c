/* SPDX-License-Identifier: Apache-2.0 */
/* The inputs section of report.json (and registration.json) and the
 * warnings report.html shows for degraded input: what the readers saw of
 * the recordings, as the core and the sources counted it. Nothing is
 * decided here: the limits and the diagnosis are src/core/diagnose.c's. */
#include "output/report.h"
#include "output/svg.h"
#include "radalign/candump.h"
#include "radalign/core.h"
#include "radalign/inputs.h"

#include <arpa/inet.h>
#include <cjson/cJSON.h>
#include <netinet/in.h>
#include <stdio.h>

static void num(cJSON *o, const char *k, double v)
{
	cJSON_AddNumberToObject(o, k, v);
}

static void span_json(cJSON *o, const struct ra_time_span *s, double gap_s)
{
	num(o, "first_s", s->first);
	num(o, "last_s", s->last);
	num(o, "duration_s", s->last - s->first);
	num(o, "gap_threshold_s", gap_s);
	num(o, "gaps", (double)s->gaps);
	num(o, "gap_max_s", s->gap_max);
	num(o, "gap_max_from_s", s->gap_at);
}

/* The frames the layout did not decode, by identifier, most first. */
static cJSON *ids_json(const struct ra_tally *t)
{
	cJSON *a = cJSON_CreateArray();
	unsigned order[RA_TALLY_SLOTS];
	size_t k = ra_tally_top(t, order, RA_TALLY_SLOTS);
	for (size_t i = 0; i < k; i++) {
		cJSON *e = cJSON_CreateObject();
		char id[16];
		uint32_t v = t->key[order[i]];
		snprintf(id, sizeof id, "0x%0*X", v & RA_CAN_EFF ? 8 : 3, (unsigned)(v & RA_CAN_ID_MASK));
		cJSON_AddStringToObject(e, "id", id);
		cJSON_AddBoolToObject(e, "extended", (v & RA_CAN_EFF) != 0);
		num(e, "frames", (double)t->n[order[i]]);
		cJSON_AddItemToArray(a, e);
	}
	return a;
}

static cJSON *radar_json(const struct ra_core *c)
{
	const struct ra_inputs *in = &c->inputs;
	const struct ra_core_stats *st = &c->stats;
	const struct ra_radar_stats *rs = &c->radar.stats;
	cJSON *o = cJSON_CreateObject();
	if (in->have_can)
		cJSON_AddStringToObject(o, "file", in->can_path);
	cJSON_AddStringToObject(o, "layout", c->radar.codec.lay.name);
	num(o, "sensor_id", c->cfg.radar_sensor_id);
	num(o, "frames_read", (double)st->can_frames);
	num(o, "frames_used", (double)(rs->headers + rs->detections + rs->aux + rs->other));
	num(o, "frames_skipped", (double)st->can_refused);
	cJSON *why = cJSON_AddObjectToObject(o, "frames_skipped_by_reason");
	for (int k = 0; k < RA_NREJECT; k++)
		if (rs->rejected[k])
			num(why, ra_radar_reject_name(k), (double)rs->rejected[k]);
	num(o, "can_fd_frames", (double)st->can_fd);
	num(o, "extended_id_frames", (double)st->can_eff);
	cJSON_AddItemToObject(o, "ids_not_decoded", ids_json(&st->can_ids));
	num(o, "ids_not_decoded_other_frames", (double)st->can_ids.other);
	num(o, "cycles", (double)st->radar_cycles);
	num(o, "lines_skipped", (double)in->can.bad_lines);
	cJSON *lr = cJSON_AddObjectToObject(o, "lines_skipped_by_reason");
	for (int k = 0; k < RA_CANDUMP_NERROR && in->have_can; k++)
		if (in->can.bad_by_reason[k])
			num(lr, ra_candump_error_name(k), (double)in->can.bad_by_reason[k]);
	cJSON *first = cJSON_AddArrayToObject(o, "lines_skipped_first");
	for (uint64_t i = 0; i < in->can.bad_lines && i < RA_CAN_BAD_FIRST; i++) {
		cJSON *e = cJSON_CreateObject();
		num(e, "line", (double)in->can.bad_first[i].line);
		cJSON_AddStringToObject(e, "reason", ra_candump_error_name(in->can.bad_first[i].why));
		cJSON_AddItemToArray(first, e);
	}
	num(o, "kernel_drops", (double)in->can.kernel_drops);
	span_json(o, &st->can_span, RA_INPUT_GAP_RADAR_S);
	return o;
}

/* The IPv4 sources whose datagrams daemon.lidar_source left out, most first. */
static cJSON *sources_json(const struct ra_tally *t)
{
	cJSON *a = cJSON_CreateArray();
	unsigned order[RA_TALLY_SLOTS];
	size_t k = ra_tally_top(t, order, RA_TALLY_SLOTS);
	for (size_t i = 0; i < k; i++) {
		char b[INET_ADDRSTRLEN];
		struct in_addr ad = {.s_addr = htonl(t->key[order[i]])};
		cJSON *e = cJSON_CreateObject();
		cJSON_AddStringToObject(e, "address", inet_ntop(AF_INET, &ad, b, sizeof b) ? b : "?");
		num(e, "datagrams", (double)t->n[order[i]]);
		cJSON_AddItemToArray(a, e);
	}
	return a;
}

static cJSON *ports_json(const struct ra_tally *t)
{
	cJSON *a = cJSON_CreateArray();
	unsigned order[RA_TALLY_SLOTS];
	size_t k = ra_tally_top(t, order, RA_TALLY_SLOTS);
	for (size_t i = 0; i < k; i++) {
		cJSON *e = cJSON_CreateObject();
		num(e, "port", t->key[order[i]]);
		num(e, "datagrams", (double)t->n[order[i]]);
		cJSON_AddItemToArray(a, e);
	}
	return a;
}

/* The Velodyne model: configured, and with "auto" the decision and its evidence. */
static cJSON *model_json(const struct ra_core *c)
{
	cJSON *m = cJSON_CreateObject();
	const struct ra_velo_decoder *d = &c->velo;
	bool autom = d->model == RA_VELO_MODEL_AUTO;
	cJSON_AddStringToObject(m, "configured", ra_velo_model_name(d->model));
	enum ra_velo_model used = autom ? d->autodet.fixed : d->model;
	if (used == RA_VELO_MODEL_AUTO)
		cJSON_AddNullToObject(m, "decided");
	else
		cJSON_AddStringToObject(m, "decided", ra_velo_model_name(used));
	if (autom)
		cJSON_AddStringToObject(m, "evidence", d->autodet.note);
	num(m, "product_mismatch", (double)d->stats.product_mismatch);
	num(m, "refused_undecided", (double)d->stats.model_pending);
	num(m, "refused_conflict", (double)d->stats.model_conflict);
	return m;
}

static void lidar_counts(cJSON *o, const struct ra_inputs *in)
{
	const struct ra_lidar_stats *ls = &in->lidar;
	num(o, "link_type", in->linktype);
	const char *lt = ra_frame_linktype_name(in->linktype);
	if (lt)
		cJSON_AddStringToObject(o, "link_type_name", lt);
	else
		cJSON_AddNullToObject(o, "link_type_name");
	num(o, "records", (double)ls->records);
	num(o, "data_port", in->lidar_port);
	/* the tallies' totals: `filtered` holds both kinds */
	num(o, "datagrams_other_ports", (double)ra_tally_total(&ls->other_ports));
	cJSON_AddItemToObject(o, "other_ports", ports_json(&ls->other_ports));
	num(o, "datagrams_other_sources", (double)ra_tally_total(&ls->other_sources));
	cJSON_AddItemToObject(o, "other_sources", sources_json(&ls->other_sources));
	num(o, "datagrams_wrong_size", (double)ls->wrong_size);
	num(o, "records_not_udp", (double)ls->not_udp);
	num(o, "records_fragments", (double)ls->fragments);
	num(o, "records_cut_short", (double)ls->truncated);
	num(o, "records_malformed", (double)ls->malformed);
	num(o, "lost", (double)ls->lost);
	uint64_t expected = ls->packets + ls->lost;
	num(o, "loss_share", expected ? (double)ls->lost / (double)expected : 0);
	num(o, "reordered", (double)ls->reordered);
	cJSON_AddBoolToObject(o, "truncated_file", in->lidar_error[0] != 0);
	if (in->lidar_error[0])
		cJSON_AddStringToObject(o, "truncated_reason", in->lidar_error);
}

static cJSON *lidar_json(const struct ra_core *c)
{
	const struct ra_inputs *in = &c->inputs;
	const struct ra_core_stats *st = &c->stats;
	cJSON *o = cJSON_CreateObject();
	/* daemon.lidar_source: the one address taken (null: any) */
	if (c->cfg.daemon.lidar_source[0])
		cJSON_AddStringToObject(o, "source_filter", c->cfg.daemon.lidar_source);
	else
		cJSON_AddNullToObject(o, "source_filter");
	if (in->have_lidar) {
		cJSON_AddStringToObject(o, "file", in->lidar_path);
		lidar_counts(o, in);
	}
	num(o, "datagrams", (double)st->lidar_datagrams);
	num(o, "not_data_packets", (double)st->lidar_not_data);
	num(o, "data_packets", (double)st->lidar_packets);
	num(o, "data_packets_refused", (double)st->lidar_refused);
	double dur = st->lidar_span.last - st->lidar_span.first;
	num(o, "packet_rate_hz", dur > 0 ? (double)(st->lidar_packets - 1) / dur : 0);
	num(o, "revolutions", (double)st->revolutions);
	num(o, "revolution_rate_hz", dur > 0 ? (double)st->revolutions / dur : 0);
	cJSON_AddItemToObject(o, "model", model_json(c));
	span_json(o, &st->lidar_span, RA_INPUT_GAP_LIDAR_S);
	return o;
}

void ra_report_inputs_add(struct cJSON *in, const struct ra_core *c)
{
	if (!in || !c)
		return;
	cJSON_AddItemToObject(in, "radar", radar_json(c));
	cJSON_AddItemToObject(in, "lidar_data", lidar_json(c));
	cJSON *lim = cJSON_AddObjectToObject(in, "limits");
	num(lim, "lidar_loss_max", RA_INPUT_MAX_LIDAR_LOSS);
	num(lim, "radar_lines_skipped_max", RA_INPUT_MAX_CAN_SKIPPED);
	cJSON_AddBoolToObject(lim, "truncated_capture_allowed", false);
	struct ra_input_warning w[RA_INPUT_MAX_WARNINGS];
	size_t n = ra_inputs_warnings(c, w, RA_INPUT_MAX_WARNINGS);
	cJSON *a = cJSON_AddArrayToObject(in, "warnings");
	for (size_t i = 0; i < n; i++) {
		cJSON *e = cJSON_CreateObject();
		cJSON_AddStringToObject(e, "text", w[i].text);
		cJSON_AddBoolToObject(e, "beyond_limit", w[i].beyond_limit);
		cJSON_AddItemToArray(a, e);
	}
}

/* report.html's box of input warnings: nothing when the input is clean. */
void ra_report_inputs_html(struct ra_svg_buf *b, const struct ra_core *c)
{
	struct ra_input_warning w[RA_INPUT_MAX_WARNINGS];
	size_t n = c ? ra_inputs_warnings(c, w, RA_INPUT_MAX_WARNINGS) : 0;
	if (!n)
		return;
	ra_svg_printf(b, "<div class='box' id='input-warnings' style='border-left-color:#9a6700'><p><b>Input "
			 "warnings</b></p><ul>");
	for (size_t i = 0; i < n; i++) {
		ra_svg_printf(b, "<li class='%s'>%s", w[i].beyond_limit ? "beyond-limit" : "stated",
			      w[i].beyond_limit ? "<b>Beyond its limit (the verdict is INCONCLUSIVE):</b> " : "");
		for (const char *q = w[i].text; *q; q++)
			ra_svg_printf(b, "%s", *q == '<' ? "&lt;" : *q == '>' ? "&gt;" : *q == '&' ? "&amp;"
					      : *q == '\'' ? "&#39;" : (char[2]){*q, 0});
		ra_svg_printf(b, "</li>");
	}
	ra_svg_printf(b, "</ul></div>\n");
}
