#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The statistics over simulated sessions (issue #6, "What must be shown").

Each session: the bundled workshop (tests/data/scenarios/workshop.json) with the
radar's mount pitch and roll drawn from a seeded RNG in +-3 deg and a seed of its
own, made smaller for time (17 heights x 3 positions, 0.15-2 m, a 20 s drive by
default); `radalign simulate`, then `radalign check --bootstrap 100` with
systemd/radalign.json; the verdict and the MAN baseline's from report.json against
truth.json. Each session's files are deleted when it is done (a pcap is ~0.1-0.3 GB).

It prints figures and asserts nothing (a benchmark): RMS error and bias of pitch and
roll (RCS method and MAN baseline), the verdict against the truth bands, PASS outside
+-1.2 deg and FAIL inside +-0.8 deg, the RCS-vs-MAN pitch error variance ratio, the
time per session; and writes one CSV row per session.

usage: bench_stats.py BUILD_DIR [--sessions N] [--jobs J] [--csv FILE] [--seed S]
                      [--heights H] [--positions P] [--drive S] [--bootstrap B]
                      [--set KEY=JSON ...] [--layout NAME] [--first I] [--keep-json DIR]
                      [--through check|daemon|both]
       bench_stats.py --summarise FILE.csv [FILE.csv ...]   (the figures again from CSVs)

--set changes the scenario (dotted key, JSON value), e.g.
  --set radar.rcs_sigma_db=0 --set radar.detect_threshold_dbsm=-40
--layout NAME simulates another radar layout and checks with a copy of the config
that names it. Runs at most 2 sessions at a time (the machine has 2 cores).

Also printed: the reported sigma against the actual error, the calibration angles'
bias, and the error split into the calibration's part (the estimated calibration with
the true ground normal) and the ground's (the true calibration with the measured normal).

--through daemon runs each session through the vehicle's program instead:
`radalignd --replay-can radar.log --replay-lidar lidar.pcap --start workshop
--exit-when-done` with a copy of the config whose daemon.bootstrap is --bootstrap, and
reads the stored result (state/result.json: pitch, roll, sigma, verdict, calibration);
the same statistics are printed (what the result does not hold, the MAN baseline and
the ground normal, is left out). --through both runs both on the same simulated files
and also prints how far the two programs' answers are apart, session by session.

Measured here (2 cores, 2 at a time): 12.6 s per session, 42 min for the 200 (4 s rests).

tests/cli/test_stats.py imports make_scenario() and run_session() from here.
"""
import argparse
import csv
import json
import math
import multiprocessing
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BASE_SCENARIO = os.path.join(ROOT, "tests", "data", "scenarios", "workshop.json")
BASE_CONFIG = os.path.join(ROOT, "systemd", "radalign.json")
PASS_BAND, FAIL_BAND = 0.8, 1.2  # no FAIL with both inside 0.8, no PASS with one outside 1.2
MAX_JOBS = 2


def truth_angles(i, seed):
    """Session i's true radar mount pitch and roll (deg), uniform in +-3."""
    rng = random.Random(seed * 1000003 + i)
    return round(rng.uniform(-3, 3), 4), round(rng.uniform(-3, 3), 4)


def set_key(s, dotted, value):
    d = s
    keys = dotted.split(".")
    for k in keys[:-1]:
        d = d.setdefault(k, {})
    d[keys[-1]] = value


def make_scenario(pitch, roll, seed, heights=17, positions=3, hmin=0.15, hmax=2.0, drive_s=20.0, sets=(),
                  layout=None):
    """The workshop scenario with the radar mounted at (pitch, roll), its own seed, smaller."""
    s = json.load(open(BASE_SCENARIO))
    s["seed"] = int(seed)
    s["session"].update({"heights": heights, "positions_per_height": positions, "height_min_m": hmin,
                         "height_max_m": hmax})
    s["drive"]["duration_s"] = float(drive_s)
    s["radar"]["mount"]["pitch_deg"] = float(pitch)
    s["radar"]["mount"]["roll_deg"] = float(roll)
    if layout:
        s["radar"]["layout"] = layout
    for k, v in sets:
        set_key(s, k, v)
    return s


def _rot(tz, ty, tx):
    """Rz(tz)·Ry(ty)·Rx(tx), degrees, as ra_rot_build (x_radar = R·x_lidar + p)."""
    tz, ty, tx = (math.radians(a) for a in (tz, ty, tx))
    cz, sz, cy, sy, cx, sx = math.cos(tz), math.sin(tz), math.cos(ty), math.sin(ty), math.cos(tx), math.sin(tx)
    return [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx]]


def pitch_roll(cal, n):
    """Radar pitch and roll (deg) from the ground normal n in the LiDAR frame and a calibration (deg)."""
    R = _rot(cal["theta_z"], cal["theta_y"], cal["theta_x"])
    l = math.sqrt(sum(x * x for x in n))
    nr = [sum(R[i][k] * n[k] / l for k in range(3)) for i in range(3)]
    return math.degrees(-math.asin(nr[0])), math.degrees(math.atan2(nr[1], nr[2]))


def band(p, r):
    m = max(abs(p), abs(r))
    return "inside" if m <= PASS_BAND else "outside" if m > FAIL_BAND else "middle"


def other_check(build, config, sdir, odir, bootstrap, row):
    """radalign check with another config on the same session (--compare-config-set): its verdict, as a row."""
    o = {k: row[k] for k in ("true_pitch", "true_roll", "poses_simulated", "sim_s", "name", "scenario_seed")}
    t0 = time.monotonic()
    c = subprocess.run([os.path.join(build, "radalign"), "check", "--quiet", "--config", config, "--can",
                        os.path.join(sdir, "radar.log"), "--lidar", os.path.join(sdir, "lidar.pcap"), "--out", odir,
                        "--bootstrap", str(bootstrap)], capture_output=True, text=True)
    o["check_s"], o["exit"] = time.monotonic() - t0, c.returncode
    try:
        r = json.load(open(os.path.join(odir, "report.json")))
        v = r["verdict"]
        o.update(status=v["status"], pitch=v["pitch_deg"], roll=v["roll_deg"], pitch_sigma=v["pitch_sigma_deg"],
                 roll_sigma=v["roll_sigma_deg"], poses=r["correspondences"])
        o["pitch_err"], o["roll_err"] = o["pitch"] - o["true_pitch"], o["roll"] - o["true_roll"]
        f = (r["calibration"].get("fit") or {}).get("step2") or {}
        o["step2_chi2_dof"] = f["chi2"] / f["dof"] if f.get("chi2") is not None and f.get("dof") else ""
    except (OSError, KeyError, ValueError):
        o.update(status="ERROR", error=c.stderr.strip())
    finally:
        shutil.rmtree(odir, ignore_errors=True)
    return o


def run_session(build, scenario, work, name="s", bootstrap=100, config=BASE_CONFIG, keep=False, keep_json=None,
                daemon=None, check=True, other=None):
    """Simulate and check one session in work/name*; returns a dict (no files left unless keep;
    keep_json: a directory to copy truth.json and report.json into, as NAME-truth.json, NAME-report.json).
    daemon: a config for radalignd: the session also goes through the daemon, its row in row["daemon"]."""
    radalign = os.path.join(build, "radalign")
    scen = os.path.join(work, name + ".json")
    sdir, odir = os.path.join(work, name), os.path.join(work, name + "-out")
    json.dump(scenario, open(scen, "w"))
    row = {"name": name, "scenario_seed": scenario.get("seed")}
    try:
        t0 = time.monotonic()
        p = subprocess.run([radalign, "simulate", "--quiet", "--scenario", scen, "--out", sdir],
                           capture_output=True, text=True)
        t1 = time.monotonic()
        row["sim_s"] = t1 - t0
        if p.returncode != 0:
            row.update(status="SIM_ERROR", exit=p.returncode, error=p.stderr.strip())
            return row
        truth = json.load(open(os.path.join(sdir, "truth.json")))
        tm = truth["radar_misalignment"]
        row["true_pitch"], row["true_roll"] = tm["pitch_deg"], tm["roll_deg"]
        tc = truth["radar_from_lidar"]
        row["true_theta_x"], row["true_theta_y"], row["true_p_z"] = tc["theta_x"], tc["theta_y"], tc["p_z"]
        row["poses_simulated"] = len(truth["target_poses"])
        if daemon:
            d = run_daemon(build, sdir, daemon, work, name)
            for k in ("true_pitch", "true_roll", "true_theta_x", "true_theta_y", "true_p_z", "poses_simulated",
                      "sim_s", "name", "scenario_seed"):
                d[k] = row[k]
            if "pitch" in d:
                d["pitch_err"], d["roll_err"] = d["pitch"] - d["true_pitch"], d["roll"] - d["true_roll"]
            row["daemon"] = d
        if other:
            row["other"] = other_check(build, other, sdir, os.path.join(work, name + "-other"), bootstrap, row)
        if not check:
            return row
        c = subprocess.run([radalign, "check", "--quiet", "--config", config, "--can", os.path.join(sdir, "radar.log"),
                            "--lidar", os.path.join(sdir, "lidar.pcap"), "--out", odir, "--bootstrap", str(bootstrap)],
                           capture_output=True, text=True)
        row["check_s"] = time.monotonic() - t1
        row["exit"] = c.returncode
        row["stdout"] = c.stdout.strip()
        rep = os.path.join(odir, "report.json")
        if not os.path.exists(rep):
            row.update(status="ERROR", error=c.stderr.strip())
            return row
        r = json.load(open(rep))
        if r.get("result") == "none":
            # schema 3: a run that stopped short leaves a report without a verdict, with its reason
            row.update(status="ERROR", error=c.stderr.strip(), reason=r.get("reason"))
            return row
        v = r["verdict"]
        row.update(status=v["status"], pitch=v["pitch_deg"], roll=v["roll_deg"], pitch_sigma=v["pitch_sigma_deg"],
                   roll_sigma=v["roll_sigma_deg"], advice=v.get("advice", ""), error=c.stderr.strip())
        row["pitch_err"] = row["pitch"] - row["true_pitch"]
        row["roll_err"] = row["roll"] - row["true_roll"]
        # schema 2: baseline_man (pitch and roll, no verdict); schema 1 had verdict_man_baseline
        m = r.get("baseline_man") or r.get("verdict_man_baseline")
        if isinstance(m, dict) and "pitch_deg" in m:
            row.update(man_status=m.get("status", ""), man_pitch=m["pitch_deg"], man_roll=m["roll_deg"])
            row["man_pitch_err"] = m["pitch_deg"] - row["true_pitch"]
            row["man_roll_err"] = m["roll_deg"] - row["true_roll"]
        cal = r["calibration"]["final"]
        row["theta_x"], row["theta_y"], row["p_z"] = (cal["theta_x"]["value"], cal["theta_y"]["value"],
                                                      cal["p_z"]["value"])
        row["c0"], row["c2"] = r["calibration"]["rcs_c0_dbsm"], r["calibration"]["rcs_c2_dbsm_per_deg2"]
        rc_ = r["calibration"].get("rcs_curve") or {}
        row["rcs_azimuth"] = int("c_phi_dbsm_per_deg2" in rc_)
        row["rcs_psi4"] = int("c4_db_at_10deg" in rc_)
        row["azimuth_scale"] = int("azimuth_scale" in r["calibration"])
        row["c_phi"] = rc_.get("c_phi_dbsm_per_deg2", "")
        row["rcs_lr_p"] = rc_.get("p_value", "")
        row["poses"] = r["correspondences"]
        fit = r["calibration"].get("fit") or {}
        for st in ("step1", "step2"):  # the chi-square of each step over its dof (1 with honest variances)
            f = fit.get(st) or {}
            row[st + "_chi2_dof"] = f["chi2"] / f["dof"] if f.get("chi2") is not None and f.get("dof") else ""
        row["identifiability"] = r["identifiability"]["verdict"]
        row["boot_used"] = r["bootstrap"]["used"]
        g = r["ground"]
        row["ground_used"], row["ground_outliers"] = g["used"], g["outliers"]
        nl = g["normal_lidar"]
        row["ground_tilt_lidar_deg"] = math.degrees(math.acos(min(1.0, abs(nl[2]) / math.sqrt(sum(x * x for x in nl)))))
        row["ground_nx_lidar_deg"] = math.degrees(math.asin(nl[0]))
        row["ground_ny_lidar_deg"] = math.degrees(math.asin(nl[1]))
        # the error split: the estimated calibration with the true ground normal (the LiDAR's up in
        # the vehicle, from its mount), and the true calibration with the measured normal
        lm = truth["mounts"]["lidar"]
        R_vl = _rot(lm["yaw_deg"], lm["pitch_deg"], lm["roll_deg"])
        n_true = [R_vl[2][i] for i in range(3)]  # vehicle z in the LiDAR frame: row 3 of R(lidar->vehicle)
        est = {k: cal[k]["value"] for k in ("theta_z", "theta_y", "theta_x")}
        pc, rc = pitch_roll(est, n_true)
        pg, rg = pitch_roll(tc, nl)
        pa, ra = pitch_roll(est, nl)
        row["pitch_err_calib"], row["roll_err_calib"] = pc - row["true_pitch"], rc - row["true_roll"]
        row["pitch_err_ground"], row["roll_err_ground"] = pg - row["true_pitch"], rg - row["true_roll"]
        row["recompute_dev"] = max(abs(pa - row["pitch"]), abs(ra - row["roll"]))
        row["theta_z_err"] = cal["theta_z"]["value"] - tc["theta_z"]
        row["p_x_err"], row["p_y_err"] = cal["p_x"]["value"] - tc["p_x"], cal["p_y"]["value"] - tc["p_y"]
        return row
    finally:
        if keep_json:
            for src, dst in ((os.path.join(sdir, "truth.json"), name + "-truth.json"),
                             (os.path.join(odir, "report.json"), name + "-report.json"),
                             (scen, name + "-scenario.json")):
                if os.path.exists(src):
                    shutil.copy(src, os.path.join(keep_json, dst))
        if not keep:
            shutil.rmtree(sdir, ignore_errors=True)
            shutil.rmtree(odir, ignore_errors=True)
            if os.path.exists(scen):
                os.unlink(scen)


VERDICTS = ["PASS", "FAIL", "INCONCLUSIVE"]  # enum ra_verdict_status, as result.json stores it


def run_daemon(build, sdir, config, work, name):
    """The session through radalignd's replay; a row like run_session's (from state/result.json)."""
    state = os.path.join(work, name + "-state")
    os.makedirs(state, exist_ok=True)
    row = {}
    try:
        t0 = time.monotonic()
        c = subprocess.run([os.path.join(build, "radalignd"), "--config", config, "--state-dir", state,
                            "--replay-can", os.path.join(sdir, "radar.log"), "--replay-lidar",
                            os.path.join(sdir, "lidar.pcap"), "--start", "workshop", "--exit-when-done"],
                           capture_output=True, text=True)
        row["check_s"] = time.monotonic() - t0
        row["exit"] = c.returncode
        res = os.path.join(state, "result.json")
        if not os.path.exists(res):
            row.update(status="ERROR", error=c.stderr.strip())
            return row
        r = json.load(open(res))
        row.update(status=VERDICTS[r["verdict"]], pitch=r["pitch_deg"], roll=r["roll_deg"],
                   pitch_sigma=r["pitch_sigma_deg"], roll_sigma=r["roll_sigma_deg"], poses=r["n_poses"],
                   ground_used=r["n_ground"], error=c.stderr.strip())
        cal = r["calibration"]  # p_x, p_y, p_z, theta_z, theta_y, theta_x (rad)
        row["theta_x"], row["theta_y"], row["p_z"] = math.degrees(cal[5]), math.degrees(cal[4]), cal[2]
        return row
    finally:
        shutil.rmtree(state, ignore_errors=True)


def daemon_config(work, base, bootstrap):
    """A copy of the config with daemon.bootstrap = bootstrap (check's --bootstrap)."""
    cfg = json.load(open(base))
    cfg.setdefault("daemon", {})["bootstrap"] = bootstrap
    path = os.path.join(work, "config-daemon.json")
    json.dump(cfg, open(path, "w"))
    return path


def _job(a):
    i, args, work, config = a
    pitch, roll = truth_angles(i, args.seed)
    sets = [(k, v) for k, v in args.set]
    s = make_scenario(pitch, roll, seed=args.seed * 100000 + i, heights=args.heights, positions=args.positions,
                      drive_s=args.drive, sets=sets, layout=args.layout)
    row = run_session(args.build, s, work, name="s%04d" % i, bootstrap=args.bootstrap, config=config,
                      keep_json=args.keep_json, daemon=args.daemon_config,
                      check=args.through != "daemon", other=args.other_config)
    row["session"] = i
    row["mount_pitch"], row["mount_roll"] = pitch, roll
    for k in ("daemon", "other"):
        if k in row:
            row[k].update(session=i, mount_pitch=pitch, mount_roll=roll)
    return row


def stats(xs):
    n = len(xs)
    if not n:
        return None
    mean = sum(xs) / n
    var = sum((x - mean) ** 2 for x in xs) / (n - 1) if n > 1 else float("nan")
    rms = math.sqrt(sum(x * x for x in xs) / n)
    return {"n": n, "mean": mean, "sd": math.sqrt(var), "var": var, "rms": rms, "se": math.sqrt(var / n),
            "maxabs": max(abs(x) for x in xs)}


def summarise(rows, wall, args):
    P = print
    ok = [r for r in rows if "pitch_err" in r]
    bad = [r for r in rows if "pitch_err" not in r]
    if args.summarise:
        what = "from " + ", ".join(args.summarise)
    else:
        what = "%d heights x %d positions, %.0f s drive, bootstrap %d, seed %d%s%s" % (
            args.heights, args.positions, args.drive, args.bootstrap, args.seed,
            "".join(" --set %s=%s" % (k, json.dumps(v)) for k, v in args.set),
            " layout " + args.layout if args.layout else "")
    P("bench_stats: %d sessions (%s), %d with a verdict, %d without" % (len(rows), what, len(ok), len(bad)))
    for r in bad:
        P("  session %d: %s: %s" % (r["session"], r.get("status"), (r.get("error") or "").splitlines()[-1:]))
    if not ok:
        return
    P("")
    P("%-22s %9s %9s %9s %9s %9s" % ("error (deg)", "RMS", "bias", "+-se", "sd", "max|e|"))
    for label, key in (("pitch (RCS method)", "pitch_err"), ("roll (RCS method)", "roll_err"),
                       ("pitch (MAN baseline)", "man_pitch_err"), ("roll (MAN baseline)", "man_roll_err")):
        s = stats([r[key] for r in ok if key in r])
        if s:
            P("%-22s %9.4f %+9.4f %9.4f %9.4f %9.4f   (n %d)" % (label, s["rms"], s["mean"], s["se"], s["sd"],
                                                               s["maxabs"], s["n"]))
    sp = stats([r["pitch_err"] for r in ok])
    sm = stats([r["man_pitch_err"] for r in ok if "man_pitch_err" in r])
    P("targets: pitch RMS %.4f, roll RMS %.4f (<= 0.1 deg)" % (sp["rms"], stats([r["roll_err"] for r in ok])["rms"]))
    if sm:
        P("RCS-vs-MAN pitch error variance: MAN %.4f deg^2 / RCS %.5f deg^2 = %.1fx (>= 10x); "
          "by MSE (bias included) %.1fx" % (sm["var"], sp["var"], sm["var"] / sp["var"],
                                             sm["rms"] ** 2 / sp["rms"] ** 2))
    # the reported sigma against the actual error
    zp = [r["pitch_err"] / r["pitch_sigma"] for r in ok if r["pitch_sigma"] > 0]
    zr = [r["roll_err"] / r["roll_sigma"] for r in ok if r["roll_sigma"] > 0]
    P("reported sigma: median pitch %.3f, roll %.3f deg; |error| <= 2 sigma: pitch %d/%d, roll %d/%d; "
      "RMS error/sigma: pitch %.2f, roll %.2f" % (
          sorted(r["pitch_sigma"] for r in ok)[len(ok) // 2], sorted(r["roll_sigma"] for r in ok)[len(ok) // 2],
          sum(abs(z) <= 2 for z in zp), len(zp), sum(abs(z) <= 2 for z in zr), len(zr),
          stats(zp)["rms"], stats(zr)["rms"]))
    # the calibration angles behind pitch and roll (LiDAR at yaw -90: pitch ~ theta_x, roll ~ -theta_y)
    ex = stats([r["theta_x"] - r["true_theta_x"] for r in ok])
    ey = stats([r["theta_y"] - r["true_theta_y"] for r in ok])
    ez = stats([r["p_z"] - r["true_p_z"] for r in ok])
    P("calibration error: theta_x bias %+.4f (RMS %.4f) deg, theta_y bias %+.4f (RMS %.4f) deg, "
      "p_z bias %+.4f (RMS %.4f) m" % (ex["mean"], ex["rms"], ey["mean"], ey["rms"], ez["mean"], ez["rms"]) +
      ("; ground tilt in the LiDAR frame: mean %.4f deg" % (sum(r["ground_tilt_lidar_deg"] for r in ok) / len(ok))
       if all("ground_tilt_lidar_deg" in r for r in ok) else ""))
    if all("pitch_err_calib" in r for r in ok) and all("theta_z_err" in r for r in ok):
        f = lambda k: stats([r[k] for r in ok])
        P("error split (bias, RMS): calibration with the true ground: pitch %+.4f, %.4f, roll %+.4f, %.4f; "
          "true calibration with the measured ground: pitch %+.4f, %.4f, roll %+.4f, %.4f deg "
          "(recomputed vs reported: %.1e deg)" % (
              f("pitch_err_calib")["mean"], f("pitch_err_calib")["rms"], f("roll_err_calib")["mean"],
              f("roll_err_calib")["rms"], f("pitch_err_ground")["mean"], f("pitch_err_ground")["rms"],
              f("roll_err_ground")["mean"], f("roll_err_ground")["rms"], max(r["recompute_dev"] for r in ok)))
        P("step-1 error: theta_z bias %+.4f (RMS %.4f) deg, p_x %+.4f, p_y %+.4f m" % (
            f("theta_z_err")["mean"], f("theta_z_err")["rms"], f("p_x_err")["mean"], f("p_y_err")["mean"]))
    P("poses registered per session: mean %.1f (min %d, max %d) of %d simulated" % (
        sum(r["poses"] for r in ok) / len(ok), min(r["poses"] for r in ok), max(r["poses"] for r in ok),
        ok[0]["poses_simulated"]))
    P("")
    P("verdict against the truth bands (max(|pitch|,|roll|) true):")
    cols = ["PASS", "FAIL", "INCONCLUSIVE", "no verdict"]
    P("  %-26s %6s %6s %13s %11s %6s" % ("", *cols, "total"))
    for b, lab in (("inside", "inside +-0.8 (both)"), ("middle", "0.8 .. 1.2"), ("outside", "outside +-1.2 (either)")):
        rs = [r for r in rows if "true_pitch" in r and band(r["true_pitch"], r["true_roll"]) == b]
        cnt = [sum(r.get("status") == c for r in rs) for c in cols[:3]]
        cnt.append(len(rs) - sum(cnt))
        P("  %-26s %6d %6d %13d %11d %6d" % (lab, *cnt, len(rs)))
    pass_out = [r for r in rows if r.get("status") == "PASS" and band(r["true_pitch"], r["true_roll"]) == "outside"]
    fail_in = [r for r in rows if r.get("status") == "FAIL" and band(r["true_pitch"], r["true_roll"]) == "inside"]
    P("PASS with a true angle outside +-1.2 deg: %d; FAIL with both inside +-0.8 deg: %d (both must be 0)" % (
        len(pass_out), len(fail_in)))
    for r in pass_out + fail_in:
        P("  session %d: %s, truth %+.2f/%+.2f, measured %+.2f/%+.2f +- %.2f/%.2f" % (
            r["session"], r["status"], r["true_pitch"], r["true_roll"], r["pitch"], r["roll"], r["pitch_sigma"],
            r["roll_sigma"]))
    sims = [r["sim_s"] for r in rows if "sim_s" in r]
    checks = [r["check_s"] for r in rows if "check_s" in r]
    P("")
    P("time per session: simulate %.1f s, %s %.1f s (mean, %d at a time)" % (
        sum(sims) / max(1, len(sims)), "radalignd" if getattr(args, "through_now", "") == "daemon" else "check",
        sum(checks) / max(1, len(checks)), args.jobs) +
      ("" if math.isnan(wall) else "; wall %.1f min for %d sessions = %.1f s per session" % (
          wall / 60, len(rows), wall / max(1, len(rows)))))


FIELDS = ["session", "scenario_seed", "mount_pitch", "mount_roll", "true_pitch", "true_roll", "band", "status", "exit",
          "pitch", "roll", "pitch_sigma", "roll_sigma", "pitch_err", "roll_err", "man_status", "man_pitch", "man_roll",
          "man_pitch_err", "man_roll_err", "theta_x", "true_theta_x", "theta_y", "true_theta_y", "p_z", "true_p_z",
          "c0", "c2", "poses", "poses_simulated", "identifiability", "boot_used", "ground_used", "ground_outliers",
          "ground_tilt_lidar_deg", "ground_nx_lidar_deg", "ground_ny_lidar_deg", "pitch_err_calib",
          "roll_err_calib", "pitch_err_ground", "roll_err_ground", "recompute_dev", "theta_z_err", "p_x_err", "p_y_err",
          "step1_chi2_dof", "step2_chi2_dof", "rcs_azimuth", "c_phi", "rcs_lr_p", "rcs_psi4", "azimuth_scale", "sim_s",
          "check_s", "error"]


def read_csv(paths):
    """Rows of earlier runs, numbers as numbers (empty fields left out)."""
    rows = []
    for p in paths:
        for r in csv.DictReader(open(p)):
            row = {}
            for k, v in r.items():
                if v == "" or v is None:
                    continue
                try:
                    row[k] = int(v) if k in ("session", "scenario_seed", "exit", "poses", "poses_simulated",
                                             "boot_used", "ground_used", "ground_outliers") else float(v)
                except ValueError:
                    row[k] = v
            rows.append(row)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build", nargs="?")
    ap.add_argument("--summarise", nargs="+", metavar="CSV", help="print the figures of earlier runs' CSVs")
    ap.add_argument("--sessions", "-n", type=int, default=200)
    ap.add_argument("--first", type=int, default=0, help="index of the first session (to split a run)")
    ap.add_argument("--jobs", "-j", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--csv", help="per-session CSV (default: a file in a new temp dir)")
    ap.add_argument("--heights", type=int, default=17)
    ap.add_argument("--positions", type=int, default=3)
    ap.add_argument("--drive", type=float, default=20.0)
    ap.add_argument("--bootstrap", type=int, default=100)
    ap.add_argument("--layout")
    ap.add_argument("--through", choices=("check", "daemon", "both"), default="check",
                    help="run the sessions through radalign check (default), radalignd's replay, or both")
    ap.add_argument("--compare-config-set", action="append", default=[], metavar="KEY=JSON",
                    type=lambda a: (a.split("=", 1)[0], json.loads(a.split("=", 1)[1])),
                    help="also run radalign check with the config changed so (its rows in CSV-other.csv), "
                         "e.g. calibration.model=\"paper\"")
    ap.add_argument("--keep-json", metavar="DIR", help="keep each session's truth.json, report.json and scenario here")
    ap.add_argument("--set", action="append", default=[], type=lambda a: (a.split("=", 1)[0], json.loads(a.split("=", 1)[1])))
    args = ap.parse_args()
    if args.summarise:
        rows = sorted(read_csv(args.summarise), key=lambda r: r["session"])
        summarise(rows, float("nan"), args)
        return
    if not args.build:
        ap.error("BUILD_DIR is required")
    args.jobs = max(1, min(MAX_JOBS, args.jobs))
    args.build = os.path.abspath(args.build)
    if args.keep_json:
        os.makedirs(args.keep_json, exist_ok=True)
    if not os.access(os.path.join(args.build, "radalign"), os.X_OK):
        sys.exit("bench_stats: %s/radalign: not built" % args.build)
    work = tempfile.mkdtemp(prefix="radalign-stats-")
    config = BASE_CONFIG
    if args.layout:
        cfg = json.load(open(BASE_CONFIG))
        cfg["radar"]["layout"] = args.layout
        config = os.path.join(work, "config.json")
        json.dump(cfg, open(config, "w"))
    args.daemon_config = daemon_config(work, config, args.bootstrap) if args.through != "check" else None
    args.other_config = None
    if args.compare_config_set:
        cfg = json.load(open(config))
        for k, v in args.compare_config_set:
            set_key(cfg, k, v)
        args.other_config = os.path.join(work, "config-other.json")
        json.dump(cfg, open(args.other_config, "w"))
    csv_path = args.csv or os.path.join(tempfile.mkdtemp(prefix="radalign-stats-csv-"), "sessions.csv")
    print("bench_stats: %d sessions, %d at a time, work in %s, CSV %s" % (args.sessions, args.jobs, work, csv_path),
          flush=True)
    rows, drows = [], []
    t0 = time.monotonic()
    jobs = [(i, args, work, config) for i in range(args.first, args.first + args.sessions)]
    dcsv = csv_path if args.through == "daemon" else csv_path[:-4] + "-daemon.csv"
    ocsv = open(csv_path[:-4] + "-other.csv", "w", newline="") if args.other_config else None
    wo = csv.DictWriter(ocsv, fieldnames=FIELDS, extrasaction="ignore") if ocsv else None
    if wo:
        wo.writeheader()
    orows = []
    try:
        with open(csv_path, "w", newline="") as f, open(dcsv, "a", newline="") as fd:
            w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
            wd = csv.DictWriter(fd, fieldnames=FIELDS, extrasaction="ignore")
            w.writeheader()
            if dcsv != csv_path:
                wd.writeheader()
            with multiprocessing.Pool(args.jobs) as pool:
                for row in pool.imap_unordered(_job, jobs):
                    for r in (row, row.get("daemon")):
                        if r and "true_pitch" in r:
                            r["band"] = band(r["true_pitch"], r["true_roll"])
                    if args.through != "daemon":
                        rows.append(row)
                        w.writerow(row)
                    if "daemon" in row:
                        drows.append(row["daemon"])
                        wd.writerow(row["daemon"])
                    if "other" in row:
                        row["other"]["band"] = row.get("band", "")
                        orows.append(row["other"])
                        wo.writerow(row["other"])
                        ocsv.flush()
                    f.flush()
                    fd.flush()
                    el = time.monotonic() - t0
                    for lab, r in (("check", row if args.through != "daemon" else None),
                                   ("radalignd", row.get("daemon"))):
                        if r:
                            print("  [%3d/%d %5.0f s] session %d: truth %+.2f/%+.2f -> %s: %s %s" % (
                                len(rows) or len(drows), len(jobs), el, row["session"], row["mount_pitch"],
                                row["mount_roll"], lab, r.get("status"), "%+.2f/%+.2f +- %.2f/%.2f" % (
                                    r["pitch"], r["roll"], r["pitch_sigma"], r["roll_sigma"]) if "pitch" in r else
                                (r.get("error") or "").splitlines()[-1:]), flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    wall = time.monotonic() - t0
    for lab, rs in (("radalign check", rows), ("radalignd --replay-can/--replay-lidar --exit-when-done", drows)):
        if not rs:
            continue
        rs.sort(key=lambda r: r["session"])
        print("")
        print("=== through %s" % lab)
        args.through_now = "daemon" if rs is drows else "check"
        summarise(rs, wall, args)
    if rows and drows:
        compare(rows, drows)
    print("per-session CSV: %s%s" % (csv_path, "" if dcsv == csv_path or not drows else ", radalignd's: " + dcsv))


def compare(rows, drows):
    """check against the daemon, session by session (the same recording)."""
    d = {r["session"]: r for r in drows}
    both = [(r, d[r["session"]]) for r in rows if r["session"] in d and "pitch" in r and "pitch" in d[r["session"]]]
    print("")
    print("=== radalignd against radalign check, %d sessions with both answers" % len(both))
    if not both:
        return
    dp = max(abs(c["pitch"] - q["pitch"]) for c, q in both)
    dr = max(abs(c["roll"] - q["roll"]) for c, q in both)
    ds = max(max(abs(c["pitch_sigma"] - q["pitch_sigma"]), abs(c["roll_sigma"] - q["roll_sigma"])) for c, q in both)
    same = sum(c["status"] == q["status"] for c, q in both)
    print("largest difference: pitch %.2e, roll %.2e, sigma %.2e deg; same verdict %d/%d; same pose count %d/%d" % (
        dp, dr, ds, same, len(both), sum(c["poses"] == q["poses"] for c, q in both), len(both)))
    for c, q in both:
        if c["status"] != q["status"] or abs(c["pitch"] - q["pitch"]) > 1e-6 or abs(c["roll"] - q["roll"]) > 1e-6:
            print("  session %d: check %s %+.4f/%+.4f, radalignd %s %+.4f/%+.4f" % (
                c["session"], c["status"], c["pitch"], c["roll"], q["status"], q["pitch"], q["roll"]))


if __name__ == "__main__":
    main()
