/* SPDX-License-Identifier: Apache-2.0 */
/* radalign tester: the technician's diagnostic tester for radalignd, over
 * the kernel's ISO-TP socket (drivers/isotp.c) with the protocol logic of
 * diag/uds_tester.h: run the alignment routine with live progress and
 * guidance, read the status, the result and the DTCs, clear them, fetch
 * the report. Exit status as radalign check's. */
#include "cli/cli.h"
#include "diag/dtc.h"
#include "diag/uds_tester.h"
#include "output/atomic_file.h"
#include "radalign/isotp.h"
#include "radalign/register.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "util/file.h"

static const char tester_help[] =
	"usage: radalign tester --can IFACE [--request-id ID --response-id ID] [--key FILE] [--timeout MS]\n"
	"                       [--json] [--quiet] COMMAND\n"
	"commands:\n"
	"  run [--mode workshop|drive|self-test] [--out DIR]\n"
	"                  the alignment routine (default workshop), with progress and guidance until\n"
	"                  its verdict; --out DIR also fetches the report into DIR\n"
	"  status          the daemon's state, the routine's progress, the sensors\n"
	"  result          the last result (verdict, pitch and roll with sigma, poses)\n"
	"  dtc             the DTCs (19 02 FF) with their names\n"
	"  clear           clear the DTCs (14 FF FF FF)\n"
	"  report --out DIR  fetch report.json and report.html (RequestFileTransfer) into DIR\n"
	"  adjust [--no-recheck] [--out DIR]\n"
	"                  after a FAIL: the live adjustment (routine mode 4) with the target at one\n"
	"                  pose: the pitch against the floor and the yaw change at 2 Hz, the screw to\n"
	"                  turn and which way; once both stay in tolerance for 3 s, the workshop\n"
	"                  routine re-checks the mounting (its verdict is the exit status)\n"
	"options:\n"
	"  --can IFACE       the CAN interface (kernel ISO-TP)\n"
	"  --request-id ID   the daemon's physical request id (default 0x7B0; above 0x7FF: 29-bit)\n"
	"  --response-id ID  its response id (default 0x7B8)\n"
	"  --key FILE        SecurityAccess key file: unlock before start, stop and clear\n"
	"  --timeout MS      wait this long for an answer (P2; default 1000; 0x78 then waits P2* 5 s)\n"
	"  --sensor-wait S   run: wait this long for the radar and LiDAR to stream (default 60)\n"
	"  --run-timeout S   run: give up after this long (default 900)\n"
	"  --json            one JSON object with the result on stdout\n"
	"  --quiet           no progress\n"
	"  --no-recheck      adjust: stop after the adjustment (exit 0 adjusted, 4 not)\n"
	"exit status: 0 PASS, 1 FAIL, 3 INCONCLUSIVE, 4 no result (the routine did not complete or has no\n"
	"  verdict), 2 usage, no answer, or a request refused (other commands: 0 done)\n";

enum { O_CAN = 1, O_REQ, O_RESP, O_KEY, O_TIMEOUT, O_JSON, O_QUIET, O_MODE, O_OUT, O_SWAIT, O_RTIMEOUT, O_HELP, O_NORECHECK };
static const struct option tester_opts[] = {
	{"can", required_argument, 0, O_CAN},
	{"request-id", required_argument, 0, O_REQ},
	{"response-id", required_argument, 0, O_RESP},
	{"key", required_argument, 0, O_KEY},
	{"timeout", required_argument, 0, O_TIMEOUT},
	{"sensor-wait", required_argument, 0, O_SWAIT},
	{"run-timeout", required_argument, 0, O_RTIMEOUT},
	{"json", no_argument, 0, O_JSON},
	{"quiet", no_argument, 0, O_QUIET},
	{"mode", required_argument, 0, O_MODE},
	{"out", required_argument, 0, O_OUT},
	{"help", no_argument, 0, O_HELP},
	{"no-recheck", no_argument, 0, O_NORECHECK},
	{"version", no_argument, 0, RA_CLI_OPT_VERSION},
	{0, 0, 0, 0}};

struct targs {
	const char *can, *key, *out, *cmd;
	uint32_t req, resp;
	int timeout_ms, mode;
	double sensor_wait_s, run_timeout_s;
	bool json, quiet, no_recheck;
};

/* The session with its transport and what is shown. Large (the tester's
 * message buffer): one static. */
struct tctx {
	const struct targs *a;
	struct ra_uds_transport tp;
	struct ra_tester t;
	uint8_t *keybuf;
	bool tty;
	/* the last progress shown */
	int shown_state, shown_pct, shown_detail, shown_sensors, shown_phase;
	char shown_guide[300];
	cJSON *json;
};

static volatile sig_atomic_t interrupted;
static void on_sigint(int sig)
{
	(void)sig;
	interrupted = 1;
}

/* --- the transport: the kernel's ISO-TP socket with a timeout --- */
static int io_send(void *ctx, const uint8_t *buf, size_t n)
{
	struct ra_uds_transport *tp = ctx;
	return tp->ops->send(tp, buf, n);
}

static int io_recv(void *ctx, uint8_t *buf, size_t cap, int timeout_ms)
{
	struct ra_uds_transport *tp = ctx;
	struct pollfd p = {.fd = tp->fd, .events = POLLIN};
	int r = poll(&p, 1, timeout_ms);
	if (r < 0)
		return errno == EINTR ? -EINTR : -errno;
	if (!r)
		return -ETIMEDOUT;
	return tp->ops->recv(tp, buf, cap);
}

static double io_now(void *ctx)
{
	(void)ctx;
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void io_sleep(void *ctx, int ms)
{
	(void)ctx;
	struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
	nanosleep(&ts, NULL);
}

static int parse_id(const char *s, uint32_t *id)
{
	char *end;
	errno = 0;
	unsigned long v = strtoul(s, &end, 0);
	if (!*s || *end || errno || v > 0x1FFFFFFF)
		return -EINVAL;
	*id = v > 0x7FF ? (uint32_t)v | RA_ISOTP_EFF : (uint32_t)v;
	return 0;
}

static int parse_mode(const char *s)
{
	if (!strcmp(s, "workshop"))
		return 1;
	if (!strcmp(s, "drive"))
		return 2;
	if (!strcmp(s, "self-test"))
		return 3;
	return -1;
}

static int parse_int(const char *s, double lo, double hi, double *v)
{
	return ra_cli_parse_double(s, v) || *v < lo || *v > hi ? -EINVAL : 0;
}

/* One option; 1 for "stop: exit with *status". */
static int take_opt(int c, const char *arg, const char *word, struct targs *a, int *status)
{
	double v;
	switch (c) {
	case O_CAN: a->can = arg; return 0;
	case O_KEY: a->key = arg; return 0;
	case O_OUT: a->out = arg; return 0;
	case O_JSON: a->json = true; return 0;
	case O_QUIET: a->quiet = true; return 0;
	case O_NORECHECK: a->no_recheck = true; return 0;
	case O_REQ:
	case O_RESP:
		if (!parse_id(arg, c == O_REQ ? &a->req : &a->resp))
			return 0;
		*status = ra_cli_usage_error("tester", "bad CAN id '%s' (0x7B0, or up to 0x1FFFFFFF for 29-bit)", arg);
		return 1;
	case O_TIMEOUT:
		if (!parse_int(arg, 1, 600000, &v)) {
			a->timeout_ms = (int)v;
			return 0;
		}
		break;
	case O_SWAIT:
	case O_RTIMEOUT:
		if (!parse_int(arg, 0, 86400, &v)) {
			*(c == O_SWAIT ? &a->sensor_wait_s : &a->run_timeout_s) = v;
			return 0;
		}
		break;
	case O_MODE:
		if ((a->mode = parse_mode(arg)) > 0)
			return 0;
		*status = ra_cli_usage_error("tester", "--mode: workshop, drive or self-test, not '%s'", arg);
		return 1;
	case O_HELP:
		fputs(tester_help, stdout);
		*status = RA_EXIT_OK;
		return 1;
	case RA_CLI_OPT_VERSION:
		*status = ra_cli_version();
		return 1;
	default:
		*status = ra_cli_usage_error("tester", "unknown or incomplete option '%s' (see --help)", word);
		return 1;
	}
	*status = ra_cli_usage_error("tester", "bad value '%s'", arg);
	return 1;
}

static int parse_args(int argc, char **argv, struct targs *a, int *status)
{
	*a = (struct targs){.req = 0x7B0, .resp = 0x7B8, .timeout_ms = 1000, .mode = 1, .sensor_wait_s = 60,
			    .run_timeout_s = 900};
	optind = 1;
	opterr = 0;
	int c;
	while ((c = getopt_long(argc, argv, "h", tester_opts, NULL)) != -1)
		if (take_opt(c == 'h' ? O_HELP : c, optarg, argv[optind - 1], a, status))
			return 1;
	static const char *const cmds[] = {"run", "status", "result", "dtc", "clear", "report", "adjust"};
	if (optind == argc) {
		*status = ra_cli_usage_error("tester", "a command is needed: run, status, result, dtc, clear, report or adjust");
		return 1;
	}
	if (optind != argc - 1) {
		*status = ra_cli_usage_error("tester", "one command only (got '%s' after '%s')", argv[argc - 1], argv[optind]);
		return 1;
	}
	a->cmd = argv[optind];
	bool known = false;
	for (size_t k = 0; k < sizeof cmds / sizeof cmds[0]; k++)
		known = known || !strcmp(a->cmd, cmds[k]);
	if (!known)
		*status = ra_cli_usage_error("tester", "unknown command '%s' (run, status, result, dtc, clear, report, adjust)",
					     a->cmd);
	else if (!a->can)
		*status = ra_cli_usage_error("tester", "--can IFACE is needed");
	else if (!strcmp(a->cmd, "report") && !a->out)
		*status = ra_cli_usage_error("tester", "report needs --out DIR");
	else
		return 0;
	return 1;
}

/* --- what went wrong, in a sentence --- */
static const char *service_name(uint8_t sid)
{
	switch (sid) {
	case 0x10: return "DiagnosticSessionControl";
	case 0x14: return "ClearDiagnosticInformation";
	case 0x19: return "ReadDTCInformation";
	case 0x22: return "ReadDataByIdentifier";
	case 0x27: return "SecurityAccess";
	case 0x31: return "RoutineControl";
	case 0x36: return "TransferData";
	case 0x37: return "RequestTransferExit";
	case 0x38: return "RequestFileTransfer";
	default: return "the request";
	}
}

static char id_text[16];
static const char *id_str(uint32_t id)
{
	snprintf(id_text, sizeof id_text, id & RA_ISOTP_EFF ? "0x%08X" : "0x%03X", id & ~RA_ISOTP_EFF);
	return id_text;
}

/* A request's failure on stderr (and in the JSON); the exit status. */
static int fail(struct tctx *x, const char *what, int rc)
{
	char msg[400];
	const struct targs *a = x->a;
	const struct ra_tester *t = &x->t;
	int status = RA_EXIT_USAGE;
	if (rc == -ETIMEDOUT)
		snprintf(msg, sizeof msg, "no answer from %s on %s within %d ms: is radalignd running?", id_str(a->resp), a->can,
			 t->n_pending ? t->tm.p2star_ms : t->tm.p2_ms);
	else if (rc == -EREMOTEIO && t->nrc == 0x33 && !a->key)
		snprintf(msg, sizeof msg, "this vehicle requires SecurityAccess: give --key FILE");
	else if (rc == -EREMOTEIO && (t->nrc == 0x11 || t->nrc == 0x31) && (t->nrc_sid == 0x38 || t->nrc_sid == 0x27))
		snprintf(msg, sizeof msg, "%s: this radalignd does not support %s yet (NRC 0x%02X %s)", what,
			 service_name(t->nrc_sid), t->nrc, ra_tester_nrc_name(t->nrc));
	else if (rc == -EREMOTEIO && t->nrc == 0x22 && t->nrc_sid == 0x38)
		snprintf(msg, sizeof msg, "%s: the vehicle has no such report yet (NRC 0x22 conditionsNotCorrect)", what);
	else if (rc == -EREMOTEIO)
		snprintf(msg, sizeof msg, "%s: %s refused: NRC 0x%02X %s: %s", what, service_name(t->nrc_sid), t->nrc,
			 ra_tester_nrc_name(t->nrc), ra_tester_nrc_sentence(t->nrc));
	else if (rc == -EBADMSG || rc == -EPROTO)
		snprintf(msg, sizeof msg, "%s: a malformed answer from %s", what, id_str(a->resp));
	else if (rc == -ENOTSUP)
		snprintf(msg, sizeof msg, "%s: the file comes compressed or encrypted, which this tester cannot read", what);
	else if (rc == -ECANCELED) {
		snprintf(msg, sizeof msg, "%s: interrupted: the routine was stopped", what);
		status = RA_EXIT_NO_RESULT;
	} else if (rc == -ETIME) {
		snprintf(msg, sizeof msg, "%s: the routine did not finish within %.0f s", what, a->run_timeout_s);
		status = RA_EXIT_NO_RESULT;
	} else
		snprintf(msg, sizeof msg, "%s: %s", what, strerror(-rc));
	fprintf(stderr, "%sradalign tester: %s\n", x->tty && !a->quiet ? "\n" : "", msg);
	if (x->json) {
		cJSON_AddStringToObject(x->json, "error", msg);
		if (rc == -EREMOTEIO)
			cJSON_AddNumberToObject(x->json, "nrc", t->nrc);
	}
	return status;
}

/* The workshop guidance in words: hold still, the next pose, or enough. */
static void guide_text(const struct ra_tester_guidance *g, char *buf, size_t len)
{
	char sig[80] = "";
	if (isfinite(g->pitch_sigma_deg) && isfinite(g->roll_sigma_deg))
		snprintf(sig, sizeof sig, " (pitch sigma %.2f, roll sigma %.2f deg; goal %.2f)", g->pitch_sigma_deg,
			 g->roll_sigma_deg, g->goal_sigma_deg);
	if (g->hold) {
		snprintf(buf, len, "hold still: %u of %u radar pairs at this pose%s", g->pairs, g->pairs_needed, sig);
	} else if (g->enough) {
		snprintf(buf, len, "enough poses (%u)%s: take the target away and keep the vehicle still", g->poses, sig);
	} else if (g->next) {
		struct ra_guidance_pose p = {g->range_m, g->azimuth_deg, g->height_m};
		char where[120];
		ra_guidance_pose_text(&p, g->floor_known, where, sizeof where);
		snprintf(buf, len, "pose %u: place the %s and hold it still%s", g->poses + 1, where, sig);
	} else {
		snprintf(buf, len, "pose %u: place the target and hold it still%s", g->poses + 1, sig);
	}
}

/* The live adjustment's reading in words. */
static void adjust_text(const struct ra_tester_adjust *a, char *buf, size_t len)
{
	char place[120] = "";
	if (isfinite(a->height_m))
		snprintf(place, sizeof place, "the target %.1f m straight ahead, the reflector %.2f m above the floor",
			 a->range_m, a->height_m);
	else
		snprintf(place, sizeof place, "the target %.1f m straight ahead", a->range_m);
	char ang[120] = "";
	if (isfinite(a->pitch_deg))
		snprintf(ang, sizeof ang, "pitch %+.2f +- %.2f deg, yaw change %+.2f +- %.2f deg", a->pitch_deg,
			 a->pitch_sigma_deg, a->yaw_change_deg, a->yaw_sigma_deg);
	if (a->status == 0)
		snprintf(buf, len, "waiting for the radar to see the reflector: %s", place);
	else if (a->status == 2)
		snprintf(buf, len, "the reflector is too near the boresight (%.1f deg): place %s", a->elevation_deg, place);
	else if (a->status == 3 || a->status == 4)
		snprintf(buf, len, "%s: in tolerance, hold still (%.1f s)", ang, a->held_s);
	else if (a->vertical_turns != 0)
		snprintf(buf, len, "%s: turn the vertical screw %s %.1f turns", ang,
			 a->vertical_turns > 0 ? "clockwise" : "counter-clockwise", fabs(a->vertical_turns));
	else if (a->horizontal_turns != 0)
		snprintf(buf, len, "%s: turn the horizontal screw %s %.1f turns (back to the checked aim)", ang,
			 a->horizontal_turns > 0 ? "clockwise" : "counter-clockwise", fabs(a->horizontal_turns));
	else
		snprintf(buf, len, "%s", ang);
}

/* --- progress: one line rewritten on a terminal, a line per change otherwise --- */
static void on_progress(void *ctx, const struct ra_tester_progress *p)
{
	struct tctx *x = ctx;
	if (x->a->quiet)
		return;
	const struct ra_tester_state *st = &p->st;
	int pct = p->phase == RA_TESTER_RUNNING ? p->rec.progress : 0;
	const char *g = ra_tester_guidance(st);
	char gbuf[240];
	if (p->phase == RA_TESTER_RUNNING && p->guide.valid && (st->sensors & 3) == 3) {
		guide_text(&p->guide, gbuf, sizeof gbuf);
		g = gbuf;
	} else if (p->phase == RA_TESTER_RUNNING && p->adj.valid && (st->sensors & 3) == 3) {
		adjust_text(&p->adj, gbuf, sizeof gbuf);
		g = gbuf;
	}
	const char *detail = ra_tester_detail_text(p->phase == RA_TESTER_RUNNING ? p->rec.detail : st->detail);
	char line[320];
	if (p->phase == RA_TESTER_WAIT_SENSORS)
		snprintf(line, sizeof line, "waiting for the sensors (%.0f s): %s", p->elapsed_s, g);
	else if (p->phase == RA_TESTER_STOPPING)
		snprintf(line, sizeof line, "stopping the routine");
	else
		snprintf(line, sizeof line, "%s%s%s%s%s", ra_tester_daemon_state_text(st->daemon_state), *detail ? " (" : "",
			 detail, *detail ? ")" : "", *g ? ": " : "");
	if (x->tty) {
		char bar[21];
		for (int k = 0; k < 20; k++)
			bar[k] = k < pct / 5 ? '#' : '.';
		bar[20] = 0;
		fprintf(stderr, "\r\033[K[%s] %3d%% %s%s", bar, pct, line, p->phase == RA_TESTER_RUNNING ? g : "");
		return;
	}
	if (pct == x->shown_pct && st->daemon_state == x->shown_state && (int)p->phase == x->shown_phase &&
	    st->sensors == x->shown_sensors && (int)p->rec.detail == x->shown_detail && strcmp(g, x->shown_guide) == 0)
		return;
	snprintf(x->shown_guide, sizeof x->shown_guide, "%s", g);
	x->shown_pct = pct, x->shown_state = st->daemon_state, x->shown_phase = (int)p->phase;
	x->shown_sensors = st->sensors, x->shown_detail = p->rec.detail;
	fprintf(stderr, "radalign tester: %3d%% %s%s\n", pct, line, p->phase == RA_TESTER_RUNNING ? g : "");
}

static void end_line(struct tctx *x)
{
	if (x->tty && !x->a->quiet)
		fputc('\n', stderr);
}

static cJSON *num(double v)
{
	return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

static void dtc_status_words(uint8_t s, char *buf, size_t len)
{
	static const char *const bit[] = {"testFailed", "testFailedThisOperationCycle", "pending", "confirmed",
					  "testNotCompletedSinceLastClear", "testFailedSinceLastClear",
					  "testNotCompletedThisOperationCycle", "warningIndicator"};
	size_t at = 0;
	buf[0] = 0;
	for (int k = 0; k < 8 && at < len; k++)
		if (s & (1u << k))
			at += (size_t)snprintf(buf + at, len - at, "%s%s", at ? ", " : "", bit[k]);
}

/* testFailed, pendingDTC, confirmedDTC, testFailedSinceLastClear */
#define FAILED_BITS 0x2D

/* 19 02 FF, shown and into the JSON. 0 or the failure's exit status. */
static int show_dtcs(struct tctx *x)
{
	struct ra_tester_dtc d[RA_TESTER_MAX_DTCS];
	int n = ra_tester_dtcs(&x->t, d, RA_TESTER_MAX_DTCS);
	if (n < 0)
		return fail(x, "DTCs", n);
	cJSON *arr = x->json ? cJSON_AddArrayToObject(x->json, "dtcs") : NULL;
	int quiet_ones = 0; /* supported, not failed: shown in the JSON only */
	for (int i = 0; i < n; i++)
		quiet_ones += !(d[i].status & FAILED_BITS);
	if (!x->a->json)
		printf("DTCs:%s\n", n > quiet_ones ? "" : " none failed");
	for (int i = 0; i < n; i++) {
		char code[9], words[200];
		ra_dtc_format(d[i].code, code);
		int k = ra_dtc_find(d[i].code);
		const char *name = k >= 0 ? ra_dtc_name((enum ra_dtc)k) : "unknown DTC";
		dtc_status_words(d[i].status, words, sizeof words);
		if (!x->a->json && (d[i].status & FAILED_BITS))
			printf("  %s %s (status 0x%02X: %s)\n", code, name, d[i].status, words);
		if (arr) {
			cJSON *o = cJSON_CreateObject();
			cJSON_AddStringToObject(o, "dtc", code);
			cJSON_AddStringToObject(o, "name", name);
			cJSON_AddNumberToObject(o, "status", d[i].status);
			cJSON_AddItemToArray(arr, o);
		}
	}
	return 0;
}

static void show_angles(struct tctx *x, uint8_t verdict, double p, double r, double sp, double sr)
{
	char corr[300];
	ra_tester_correction(p, r, corr, sizeof corr);
	if (!x->a->json) {
		printf("verdict: %s\n", ra_tester_verdict_text(verdict));
		if (isfinite(p))
			printf("pitch %+.2f +- %.2f deg, roll %+.2f +- %.2f deg (positive pitch: boresight below the horizon)\n",
			       p, sp, r, sr);
		if (isfinite(p) && verdict != 0)
			printf("correction: %s\n", corr);
	}
	if (x->json) {
		cJSON_AddStringToObject(x->json, "verdict", ra_tester_verdict_text(verdict));
		cJSON_AddItemToObject(x->json, "pitch_deg", num(p));
		cJSON_AddItemToObject(x->json, "roll_deg", num(r));
		cJSON_AddItemToObject(x->json, "pitch_sigma_deg", num(sp));
		cJSON_AddItemToObject(x->json, "roll_sigma_deg", num(sr));
		if (isfinite(p))
			cJSON_AddStringToObject(x->json, "correction", corr);
	}
}

/* The stored result's yaw (DID 0xA105; a daemon without it refuses: nothing
 * is said), which can be what made the verdict FAIL. */
static void show_yaw(struct tctx *x)
{
	struct ra_tester_yaw y;
	if (ra_tester_read_yaw(&x->t, &y) || y.verdict == 0xFF)
		return;
	char line[160];
	if (y.verdict == 0xFE)
		snprintf(line, sizeof line, "yaw not measured (the layout has no radial velocity)");
	else if (isfinite(y.yaw_deg))
		snprintf(line, sizeof line, "yaw %s: %+.2f +- %.2f deg against the thrust line (positive: boresight left of it)",
			 ra_tester_verdict_text(y.verdict), y.yaw_deg, y.sigma_deg);
	else
		snprintf(line, sizeof line, "yaw INCONCLUSIVE: the drive could not give it (a turn, too slow or too short)");
	if (!x->a->json)
		printf("%s\n", line);
	if (x->json) {
		cJSON *o = cJSON_AddObjectToObject(x->json, "yaw");
		cJSON_AddStringToObject(o, "verdict", y.verdict == 0xFE ? "not measured" : ra_tester_verdict_text(y.verdict));
		cJSON_AddItemToObject(o, "yaw_deg", num(y.yaw_deg));
		cJSON_AddItemToObject(o, "sigma_deg", num(y.sigma_deg));
	}
}

static void show_result(struct tctx *x, const struct ra_tester_result *res)
{
	show_angles(x, res->verdict, res->pitch_deg, res->roll_deg, res->pitch_sigma_deg, res->roll_sigma_deg);
	if (res->verdict != 0xFF)
		show_yaw(x);
	static const char *const val[] = {"current", "previous (a re-check is running or was interrupted)"};
	const char *v = res->validity < 2 ? val[res->validity] : "none";
	if (!x->a->json && res->verdict != 0xFF)
		printf("target poses %u, drive revolutions %u, result %s, at %lu (Unix time)\n", res->n_poses, res->n_ground, v,
		       (unsigned long)res->time);
	if (x->json) {
		cJSON_AddNumberToObject(x->json, "poses", res->n_poses);
		cJSON_AddNumberToObject(x->json, "drive_revolutions", res->n_ground);
		cJSON_AddNumberToObject(x->json, "time", res->time);
		cJSON_AddStringToObject(x->json, "validity", res->validity < 2 ? (res->validity ? "previous" : "current") : "none");
	}
}

/* One file by RequestFileTransfer into DIR, atomically. */
static int fetch_file(struct tctx *x, const char *name)
{
	struct ra_tester_file f;
	int rc = ra_tester_file_open(&x->t, name, &f);
	if (rc)
		return fail(x, name, rc);
	if (f.size > 64u << 20) {
		fprintf(stderr, "radalign tester: %s: %llu bytes is more than a report can be\n", name, (unsigned long long)f.size);
		return RA_EXIT_USAGE;
	}
	uint8_t *buf = malloc(f.size ? (size_t)f.size : 1);
	if (!buf)
		return fail(x, name, -ENOMEM);
	rc = ra_tester_file_read(&x->t, &f, buf, (size_t)f.size);
	char err[300];
	if (!rc && ra_write_atomic(x->a->out, name, buf, (size_t)f.size, err, sizeof err)) {
		fprintf(stderr, "radalign tester: %s\n", err);
		free(buf);
		return RA_EXIT_USAGE;
	}
	free(buf);
	if (rc)
		return fail(x, name, rc);
	if (!x->a->json && !x->a->quiet)
		fprintf(stderr, "radalign tester: %s: %llu bytes into %s/%s\n", name, (unsigned long long)f.size, x->a->out, name);
	return 0;
}

static int cmd_report(struct tctx *x)
{
	int rc = ra_tester_session(&x->t, 0x03);
	if (rc)
		return fail(x, "extended session", rc);
	if (mkdir(x->a->out, 0755) && errno != EEXIST) {
		fprintf(stderr, "radalign tester: %s: %s\n", x->a->out, strerror(errno));
		return RA_EXIT_USAGE;
	}
	int st = fetch_file(x, "report.json");
	if (!st)
		st = fetch_file(x, "report.html");
	if (x->json)
		cJSON_AddBoolToObject(x->json, "report_fetched", !st);
	return st;
}

static int run_mode(struct tctx *x, int mode)
{
	struct ra_tester_record rec;
	struct ra_tester_result res;
	int rc = ra_tester_run(&x->t, (uint8_t)mode, on_progress, x, &rec, &res);
	end_line(x);
	if (rc)
		return fail(x, "run", rc);
	int status = ra_tester_exit_status(&rec);
	const char *detail = ra_tester_detail_text(rec.detail);
	if (!x->a->json)
		printf("routine %s (%s)%s%s\n", ra_tester_routine_state_text(rec.state), ra_tester_mode_text((uint8_t)mode),
		       *detail ? ": " : "", detail);
	if (x->json) {
		cJSON_AddStringToObject(x->json, "routine", ra_tester_routine_state_text(rec.state));
		cJSON_AddStringToObject(x->json, "mode", ra_tester_mode_text((uint8_t)mode));
		cJSON_AddStringToObject(x->json, "detail", detail);
	}
	if (rec.state == 2)
		show_result(x, &res);
	else
		show_angles(x, 0xFF, NAN, NAN, NAN, NAN);
	/* the verdict stands even when the DTCs or the report cannot be read
	 * (each says so): the exit status is the routine's */
	show_dtcs(x);
	if (x->a->out)
		cmd_report(x);
	ra_tester_session(&x->t, 0x01); /* leave the vehicle in its default session */
	return status;
}

/* The adjustment (mode 4), then the workshop routine's re-check. */
static int cmd_run(struct tctx *x)
{
	return run_mode(x, x->a->mode);
}

static int cmd_adjust(struct tctx *x)
{
	struct ra_tester_record rec;
	struct ra_tester_result res;
	int rc = ra_tester_run(&x->t, 4, on_progress, x, &rec, &res);
	end_line(x);
	if (rc)
		return fail(x, "adjust", rc);
	bool done = rec.state == 2;
	if (!x->a->json)
		printf("adjustment %s%s\n", ra_tester_routine_state_text(rec.state),
		       done ? ": in tolerance" : "");
	if (x->json)
		cJSON_AddStringToObject(x->json, "adjustment", ra_tester_routine_state_text(rec.state));
	if (!done || x->a->no_recheck) {
		ra_tester_session(&x->t, 0x01);
		return done ? RA_EXIT_OK : 4;
	}
	if (!x->a->json)
		printf("re-check: the workshop routine\n");
	return run_mode(x, 1);
}

static int cmd_status(struct tctx *x)
{
	struct ra_tester_state st;
	int rc = ra_tester_read_state(&x->t, &st);
	if (rc)
		return fail(x, "status", rc);
	const char *detail = ra_tester_detail_text(st.detail), *g = ra_tester_guidance(&st);
	if (!x->a->json)
		printf("daemon %s; routine %s (mode %s), %u%%%s%s\nsensors streaming: radar %s, LiDAR %s\n%s%s",
		       ra_tester_daemon_state_text(st.daemon_state), ra_tester_routine_state_text(st.routine_state),
		       ra_tester_mode_text(st.mode), st.progress, *detail ? ": " : "", detail, st.sensors & 1 ? "yes" : "no",
		       st.sensors & 2 ? "yes" : "no", g, *g ? "\n" : "");
	if (x->json) {
		cJSON_AddStringToObject(x->json, "daemon_state", ra_tester_daemon_state_text(st.daemon_state));
		cJSON_AddStringToObject(x->json, "routine", ra_tester_routine_state_text(st.routine_state));
		cJSON_AddStringToObject(x->json, "mode", ra_tester_mode_text(st.mode));
		cJSON_AddNumberToObject(x->json, "progress", st.progress);
		cJSON_AddStringToObject(x->json, "detail", detail);
		cJSON_AddBoolToObject(x->json, "radar_streaming", st.sensors & 1);
		cJSON_AddBoolToObject(x->json, "lidar_streaming", (st.sensors & 2) != 0);
		cJSON_AddStringToObject(x->json, "guidance", g);
	}
	return RA_EXIT_OK;
}

static int cmd_result(struct tctx *x)
{
	struct ra_tester_result res;
	int rc = ra_tester_read_result(&x->t, &res);
	if (rc)
		return fail(x, "result", rc);
	show_result(x, &res);
	struct ra_tester_record rec = {.state = 2, .verdict = res.verdict};
	return ra_tester_exit_status(&rec);
}

static int cmd_clear(struct tctx *x)
{
	int rc = ra_tester_session(&x->t, 0x03);
	if (!rc)
		rc = ra_tester_clear(&x->t);
	if (rc)
		return fail(x, "clear", rc);
	if (!x->a->json)
		printf("DTCs cleared\n");
	return RA_EXIT_OK;
}

static int open_transport(struct tctx *x)
{
	struct ra_isotp_opts o;
	ra_isotp_opts_default(&o);
	o.rx_id = x->a->resp;
	o.tx_id = x->a->req;
	o.tx_wait_ms = 50;
	int rc = ra_isotp_open(&x->tp, x->a->can, &o);
	if (rc) {
		fprintf(stderr, "radalign tester: ISO-TP on %s: %s\n", x->a->can,
			rc == -EAFNOSUPPORT ? "this kernel has no CAN ISO-TP support (modprobe can-isotp)" : strerror(-rc));
		return RA_EXIT_USAGE;
	}
	struct ra_tester_io io = {.send = io_send, .recv = io_recv, .now = io_now, .sleep_ms = io_sleep, .ctx = &x->tp};
	ra_tester_init(&x->t, &io);
	x->t.tm.p2_ms = x->a->timeout_ms;
	x->t.tm.sensor_wait_s = x->a->sensor_wait_s;
	x->t.tm.run_timeout_s = x->a->run_timeout_s;
	x->t.cancel = &interrupted;
	return 0;
}

/* The key file: its bytes are the HMAC key. Readable by others: said. */
static int load_key(struct tctx *x)
{
	char err[300];
	size_t len;
	struct stat sb;
	x->keybuf = (uint8_t *)ra_read_file_alloc(x->a->key, 4096, &len, err, sizeof err);
	if (!x->keybuf) {
		fprintf(stderr, "radalign tester: --key: %s\n", err);
		return RA_EXIT_USAGE;
	}
	if (!stat(x->a->key, &sb) && (sb.st_mode & 077))
		fprintf(stderr, "radalign tester: warning: the key file %s is readable by others (chmod 600 it)\n", x->a->key);
	x->t.key = x->keybuf;
	x->t.key_len = len;
	return 0;
}

static int dispatch(struct tctx *x)
{
	const char *c = x->a->cmd;
	if (!strcmp(c, "run"))
		return cmd_run(x);
	if (!strcmp(c, "status"))
		return cmd_status(x);
	if (!strcmp(c, "result"))
		return cmd_result(x);
	if (!strcmp(c, "dtc"))
		return show_dtcs(x);
	if (!strcmp(c, "clear"))
		return cmd_clear(x);
	if (!strcmp(c, "adjust"))
		return cmd_adjust(x);
	return cmd_report(x);
}

int ra_cli_tester(int argc, char **argv)
{
	static struct tctx x;
	struct targs a;
	int status;
	if (parse_args(argc, argv, &a, &status))
		return status;
	memset(&x, 0, sizeof x);
	x.a = &a;
	x.tty = isatty(STDERR_FILENO) == 1;
	x.shown_pct = x.shown_state = x.shown_phase = -1;
	if ((status = open_transport(&x)))
		return status;
	if (a.key && (status = load_key(&x))) {
		x.tp.ops->close(&x.tp);
		return status;
	}
	struct sigaction sa = {.sa_handler = on_sigint};
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	if (a.json) {
		x.json = cJSON_CreateObject();
		cJSON_AddStringToObject(x.json, "command", a.cmd);
		cJSON_AddStringToObject(x.json, "interface", a.can);
	}
	status = dispatch(&x);
	if (x.json) {
		cJSON_AddNumberToObject(x.json, "exit_status", status);
		char *s = cJSON_PrintUnformatted(x.json);
		if (s)
			puts(s);
		free(s);
		cJSON_Delete(x.json);
	}
	x.tp.ops->close(&x.tp);
	if (x.keybuf) {
		explicit_bzero(x.keybuf, x.t.key_len);
		free(x.keybuf);
	}
	return status;
}
