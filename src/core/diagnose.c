/* SPDX-License-Identifier: Apache-2.0 */
/* The diagnosis of a session's inputs (radalign/inputs.h): what the
 * readers saw, said with numbers, before the job blames the target. One
 * place for radalign check, radalign register and the daemon's replay. */
#include "radalign/inputs.h"
#include "radalign/candump.h"
#include "radalign/core.h"

#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define IDS_SHOWN 4  /* "ids seen most": this many */
#define PORTS_SHOWN 4

void ra_time_span_add(struct ra_time_span *s, double t, double gap_s)
{
	if (s->first == 0 && s->last == 0) {
		s->first = s->last = t;
		return;
	}
	double g = t - s->last;
	if (g > gap_s)
		s->gaps++;
	if (g > s->gap_max) {
		s->gap_max = g;
		s->gap_at = s->last;
	}
	if (t > s->last)
		s->last = t;
}

void ra_inputs_take(struct ra_inputs *in, const char *can_path, const struct ra_can_source *can,
		    const char *lidar_path, const struct ra_lidar_source *lidar, uint16_t port)
{
	memset(in, 0, sizeof *in);
	in->linktype = -1;
	if (can) {
		in->have_can = true;
		in->can = can->stats;
		snprintf(in->can_path, sizeof in->can_path, "%s", can_path ? can_path : "radar");
	}
	if (lidar) {
		/* a pcap replay: the one LiDAR source a session file run has */
		in->have_lidar = true;
		in->lidar = lidar->stats;
		in->linktype = ra_pcap_linktype(lidar);
		in->lidar_port = port;
		const char *e = ra_pcap_last_error(lidar);
		snprintf(in->lidar_error, sizeof in->lidar_error, "%s", e ? e : "");
		snprintf(in->lidar_path, sizeof in->lidar_path, "%s", lidar_path ? lidar_path : "lidar");
	}
}

/* n with thousands separators ("7,068"), as a technician reads counts. */
static const char *num(char b[32], uint64_t n)
{
	char raw[24];
	int len = snprintf(raw, sizeof raw, "%" PRIu64, n), o = 0;
	for (int i = 0; i < len; i++) {
		if (i && (len - i) % 3 == 0)
			b[o++] = ',';
		b[o++] = raw[i];
	}
	b[o] = 0;
	return b;
}

/* printf at *used into m, never past len. */
static void add(char *m, size_t len, size_t *used, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static void add(char *m, size_t len, size_t *used, const char *fmt, ...)
{
	if (*used >= len)
		return;
	va_list ap;
	va_start(ap, fmt);
	int n = vsnprintf(m + *used, len - *used, fmt, ap);
	va_end(ap);
	if (n > 0)
		*used = *used + (size_t)n < len ? *used + (size_t)n : len;
}

static const char *can_label(const struct ra_core *c)
{
	return c->inputs.have_can ? c->inputs.can_path : "the radar";
}

static const char *lidar_label(const struct ra_core *c)
{
	return c->inputs.have_lidar ? c->inputs.lidar_path : "the LiDAR";
}

/* "0x60A x1,830, 0x60B x1,830 (and 12 frames of other ids)" */
static void top_ids(const struct ra_tally *t, char *m, size_t len, size_t *used)
{
	unsigned order[IDS_SHOWN];
	size_t k = ra_tally_top(t, order, IDS_SHOWN);
	uint64_t shown = 0;
	for (size_t i = 0; i < k; i++) {
		char b[32];
		uint32_t id = t->key[order[i]];
		shown += t->n[order[i]];
		add(m, len, used, "%s0x%0*" PRIX32 " x%s", i ? ", " : "", id & RA_CAN_EFF ? 8 : 3, id & RA_CAN_ID_MASK,
		    num(b, t->n[order[i]]));
	}
	uint64_t rest = ra_tally_total(t) - shown;
	if (rest) {
		char b[32];
		add(m, len, used, " (and %s frames of other ids)", num(b, rest));
	}
}

/* How many of the tallied frames a layout at a sensor id would take. */
static uint64_t layout_score(const struct ra_tally *t, const struct ra_radar_layout *l, unsigned sensor)
{
	struct ra_radar_codec codec;
	char e[120];
	if (ra_radar_codec_init(&codec, l, sensor, e, sizeof e))
		return 0;
	uint32_t ids[64];
	size_t n = ra_radar_codec_ids(&codec, ids, 64);
	uint64_t s = 0;
	for (size_t i = 0; i < n; i++)
		s += ra_tally_count(t, ids[i]);
	return s;
}

/* The configuration the ids seen fit best: the same layout at another
 * sensor id, or another shipped layout. */
static void radar_hint(const struct ra_core *c, char *m, size_t len, size_t *used)
{
	const struct ra_tally *t = &c->stats.can_ids;
	const struct ra_radar_layout *own = &c->radar.codec.lay;
	uint64_t best = 0;
	unsigned best_sensor = 0;
	const char *best_name = NULL;
	for (unsigned s = 0; s < 16; s++) {
		uint64_t v = layout_score(t, own, s);
		if (v > best)
			best = v, best_sensor = s, best_name = own->name;
	}
	if (best_name) {
		add(m, len, used, ": they are the %s layout's for sensor %u: is radar.sensor_id (%u) right?", best_name,
		    best_sensor, c->cfg.radar_sensor_id);
		return;
	}
	for (unsigned i = 0; ra_radar_layout_builtin_name(i); i++) {
		const struct ra_radar_layout *l = ra_radar_layout_builtin(ra_radar_layout_builtin_name(i));
		for (unsigned s = 0; l && s < 16; s++) {
			uint64_t v = layout_score(t, l, s);
			if (v > best)
				best = v, best_sensor = s, best_name = l->name;
		}
	}
	if (best_name)
		add(m, len, used, ": they are the %s layout's (sensor %u): is radar.layout right?", best_name, best_sensor);
	else
		add(m, len, used, ": is radar.layout right?");
}

/* The layout's own ids: "0x70B/0x70C" */
static void layout_ids(const struct ra_core *c, char *m, size_t len, size_t *used)
{
	uint32_t ids[64];
	size_t n = ra_radar_codec_ids(&c->radar.codec, ids, 64);
	for (size_t i = 0; i < n && i < 4; i++)
		add(m, len, used, "%s0x%03" PRIX32, i ? "/" : "", ids[i]);
	if (n > 4)
		add(m, len, used, "/...");
}

static void no_frames(const struct ra_core *c, char *m, size_t len, size_t *used)
{
	const struct ra_can_stats *cs = &c->inputs.can;
	char b[32];
	if (!c->inputs.have_can || !cs->bad_lines) {
		add(m, len, used, "%s: no CAN frames", can_label(c));
		return;
	}
	add(m, len, used, "%s: no CAN frames: none of its %s non-empty lines is a candump -l frame (line %" PRIu64 ": %s",
	    can_label(c), num(b, cs->bad_lines), cs->bad_first[0].line,
	    ra_candump_error_name((enum ra_candump_error)cs->bad_first[0].why));
	if (cs->bad_lines > 1)
		add(m, len, used, ", line %" PRIu64 ": %s", cs->bad_first[1].line,
		    ra_candump_error_name((enum ra_candump_error)cs->bad_first[1].why));
	add(m, len, used, ")");
}

/* The radar's part: only when not one radar cycle was decoded. */
static bool radar_diag(const struct ra_core *c, char *m, size_t len, size_t *used)
{
	const struct ra_core_stats *st = &c->stats;
	const struct ra_radar_layout *lay = &c->radar.codec.lay;
	char b[32], b2[32];
	if (st->radar_cycles || c->radar.stats.headers)
		return false;
	if (!st->can_frames) {
		no_frames(c, m, len, used);
		return true;
	}
	if (st->can_fd + st->can_eff >= st->can_frames) {
		if (st->can_fd == st->can_frames)
			add(m, len, used, "%s: all %s frames are CAN FD; the %s layout is classic CAN", can_label(c),
			    num(b, st->can_frames), lay->name);
		else if (st->can_eff == st->can_frames)
			add(m, len, used, "%s: all %s frames have 29-bit identifiers; the %s layout's are 11-bit",
			    can_label(c), num(b, st->can_frames), lay->name);
		else
			add(m, len, used, "%s: all %s frames are CAN FD (%s) or have 29-bit identifiers (%s); the %s "
			    "layout is classic CAN with 11-bit identifiers", can_label(c), num(b, st->can_frames),
			    num(b2, st->can_fd), num((char[32]){0}, st->can_eff), lay->name);
		add(m, len, used, " (ids seen most: ");
		top_ids(&st->can_ids, m, len, used);
		add(m, len, used, "): is it the radar's bus?");
		return true;
	}
	const uint64_t *rej = c->radar.stats.rejected;
	uint64_t known = st->can_frames - rej[RA_REJ_UNKNOWN_ID] - rej[RA_REJ_FD] - rej[RA_REJ_FRAME_TYPE] -
			 rej[RA_REJ_ERROR_FRAME];
	add(m, len, used, "%s: %s of %s frames carry the %s layout's ids ", can_label(c), num(b, known),
	    num(b2, st->can_frames), lay->name);
	layout_ids(c, m, len, used);
	add(m, len, used, " (sensor %u); ids seen most: ", c->cfg.radar_sensor_id);
	top_ids(&st->can_ids, m, len, used);
	radar_hint(c, m, len, used);
	return true;
}

/* "2369 x5,000, 8308 x12" */
static void top_ports(const struct ra_tally *t, char *m, size_t len, size_t *used)
{
	unsigned order[PORTS_SHOWN];
	size_t k = ra_tally_top(t, order, PORTS_SHOWN);
	for (size_t i = 0; i < k; i++) {
		char b[32];
		add(m, len, used, "%s%" PRIu32 " x%s", i ? ", " : "", t->key[order[i]], num(b, t->n[order[i]]));
	}
	if (t->other)
		add(m, len, used, ", more");
}

/* Nothing reached the Velodyne decoder: why, from the pcap reader's counts. */
static void no_datagrams(const struct ra_core *c, char *m, size_t len, size_t *used)
{
	const struct ra_inputs *in = &c->inputs;
	const struct ra_lidar_stats *ls = &in->lidar;
	const char *lt = ra_frame_linktype_name(in->linktype);
	char b[32], b2[32];
	if (!lt) {
		add(m, len, used, "%s: link type %d is not supported (Ethernet, raw IP, Linux cooked and BSD loopback are)",
		    lidar_label(c), in->linktype);
		return;
	}
	if (!ls->records) {
		add(m, len, used, "%s: no records%s%s", lidar_label(c), in->lidar_error[0] ? ": " : "", in->lidar_error);
		return;
	}
	if (ls->filtered) {
		add(m, len, used, "%s: no UDP datagrams to port %u in %s records (ports seen: ", lidar_label(c),
		    in->lidar_port, num(b, ls->records));
		top_ports(&ls->other_ports, m, len, used);
		add(m, len, used, "): is the LiDAR's data port right?");
	} else {
		add(m, len, used, "%s: none of its %s records is an IPv4 UDP datagram as link type %d (%s) reads them "
		    "(%s not IPv4/UDP, %s fragments, %s cut short, %s malformed): is the file's link type right?",
		    lidar_label(c), num(b, ls->records), in->linktype, lt, num(b2, ls->not_udp),
		    num((char[32]){0}, ls->fragments), num((char[32]){0}, ls->truncated), num((char[32]){0}, ls->malformed));
	}
	if (in->lidar_error[0])
		add(m, len, used, "; the capture ends early: %s", in->lidar_error);
}

/* The LiDAR's part: only when not one data packet was decoded. */
static bool lidar_diag(const struct ra_core *c, char *m, size_t len, size_t *used)
{
	const struct ra_core_stats *st = &c->stats;
	char b[32], b2[32];
	if (st->lidar_packets || (c->inputs.have_can && !c->inputs.have_lidar))
		return false; /* decoded, or a file run without a LiDAR (register --camera) */
	if (*used)
		add(m, len, used, "; ");
	if (!st->lidar_datagrams) {
		if (c->inputs.have_lidar)
			no_datagrams(c, m, len, used);
		else
			add(m, len, used, "%s: no data packets", lidar_label(c));
		return true;
	}
	if (st->lidar_not_data == st->lidar_datagrams) {
		add(m, len, used, "%s: %s datagrams to port %u, none a Velodyne data packet (1206 bytes)", lidar_label(c),
		    num(b, st->lidar_datagrams), c->inputs.lidar_port);
		return true;
	}
	const struct ra_velo_stats *vs = &c->velo.stats;
	add(m, len, used, "%s: all %s Velodyne data packets refused (bad flag %s, bad return mode %s, model undecided %s, "
	    "evidence in conflict %s)", lidar_label(c), num(b, st->lidar_refused), num(b2, vs->bad_flag),
	    num((char[32]){0}, vs->bad_return_mode), num((char[32]){0}, vs->model_pending),
	    num((char[32]){0}, vs->model_conflict));
	if (c->velo.autodet.note[0])
		add(m, len, used, ": %s", c->velo.autodet.note);
	return true;
}

int ra_inputs_diagnose(const struct ra_core *c, char *msg, size_t len)
{
	size_t used = 0;
	if (len)
		msg[0] = 0;
	bool bad = radar_diag(c, msg, len, &used);
	bad |= lidar_diag(c, msg, len, &used);
	return bad ? -ENODATA : 0;
}

static void put(struct ra_input_warning *x, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(struct ra_input_warning *x, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(x->text, sizeof x->text, fmt, ap);
	va_end(ap);
}

static struct ra_input_warning *warn(struct ra_input_warning *w, size_t max, size_t *n, bool beyond)
{
	if (*n >= max)
		return NULL;
	struct ra_input_warning *x = &w[(*n)++];
	x->beyond_limit = beyond;
	x->text[0] = 0;
	return x;
}

/* Refused log lines: their share against the limit, the first few by number. */
static void warn_can(const struct ra_core *c, struct ra_input_warning *w, size_t max, size_t *n)
{
	const struct ra_can_stats *cs = &c->inputs.can;
	if (!c->inputs.have_can || !cs->bad_lines)
		return;
	uint64_t lines = cs->frames + cs->bad_lines;
	double share = (double)cs->bad_lines / (double)lines;
	struct ra_input_warning *x = warn(w, max, n, share > RA_INPUT_MAX_CAN_SKIPPED);
	if (!x)
		return;
	char b[32], b2[32];
	size_t used = 0, len = sizeof x->text;
	add(x->text, len, &used, "%s: %s of %s lines skipped (%.1f%%; limit %.0f%%):", c->inputs.can_path,
	    num(b, cs->bad_lines), num(b2, lines), 100 * share, 100 * RA_INPUT_MAX_CAN_SKIPPED);
	for (uint64_t i = 0; i < cs->bad_lines && i < RA_CAN_BAD_FIRST; i++)
		add(x->text, len, &used, "%s line %" PRIu64 " (%s)", i ? "," : "", cs->bad_first[i].line,
		    ra_candump_error_name((enum ra_candump_error)cs->bad_first[i].why));
	if (cs->bad_lines > RA_CAN_BAD_FIRST)
		add(x->text, len, &used, ", ...");
}

static void warn_lidar(const struct ra_core *c, struct ra_input_warning *w, size_t max, size_t *n)
{
	const struct ra_inputs *in = &c->inputs;
	const struct ra_lidar_stats *ls = &in->lidar;
	char b[32], b2[32];
	struct ra_input_warning *x;
	if (!in->have_lidar)
		return;
	uint64_t expected = ls->packets + ls->lost;
	if (ls->lost && (x = warn(w, max, n, (double)ls->lost > RA_INPUT_MAX_LIDAR_LOSS * (double)expected)))
		put(x, "%s: %s of %s data packets lost (%.1f%%, from the device timestamps; "
			 "limit %.0f%%)", in->lidar_path, num(b, ls->lost), num(b2, expected),
			 100.0 * (double)ls->lost / (double)expected, 100 * RA_INPUT_MAX_LIDAR_LOSS);
	if (in->lidar_error[0] && (x = warn(w, max, n, true)))
		put(x, "%s: the capture is cut short after %s records (%s): the session's "
			 "end is missing", in->lidar_path, num(b, ls->records), in->lidar_error);
	if (c->velo.stats.product_mismatch && (x = warn(w, max, n, false)))
		put(x, "%s: %s packets name another model in their product byte: %s",
			 in->lidar_path, num(b, c->velo.stats.product_mismatch), c->velo.autodet.note);
}

static void warn_gaps(const struct ra_core *c, struct ra_input_warning *w, size_t max, size_t *n)
{
	const struct ra_time_span *sp[2] = {&c->stats.can_span, &c->stats.lidar_span};
	const char *label[2] = {can_label(c), lidar_label(c)};
	const double limit[2] = {RA_INPUT_GAP_RADAR_S, RA_INPUT_GAP_LIDAR_S};
	for (int k = 0; k < 2; k++) {
		struct ra_input_warning *x;
		if (sp[k]->gaps && (x = warn(w, max, n, false)))
			put(x, "%s: %lu gaps in time over %.1f s, the longest %.2f s from %.3f",
				 label[k], sp[k]->gaps, limit[k], sp[k]->gap_max, sp[k]->gap_at);
	}
	struct ra_input_warning *x;
	if (c->inputs.can.kernel_drops && (x = warn(w, max, n, false)))
		put(x, "%s: the kernel dropped %" PRIu64 " CAN frames while it was logged",
			 c->inputs.can_path, c->inputs.can.kernel_drops);
}

size_t ra_inputs_warnings(const struct ra_core *c, struct ra_input_warning *w, size_t max)
{
	size_t n = 0;
	warn_can(c, w, max, &n);
	warn_lidar(c, w, max, &n);
	warn_gaps(c, w, max, &n);
	return n;
}
