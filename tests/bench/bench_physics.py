#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Radar physics outside the estimator's model (issue #21): each effect alone and
all together, through radalign check and radalignd, with bench_stats.py.

Each condition is bench_stats.py BUILD -n N --heights 9 --positions 3 --through both
with the condition's --set options (the scenario's "physics" section, README
`radalign simulate`); the same N true pitch/roll pairs (seed 1, +-3 deg) and seeds
in every condition, so the rows differ by the effect alone. Prints one table row per
condition and program: bias and RMS of pitch and roll, RMS(error/sigma), step 2's
chi2/dof median, the verdicts and the wrong ones (PASS outside +-1.2 deg, FAIL
inside +-0.8 deg), and how far radalignd is from check.

usage: bench_physics.py BUILD [--sessions N] [--out DIR] [--only NAME ...] [--jobs J]
       bench_physics.py --summarise DIR      (the table again from DIR's CSVs)
"""
import argparse
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import bench_stats  # noqa: E402

# name, what, the --set options (realistic strengths; their sources in sim_physics.c and the README)
CONDITIONS = [
    ("model", "the estimator's own model (no physics section)", []),
    ("azimuth_gain", "antenna azimuth gain -3 dB at +-75 deg (SRR 20X HFoV 150 deg)",
     ["physics.azimuth_gain_db=-3"]),
    ("sinc2", "sinc^2 elevation pattern, the same -3 dB width", ['physics.elevation_pattern="sinc2"']),
    ("directivity", "trihedral directivity (-3 dB at 20 deg), axis level, aim error 3 deg",
     ["physics.reflector_directivity=1"]),
    ("multipath", "floor multipath, concrete (ITU-R P.2040), 24 GHz, horizontal pol.",
     ["physics.multipath=1"]),
    ("biases", "range bias +0.1 m, azimuth scale error +2%",
     ["radar.range_bias_m=0.1", "physics.azimuth_scale_error=0.02"]),
    ("dry", "all of the above but the multipath (a floor that does not reflect)",
     ["physics.azimuth_gain_db=-3", 'physics.elevation_pattern="sinc2"', "physics.reflector_directivity=1",
      "radar.range_bias_m=0.1", "physics.azimuth_scale_error=0.02"]),
    ("all", "all of the above together",
     ["physics.azimuth_gain_db=-3", 'physics.elevation_pattern="sinc2"', "physics.reflector_directivity=1",
      "physics.multipath=1", "radar.range_bias_m=0.1", "physics.azimuth_scale_error=0.02"]),
]


def run(build, name, sets, n, out, jobs):
    csv = os.path.join(out, name + ".csv")
    cmd = [sys.executable, os.path.join(HERE, "bench_stats.py"), build, "-n", str(n), "-j", str(jobs), "--heights", "9",
           "--positions", "3", "--through", "both", "--csv", csv, "--compare-config-set",
           'calibration.model="paper"']
    for s in sets:
        cmd += ["--set", s]
    log = open(os.path.join(out, name + ".log"), "w")
    print("bench_physics: %s: %s" % (name, " ".join(cmd)), flush=True)
    subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, check=False)


def figures(rows):
    ok = [r for r in rows if "pitch_err" in r and r.get("pitch_sigma", 0) > 0]
    if not ok:
        return None
    f = {"n": len(rows), "ok": len(ok)}
    for a in ("pitch", "roll"):
        e = [r[a + "_err"] for r in ok]
        s = bench_stats.stats(e)
        f[a + "_bias"], f[a + "_se"], f[a + "_rms"] = s["mean"], s["se"], s["rms"]
        f[a + "_z"] = bench_stats.stats([r[a + "_err"] / r[a + "_sigma"] for r in ok])["rms"]
        f[a + "_sigma"] = sorted(r[a + "_sigma"] for r in ok)[len(ok) // 2]
    # the error's slope against the true angle: a bias that grows with the misalignment
    for a in ("pitch", "roll"):
        xs, ys = [r["true_" + a] for r in ok], [r[a + "_err"] for r in ok]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        sxx = sum((x - mx) ** 2 for x in xs)
        f[a + "_slope"] = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else float("nan")
    az = [r.get("rcs_azimuth") for r in ok if r.get("rcs_azimuth") in (0, 1, 0.0, 1.0)]
    f["cphi"] = "%d/%d" % (sum(int(x) for x in az), len(az)) if az else "–"
    # the quartic term and the azimuth scale (columns of newer runs only)
    for key, col in (("c4", "rcs_psi4"), ("kphi", "azimuth_scale")):
        v = [r.get(col) for r in ok if r.get(col) in (0, 1, 0.0, 1.0)]
        f[key] = "%d/%d" % (sum(int(x) for x in v), len(v)) if v else "–"
    c2 = sorted(r["step2_chi2_dof"] for r in ok if isinstance(r.get("step2_chi2_dof"), float))
    f["chi2"] = c2[len(c2) // 2] if c2 else float("nan")
    f["verdicts"] = "/".join(str(sum(r.get("status") == k for r in rows)) for k in ("PASS", "FAIL", "INCONCLUSIVE"))
    f["wrong"] = sum(1 for r in rows if "true_pitch" in r and (
        (r.get("status") == "PASS" and bench_stats.band(r["true_pitch"], r["true_roll"]) == "outside") or
        (r.get("status") == "FAIL" and bench_stats.band(r["true_pitch"], r["true_roll"]) == "inside")))
    f["near"] = sum(1 for r in rows if "true_pitch" in r and bench_stats.band(r["true_pitch"], r["true_roll"]) == "middle")
    return f


def table(out):
    print("| condition | program | sessions | pitch bias (±se) | pitch RMS | roll bias (±se) | roll RMS | "
          "median σ pitch/roll | RMS error/σ pitch/roll | |bias| < σ/3 | error slope vs truth pitch/roll | "
          "step-2 χ²/dof median | c_φ / c4 / k_φ kept | PASS/FAIL/INCONCL. | wrong |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, what, _ in CONDITIONS:
        for prog, suffix in (("check, paper's curve", "-other.csv"), ("check", ".csv"), ("radalignd", "-daemon.csv")):
            p = os.path.join(out, name + suffix)
            if not os.path.exists(p):
                continue
            f = figures(bench_stats.read_csv([p]))
            if not f:
                continue
            under = abs(f["pitch_bias"]) < f["pitch_sigma"] / 3 and abs(f["roll_bias"]) < f["roll_sigma"] / 3
            print("| %s | %s | %d | %+.3f° (±%.3f) | %.3f° | %+.3f° (±%.3f) | %.3f° | %.3f° / %.3f° | %.2f / %.2f | %s "
                  "| %+.3f / %+.3f | %s | %s | %s | %d |" % (
                      name if suffix == "-other.csv" else "", prog, f["ok"], f["pitch_bias"], f["pitch_se"], f["pitch_rms"],
                      f["roll_bias"], f["roll_se"], f["roll_rms"], f["pitch_sigma"], f["roll_sigma"], f["pitch_z"],
                      f["roll_z"], "yes" if under else "NO", f["pitch_slope"], f["roll_slope"],
                      "%.2f" % f["chi2"] if not math.isnan(f["chi2"]) else "–",
                      "%s / %s / %s" % (f["cphi"], f["c4"], f["kphi"]) if prog == "check" else "–",
                      f["verdicts"], f["wrong"]))
    for name, what, sets in CONDITIONS:
        print("- %s: %s (%s)" % (name, what, " ".join("--set " + s for s in sets) or "no --set"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build", nargs="?")
    ap.add_argument("--sessions", "-n", type=int, default=20)
    ap.add_argument("--jobs", "-j", type=int, default=2)
    ap.add_argument("--out", default=None, help="directory for the CSVs and logs (default build/bench/physics)")
    ap.add_argument("--only", nargs="+", help="these conditions only")
    ap.add_argument("--summarise", metavar="DIR")
    a = ap.parse_args()
    if a.summarise:
        table(a.summarise)
        return
    if not a.build:
        ap.error("BUILD is required")
    out = a.out or os.path.join(a.build, "bench", "physics")
    os.makedirs(out, exist_ok=True)
    # the combined case and the model first: they matter most when a run is cut short
    first = ["all", "model", "dry", "azimuth_gain", "multipath"]
    order = sorted(CONDITIONS, key=lambda c: first.index(c[0]) if c[0] in first else len(first))
    for name, _, sets in order:
        if a.only and name not in a.only:
            continue
        run(os.path.abspath(a.build), name, sets, a.sessions, out, a.jobs)
    table(out)


if __name__ == "__main__":
    main()
