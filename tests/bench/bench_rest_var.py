#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Are the registrar's rest variances honest? (issue #21, "Whole sessions")

For each simulated session (bench_stats.make_scenario with the given layout,
seed and --set options): radalign simulate, then radalign register; each
accepted rest group is matched to its true pose in truth.json (the nearest
true reflector in the LiDAR frame), and its means are compared with the truth:
for range, azimuth and each LiDAR position axis, the squared error of the rest
mean over the variance the registrar states for it (correspondences.csv). An
honest variance gives err^2/var of mean 1; the LiDAR position also as its
Mahalanobis distance over 3 with the full covariance.

Printed per condition and component: the mean of err^2/var (with its standard
error), the median, and mean(err^2)/mean(var); also the radar terms: sd^2/n,
the quantisation term as each rest would state it by itself (its own
Sheppard-corrected sigma; the registrar now pools sigma over the rests) and from
the simulator's true sigma.

usage: bench_rest_var.py BUILD [--sessions N] [--seed S] [--layout NAME ...]
                         [--set KEY=JSON ...] [--heights H] [--positions P] [--csv FILE]
       bench_rest_var.py --summarise FILE.csv
Asserts nothing (a benchmark); one session is ~30 s here.
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import bench_stats  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
# the layouts' steps (src/sensor/radar_layouts.c): range m, azimuth deg, Cartesian x/y m
STEPS = {"srr208": (0.2, 2.0, 0), "esr": (0.1, 0.1, 0), "mrr": (0.015625, math.degrees(0.0003834), 0),
         "ars408-clusters": (0, 0, 0.2), "ars408-objects": (0, 0, 0.2)}


def quantised_mean_ms(q, sigma):
    """As register.c: the mean square a step-q quantiser adds to the mean of many readings of noise sigma."""
    if not q > 0:
        return 0.0
    a = 4 * math.pi ** 2 * sigma ** 2 / q ** 2
    return q * q / (2 * math.pi ** 2) * sum(math.exp(-a * k * k) / (k * k) for k in range(1, 200))


def read_corr(path):
    rows = [l for l in open(path) if not l.startswith("#")]
    return list(csv.DictReader(rows))


def session(build, args, layout, i, work):
    pitch, roll = bench_stats.truth_angles(i, args.seed)
    sets = [(k, json.loads(v)) for k, v in (s.split("=", 1) for s in args.set)]
    scen = bench_stats.make_scenario(pitch, roll, args.seed * 1000 + i, heights=args.heights,
                                     positions=args.positions, sets=sets, layout=layout)
    sdir, rdir = os.path.join(work, "s%d" % i), os.path.join(work, "r%d" % i)
    sj = os.path.join(work, "s%d.json" % i)
    json.dump(scen, open(sj, "w"))
    cfg = json.load(open(os.path.join(ROOT, "systemd", "radalign.json")))
    cfg["radar"]["layout"] = layout
    cj = os.path.join(work, "c%d.json" % i)
    json.dump(cfg, open(cj, "w"))
    radalign = os.path.join(build, "radalign")
    rows = []
    try:
        subprocess.run([radalign, "simulate", "--quiet", "--scenario", sj, "--out", sdir], check=True,
                       capture_output=True)
        subprocess.run([radalign, "register", "--quiet", "--config", cj, "--can", os.path.join(sdir, "radar.log"),
                        "--lidar", os.path.join(sdir, "lidar.pcap"), "--out", rdir], check=True, capture_output=True)
        truth = json.load(open(os.path.join(sdir, "truth.json")))
        reg = json.load(open(os.path.join(rdir, "registration.json")))
        corr = read_corr(os.path.join(rdir, "correspondences.csv"))
        rbias = scen["radar"].get("range_bias_m", 0.0)
        for g in reg["groups"]:
            if g["status"] != "accepted" or g.get("correspondence", -1) < 0:
                continue
            c = corr[g["correspondence"]]
            x = [float(c[k]) for k in ("x_m", "y_m", "z_m")]
            pose = min(truth["target_poses"], key=lambda p: sum((a - b) ** 2 for a, b in zip(p["reflector_lidar_m"], x)))
            tl = pose["reflector_lidar_m"]
            cov = [[float(c["cov_" + "".join(sorted(a + b, key="xyz".index)) + "_m2"]) for b in "xyz"] for a in "xyz"]
            row = {"layout": layout, "session": i, "pose": pose["pose"], "pairs": g["pairs"], "fixes": g["fixes"],
                   "range_err": float(c["range_m"]) - pose["range_m"] - rbias,
                   "azimuth_err": float(c["azimuth_deg"]) - pose["azimuth_deg"],
                   "range_var": float(c["range_var_m2"]), "azimuth_var": float(c["azimuth_var_deg2"]),
                   "range_sd": g["range_sd_m"], "azimuth_sd": g["azimuth_sd_deg"], "range": pose["range_m"]}
            for k, a in enumerate("xyz"):
                row[a + "_err"] = x[k] - tl[k]
                row[a + "_var"] = cov[k][k]
            e = [row[a + "_err"] for a in "xyz"]
            try:
                inv = invert3(cov)
                row["maha3"] = sum(e[a] * inv[a][b] * e[b] for a in range(3) for b in range(3)) / 3
            except ZeroDivisionError:
                row["maha3"] = float("nan")
            rows.append(row)
    finally:
        for p in (sdir, rdir):
            shutil.rmtree(p, ignore_errors=True)
    return rows


def invert3(m):
    a, b, c = m[0]
    d, e, f = m[1]
    g, h, i = m[2]
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if det == 0:
        raise ZeroDivisionError
    return [[(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det],
            [(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det],
            [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det]]


def ratio_stats(rs):
    rs = [r for r in rs if math.isfinite(r)]
    if not rs:
        return "-"
    n = len(rs)
    m = sum(rs) / n
    se = math.sqrt(sum((r - m) ** 2 for r in rs) / (n - 1) / n) if n > 1 else float("nan")
    med = sorted(rs)[n // 2]
    return "%.2f ± %.2f (median %.2f)" % (m, se, med)


def summarise(rows, args_set, scen_sigma):
    by = {}
    for r in rows:
        by.setdefault(r["layout"], []).append(r)
    for lay, rs in by.items():
        print("%s: %d rests from %d sessions %s" % (lay, len(rs), len({r["session"] for r in rs}), args_set))
        for comp in ("range", "azimuth", "x", "y", "z"):
            q = [float(r[comp + "_err"]) ** 2 / float(r[comp + "_var"]) for r in rs if float(r[comp + "_var"]) > 0]
            me = sum(float(r[comp + "_err"]) ** 2 for r in rs) / len(rs)
            mv = sum(float(r[comp + "_var"]) for r in rs) / len(rs)
            print("  %-8s mean err^2/var %s; mean err^2 / mean var %.2f" % (comp, ratio_stats(q), me / mv))
        print("  %-8s mean %s" % ("xyz maha/3", ratio_stats([float(r["maha3"]) for r in rs])))
        qr, qa, _ = STEPS.get(lay, (0, 0, 0))
        sr, sa = scen_sigma
        for comp, q, s in (("range", qr, sr), ("azimuth", qa, sa)):
            if not q:
                continue
            # what the registrar states, split; and the same from the true sigma
            noise = [float(r[comp + "_sd"]) ** 2 / float(r["pairs"]) for r in rs]
            quant = [quantised_mean_ms(q, math.sqrt(max(float(r[comp + "_sd"]) ** 2 - q * q / 12, 0))) for r in rs]
            sd2 = sum(float(r[comp + "_sd"]) ** 2 for r in rs) / len(rs)
            print("  %-8s sd^2/n %.3g; the q term from each rest's own Sheppard sigma %.3g (mean); from the true sigma %.3g:"
                  " %.3g; mean sd^2 %.3g"
                  " (sigma^2 + q^2/12 = %.3g); mean err^2 %.3g" % (
                      comp, sum(noise) / len(rs), sum(quant) / len(rs), s, quantised_mean_ms(q, s), sd2,
                      s * s + q * q / 12, sum(float(r[comp + "_err"]) ** 2 for r in rs) / len(rs)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build", nargs="?")
    ap.add_argument("--sessions", "-n", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--layout", nargs="+", default=["srr208"])
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--heights", type=int, default=9)
    ap.add_argument("--positions", type=int, default=3)
    ap.add_argument("--csv")
    ap.add_argument("--summarise", nargs="+", metavar="CSV")
    args = ap.parse_args()
    base = json.load(open(bench_stats.BASE_SCENARIO))["radar"]
    sig = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.set)}
    sigma = (sig.get("radar.range_sigma_m", base["range_sigma_m"]), sig.get("radar.azimuth_sigma_deg",
                                                                           base["azimuth_sigma_deg"]))
    if args.summarise:
        rows = []
        for p in args.summarise:
            rows += list(csv.DictReader(open(p)))
        summarise(rows, args.set, sigma)
        return 0
    work = tempfile.mkdtemp(prefix="rest_var_")
    rows = []
    try:
        for lay in args.layout:
            for i in range(args.sessions):
                rows += session(args.build, args, lay, i, work)
                print("bench_rest_var: %s session %d: %d rests" % (lay, i, len(rows)), file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if args.csv and rows:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    summarise(rows, args.set, sigma)
    return 0


if __name__ == "__main__":
    sys.exit(main())
