/* SPDX-License-Identifier: Apache-2.0 */
/* candump-log replay. Real-time pacing maps the log's first timestamp to
 * the monotonic clock at the first read, so a replay keeps the recorded
 * spacing without sleeping: the event loop waits until next_due_ns. */
#include "radalign/can_drivers.h"
#include "radalign/candump.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/clock.h"

#define LINE_MAX_LEN 512

_Static_assert(RA_CANDUMP_NERROR <= RA_CAN_BAD_REASONS, "ra_can_stats counts every candump reason");

struct replay {
	FILE *f;
	bool realtime, have_next, eof;
	double speed; /* recorded seconds per wall second */
	char iface[16];
	struct ra_can_frame next;
	int64_t t0_log, t0_mono;
	uint64_t line_no;
	char line[LINE_MAX_LEN];
};

/* A refused line: counted by reason, the first few kept by number so a
 * report can point at them. */
static void bad_line(struct ra_can_source *s, uint64_t line_no, enum ra_candump_error why)
{
	struct ra_can_stats *st = &s->stats;
	if (st->bad_lines < RA_CAN_BAD_FIRST) {
		st->bad_first[st->bad_lines].line = line_no;
		st->bad_first[st->bad_lines].why = (uint8_t)why;
	}
	st->bad_lines++;
	if ((unsigned)why < RA_CAN_BAD_REASONS)
		st->bad_by_reason[why]++;
}

/* Read ahead to the next good frame; bad lines are counted and skipped. */
static void fill(struct ra_can_source *s)
{
	struct replay *r = s->priv;
	while (!r->have_next && !r->eof) {
		if (!fgets(r->line, sizeof r->line, r->f)) {
			r->eof = true;
			break;
		}
		r->line_no++;
		size_t len = strlen(r->line);
		if (len && r->line[len - 1] != '\n' && !feof(r->f)) {
			/* longer than any candump line: skip the rest of it */
			int c;
			while ((c = fgetc(r->f)) != EOF && c != '\n')
				;
			bad_line(s, r->line_no, RA_CANDUMP_TOO_LONG);
			continue;
		}
		while (len && (r->line[len - 1] == '\n' || r->line[len - 1] == '\r'))
			len--;
		if (len == 0)
			continue;
		char iface[16];
		enum ra_candump_error why;
		uint64_t dropped;
		if (ra_candump_parse_dropcount(r->line, len, &dropped) == 0) {
			s->stats.kernel_drops += dropped;
			continue;
		}
		if (ra_candump_parse_line(r->line, len, &r->next, iface, sizeof iface, &why)) {
			bad_line(s, r->line_no, why);
			continue;
		}
		if (r->iface[0] && strcmp(iface, r->iface))
			continue;
		r->have_next = true;
	}
}

static int replay_read(struct ra_can_source *s, struct ra_can_frame *f)
{
	struct replay *r = s->priv;
	fill(s);
	if (!r->have_next)
		return ferror(r->f) ? -EIO : -ENODATA;
	if (r->realtime) {
		int64_t now = ra_mono_ns();
		if (!r->t0_mono) {
			r->t0_mono = now;
			r->t0_log = r->next.t_ns;
		}
		if (now < r->t0_mono + (int64_t)((r->next.t_ns - r->t0_log) / r->speed))
			return -EAGAIN;
	}
	*f = r->next;
	r->have_next = false;
	s->stats.frames++;
	return 0;
}

static int replay_fd(const struct ra_can_source *s)
{
	(void)s;
	return -1;
}

static int64_t replay_next_due(const struct ra_can_source *s)
{
	const struct replay *r = s->priv;
	if (!r->realtime || !r->have_next || !r->t0_mono)
		return -1;
	return r->t0_mono + (int64_t)((r->next.t_ns - r->t0_log) / r->speed);
}

static void replay_close(struct ra_can_source *s)
{
	struct replay *r = s->priv;
	if (r) {
		if (r->f)
			fclose(r->f);
		free(r);
	}
	s->priv = NULL;
}

static const struct ra_can_source_ops replay_ops = {
	.name = "candump",
	.read = replay_read,
	.fd = replay_fd,
	.next_due_ns = replay_next_due,
	.close = replay_close,
};

int ra_candump_open(struct ra_can_source *s, const char *path, const struct ra_candump_opts *o)
{
	memset(s, 0, sizeof *s);
	struct replay *r = calloc(1, sizeof *r);
	if (!r)
		return -ENOMEM;
	r->f = fopen(path, "r");
	if (!r->f) {
		int e = errno;
		free(r);
		return -e;
	}
	r->speed = 1.0;
	if (o) {
		r->realtime = o->realtime;
		r->speed = o->speed > 0 ? o->speed : 1.0;
		if (o->iface)
			snprintf(r->iface, sizeof r->iface, "%s", o->iface);
	}
	s->ops = &replay_ops;
	s->priv = r;
	return 0;
}
