#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The yaw's short test for make check (the statistics are tests/bench/bench_yaw.py,
make bench). Five small simulated sessions (tests/data/scenarios/yaw.json, a level
radar so that pitch and roll PASS):

- a straight drive with the radar yawed 2 deg and a 0.2 deg thrust angle: both paths
  (the radar's Doppler, the LiDAR's motion through the calibration) measured, each
  within 4 sigma + 0.05 deg of truth.json's yaw against the thrust line, their
  difference within 3 sigma, the combination judged (within 4 sigma + 0.05 deg, its
  sigma below either path's), yaw FAIL, the correction says turn it right, and the
  verdict is FAIL through the yaw; radalignd's routine on the recording gives the same
  yaw section (daemon.bootstrap 0, so that the calibration's covariance is check's
  --bootstrap 0 one); with check.yaw_tolerance_deg 3 the yaw and the verdict PASS;
  with a layout file without range_rate the LiDAR path alone judged (FAIL), and with
  check.yaw_lidar false too "yaw not measured (layout has no radial velocity)" and
  the verdict PASS;
- the same drive with the LiDAR knocked 2 deg on its mount after the calibration
  (drive.lidar_yaw_deg): the LiDAR path off by 2 deg, the paths disagree beyond 3
  sigma, the yaw INCONCLUSIVE "paths_disagree" and so the verdict (exit 3), not
  averaged away;
- a circle (a turn), an arc of 300 m radius (a curve that could bias the yaw by 0.76
  deg with the radar 4 m ahead of the rear axle: only the LiDAR's scan matching sees
  it, and both paths are held to it), a drive at 0.6 m/s (too slow) and one of 15 m
  (too short): the yaw INCONCLUSIVE with that reason, the verdict pitch and roll's
  (PASS), and INCONCLUSIVE with check.yaw_required;
- the straight drive's straightness from the scan matching, and with check.yaw_lidar
  false from the range images, the radar path still measured.
- two radars pitched and rolled (pitch +5 and -5, roll 4 deg; issue 17): the radar
  path's ground-plane yaw within 2.5 sigma and 0.08 deg of truth (the projection of
  the azimuth plane's psi alone is off by a part of roll x tan(pitch), the
  elevations the 2D radar does not measure), its tilt term against roll x tan(pitch)
  and in its sigma; the level radar above has neither;

usage: test_yaw.py BUILD_DIR        (ends "N passed, N failed")
"""
import glob
import json
import math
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


def config(tmp, name, cfg):
    """The shipped config with cfg (a dict of sections) over it, as a file."""
    base = json.load(open(os.path.join(ROOT, "systemd/radalign.json")))
    for k, v in cfg.items():
        base.setdefault(k, {}).update(v)
    cf = os.path.join(tmp, name + "-cfg.json")
    json.dump(base, open(cf, "w"))
    return cf


def near(p, t, extra=0.05):
    """A path's (or the result's) yaw within 4 sigma + extra of t."""
    y, s = p.get("yaw_deg"), p.get("sigma_deg", p.get("yaw_sigma_deg"))
    return y is not None and s is not None and abs(y - t) <= 4 * s + extra


def recheck(build, tmp, name, cfg):
    """The session name checked again with the config cfg (a dict over the shipped one)."""
    cf = config(tmp, name, cfg)
    d = os.path.join(tmp, name)
    out = os.path.join(d, "out2")
    r = subprocess.run([os.path.join(build, "radalign"), "check", "--quiet", "--config", cf, "--can",
                        os.path.join(d, "radar.log"), "--lidar", os.path.join(d, "lidar.pcap"), "--out", out,
                        "--bootstrap", "0"], stdout=subprocess.PIPE, text=True)
    return r, json.load(open(os.path.join(out, "report.json")))


def tilted(build, tmp):
    """Two radars pitched and rolled: the radar path's yaw on the ground plane."""
    for k, (pitch, roll) in enumerate(((5.0, 4.0), (-5.0, 4.0))):
        s = scenario(61 + k)
        s["radar"]["mount"].update({"pitch_deg": pitch, "roll_deg": roll, "yaw_deg": 1.0 - k})
        truth, rep = by.run_session(build, tmp, "tilted%d" % k, s)
        t, rp = truth["radar_yaw"]["yaw_thrust_deg"], rep["yaw"].get("radar", {})
        y, sg = rp.get("yaw_deg"), rp.get("sigma_deg")
        check(y is not None and sg and abs(y - t) <= min(2.5 * sg, 0.08),
              "pitch %+.0f roll %+.0f: radar path %s +- %s against truth %.3f (azimuth plane %s)" % (
                  pitch, roll, y, sg, t, rp.get("azimuth_plane_yaw_deg")))
        rt = math.degrees(math.atan(math.tan(math.radians(roll)) * math.tan(math.radians(pitch))))
        tc, ts = rp.get("tilt_correction_deg"), rp.get("tilt_sigma_deg")
        check(tc is not None and ts is not None and -0.9 < tc / rt < -0.3 and 0 < ts < sg,
              "pitch %+.0f roll %+.0f: tilt term %s (roll x tan(pitch) %.3f), its sigma %s of %s" % (
                  pitch, roll, tc, rt, ts, sg))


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
        rp, lp = y.get("radar", {}), y.get("lidar", {})
        check(rp.get("measured") and lp.get("measured") and y.get("judged") == "combined",
              "both paths: radar %s lidar %s judged %s" % (rp, lp.get("message"), y.get("judged")))
        check(near(rp, t) and near(lp, t), "paths against truth %.3f: radar %s +- %s, LiDAR %s +- %s" % (
            t, rp.get("yaw_deg"), rp.get("sigma_deg"), lp.get("yaw_deg"), lp.get("sigma_deg")))
        check(y.get("difference_deg") is not None and abs(y["difference_deg"]) <= 3 * y["difference_sigma_deg"],
              "difference %s +- %s" % (y.get("difference_deg"), y.get("difference_sigma_deg")))
        c = y.get("combined", {})
        check(c.get("yaw_deg") == y["yaw_deg"] and c.get("sigma_deg") == y["yaw_sigma_deg"]
              and y["yaw_sigma_deg"] < min(rp["sigma_deg"], lp["sigma_deg"]), "combined %s, judged %s +- %s" % (
                  c, y["yaw_deg"], y["yaw_sigma_deg"]))
        check(abs(rp.get("tilt_correction_deg", 1)) < 0.005 and rp.get("tilt_sigma_deg", 1) < 0.005,
              "level radar: tilt term %s, sigma %s" % (rp.get("tilt_correction_deg"), rp.get("tilt_sigma_deg")))
        check(lp.get("pairs", 0) >= 30 and lp.get("used", 0) >= 30 and abs(lp.get("speed_mps", 0) - 2) < 0.1
              and abs(lp.get("heading_change_deg", 9)) < 0.5, "LiDAR's drive %s" % lp)
        dv = y["drive"]
        check(dv.get("straightness_source") == "lidar_scan_match" and dv.get("turn_deg_per_m") == lp.get("turn_deg_per_m")
              and dv.get("curve_bias_deg") is not None and dv["curve_bias_deg"] < dv.get("max_curve_bias_deg", 0),
              "straight: the drive's straightness from the scan matching %s" % dv)
        # radalignd's routine on the same recording: the same yaw, to the bit (one core)
        d = os.path.join(tmp, "straight")
        os.makedirs(os.path.join(d, "state"))
        dcf = config(tmp, "daemon", {"daemon": {"bootstrap": 0}})
        dr = subprocess.run([os.path.join(build, "radalignd"), "--config", dcf,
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
        y = rep["yaw"]
        check(y["status"] == "FAIL" and y.get("judged") == "lidar" and y["radar"]["reason"] == "no_radial_velocity"
              and near(y, t) and rep["verdict"]["status"] == "FAIL"
              and "radar not measured: yaw not measured (layout has no radial velocity)" in r.stdout,
              "no velocity, the LiDAR alone: %s %s %s %s" % (y["status"], y.get("judged"), rep["verdict"]["status"],
                                                           r.stdout))
        # the LiDAR path off: the radar path's straightness from the range images, still measured
        r, rep = recheck(build, tmp, "straight", {"check": {"yaw_lidar": False}})
        y = rep["yaw"]
        check(y["drive"].get("straightness_source") == "range_images" and y["drive"].get("curve_bias_deg") is None
              and y["radar"]["measured"] and y.get("judged") == "radar" and near(y, t),
              "the LiDAR path off: %s, judged %s %s" % (y["drive"], y.get("judged"), y.get("yaw_deg")))
        r, rep = recheck(build, tmp, "straight", {"radar": {"layout": lf}, "check": {"yaw_lidar": False}})
        check(rep["yaw"]["status"] == "not_measured" and rep["verdict"]["status"] == "PASS"
              and "yaw not measured (layout has no radial velocity)" in r.stdout,
              "no velocity, no LiDAR path: %s %s %s" % (rep["yaw"]["status"], rep["verdict"]["status"], r.stdout))
        tilted(build, tmp)
        # the LiDAR knocked after the calibration: a fault, not an average
        s["drive"]["lidar_yaw_deg"] = 2.0
        truth, rep = by.run_session(build, tmp, "knocked", s)
        y = rep["yaw"]
        check(y["status"] == "INCONCLUSIVE" and y["reason"] == "paths_disagree" and "disagree" in y.get("message", "")
              and not y["measured"] and y["yaw_deg"] is None,
              "knocked LiDAR: %s %s %s" % (y["status"], y["reason"], y.get("message")))
        check(near(y["radar"], t) and near(y["lidar"], t + 2.0) and abs(y["difference_deg"]) > 3 * y["difference_sigma_deg"],
              "knocked: radar %s, LiDAR %s (truth %.2f, +2), difference %s +- %s" % (
                  y["radar"]["yaw_deg"], y["lidar"]["yaw_deg"], t, y["difference_deg"], y["difference_sigma_deg"]))
        r, rep = recheck(build, tmp, "knocked", {})
        check(rep["verdict"]["status"] == "INCONCLUSIVE" and r.returncode == 3 and "disagree" in r.stdout,
              "knocked: verdict %s exit %d %s" % (rep["verdict"]["status"], r.returncode, r.stdout))
        for name, drive, reason in (("circle", {"path": "circle", "speed_mps": 1.5}, "turn"),
                                    ("arc", {"path": "arc", "radius_m": 300}, "turn"),
                                    ("slow", {"speed_mps": 0.6}, "too_slow"),
                                    ("short", {"duration_s": 11, "speed_mps": 1.3}, "too_short")):
            truth, rep = by.run_session(build, tmp, name, scenario(43, **drive))
            y = rep.get("yaw", {})
            check(y.get("status") == "INCONCLUSIVE" and y.get("reason") == reason and y.get("message"),
                  "%s: yaw %s %s %s" % (name, y.get("status"), y.get("reason"), y.get("message")))
            lp = y.get("lidar", {})
            check(lp.get("attempted") and not lp.get("measured") and (lp.get("reason") == reason or name == "circle"),
                  "%s: the LiDAR path %s %s" % (name, lp.get("reason"), lp.get("message")))
            check(rep.get("verdict", {}).get("status") == "PASS", "%s: verdict %s" % (name, rep.get("verdict")))
            if name == "arc":  # a gentle curve: only the scan matching sees it, both paths held to it
                rp = y.get("radar", {})
                check(rp.get("reason") == "turn" and "a curve" in rp.get("message", "") and "a curve" in lp.get("message", "")
                      and y["drive"].get("straightness_source") == "lidar_scan_match"
                      and y["drive"]["curve_bias_deg"] > y["drive"]["max_curve_bias_deg"],
                      "arc: radar %s, LiDAR %s, drive %s" % (rp.get("message"), lp.get("message"), y.get("drive")))
            r, rep = recheck(build, tmp, name, {"check": {"yaw_required": True}})
            check(rep["verdict"]["status"] == "INCONCLUSIVE" and r.returncode == 3,
                  "%s required: %s exit %d" % (name, rep["verdict"]["status"], r.returncode))
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
