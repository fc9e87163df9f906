/* SPDX-License-Identifier: Apache-2.0 */
/* daemon/reports: each routine's report in its own directory named by its
 * UTC start (a suffix for a second one in the same second), written whole
 * (no temporary left), the newest found, the oldest beyond `keep` removed,
 * a crash's temporaries swept; the files are radalign check's writer's. */
#include "harness.h"

#include "daemon/reports.h"
#include "output/report.h"

#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char state[256];

static int count(const char *prefix)
{
	char path[400];
	snprintf(path, sizeof path, "%s/reports", state);
	DIR *d = opendir(path);
	int n = 0;
	for (struct dirent *e; d && (e = readdir(d));)
		n += !strncmp(e->d_name, prefix, strlen(prefix));
	if (d)
		closedir(d);
	return n;
}

static bool exists(const char *name, const char *file)
{
	char path[600];
	struct stat st;
	snprintf(path, sizeof path, "%s/reports/%s%s%s", state, name, file ? "/" : "", file ? file : "");
	return stat(path, &st) == 0;
}

int main(void)
{
	snprintf(state, sizeof state, "/tmp/test_reports.XXXXXX");
	CHECK(mkdtemp(state) != NULL, "a state directory");
	/* a run that stopped short before reading anything: the smallest report */
	static struct ra_check_result r;
	static struct ra_check_outcome o;
	o.stopped = RA_CHECK_TOO_FEW_POSES;
	snprintf(o.message, sizeof o.message, "3 target poses registered, 7 needed");
	r.outcome = &o;
	r.config = "cfg.json", r.can = "can0", r.lidar = "udp:2368";
	r.header.program = "radalignd";
	char name[RA_REPORT_NAME_MAX], err[600];
	CHECK(ra_reports_latest(state, name) == 0 && name[0] == 0, "no reports directory: none, no error");
	/* 2025-01-02T03:04:05Z */
	const int64_t t0 = 1735787045;
	CHECK(ra_reports_write(state, t0, &r, name, err, sizeof err) == 0, "write: %s", err);
	CHECK(!strcmp(name, "routine-20250102T030405Z"), "named by the UTC start: %s", name);
	CHECK(exists(name, "report.json") && exists(name, "report.html"), "both files");
	CHECK(ra_reports_write(state, t0, &r, name, err, sizeof err) == 0, "write: %s", err);
	CHECK(!strcmp(name, "routine-20250102T030405Z-02"), "the same second: a suffix, %s", name);
	char js[8192];
	snprintf(err, sizeof err, "%s/reports/%s/report.json", state, name);
	FILE *f = fopen(err, "r");
	size_t n = f ? fread(js, 1, sizeof js - 1, f) : 0;
	js[n] = 0;
	if (f)
		fclose(f);
	CHECK(strstr(js, "\"program\":\t\"radalignd\"") && strstr(js, "\"reason\":\t\"too_few_poses\""),
	      "radalign check's report.json, the daemon's program: %.200s", js);
	for (int k = 1; k <= 5; k++)
		CHECK(ra_reports_write(state, t0 + 3600 * k, &r, name, err, sizeof err) == 0, "write %d: %s", k, err);
	CHECK(count("routine-") == 7 && count(".tmp-") == 0, "7 routines, no temporary");
	CHECK(ra_reports_latest(state, name) == 0 && !strcmp(name, "routine-20250102T080405Z"), "the newest: %s", name);
	CHECK(ra_reports_prune(state, 5, err, sizeof err) == 2, "two removed");
	CHECK(count("routine-") == 5, "5 kept");
	CHECK(!exists("routine-20250102T030405Z", NULL) && !exists("routine-20250102T030405Z-02", NULL),
	      "the oldest two went");
	CHECK(exists("routine-20250102T040405Z", "report.json") && exists("routine-20250102T080405Z", "report.json"),
	      "the newest five stay");
	CHECK(ra_reports_prune(state, 5, err, sizeof err) == 0, "nothing more to remove");
	/* a crash's temporary: swept; and never taken for the newest */
	snprintf(err, sizeof err, "%s/reports/.tmp-routine-20300101T000000Z", state);
	CHECK(mkdir(err, 0755) == 0, "a leftover temporary");
	snprintf(err + strlen(err), sizeof err - strlen(err), "/report.html");
	f = fopen(err, "w");
	if (f)
		fclose(f);
	CHECK(ra_reports_latest(state, name) == 0 && !strcmp(name, "routine-20250102T080405Z"), "not the temporary: %s", name);
	CHECK(ra_reports_sweep(state) == 1 && count(".tmp-") == 0, "swept");
	/* keep 1 */
	CHECK(ra_reports_prune(state, 1, err, sizeof err) == 4 && count("routine-") == 1, "keep 1");
	/* a write that cannot be done leaves nothing */
	char bad[300];
	snprintf(bad, sizeof bad, "%s/nowhere/deeper", state);
	CHECK(ra_reports_write(bad, t0, &r, name, err, sizeof err) < 0 && name[0] == 0, "no state dir: an error");
	CHECK(ra_reports_prune(state, 0, err, sizeof err) == 1 && count("routine-") == 0, "keep 0: all");
	snprintf(err, sizeof err, "rm -rf '%s'", state);
	CHECK(system(err) == 0, "cleaned up");
	return t_finish();
}
