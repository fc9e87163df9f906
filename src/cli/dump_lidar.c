/* SPDX-License-Identifier: Apache-2.0 */
/* radalign dump --lidar: per-revolution statistics of a Velodyne stream,
 * live (udp:PORT) or from a pcap file. A revolution is reported when the
 * next one begins, so its rate comes from the device clock of both starts. */
#include "cli/cli.h"
#include "cli/dump.h"
#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "util/clock.h"

#define CMD "dump"

static volatile sig_atomic_t stop;
static void on_signal(int sig)
{
	(void)sig;
	stop = 1;
}

/* One revolution as it accumulates. */
struct rev {
	uint64_t index;
	bool complete;          /* began at a revolution mark (the first one of a stream does not) */
	uint64_t points, packets, lost;
	uint16_t first_az, last_az;
	uint8_t bins[45];       /* 1° bins of block azimuths seen: coverage */
	double t_dev_us;        /* device time of its first firing, µs since the hour */
	int64_t t_rx_ns;        /* receive time of its first packet */
	enum ra_velo_model model;
	uint8_t return_mode;
	bool any;
};

struct dump {
	FILE *out;
	bool json;
	struct rev cur;
	uint64_t revolutions, complete;
	double rate_sum;
	uint64_t data, position, other, points;
	enum ra_velo_model model_seen;
	uint8_t mode_seen;
	char nmea[128];
};

static double device_span_us(double from, double to)
{
	double d = to - from;
	while (d < 0)
		d += RA_VELO_US_PER_HOUR; /* the device clock restarts every hour */
	return d;
}

static unsigned coverage_deg(const struct rev *r)
{
	unsigned n = 0;
	for (size_t i = 0; i < sizeof r->bins; i++)
		n += (unsigned)__builtin_popcount(r->bins[i]);
	return n;
}

/* Print r; end_us is the next revolution's start (device time), or < 0. */
static void report(struct dump *d, const struct rev *r, double end_us)
{
	double span = end_us >= 0 ? device_span_us(r->t_dev_us, end_us) : -1;
	bool rate_ok = r->complete && span > 0;
	double hz = rate_ok ? 1e6 / span : 0;
	if (rate_ok) {
		d->complete++;
		d->rate_sum += hz;
	}
	if (d->json) {
		cJSON *o = cJSON_CreateObject();
		cJSON_AddNumberToObject(o, "schema_version", RA_CLI_JSON_SCHEMA);
		cJSON_AddNumberToObject(o, "revolution", (double)r->index);
		cJSON_AddBoolToObject(o, "complete", rate_ok);
		cJSON_AddNumberToObject(o, "t", r->t_rx_ns / 1e9);
		cJSON_AddNumberToObject(o, "device_time_us", r->t_dev_us);
		cJSON_AddStringToObject(o, "model", ra_velo_model_name(r->model));
		cJSON_AddStringToObject(o, "return_mode", ra_velo_return_name(r->return_mode));
		cJSON_AddNumberToObject(o, "points", (double)r->points);
		cJSON_AddNumberToObject(o, "packets", (double)r->packets);
		cJSON_AddNumberToObject(o, "azimuth_first_deg", r->first_az / 100.0);
		cJSON_AddNumberToObject(o, "azimuth_last_deg", r->last_az / 100.0);
		cJSON_AddNumberToObject(o, "coverage_deg", coverage_deg(r));
		if (rate_ok)
			cJSON_AddNumberToObject(o, "rate_hz", hz);
		else
			cJSON_AddNullToObject(o, "rate_hz");
		cJSON_AddNumberToObject(o, "lost_packets", (double)r->lost);
		char *s = cJSON_PrintUnformatted(o);
		if (s)
			fprintf(d->out, "%s\n", s);
		free(s);
		cJSON_Delete(o);
		return;
	}
	fprintf(d->out, "revolution %" PRIu64 "%s t %.6f: %" PRIu64 " points, %" PRIu64 " packets, azimuth %.2f-%.2f deg, "
		"coverage %u deg, ",
		r->index, rate_ok ? "" : " (partial)", r->t_rx_ns / 1e9, r->points, r->packets, r->first_az / 100.0,
		r->last_az / 100.0, coverage_deg(r));
	if (rate_ok)
		fprintf(d->out, "%.3f Hz, ", hz);
	fprintf(d->out, "%" PRIu64 " lost\n", r->lost);
}

static void begin(struct dump *d, bool complete, double t_dev_us, int64_t t_rx_ns)
{
	memset(&d->cur, 0, sizeof d->cur);
	d->cur.index = d->revolutions++;
	d->cur.complete = complete;
	d->cur.t_dev_us = t_dev_us;
	d->cur.t_rx_ns = t_rx_ns;
}

static void on_packet(struct dump *d, const struct ra_velo_packet_info *info, int64_t t_rx_ns, uint64_t lost)
{
	const bool dual = info->return_mode == RA_VELO_RET_DUAL;
	bool counted = false;
	d->model_seen = info->model;
	d->mode_seen = info->return_mode;
	for (int b = 0; b < RA_VELO_BLOCKS; b++) {
		double t = info->timestamp_us + ra_velo_firing_offset_us(info->model, dual, (unsigned)b, 0);
		if (info->new_revolution >> b & 1) {
			if (d->cur.any)
				report(d, &d->cur, t);
			begin(d, true, t, t_rx_ns);
			counted = false;
		} else if (!d->cur.any && d->revolutions == 0) {
			begin(d, false, t, t_rx_ns);
		}
		struct rev *r = &d->cur;
		if (!counted) {
			r->packets++;
			r->lost += lost;
			lost = 0;
			counted = true;
		}
		unsigned az = info->azimuth[b] % RA_VELO_AZIMUTH_UNITS;
		if (!r->any)
			r->first_az = info->azimuth[b];
		r->last_az = info->azimuth[b]; /* as sent: 36000 shows as 360.00 */
		r->bins[az / 800] |= (uint8_t)(1u << (az / 100 % 8));
		r->points += (uint64_t)(info->block_start[b + 1] - info->block_start[b]);
		r->model = info->model;
		r->return_mode = info->return_mode;
		r->any = true;
	}
}

/* Whether the auto model's decision deserves a word: it waited, was
 * refused, or overrode the product byte. */
static bool model_doubted(const struct ra_velo_decoder *dec)
{
	const struct ra_velo_stats *v = &dec->stats;
	return dec->model == RA_VELO_MODEL_AUTO && dec->autodet.note[0] &&
	       (v->model_pending || v->model_conflict || v->product_mismatch);
}

/* The summary as one JSON line. */
static void summary_json(struct dump *d, const struct ra_velo_decoder *dec, const struct ra_lidar_source *s,
			 const char *source, const char *err, double mean)
{
	const struct ra_velo_stats *v = &dec->stats;
	const struct ra_lidar_stats *l = &s->stats;
	cJSON *o = cJSON_CreateObject(), *sum = cJSON_CreateObject(), *rej = cJSON_CreateObject(),
	      *src = cJSON_CreateObject();
	cJSON_AddNumberToObject(o, "schema_version", RA_CLI_JSON_SCHEMA);
	cJSON_AddStringToObject(sum, "source", source);
	cJSON_AddStringToObject(sum, "driver", s->ops->name);
	cJSON_AddStringToObject(sum, "model", ra_velo_model_name(d->model_seen));
	cJSON_AddStringToObject(sum, "return_mode", ra_velo_return_name(d->mode_seen));
	cJSON_AddNumberToObject(sum, "data_packets", (double)d->data);
	cJSON_AddNumberToObject(sum, "position_packets", (double)d->position);
	cJSON_AddNumberToObject(sum, "other_packets", (double)d->other);
	cJSON_AddNumberToObject(sum, "points", (double)v->points);
	cJSON_AddNumberToObject(sum, "no_returns", (double)v->no_returns);
	cJSON_AddNumberToObject(sum, "revolutions", (double)d->revolutions);
	cJSON_AddNumberToObject(sum, "complete_revolutions", (double)d->complete);
	if (d->complete)
		cJSON_AddNumberToObject(sum, "mean_rate_hz", mean);
	else
		cJSON_AddNullToObject(sum, "mean_rate_hz");
	cJSON_AddNumberToObject(sum, "lost_packets", (double)l->lost);
	cJSON_AddNumberToObject(rej, "bad_length", (double)v->bad_length);
	cJSON_AddNumberToObject(rej, "unknown_product", (double)v->unknown_product);
	cJSON_AddNumberToObject(rej, "bad_return_mode", (double)v->bad_return_mode);
	cJSON_AddNumberToObject(rej, "bad_flag", (double)v->bad_flag);
	cJSON_AddNumberToObject(rej, "bad_azimuth", (double)v->bad_azimuth);
	/* the auto model's doubts, only when there were any (keeps the
	 * usual summary as it was) */
	if (v->model_pending)
		cJSON_AddNumberToObject(rej, "model_pending", (double)v->model_pending);
	if (v->model_conflict)
		cJSON_AddNumberToObject(rej, "model_conflict", (double)v->model_conflict);
	if (v->product_mismatch)
		cJSON_AddNumberToObject(sum, "product_mismatch", (double)v->product_mismatch);
	if (model_doubted(dec))
		cJSON_AddStringToObject(sum, "model_note", dec->autodet.note);
	cJSON_AddItemToObject(sum, "rejected", rej);
	cJSON_AddNumberToObject(src, "reordered", (double)l->reordered);
	cJSON_AddNumberToObject(src, "kernel_drops", (double)l->kernel_drops);
	cJSON_AddNumberToObject(src, "filtered", (double)l->filtered);
	cJSON_AddNumberToObject(src, "not_udp", (double)l->not_udp);
	cJSON_AddNumberToObject(src, "fragments", (double)l->fragments);
	cJSON_AddNumberToObject(src, "truncated", (double)l->truncated);
	cJSON_AddNumberToObject(src, "malformed", (double)l->malformed);
	cJSON_AddNumberToObject(src, "bad_records", (double)l->bad_records);
	cJSON_AddNumberToObject(src, "errors", (double)l->errors);
	cJSON_AddItemToObject(sum, "skipped", src);
	if (d->nmea[0])
		cJSON_AddStringToObject(sum, "last_nmea", d->nmea);
	if (err)
		cJSON_AddStringToObject(sum, "read_error", err);
	cJSON_AddItemToObject(o, "summary", sum);
	char *t = cJSON_PrintUnformatted(o);
	if (t)
		fprintf(d->out, "%s\n", t);
	free(t);
	cJSON_Delete(o);
}

static void summary(struct dump *d, const struct ra_velo_decoder *dec, const struct ra_lidar_source *s,
		    const char *source, const char *err)
{
	const struct ra_velo_stats *v = &dec->stats;
	const struct ra_lidar_stats *l = &s->stats;
	double mean = d->complete ? d->rate_sum / (double)d->complete : 0;
	if (d->json) {
		summary_json(d, dec, s, source, err, mean);
		return;
	}
	fprintf(d->out, "summary (%s, %s, %s): %" PRIu64 " data packets, %" PRIu64 " position, %" PRIu64
		" other; %" PRIu64 " points; %" PRIu64 " revolutions (%" PRIu64 " complete",
		ra_velo_model_name(d->model_seen), ra_velo_return_name(d->mode_seen), s->ops->name, d->data,
		d->position, d->other, v->points, d->revolutions, d->complete);
	if (d->complete)
		fprintf(d->out, ", mean %.3f Hz", mean);
	fprintf(d->out, "); %" PRIu64 " lost", l->lost);
	const struct { const char *name; uint64_t n; } skipped[] = {
		{"wrong length", v->bad_length}, {"unknown product", v->unknown_product},
		{"bad return mode", v->bad_return_mode}, {"bad block flag", v->bad_flag},
		{"bad azimuth", v->bad_azimuth}, {"before the model was known", v->model_pending},
		{"the model's evidence disagreed", v->model_conflict}, {"reordered", l->reordered}, {"dropped by the kernel", l->kernel_drops},
		{"filtered", l->filtered}, {"not UDP", l->not_udp}, {"IP fragments", l->fragments},
		{"truncated", l->truncated}, {"malformed", l->malformed}, {"unreadable records", l->bad_records},
		{"read errors", l->errors}};
	for (size_t i = 0; i < sizeof skipped / sizeof skipped[0]; i++)
		if (skipped[i].n)
			fprintf(d->out, ", %" PRIu64 " %s", skipped[i].n, skipped[i].name);
	fputc('\n', d->out);
	if (model_doubted(dec))
		fprintf(d->out, "model: %s\n", dec->autodet.note);
	if (d->nmea[0])
		fprintf(d->out, "last NMEA: %s\n", d->nmea);
}

static int open_source(const struct ra_dump_opts *o, struct ra_lidar_source *s, bool *live)
{
	char err[512];
	int rc;
	*live = !strncmp(o->source, "udp:", 4);
	if (*live) {
		unsigned long long port;
		if (ra_cli_parse_u64(o->source + 4, &port) || port == 0 || port > 65535)
			return ra_cli_usage_error(CMD, "--lidar %s: expected udp:PORT with PORT 1..65535", o->source);
		struct ra_velo_udp_opts uo = {.port = (uint16_t)port, .rcvbuf = 4 << 20};
		rc = ra_velo_udp_open(s, &uo, err, sizeof err);
	} else {
		struct ra_pcap_opts po = {.realtime = o->realtime};
		rc = ra_pcap_open(s, o->source, &po, err, sizeof err);
	}
	if (rc) {
		/* libpcap's messages already start with the file name */
		bool named = !strncmp(err, o->source, strlen(o->source));
		fprintf(stderr, "radalign %s: %s%s%s\n", CMD, named ? "" : o->source, named ? "" : ": ", err);
		return RA_EXIT_USAGE;
	}
	return 0;
}

static void wait_for(const struct ra_lidar_source *s, bool live)
{
	if (live) {
		struct pollfd p = {.fd = s->ops->fd(s), .events = POLLIN};
		poll(&p, 1, 200);
		return;
	}
	int64_t due = s->ops->next_due_ns(s);
	if (due > 0) {
		struct timespec ts = {due / 1000000000, due % 1000000000};
		clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
	}
}

int ra_dump_lidar(const struct ra_dump_opts *o, FILE *out)
{
	static struct ra_velo_decoder dec;
	static struct ra_velo_point pts[RA_VELO_MAX_POINTS];
	static struct ra_lidar_packet pkt;
	static struct dump d;
	struct ra_lidar_source src;
	enum ra_velo_model model = RA_VELO_MODEL_AUTO;
	char err[512];
	bool live;
	int rc;

	if (!o->source)
		return ra_cli_usage_error(CMD, "--lidar needs a source: udp:PORT or a pcap file");
	if (o->model && ra_velo_model_parse(o->model, &model))
		return ra_cli_usage_error(CMD, "--model: expected hdl32e or vlp16, got '%s'", o->model);
	ra_velo_decoder_init(&dec, model);
	if (o->calibration) {
		struct ra_velo_calib c;
		if (ra_velo_calib_read_xml(o->calibration, &c, err, sizeof err)) {
			fprintf(stderr, "radalign %s: %s\n", CMD, err);
			return RA_EXIT_USAGE;
		}
		if (ra_velo_decoder_set_calib(&dec, model, &c)) {
			fprintf(stderr, "radalign %s: %s: %u lasers, too few for %s\n", CMD, o->calibration, c.n_lasers,
				model == RA_VELO_MODEL_AUTO ? "either model" : ra_velo_model_name(model));
			return RA_EXIT_USAGE;
		}
	}
	if ((rc = open_source(o, &src, &live)))
		return rc;

	memset(&d, 0, sizeof d);
	d.out = out;
	d.json = o->json;
	stop = 0;
	void (*old_int)(int) = signal(SIGINT, on_signal);
	void (*old_term)(int) = signal(SIGTERM, on_signal);
	double t0 = ra_mono_s();
	const char *read_error = NULL;
	while (!stop) {
		if (live && o->max_seconds) {
			/* elapsed time, not a difference of whole seconds (which
			 * ended --seconds 1 at the next second's turn) */
			if (ra_mono_s() - t0 >= o->max_seconds)
				break;
		}
		uint64_t lost_before = src.stats.lost;
		rc = src.ops->read(&src, &pkt);
		if (rc == -ENODATA)
			break;
		if (rc == -EAGAIN) {
			wait_for(&src, live);
			continue;
		}
		if (rc < 0) {
			if (live)
				continue; /* counted by the source */
			read_error = ra_pcap_last_error(&src);
			if (!read_error)
				read_error = strerror(-rc);
			fprintf(stderr, "radalign %s: %s: %s\n", CMD, o->source, read_error);
			continue; /* the replay reports the end next */
		}
		struct ra_velo_position pos;
		struct ra_velo_packet_info info;
		if (pkt.len == RA_VELO_POSITION_LEN && ra_velo_parse_position(pkt.data, pkt.len, &pos) == 0) {
			d.position++;
			if (pos.nmea[0])
				snprintf(d.nmea, sizeof d.nmea, "%s", pos.nmea);
		} else if (pkt.len != RA_VELO_PACKET_LEN) {
			d.other++;
		} else if (ra_velo_decode(&dec, pkt.data, pkt.len, pts, RA_VELO_MAX_POINTS, &info) >= 0) {
			d.data++;
			on_packet(&d, &info, pkt.t_ns, src.stats.lost - lost_before);
		}
	}
	signal(SIGINT, old_int);
	signal(SIGTERM, old_term);
	if (d.cur.any)
		report(&d, &d.cur, -1);
	summary(&d, &dec, &src, o->source, read_error);
	src.ops->close(&src);
	return read_error ? RA_EXIT_FAIL : RA_EXIT_OK;
}
