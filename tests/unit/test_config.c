/* SPDX-License-Identifier: Apache-2.0 */
/* The configuration's refusals (issue 18, Config): broken configurations,
 * each with the message a user must see: where the JSON stops being JSON
 * (line and column), text after the value, a fraction for an integer
 * naming its JSON path, a directory or a binary file given as the config.
 * And what must still be accepted beside them. */
#include "harness.h"
#include "radalign/config.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const struct {
	const char *json, *want;
} broken[] = {
	/* not JSON: where it stops */
	{"{\"daemon\": }", "config: not valid JSON at line 1, column 12: near '}'"},
	{"{\n  \"daemon\": {\n    \"min_poses\": 7,,\n  }\n}", "config: not valid JSON at line 3, column "},
	{"   \n\n  {\"daemon\": 5", "not valid JSON at line 3, column "},
	{"", "config: not valid JSON at line 1, column 1: the file ends there"},
	{"{\"radar\": ", "not valid JSON at line 1, column 11: the file ends there"},
	{"{\"guidance\": {\"range_min_m\": 6, \"range_max_m\": 3}}", "guidance: a maximum is below its minimum"},
	{"{\"guidance\": {\"rcs_drop_max_db\": 3}}", "rcs_drop_max_db"},
	{"{\"radar\": {\"layout\": \"srr208\"}", "not valid JSON at line 1, column "},
	{"[1 2]", "not valid JSON at line 1, column 4: near '2]'"},
	{"{'radar': {}}", "not valid JSON at line 1, column 3: near 'radar'"},
	{"{\"daemon\": {\"drive_s\": tru}}", "not valid JSON at line 1, column 24: near 'tru}}'"},
	{"{\"daemon\": {\"drive_s\": 1.2.3}}", "not valid JSON at line 1, column "},
	/* text after the value */
	{"{\"daemon\": {}} x", "config: text after the JSON value at line 1, column 16: near 'x'"},
	{"{}\n{}", "text after the JSON value at line 2, column 1: near '{}'"},
	{"{\"radar\": {}}}", "text after the JSON value at line 1, column 14: near '}'"},
	{"{} // a comment", "text after the JSON value at line 1, column 4"},
	/* a fraction for an integer, named by its JSON path */
	{"{\"daemon\": {\"min_poses\": 7.9}}", "daemon.min_poses: expected an integer, not 7.9"},
	{"{\"daemon\": {\"lidar_port\": 2368.5}}", "daemon.lidar_port: expected an integer, not 2368.5"},
	{"{\"daemon\": {\"bootstrap\": 10.25}}", "daemon.bootstrap: expected an integer, not 10.25"},
	{"{\"radar\": {\"sensor_id\": 1.5}}", "radar.sensor_id: expected an integer, not 1.5"},
	{"{\"registration\": {\"min_fixes\": 3.5}}", "registration.min_fixes: expected an integer, not 3.5"},
	{"{\"registration\": {\"min_pairs\": 2.2}}", "registration.min_pairs: expected an integer, not 2.2"},
	{"{\"registration\": {\"camera\": {\"min_fixes\": 7.5}}}", "registration.camera.min_fixes: expected an integer"},
	{"{\"daemon\": {\"gpio\": {\"line\": 2.5}}}", "daemon.gpio.line: expected an integer, not 2.5"},
	{"{\"target\": {\"pattern_rows\": 4.5}}", "target.pattern_rows: expected an integer, not 4.5"},
	/* numbers: types and ranges */
	{"{\"daemon\": {\"min_poses\": \"7\"}}", "daemon.min_poses: expected a number"},
	{"{\"daemon\": {\"min_poses\": 3}}", "daemon.min_poses: 3 is out of range [7, "},
	{"{\"daemon\": {\"min_poses\": 1e400}}", "daemon.min_poses: inf is out of range"},
	{"{\"daemon\": {\"lidar_port\": 0}}", "daemon.lidar_port: 0 is out of range [1, 65535]"},
	/* the yaw's (check section) */
	{"{\"check\": {\"yaw_tolerance_deg\": 0}}", "check.yaw_tolerance_deg: 0 is out of range [0.01, 45]"},
	{"{\"check\": {\"yaw_required\": 1}}", "check.yaw_required: expected true or false"},
	{"{\"check\": {\"yaw_tolerence_deg\": 1}}", "check.yaw_tolerence_deg: unknown key"},
	{"{\"check\": {\"yaw_axle_distance_m\": 25}}", "check.yaw_axle_distance_m: 25 is out of range [0, 20]"},
	{"{\"check\": {\"yaw_max_curve_bias_share\": 0}}", "check.yaw_max_curve_bias_share: 0 is out of range [0.01, 1]"},
	/* the shape, the keys, the strings */
	{"[]", "config: expected an object"},
	{"{\"colour\": 1}", "config.colour: unknown key"},
	{"{\"daemon\": {\"colour\": 1}}", "daemon.colour: unknown key"},
	{"{\"calibration\": {\"model\": \"quartic\"}}", "calibration.model: expected \"auto\", \"paper\" or \"azimuth\""},
	{"{\"calibration\": {\"model\": 1}}", "calibration.model: expected \"auto\""},
	{"{\"daemon\": {\"state_dir\": \"relative\"}}", "daemon.state_dir: expected an absolute path"},
	{"{\"daemon\": {\"state_dir\": \"\"}}", "daemon.state_dir: expected a non-empty string"},
	{"{\"daemon\": {\"can_interface\": \"can 0\"}}", "daemon.can_interface: 'can 0' is not an interface name"},
	{"{\"daemon\": {\"lidar_source\": \"10.0.0.300\"}}", "daemon.lidar_source: '10.0.0.300' is not an IPv4 address"},
	{"{\"daemon\": {\"uds\": {\"physical_request_id\": -1}}}", "daemon.uds.physical_request_id: not a CAN identifier"},
	{"{\"lidar\": {\"model\": \"hdl64\"}}", "lidar.model: expected \"auto\", \"hdl32e\" or \"vlp16\""},
	{"{\"radar\": {\"layout\": 208}}", "radar.layout: expected a non-empty string"},
	{"{\"radar\": {\"detection_floor_dbsm\": \"on\"}}", "radar.detection_floor_dbsm: expected \"auto\", \"off\""},
	{"{\"vehicle\": {\"vin\": \"1HGCM82633A00435O\"}}", "vehicle.vin: expected 17 characters"},
	{"{\"camera_target\": {\"min_range_m\": 50, \"max_range_m\": 10}}", "camera_target.min_range_m: must be below"},
	{"{\"daemon\": 5}", "daemon: expected an object"},
};

static void test_broken(void)
{
	struct ra_config c;
	char err[600];
	size_t n = sizeof broken / sizeof broken[0];
	CHECK(n >= 30, "%zu broken configurations", n);
	for (size_t i = 0; i < n; i++) {
		ra_config_default(&c);
		strcpy(err, "(none)");
		int rc = ra_config_parse(broken[i].json, &c, err, sizeof err);
		CHECK(rc == -EINVAL && strstr(err, broken[i].want), "case %zu '%s': rc %d, '%s', want '%s'", i, broken[i].json,
		      rc, err, broken[i].want);
	}
}

/* What the refusals must not catch. */
static void test_accepted(void)
{
	struct ra_config c;
	char err[600] = "";
	static const char *const good[] = {
		"{}",
		"  {}  \n\n\t",
		"{\"daemon\": {\"min_poses\": 7.0, \"lidar_port\": 2368, \"bootstrap\": 0}}",
		"{\"daemon\": {\"min_poses\": 1e1}}",
		"{\"daemon\": {\"drive_s\": 12.5, \"status_frame\": {\"period_ms\": 12.5}}}",
		"{\n \"comment\": \"a workshop's\",\n \"radar\": {\"sensor_id\": 3}\n}\n",
	};
	for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
		ra_config_default(&c);
		CHECK(ra_config_parse(good[i], &c, err, sizeof err) == 0, "good case %zu: %s", i, err);
	}
	ra_config_default(&c);
	CHECK(ra_config_parse("{\"daemon\": {\"min_poses\": 9}}", &c, err, sizeof err) == 0 && c.daemon.min_poses == 9,
	      "min_poses 9 read");
	CHECK(ra_config_read_file("systemd/radalign.json", &c, err, sizeof err) == 0, "the shipped config: %s", err);
	/* step 2's curve (issue #21): by the data unless the config says */
	ra_config_default(&c);
	CHECK(c.rcs_curve == RA_RCS_CURVE_AUTO, "model auto by default");
	static const char *const curves[] = {"auto", "paper", "azimuth"};
	for (int k = 0; k < 3; k++) {
		char j[96];
		snprintf(j, sizeof j, "{\"calibration\": {\"model\": \"%s\"}}", curves[k]);
		ra_config_default(&c);
		CHECK(ra_config_parse(j, &c, err, sizeof err) == 0 && (int)c.rcs_curve == k, "model %s: %s", curves[k], err);
	}
}

static void put(const char *path, const char *bytes, size_t n)
{
	FILE *f = fopen(path, "wb");
	if (f) {
		fwrite(bytes, 1, n, f);
		fclose(f);
	}
}

/* The file itself: each message starts with its path. */
static void test_files(void)
{
	char dir[] = "/tmp/radalign-config-XXXXXX", p[600], want[700], err[800];
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	struct ra_config c;
	struct {
		const char *name, *want;
		int rc;
	} cases[] = {
		{"", "is a directory, not a configuration file", -EISDIR},
		{"missing.json", "No such file or directory", -ENOENT},
		{"nul.json", "config: a NUL byte at offset 2: not a text file", -EINVAL},
		{"big.json", "larger than 1 MiB", -EFBIG},
		{"lines.json", "config: not valid JSON at line 2, column 13: near ','", -EINVAL},
		{"frac.json", "daemon.min_poses: expected an integer, not 7.9", -EINVAL},
	};
	snprintf(p, sizeof p, "%s/nul.json", dir);
	put(p, "{}\0{\"x\": 1}", 11);
	snprintf(p, sizeof p, "%s/big.json", dir);
	size_t big = (1u << 20) + 10;
	char *b = malloc(big);
	if (b) {
		memset(b, ' ', big);
		b[0] = '{', b[big - 1] = '}';
		put(p, b, big);
		free(b);
	}
	snprintf(p, sizeof p, "%s/lines.json", dir);
	put(p, "{\n  \"daemon\": ,\n}\n", 18);
	snprintf(p, sizeof p, "%s/frac.json", dir);
	put(p, "{\"daemon\": {\"min_poses\": 7.9}}\n", 31);
	for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
		snprintf(p, sizeof p, "%s%s%s", dir, cases[i].name[0] ? "/" : "", cases[i].name);
		snprintf(want, sizeof want, "%s: ", p);
		ra_config_default(&c);
		strcpy(err, "(none)");
		int rc = ra_config_read_file(p, &c, err, sizeof err);
		CHECK(rc == cases[i].rc && !strncmp(err, want, strlen(want)) && strstr(err, cases[i].want),
		      "file %s: rc %d '%s', want %d '%s'", p, rc, err, cases[i].rc, cases[i].want);
		if (cases[i].name[0])
			unlink(p);
	}
	CHECK(rmdir(dir) == 0, "only our files were left");
}

int main(void)
{
	test_broken();
	test_accepted();
	test_files();
	return t_finish();
}
