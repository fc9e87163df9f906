/* SPDX-License-Identifier: Apache-2.0 */
/* radalign dump --can: decoded radar cycles from a live interface or a log. */
#include "radalign/can_drivers.h"
#include "radalign/candump.h"
#include "cli/cli.h"
#include "radalign/core.h"
#include "cli/dump.h"
#include "radalign/radar.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "util/clock.h"
#include "util/units.h"

static volatile sig_atomic_t stop;
static void on_signal(int sig)
{
	(void)sig;
	stop = 1;
}

static void print_cycle(FILE *out, const struct ra_radar_cycle *c, bool json)
{
	if (json) {
		cJSON *o = cJSON_CreateObject(), *arr = cJSON_CreateArray();
		cJSON_AddNumberToObject(o, "schema_version", RA_CLI_JSON_SCHEMA);
		cJSON_AddNumberToObject(o, "t", c->t_ns / 1e9);
		cJSON_AddNumberToObject(o, "counter", c->counter);
		cJSON_AddNumberToObject(o, "expected", c->expected);
		cJSON_AddNumberToObject(o, "received", c->received);
		cJSON_AddBoolToObject(o, "complete", c->complete);
		for (uint32_t i = 0; i < c->n; i++) {
			const struct ra_detection *d = &c->det[i];
			cJSON *j = cJSON_CreateObject();
			cJSON_AddNumberToObject(j, "key", d->key);
			static const char *const keys[RA_NFIELDS] = {"range_m", "azimuth_deg", "x_m", "y_m", "rcs_dbsm",
								     "range_rate_mps", "vx_mps", "vy_mps", "status",
								     "quality", "invalid"};
			for (int f = 0; f < RA_NFIELDS; f++)
				if (d->has & (1u << f))
					cJSON_AddNumberToObject(j, keys[f], f == RA_F_AZIMUTH ? d->v[f] * RA_RAD2DEG : d->v[f]);
			cJSON_AddItemToArray(arr, j);
		}
		cJSON_AddItemToObject(o, "detections", arr);
		char *s = cJSON_PrintUnformatted(o);
		if (s)
			fprintf(out, "%s\n", s);
		free(s);
		cJSON_Delete(o);
		return;
	}
	fprintf(out, "cycle %" PRIu32 " t %.6f: %" PRIu32 " of %" PRIu32 " messages%s, %" PRIu32 " detections\n",
		c->counter, c->t_ns / 1e9, c->received, c->expected, c->complete ? "" : " (incomplete)", c->n);
	for (uint32_t i = 0; i < c->n; i++) {
		const struct ra_detection *d = &c->det[i];
		fprintf(out, "  %3" PRIu32 "  range %7.2f m  azimuth %7.2f deg", d->key, d->v[RA_F_RANGE],
			d->v[RA_F_AZIMUTH] * RA_RAD2DEG);
		if (d->has & (1u << RA_F_RCS))
			fprintf(out, "  RCS %6.1f dBsm", d->v[RA_F_RCS]);
		if (d->has & (1u << RA_F_RANGE_RATE))
			fprintf(out, "  range rate %6.2f m/s", d->v[RA_F_RANGE_RATE]);
		if (d->has & (1u << RA_F_STATUS))
			fprintf(out, "  status %g", d->v[RA_F_STATUS]);
		if (d->has & (1u << RA_F_QUALITY))
			fprintf(out, "  quality %g", d->v[RA_F_QUALITY]);
		fputc('\n', out);
	}
}

/* Which lines were refused and why: the reasons' counts and the first
 * few line numbers, so a user can open the log at them. */
static void print_bad_lines(FILE *out, const struct ra_can_stats *st)
{
	fprintf(out, ", %" PRIu64 " bad log lines (", st->bad_lines);
	const char *sep = "";
	for (int w = 0; w < RA_CANDUMP_NERROR; w++)
		if (st->bad_by_reason[w]) {
			fprintf(out, "%s%" PRIu64 " %s", sep, st->bad_by_reason[w], ra_candump_error_name(w));
			sep = ", ";
		}
	fprintf(out, "; first at line");
	uint64_t n = st->bad_lines < RA_CAN_BAD_FIRST ? st->bad_lines : RA_CAN_BAD_FIRST;
	for (uint64_t i = 0; i < n; i++)
		fprintf(out, "%s %" PRIu64 " (%s)", i ? "," : "", st->bad_first[i].line,
			ra_candump_error_name(st->bad_first[i].why));
	fputc(')', out);
}

static void add_bad_lines_json(cJSON *sum, const struct ra_can_stats *st)
{
	cJSON *why = cJSON_CreateObject(), *first = cJSON_CreateArray();
	for (int w = 1; w < RA_CANDUMP_NERROR; w++)
		if (st->bad_by_reason[w])
			cJSON_AddNumberToObject(why, ra_candump_error_name(w), (double)st->bad_by_reason[w]);
	uint64_t n = st->bad_lines < RA_CAN_BAD_FIRST ? st->bad_lines : RA_CAN_BAD_FIRST;
	for (uint64_t i = 0; i < n; i++) {
		cJSON *j = cJSON_CreateObject();
		cJSON_AddNumberToObject(j, "line", (double)st->bad_first[i].line);
		cJSON_AddStringToObject(j, "reason", ra_candump_error_name(st->bad_first[i].why));
		cJSON_AddItemToArray(first, j);
	}
	cJSON_AddItemToObject(sum, "bad_line_reasons", why);
	cJSON_AddItemToObject(sum, "bad_lines_first", first);
}

static void print_summary(FILE *out, const struct ra_radar_decoder *d, const struct ra_can_source *s, bool json)
{
	const struct ra_radar_stats *st = &d->stats;
	if (json) {
		cJSON *o = cJSON_CreateObject(), *sum = cJSON_CreateObject(), *rej = cJSON_CreateObject();
		cJSON_AddNumberToObject(o, "schema_version", RA_CLI_JSON_SCHEMA);
		cJSON_AddStringToObject(sum, "layout", d->codec.lay.name);
		cJSON_AddNumberToObject(sum, "frames", (double)st->frames);
		cJSON_AddNumberToObject(sum, "cycles", (double)st->cycles);
		cJSON_AddNumberToObject(sum, "incomplete_cycles", (double)st->incomplete_cycles);
		cJSON_AddNumberToObject(sum, "headers", (double)st->headers);
		cJSON_AddNumberToObject(sum, "detection_messages", (double)st->detections);
		cJSON_AddNumberToObject(sum, "aux_messages", (double)st->aux);
		cJSON_AddNumberToObject(sum, "other_messages", (double)st->other);
		cJSON_AddNumberToObject(sum, "dropped_detections", (double)st->dropped_detections);
		for (int r = 0; r < RA_NREJECT; r++)
			cJSON_AddNumberToObject(rej, ra_radar_reject_name(r), (double)st->rejected[r]);
		cJSON_AddItemToObject(sum, "rejected", rej);
		cJSON_AddNumberToObject(sum, "bad_lines", (double)s->stats.bad_lines);
		add_bad_lines_json(sum, &s->stats);
		cJSON_AddNumberToObject(sum, "kernel_drops", (double)s->stats.kernel_drops);
		cJSON_AddItemToObject(o, "summary", sum);
		char *t = cJSON_PrintUnformatted(o);
		if (t)
			fprintf(out, "%s\n", t);
		free(t);
		cJSON_Delete(o);
		return;
	}
	fprintf(out, "summary (%s): %" PRIu64 " frames, %" PRIu64 " cycles (%" PRIu64 " incomplete), %" PRIu64
		" detection, %" PRIu64 " auxiliary, %" PRIu64 " other messages",
		d->codec.lay.name, st->frames, st->cycles, st->incomplete_cycles, st->detections, st->aux, st->other);
	for (int r = 0; r < RA_NREJECT; r++)
		if (st->rejected[r])
			fprintf(out, ", %" PRIu64 " rejected (%s)", st->rejected[r], ra_radar_reject_name(r));
	if (s->stats.bad_lines)
		print_bad_lines(out, &s->stats);
	if (s->stats.kernel_drops)
		fprintf(out, ", %" PRIu64 " dropped by the kernel", s->stats.kernel_drops);
	fputc('\n', out);
}

static int is_file(const char *p)
{
	struct stat st;
	return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

int ra_dump_can(const struct ra_dump_opts *o, FILE *out)
{
	static struct ra_radar_decoder dec;
	static struct ra_radar_cycle cyc;
	struct ra_radar_layout lay;
	struct ra_can_source src;
	char err[512];
	int rc;

	if (!o->radar)
		return ra_cli_usage_error("dump", "--can needs --radar LAYOUT (a shipped layout name or a layout file)");
	if (ra_layout_load(o->radar, &lay, err, sizeof err)) {
		fprintf(stderr, "radalign dump: %s\n", err);
		return RA_EXIT_USAGE;
	}
	if ((rc = ra_radar_decoder_init(&dec, &lay, o->sensor_id, err, sizeof err))) {
		fprintf(stderr, "radalign dump: %s\n", err);
		return RA_EXIT_USAGE;
	}
	bool live = !is_file(o->source);
	if (live) {
		uint32_t ids[RA_SOCKETCAN_MAX_FILTERS];
		size_t n = ra_radar_codec_ids(&dec.codec, ids, RA_SOCKETCAN_MAX_FILTERS);
		struct ra_socketcan_opts so = {.ids = ids, .n_ids = n};
		rc = ra_socketcan_open(&src, o->source, &so);
		if (rc) {
			fprintf(stderr, "radalign dump: %s: neither a log file nor a usable CAN interface (%s)\n",
				o->source, strerror(-rc));
			return RA_EXIT_USAGE;
		}
		/* from here on nothing the radar sends is lost: say so */
		fprintf(stderr, "radalign dump: listening on %s (%s)\n", o->source, lay.name);
	} else {
		struct ra_candump_opts co = {.realtime = o->realtime};
		if ((rc = ra_candump_open(&src, o->source, &co))) {
			fprintf(stderr, "radalign dump: %s: %s\n", o->source, strerror(-rc));
			return RA_EXIT_USAGE;
		}
	}
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	double t0 = ra_mono_s();
	while (!stop) {
		struct ra_can_frame f;
		rc = src.ops->read(&src, &f);
		if (rc == -ENODATA)
			break;
		if (rc == -EAGAIN) {
			if (live) {
				struct pollfd p = {.fd = src.ops->fd(&src), .events = POLLIN};
				poll(&p, p.fd >= 0 ? 1 : 0, 200);
				/* elapsed time, not a difference of whole seconds (which
				 * ended --seconds 1 at the next second's turn) */
				if (o->max_seconds && ra_mono_s() - t0 >= o->max_seconds)
					break;
			} else {
				int64_t due = src.ops->next_due_ns(&src);
				struct timespec ts = {due / 1000000000, due % 1000000000};
				if (due > 0)
					clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
			}
			continue;
		}
		if (rc < 0) {
			if (!live)
				break;
			continue; /* counted by the source; a live interface may come back */
		}
		if (ra_radar_decode(&dec, &f, &cyc) == 1)
			print_cycle(out, &cyc, o->json);
	}
	if (ra_radar_flush(&dec, &cyc) == 1)
		print_cycle(out, &cyc, o->json);
	print_summary(out, &dec, &src, o->json);
	src.ops->close(&src);
	return RA_EXIT_OK;
}
