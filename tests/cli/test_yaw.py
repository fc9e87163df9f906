#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The yaw's short test for make check (the statistics are tests/bench/bench_yaw.py,
make bench). Four small simulated sessions (tests/data/scenarios/yaw.json, a level
radar so that pitch and roll PASS):

- a straight drive with the radar yawed 2 deg and a 0.2 deg thrust angle: yaw within
  4 sigma + 0.05 deg of truth.json's yaw against the thrust line, yaw FAIL, the
  correction says turn it right, and the verdict is FAIL through the yaw; radalignd's
  routine on the recording gives the same yaw section; with
  check.yaw_tolerance_deg 3 the yaw and the verdict PASS; with a layout file without
  range_rate "yaw not measured (layout has no radial velocity)" and the verdict PASS;
- a circle (a turn), a drive at 0.6 m/s (too slow) and one of 15 m (too short): the yaw
  INCONCLUSIVE with that reason, the verdict pitch and roll's (PASS), and INCONCLUSIVE
  with check.yaw_required.

usage: test_yaw.py BUILD_DIR        (ends "N passed, N failed")
"""
import glob
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(HERE, "..", "bench"))
import bench_yaw as by  # noqa: E402

passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL: " + what)


def scenario(seed, **drive):
    s = by.base()
    s["seed"] = seed
    s["radar"]["mount"].update({"pitch_deg": 0.2, "roll_deg": 0.1})
    s["drive"].update(drive)
    return s


def recheck(build, tmp, name, cfg):
    """The session name checked again with the config cfg (a dict over the shipped one)."""
    base = json.load(open(os.path.join(ROOT, "systemd/radalign.json")))
    for k, v in cfg.items():
        base.setdefault(k, {}).update(v)
    cf = os.path.join(tmp, name + "-cfg.json")
    json.dump(base, open(cf, "w"))
    d = os.path.join(tmp, name)
    out = os.path.join(d, "out2")
    r = subprocess.run([os.path.join(build, "radalign"), "check", "--quiet", "--config", cf, "--can",
                        os.path.join(d, "radar.log"), "--lidar", os.path.join(d, "lidar.pcap"), "--out", out,
                        "--bootstrap", "0"], stdout=subprocess.PIPE, text=True)
    return r, json.load(open(os.path.join(out, "report.json")))


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    with tempfile.TemporaryDirectory() as tmp:
        s = scenario(41, thrust_angle_deg=0.2)
        s["radar"]["mount"]["yaw_deg"] = 2.0
        truth, rep = by.run_session(build, tmp, "straight", s)
        y, t = rep["yaw"], truth["radar_yaw"]["yaw_thrust_deg"]
        check(abs(t - 1.8) < 0.01, "truth's yaw against the thrust line %.4f (mount 2, thrust 0.2)" % t)
        check(y["measured"] and abs(y["yaw_deg"] - t) <= 4 * y["yaw_sigma_deg"] + 0.05,
              "yaw %s +- %s against truth %.3f" % (y.get("yaw_deg"), y.get("yaw_sigma_deg"), t))
        check(0 < y["yaw_sigma_deg"] < 0.2, "sigma %s" % y.get("yaw_sigma_deg"))
        check(y["status"] == "FAIL" and "right" in y.get("correction", ""), "yaw %s, %s" % (y["status"], y.get("correction")))
        check(rep["verdict"]["status"] == "FAIL", "verdict %s (pitch/roll level, the yaw 1.8 deg)" % rep["verdict"]["status"])
        check(y["fit"]["rejected"] > 0 and y["fit"]["used"] > 1000, "fit %s" % y["fit"])
        check(1.5 < y["drive"]["speed_mps"] < 2.5 and y["drive"]["distance_m"] > 30, "drive %s" % y["drive"])
        # radalignd's routine on the same recording: the same yaw, to the bit (one core)
        d = os.path.join(tmp, "straight")
        os.makedirs(os.path.join(d, "state"))
        dr = subprocess.run([os.path.join(build, "radalignd"), "--config", os.path.join(ROOT, "systemd/radalign.json"),
                             "--state-dir", os.path.join(d, "state"), "--replay-can", os.path.join(d, "radar.log"),
                             "--replay-lidar", os.path.join(d, "lidar.pcap"), "--start", "workshop",
                             "--exit-when-done"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        reports = glob.glob(os.path.join(d, "state", "reports", "routine-*", "report.json"))
        dy = json.load(open(reports[0]))["yaw"] if len(reports) == 1 else {}
        check(dy == y and "yaw FAIL: " in dr.stderr, "radalignd's yaw %s (%s)" % (dy.get("yaw_deg"), dr.stderr[-300:]))
        r, rep = recheck(build, tmp, "straight", {"check": {"yaw_tolerance_deg": 3}})
        check(rep["yaw"]["status"] == "PASS" and rep["verdict"]["status"] == "PASS" and r.returncode == 0,
              "tolerance 3: yaw %s verdict %s exit %d" % (rep["yaw"]["status"], rep["verdict"]["status"], r.returncode))
        check("yaw PASS: +1.8" in r.stdout or "yaw PASS: +1.7" in r.stdout or "yaw PASS: +1.9" in r.stdout,
              "terminal: %s" % r.stdout)
        lay = json.load(open(os.path.join(ROOT, "tests/data/layouts/srr208.json")))
        del lay["detection"]["fields"]["range_rate"]
        lf = os.path.join(tmp, "no-velocity.json")
        json.dump(lay, open(lf, "w"))
        r, rep = recheck(build, tmp, "straight", {"radar": {"layout": lf}})
        check(rep["yaw"]["status"] == "not_measured" and rep["verdict"]["status"] == "PASS"
              and "yaw not measured (layout has no radial velocity)" in r.stdout,
              "no velocity: %s %s %s" % (rep["yaw"]["status"], rep["verdict"]["status"], r.stdout))
        for name, drive, reason in (("circle", {"path": "circle", "speed_mps": 1.5}, "turn"),
                                    ("slow", {"speed_mps": 0.6}, "too_slow"),
                                    ("short", {"duration_s": 11, "speed_mps": 1.3}, "too_short")):
            truth, rep = by.run_session(build, tmp, name, scenario(43, **drive))
            y = rep.get("yaw", {})
            check(y.get("status") == "INCONCLUSIVE" and y.get("reason") == reason and y.get("message"),
                  "%s: yaw %s %s %s" % (name, y.get("status"), y.get("reason"), y.get("message")))
            check(rep.get("verdict", {}).get("status") == "PASS", "%s: verdict %s" % (name, rep.get("verdict")))
            r, rep = recheck(build, tmp, name, {"check": {"yaw_required": True}})
            check(rep["verdict"]["status"] == "INCONCLUSIVE" and r.returncode == 3,
                  "%s required: %s exit %d" % (name, rep["verdict"]["status"], r.returncode))
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
