#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""radalignd's routine report is radalign check's on the same recordings:
every key the same but the run's id, the program and the times. Exit 0 and
the differing keys on stdout, or exit 1 with the others.

usage: same_report.py CHECK_REPORT.json DAEMON_REPORT.json [more daemon reports: refused]
"""
import json
import sys

ALLOWED = {"run_id", "program", "header.time_utc", "header.time_local"}


def differing(x, y, p=""):
    """The dotted keys where x and y differ (a key in one only counts)."""
    if isinstance(x, dict) and isinstance(y, dict):
        out = []
        for k in sorted(set(x) | set(y)):
            out += [p + k] if k not in x or k not in y else differing(x[k], y[k], p + k + ".")
        return out
    return [] if x == y else [p[:-1]]


def main(argv):
    if len(argv) != 3:
        print("one routine, one report: %s" % argv[2:])
        return 1
    c, d = json.load(open(argv[1])), json.load(open(argv[2]))
    if (c.get("program"), d.get("program")) != ("radalign check", "radalignd"):
        print("programs: %s, %s" % (c.get("program"), d.get("program")))
        return 1
    diff = set(differing(c, d))
    if not diff <= ALLOWED:
        print("the daemon's report differs from check's in %s" % sorted(diff - ALLOWED))
        return 1
    print("the daemon's report.json is radalign check's but for %s" % ", ".join(sorted(diff)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
