#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""radalign check's report.json against a radalignd result.json (the state
directory's, or a recording's copy): the six calibration parameters, pitch,
roll, their sigmas and the verdict must agree to 1e-9 (#13, the same answer).
Prints the largest difference of each; exit status 1 when one is beyond.

usage: same_answer.py REPORT_JSON RESULT_JSON [LABEL]
"""
import json
import math
import sys

VERDICTS = ["PASS", "FAIL", "INCONCLUSIVE", "NONE"]  # enum ra_verdict_status


def compare(report, result):
    c, r = json.load(open(report)), json.load(open(result))
    fin = c["calibration"]["final"]
    want = [fin[k]["value"] * (math.pi / 180 if k.startswith("theta") else 1)
            for k in ("p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x")]
    v = c["verdict"]
    d = {
        "calibration": max(abs(a - b) for a, b in zip(r["calibration"], want)),
        "pitch": abs(r["pitch_deg"] - v["pitch_deg"]),
        "roll": abs(r["roll_deg"] - v["roll_deg"]),
        "pitch_sigma": abs(r["pitch_sigma_deg"] - v["pitch_sigma_deg"]),
        "roll_sigma": abs(r["roll_sigma_deg"] - v["roll_sigma_deg"]),
    }
    verdicts = (VERDICTS[r["verdict"]], v["status"])
    counts = ((r["n_poses"], r["n_ground"]), (c["correspondences"], c["ground"]["used"]))
    return d, verdicts, counts, v


def main():
    d, verdicts, counts, v = compare(sys.argv[1], sys.argv[2])
    label = sys.argv[3] if len(sys.argv) > 3 else "check vs daemon"
    print("%s: %s (daemon) %s (check), pitch %+.6f roll %+.6f deg; max |diff|: %s; poses/ground %s vs %s" % (
        label, verdicts[0], verdicts[1], v["pitch_deg"], v["roll_deg"],
        ", ".join("%s %.1e" % kv for kv in d.items()), counts[0], counts[1]))
    ok = all(x < 1e-9 for x in d.values()) and verdicts[0] == verdicts[1] and counts[0] == counts[1]
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
