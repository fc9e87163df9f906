#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# The yaw's statistics (issue 17, the radar path): simulated sessions with the
# radar's yaw uniform in +-3 deg and the thrust angle in +-0.3 deg
# (tests/data/scenarios/yaw.json, a straight drive with the Doppler), each
# through `radalign check` (bootstrap 0) and through the vehicle's program,
# `radalignd --replay-can radar.log --replay-lidar lidar.pcap --start workshop
# --exit-when-done` (daemon.bootstrap 0): for each, the yaw's RMS error against
# truth.json's radar_yaw.yaw_thrust_deg, RMS(error/sigma), PASS outside
# +-1.2 deg and FAIL inside +-0.8 deg (the tolerance is 1 deg), how many were
# INCONCLUSIVE; and how far the daemon's yaw is from check's on the same
# recording (its report's yaw section and its result.json's yaw: one code
# path, so they must be equal).
# With --arcs: the base scenario driven on arcs (drive.path "arc") of radius
# 100, 300, 1000 and 3000 m, both ways, and straight: per drive the radar
# path's yaw error, the Doppler's shift from the straight drive's against
# -atan(L/R) (L the simulated radar's distance ahead of the vehicle's
# origin), what the drive's and the LiDAR's turn read, which judged the
# straightness, and the yaw's status; it asserts that the straight drive
# and the 3000 m arcs are measured and the 100 and 300 m arcs INCONCLUSIVE
# "turn" (with the shipped config: a curve beyond 0.0625 deg/m is a turn).
# Each path is tabulated too: the radar's Doppler alone, the LiDAR's alone
# (each judged by the same k-sigma rule as the yaw) and what the report
# judged (their combination when both are measured).
# With --worlds: the radar also pitched uniformly in +-6 deg and rolled in
# +-5 deg, and the radar's static world cycling through five (WORLDS: the
# default, low, tall, near with 70 % on the left, far with 35 %), drawn from
# a second stream so the plain run's draws are unchanged.
# With --floor F: check.yaw_sigma_floor_deg F for both programs (default: the
# shipped config's). --refloor F1,F2,... (with --summarise): the radar path's
# sigma, the paths' test and combination and each verdict recomputed for
# other floors (sigma^2 - floor^2 + F^2: the floor is added in quadrature),
# to choose the floor from one run.
# usage: bench_yaw.py BUILD [--sessions N] [--seed S] [--through check|daemon|both] [--jobs J] [--worlds]
#                     [--floor F] [--bootstrap B] [--poses yaw|workshop] [--skip K]
# --skip K: sessions K to N-1 only (the same draws), so a long run can be
# split over processes and its logs joined for --summarise.
# --bootstrap B: the calibration's bootstrap runs in both programs (default 0,
# the CRLB; the shipped default is 200, which the LiDAR path's sigma, through
# the calibration's theta_z, depends on).
# --poses workshop: the session part (the pose grid, the rest and move times)
# from tests/data/scenarios/workshop.json (17 heights x 4 positions, 4 s
# rests) instead of yaw.json's 8 x 2 with 2 s rests, the drive, Doppler and
# radar kept: the calibration (and so the LiDAR path's theta_z) a workshop
# would get. The radar does not see the target at the top heights (its RCS
# falls off with the elevation), so the last pose it saw is ~110 s before
# the drive: both programs get daemon.drive_wait_s WORKSHOP_DRIVE_WAIT_S so
# the drive is found (the shipped 120 s leaves ~10 s of it in the window).
# Each row carries the calibration's theta_z error against truth.json and
# its sigma, and the LiDAR path's direction of travel against the truth
# (the thrust angle less the LiDAR's mount yaw), so the LiDAR path's error
# can be split into the calibration's and the scan matching's.
#        bench_yaw.py BUILD --arcs [--jobs J]
#        bench_yaw.py --summarise LOG [--refloor F1,F2,...]   (the sessions a run printed, e.g. one cut short)
import glob, json, math, multiprocessing, os, random, shutil, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIG = os.path.join(ROOT, "systemd/radalign.json")
# result.json's yaw status (enum ra_verdict_status), as report.json names it
STATUS = ["PASS", "FAIL", "INCONCLUSIVE"]


def simulate(build, tmp, name, scen):
    """Simulate scen into tmp/name: (its directory, truth)."""
    d = os.path.join(tmp, name)
    os.makedirs(d, exist_ok=True)
    sf = os.path.join(d, "scenario.json")
    with open(sf, "w") as f:
        json.dump(scen, f)
    subprocess.run([os.path.join(build, "radalign"), "simulate", "--quiet", "--scenario", sf, "--out", d], check=True)
    return d, json.load(open(os.path.join(d, "truth.json")))


def check_session(build, d, check_args=(), config=CONFIG, bootstrap=0):
    """radalign check on the session in d: its report."""
    subprocess.run([os.path.join(build, "radalign"), "check", "--quiet", "--config", config, "--can",
                    os.path.join(d, "radar.log"), "--lidar", os.path.join(d, "lidar.pcap"), "--out",
                    os.path.join(d, "out"), "--bootstrap", str(bootstrap), *check_args], stdout=subprocess.DEVNULL)
    return json.load(open(os.path.join(d, "out", "report.json")))


def run_session(build, tmp, name, scen, check_args=()):
    """Simulate scen into tmp/name and check it: (truth, report)."""
    d, truth = simulate(build, tmp, name, scen)
    return truth, check_session(build, d, check_args)


def daemon_config(tmp, floor=None, bootstrap=0, drive_wait_s=None):
    """The shipped config with daemon.bootstrap bootstrap, as check's
    --bootstrap (and check.yaw_sigma_floor_deg floor, daemon.drive_wait_s
    drive_wait_s when given)."""
    cfg = json.load(open(CONFIG))
    cfg.setdefault("daemon", {})["bootstrap"] = bootstrap
    if drive_wait_s is not None:
        cfg["daemon"]["drive_wait_s"] = drive_wait_s
    if floor is not None:
        cfg.setdefault("check", {})["yaw_sigma_floor_deg"] = floor
    path = os.path.join(tmp, "config-daemon.json")
    with open(path, "w") as f:
        json.dump(cfg, f)
    return path


def daemon_session(build, d, config, state=None):
    """radalignd's workshop routine replayed on the session in d, its state
    directory state (default d/state): (its report's yaw section or None,
    result.json's yaw or None, result.json, stderr)."""
    state = state or os.path.join(d, "state")
    os.makedirs(state, exist_ok=True)
    r = subprocess.run([os.path.join(build, "radalignd"), "--config", config, "--state-dir", state,
                        "--replay-can", os.path.join(d, "radar.log"), "--replay-lidar", os.path.join(d, "lidar.pcap"),
                        "--start", "workshop", "--exit-when-done"], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    ry = (routine_report(state) or {}).get("yaw")
    res = os.path.join(state, "result.json")
    result = json.load(open(res)) if os.path.exists(res) else None
    return ry, (result or {}).get("yaw"), result, r.stderr


def routine_report(state):
    """The daemon's routine report.json in its state directory, or None."""
    reports = glob.glob(os.path.join(state, "reports", "routine-*", "report.json"))
    return json.load(open(reports[0])) if len(reports) == 1 else None


def _path(p):
    p = p or {}
    return {"yaw": p.get("yaw_deg") if p.get("measured") else None, "sigma": p.get("sigma_deg"),
            "reason": p.get("reason")}


def row_of(truth, y, floor=None):
    """A row from a report's yaw section (None: no report): what it judged,
    and each path."""
    y = y or {}
    r = {"truth": truth, "yaw": y.get("yaw_deg"), "sigma": y.get("yaw_sigma_deg"), "status": y.get("status"),
         "reason": y.get("reason"), "judged": y.get("judged"), "k_sigma": y.get("k_sigma"),
         "tolerance": y.get("tolerance_deg"), "floor": floor, "radar": _path(y.get("radar")),
         "lidar": _path(y.get("lidar"))}
    r["radar"]["tilt_sigma"] = (y.get("radar") or {}).get("tilt_sigma_deg")
    return r


def lidar_truth(truth):
    """What the LiDAR path's two parts should read: the calibration's theta_z
    (truth.json's radar_from_lidar) and the direction of travel in the LiDAR
    frame (the thrust angle against the body's x axis less the LiDAR's mount
    yaw; its mount is level in the scenarios)."""
    return {"theta_z": truth["radar_from_lidar"]["theta_z"],
            "direction": truth["radar_yaw"]["thrust_angle_deg"] - truth["mounts"]["lidar"]["yaw_deg"]}


def add_sources(row, rep, lt):
    """Into row (row_of's): the calibration's theta_z error and sigma
    (report.json's calibration.final) and the LiDAR path's direction of
    travel error and its parts of sigma, from the whole report rep."""
    tz = (((rep or {}).get("calibration") or {}).get("final") or {}).get("theta_z") or {}
    lid = ((rep or {}).get("yaw") or {}).get("lidar") or {}
    d = lid.get("direction_deg") if lid.get("measured") else None
    row["calib"] = {"theta_z_error": tz["value"] - lt["theta_z"] if "value" in tz else None,
                    "theta_z_sigma": tz.get("sigma"), "sigma_source": (rep or {}).get("calibration", {}).get(
                        "sigma_source"), "poses": ((rep or {}).get("seen") or {}).get("target_poses")}
    row["lidar"].update({"direction_error": (d - lt["direction"] + 180) % 360 - 180 if d is not None else None,
                         "direction_sigma": lid.get("direction_sigma_deg"),
                         "calibration_sigma": lid.get("calibration_sigma_deg")})
    return row


# The radar's static world (the simulator's doppler.static_*), --worlds
WORLDS = [("default", {}),
          ("low", {"static_height_min_m": 0.1, "static_height_max_m": 0.6}),
          ("tall", {"static_height_min_m": 0.5, "static_height_max_m": 3.0}),
          ("near-left", {"static_range_min_m": 3, "static_range_max_m": 15, "static_left_share": 0.7}),
          ("far-right", {"static_range_min_m": 15, "static_range_max_m": 45, "static_left_share": 0.35})]


def _session(a):
    build, seed, i, yaw, thrust, through, config, world, boot, poses = a
    s = base()
    if poses == "workshop":
        s["session"] = workshop_session()
    s["seed"] = seed * 1000 + i
    s["radar"]["mount"]["yaw_deg"] = yaw
    s["drive"]["thrust_angle_deg"] = thrust
    if world:
        name, pitch, roll = world
        s["radar"]["mount"].update({"pitch_deg": pitch, "roll_deg": roll})
        s["doppler"].update(dict(WORLDS)[name])
    floor = json.load(open(config)).get("check", {}).get("yaw_sigma_floor_deg")
    tmp = tempfile.mkdtemp(prefix="bench_yaw-")
    try:  # one session at a time on disk: a session's pcap is ~155 MB
        d, truth = simulate(build, tmp, "s%03d" % i, s)
        t, lt = truth["radar_yaw"]["yaw_thrust_deg"], lidar_truth(truth)
        out = {"i": i, "world": world}
        check_yaw = None
        if through != "daemon":
            # the shipped config unless the run changed it (the floor, the drive's wait)
            own = floor is not None or poses == "workshop"
            rep = check_session(build, d, config=config if own else CONFIG, bootstrap=boot)
            check_yaw = rep.get("yaw")
            out["check"] = add_sources(row_of(t, check_yaw, floor), rep, lt)
        if through != "check":
            ry, jy, _, err = daemon_session(build, d, config)
            out["daemon"] = add_sources(row_of(t, ry, floor), routine_report(os.path.join(d, "state")), lt)
            out["daemon"]["result_yaw"] = jy
            out["daemon"]["error"] = err.strip()[-300:] if ry is None else ""
            if through == "both":
                out["same_section"] = ry == check_yaw
        return out
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def base():
    with open(os.path.join(ROOT, "tests/data/scenarios/yaw.json")) as f:
        return json.load(f)


# --poses workshop: the drive is found up to this long after the last pose the
# radar saw (see the top; the shipped daemon.drive_wait_s is 120)
WORKSHOP_DRIVE_WAIT_S = 300


def workshop_session():
    """The bundled workshop's session part (its poses and times), --poses workshop."""
    with open(os.path.join(ROOT, "tests/data/scenarios/workshop.json")) as f:
        return json.load(f)["session"]


def sessions(build, n, seed, tmp, through="check", jobs=1, progress=False, worlds=False, floor=None, bootstrap=0,
             poses="yaw", skip=0):
    """n sessions (the yaw and thrust angle drawn from seed, in order, so a run
    of n is a prefix of a run of more): a list of {i, check, daemon, ...}."""
    rng = random.Random(seed)
    draws = [(rng.uniform(-3, 3), rng.uniform(-0.3, 0.3)) for _ in range(n)]
    wrng = random.Random(seed + 7919)
    tilts = [(WORLDS[i % len(WORLDS)][0], wrng.uniform(-6, 6), wrng.uniform(-5, 5)) for i in range(n)]
    config = daemon_config(tmp, floor, bootstrap, WORKSHOP_DRIVE_WAIT_S if poses == "workshop" else None)
    args = [(build, seed, i, y, th, through, config, tilts[i] if worlds else None, bootstrap, poses)
            for i, (y, th) in enumerate(draws)][skip:]
    out = []
    with multiprocessing.Pool(jobs) if jobs > 1 else _Serial() as p:
        for o in p.imap_unordered(_session, args):
            if progress:  # one line a session, so a run cut short still tells
                print("bench_yaw: session " + json.dumps(o), flush=True)
            out.append(o)
    return sorted(out, key=lambda r: r["i"])


class _Serial:
    """multiprocessing.Pool's imap_unordered, in this process."""

    def __enter__(self):
        return self

    def __exit__(self, *a):
        return False

    def imap_unordered(self, f, xs):
        return map(f, xs)


def summary(rows):
    got = [r for r in rows if r["yaw"] is not None and r["sigma"]]
    err = [r["yaw"] - r["truth"] for r in got]
    z = [(r["yaw"] - r["truth"]) / r["sigma"] for r in got]
    s = {"sessions": len(rows), "measured": len(got),
         "rms_error_deg": math.sqrt(sum(e * e for e in err) / len(err)) if err else float("nan"),
         "max_abs_error_deg": max(abs(e) for e in err) if err else float("nan"),
         "mean_error_deg": sum(err) / len(err) if err else float("nan"),
         "rms_z": math.sqrt(sum(v * v for v in z) / len(z)) if z else float("nan"),
         "mean_sigma_deg": sum(r["sigma"] for r in got) / len(got) if got else float("nan"),
         "pass": sum(1 for r in rows if r["status"] == "PASS"),
         "fail": sum(1 for r in rows if r["status"] == "FAIL"),
         "inconclusive": sum(1 for r in rows if r["status"] == "INCONCLUSIVE"),
         "pass_outside_1.2": sum(1 for r in rows if r["status"] == "PASS" and abs(r["truth"]) > 1.2),
         "fail_inside_0.8": sum(1 for r in rows if r["status"] == "FAIL" and abs(r["truth"]) < 0.8),
         "not_measured": len(rows) - len(got)}
    return s


# config.c's defaults for what the shipped config leaves out
DEFAULT_FLOOR_DEG, PATHS_K_SIGMA = 0.01, 3.0
# the drive's reasons: no path is judged whatever it measured
_YAW_REASONS = (None, "paths_disagree")


def _verdict(y, sigma, k, tol):
    a, s = abs(y), k * sigma
    return "FAIL" if a - s > tol else "PASS" if a + s <= tol else "INCONCLUSIVE"


def path_rows(rows, path, refloor=None):
    """Rows of one path ("radar", "lidar"; "judged": the report's), each
    path judged by the yaw's k-sigma rule; with refloor the radar path's
    floor replaced (and the combination redone) as the program would."""
    out = []
    for r in rows:
        k, tol = r.get("k_sigma") or 2.0, r.get("tolerance") or 1.0
        rd, ld = dict(r.get("radar") or {}), dict(r.get("lidar") or {})
        if refloor is not None and rd.get("yaw") is not None:
            f0 = DEFAULT_FLOOR_DEG if r.get("floor") is None else r["floor"]
            rd["sigma"] = math.sqrt(max(rd["sigma"] ** 2 - f0 ** 2, 0.0) + refloor ** 2)
        judgeable = r.get("reason") in _YAW_REASONS and r.get("status") is not None
        if path in ("radar", "lidar"):
            p = rd if path == "radar" else ld
            y, sg = p.get("yaw"), p.get("sigma")
            st = _verdict(y, sg, k, tol) if judgeable and y is not None else r.get("status") and "INCONCLUSIVE"
        elif refloor is None:
            y, sg, st = r["yaw"], r["sigma"], r["status"]
        elif not judgeable:
            y, sg, st = None, None, r.get("status")
        elif rd.get("yaw") is not None and ld.get("yaw") is not None:
            d, sd = rd["yaw"] - ld["yaw"], math.hypot(rd["sigma"], ld["sigma"])
            wr, wl = rd["sigma"] ** -2, ld["sigma"] ** -2
            y, sg = (rd["yaw"] * wr + ld["yaw"] * wl) / (wr + wl), (wr + wl) ** -0.5
            if abs(d) > PATHS_K_SIGMA * sd:  # paths_disagree: no yaw judged
                y, sg, st = None, None, "INCONCLUSIVE"
            else:
                st = _verdict(y, sg, k, tol)
        else:
            p = rd if rd.get("yaw") is not None else ld
            y, sg = p.get("yaw"), p.get("sigma")
            st = _verdict(y, sg, k, tol) if y is not None else "INCONCLUSIVE"
        out.append({"truth": r["truth"], "yaw": y, "sigma": sg, "status": st})
    return out


def _rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")


def lidar_sources(rows):
    """The LiDAR path's error split into its two parts over the rows that
    measured it and carry them (add_sources): the calibration's theta_z
    error and the direction of travel's (the scan matching's). The path's
    yaw is the direction turned by theta_z into the radar frame, so to first
    order its error is -(direction error + theta_z error); what is left is
    the calibration's tilt (theta_y, theta_x) through the ground plane."""
    got = [r for r in rows if (r.get("lidar") or {}).get("yaw") is not None
           and (r.get("calib") or {}).get("theta_z_error") is not None
           and r["lidar"].get("direction_error") is not None]
    if not got:
        return None
    tz = [r["calib"]["theta_z_error"] for r in got]
    dr = [r["lidar"]["direction_error"] for r in got]
    err = [r["lidar"]["yaw"] - r["truth"] for r in got]
    tzs = [r["calib"]["theta_z_sigma"] for r in got]
    drs = [r["lidar"]["direction_sigma"] for r in got]
    return {"measured": len(got), "lidar_rms_error_deg": _rms(err),
            "theta_z_rms_error_deg": _rms(tz), "theta_z_max_abs_error_deg": max(abs(v) for v in tz),
            "theta_z_mean_sigma_deg": sum(tzs) / len(tzs),
            "theta_z_rms_z": _rms([e / sg for e, sg in zip(tz, tzs) if sg]),
            "direction_rms_error_deg": _rms(dr), "direction_max_abs_error_deg": max(abs(v) for v in dr),
            "direction_mean_sigma_deg": sum(drs) / len(drs),
            "direction_rms_z": _rms([e / sg for e, sg in zip(dr, drs) if sg]),
            "rest_rms_deg": _rms([e + a + b for e, a, b in zip(err, tz, dr)]),
            "mean_calibration_sigma_deg": sum(r["lidar"]["calibration_sigma"] for r in got) / len(got),
            "mean_poses": sum(r["calib"]["poses"] or 0 for r in got) / len(got)}


def compare(out):
    """The daemon against check on the same recordings: the largest
    differences of the reports' yaw and sigma (both printed by cJSON), of
    result.json's (printed %.17g: exact) from check's report, and the sessions
    whose verdicts or whole yaw sections differ. cJSON prints a number with 15
    digits when that reads back within DBL_EPSILON of it (relative), so a
    report.json number can be 1 ulp off the double: result.json against a
    report is compared relatively."""
    dy = ds = dj = rel = 0.0
    verdicts = sections = missing = 0
    for o in out:
        c, d = o["check"], o["daemon"]
        jy = d.get("result_yaw") or {}
        if c["yaw"] is None or d["yaw"] is None:
            missing += (c["yaw"] is None) != (d["yaw"] is None)
        elif "yaw_deg" not in jy:
            missing += 1  # measured, but result.json does not hold it
        else:
            dy = max(dy, abs(c["yaw"] - d["yaw"]))
            ds = max(ds, abs(c["sigma"] - d["sigma"]))
            for a, b in ((c["yaw"], jy["yaw_deg"]), (c["sigma"], jy["sigma_deg"])):
                dj = max(dj, abs(a - b))
                rel = max(rel, abs(a - b) / max(abs(a), abs(b), 1e-300))
        stored = STATUS[jy["status"]] if jy.get("status") in (0, 1, 2) else None
        verdicts += c["status"] != d["status"] or (c["status"] in STATUS and stored != c["status"])
        sections += not o.get("same_section")
    return {"max_abs_yaw_check_minus_daemon_deg": dy, "max_abs_sigma_check_minus_daemon_deg": ds,
            "max_abs_check_report_minus_result_json_deg": dj, "max_rel_check_report_minus_result_json": rel,
            "verdicts_differ": verdicts,
            "yaw_sections_differ": sections, "measured_by_one_only": missing}


def criteria(s, n):
    return [s["measured"] == n, s["rms_error_deg"] <= 0.1, 0.8 <= s["rms_z"] <= 1.25,
            s["pass_outside_1.2"] == 0, s["fail_inside_0.8"] == 0]


ARC_RADII = [None, 100, -100, 300, -300, 1000, -1000, 3000, -3000]


def _arc(a):
    build, r = a
    s = base()
    if r is not None:
        s["drive"].update({"path": "arc", "radius_m": r})
    tmp = tempfile.mkdtemp(prefix="bench_yaw-arc-")
    try:
        truth, rep = run_session(build, tmp, "arc", s)
        y = rep["yaw"]
        rd = y["radar"]
        return {"radius_m": r, "lever_m": s["radar"]["mount"]["position_m"][0],
                "radar_error_deg": rd["yaw_deg"] - truth["radar_yaw"]["yaw_thrust_deg"] if rd["measured"] else None,
                "doppler_psi_deg": rd.get("azimuth_plane_yaw_deg"), "radar_reason": rd.get("reason"),
                "drive_turn_deg_per_m": y["drive"]["turn_deg_per_m"], "lidar_turn_deg_per_m": y["lidar"]["turn_deg_per_m"],
                "lidar_heading_change_deg": y["lidar"]["heading_change_deg"],
                "straightness_source": y["drive"].get("straightness_source"),
                "curve_bias_deg": y["drive"].get("curve_bias_deg"), "status": y["status"], "reason": y["reason"]}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def arcs(build, jobs):
    """The arcs' table (see the top) and its checks."""
    with multiprocessing.Pool(jobs) if jobs > 1 else _Serial() as p:
        rows = list(p.imap_unordered(_arc, [(build, r) for r in ARC_RADII]))
    rows.sort(key=lambda o: ARC_RADII.index(o["radius_m"]))
    psi0 = rows[0]["doppler_psi_deg"]
    for o in rows:
        r = o["radius_m"]
        o["doppler_shift_deg"] = o["doppler_psi_deg"] - psi0 if o["doppler_psi_deg"] is not None else None
        o["predicted_shift_deg"] = -math.degrees(math.atan(o["lever_m"] / r)) if r else 0.0
        print("bench_yaw: arc " + json.dumps(o), flush=True)
    by = {o["radius_m"]: o for o in rows}
    ok = [by[None]["status"] != "INCONCLUSIVE", by[3000]["status"] != "INCONCLUSIVE",
          by[-3000]["status"] != "INCONCLUSIVE"]
    ok += [by[r]["status"] == "INCONCLUSIVE" and by[r]["reason"] == "turn" for r in (100, -100, 300, -300)]
    print("%d passed, %d failed" % (sum(ok), len(ok) - sum(ok)))


def main():
    build = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else "build"
    if "--arcs" in sys.argv:
        jobs = int(sys.argv[sys.argv.index("--jobs") + 1]) if "--jobs" in sys.argv else 1
        return arcs(build, jobs)
    n, seed, through, jobs = 200, 1, "both", 1
    if "--sessions" in sys.argv:
        n = int(sys.argv[sys.argv.index("--sessions") + 1])
    if "--seed" in sys.argv:
        seed = int(sys.argv[sys.argv.index("--seed") + 1])
    if "--through" in sys.argv:
        through = sys.argv[sys.argv.index("--through") + 1]
        assert through in ("check", "daemon", "both"), through
    if "--jobs" in sys.argv:
        jobs = int(sys.argv[sys.argv.index("--jobs") + 1])
    floor = float(sys.argv[sys.argv.index("--floor") + 1]) if "--floor" in sys.argv else None
    boot = int(sys.argv[sys.argv.index("--bootstrap") + 1]) if "--bootstrap" in sys.argv else 0
    poses = sys.argv[sys.argv.index("--poses") + 1] if "--poses" in sys.argv else "yaw"
    skip = int(sys.argv[sys.argv.index("--skip") + 1]) if "--skip" in sys.argv else 0
    assert poses in ("yaw", "workshop"), poses
    refloor = [float(f) for f in sys.argv[sys.argv.index("--refloor") + 1].split(",")] if "--refloor" in sys.argv else []
    t0 = time.time()
    if "--summarise" in sys.argv:
        pre = "bench_yaw: session "
        with open(sys.argv[sys.argv.index("--summarise") + 1]) as f:
            out = sorted((json.loads(l[len(pre):]) for l in f if l.startswith(pre)), key=lambda r: r["i"])
        n = len(out)  # the pose set is not in the rows: --poses says it for the summary line
        through = "both" if "check" in out[0] and "daemon" in out[0] else "daemon" if "daemon" in out[0] else "check"
    else:
        with tempfile.TemporaryDirectory() as tmp:
            out = sessions(build, n, seed, tmp, through, jobs, progress=True, worlds="--worlds" in sys.argv, floor=floor,
                           bootstrap=boot, poses=poses, skip=skip)
    ok = []
    for lab, key in (("radalign check", "check"), ("radalignd", "daemon")):
        if key not in out[0]:
            continue
        s = summary([o[key] for o in out])
        print("bench_yaw: %s: %s" % (lab, json.dumps(s)))
        ok += criteria(s, n)
        for path in ("radar", "lidar"):
            ps = summary(path_rows([o[key] for o in out], path))
            print("bench_yaw: %s, the %s path alone: %s" % (lab, path, json.dumps(ps)))
            ok += criteria(ps, n)[1:]  # a path may not measure every session
        src = lidar_sources([o[key] for o in out])
        if src:
            print("bench_yaw: %s, the LiDAR path's parts: %s" % (lab, json.dumps(src)))
        for f in refloor:
            for path in ("radar", "judged"):
                ps = summary(path_rows([o[key] for o in out], path, f))
                print("bench_yaw: %s, floor %.4g deg, %s: %s" % (lab, f, path, json.dumps(ps)))
    if through == "both":
        c = compare(out)
        print("bench_yaw: radalignd against radalign check: " + json.dumps(c))
        for o in out:
            if not o.get("same_section"):
                print("  session %d: check %s %s, radalignd %s %s %s" % (
                    o["i"], o["check"]["status"], o["check"]["yaw"], o["daemon"]["status"], o["daemon"]["yaw"],
                    o["daemon"].get("error", "")))
        ok += [c["max_abs_yaw_check_minus_daemon_deg"] == 0, c["max_abs_sigma_check_minus_daemon_deg"] == 0,
               c["max_rel_check_report_minus_result_json"] <= sys.float_info.epsilon,
               c["verdicts_differ"] == 0, c["yaw_sections_differ"] == 0, c["measured_by_one_only"] == 0]
    print("bench_yaw: %d sessions (%s), seed %d, through %s, poses %s, %.0f s" % (
        n, "the first %d" % n if n and out[-1]["i"] == n - 1 else "numbers %s" % [o["i"] for o in out],
        seed, through, poses, time.time() - t0))
    print("%d passed, %d failed" % (sum(ok), len(ok) - sum(ok)))


if __name__ == "__main__":
    main()
