#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# The yaw's statistics (issue 17, the radar path): simulated sessions with the
# radar's yaw uniform in +-3 deg and the thrust angle in +-0.3 deg
# (tests/data/scenarios/yaw.json, a straight drive with the Doppler), each
# through `radalign check` (bootstrap 0): the yaw's RMS error against
# truth.json's radar_yaw.yaw_thrust_deg, RMS(error/sigma), PASS outside
# +-1.2 deg and FAIL inside +-0.8 deg (the tolerance is 1 deg), and how many
# were INCONCLUSIVE. usage: bench_yaw.py BUILD [--sessions N] [--seed S]
import json, math, os, random, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_session(build, tmp, name, scen, check_args=()):
    """Simulate scen into tmp/name and check it: (truth, report)."""
    d = os.path.join(tmp, name)
    os.makedirs(d, exist_ok=True)
    sf = os.path.join(d, "scenario.json")
    with open(sf, "w") as f:
        json.dump(scen, f)
    subprocess.run([os.path.join(build, "radalign"), "simulate", "--quiet", "--scenario", sf, "--out", d], check=True)
    subprocess.run([os.path.join(build, "radalign"), "check", "--quiet", "--config",
                    os.path.join(ROOT, "systemd/radalign.json"), "--can", os.path.join(d, "radar.log"),
                    "--lidar", os.path.join(d, "lidar.pcap"), "--out", os.path.join(d, "out"),
                    "--bootstrap", "0", *check_args], stdout=subprocess.DEVNULL)
    truth = json.load(open(os.path.join(d, "truth.json")))
    report = json.load(open(os.path.join(d, "out", "report.json")))
    return truth, report


def base():
    with open(os.path.join(ROOT, "tests/data/scenarios/yaw.json")) as f:
        return json.load(f)


def sessions(build, n, seed, tmp):
    rng = random.Random(seed)
    rows = []
    for i in range(n):
        s = base()
        s["seed"] = seed * 1000 + i
        s["radar"]["mount"]["yaw_deg"] = rng.uniform(-3, 3)
        s["drive"]["thrust_angle_deg"] = rng.uniform(-0.3, 0.3)
        truth, rep = run_session(build, tmp, "s%03d" % i, s)
        y = rep.get("yaw", {})
        rows.append({"truth": truth["radar_yaw"]["yaw_thrust_deg"], "yaw": y.get("yaw_deg"),
                     "sigma": y.get("yaw_sigma_deg"), "status": y.get("status"), "reason": y.get("reason")})
    return rows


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
         "pass_outside_1.2": sum(1 for r in rows if r["status"] == "PASS" and abs(r["truth"]) > 1.2),
         "fail_inside_0.8": sum(1 for r in rows if r["status"] == "FAIL" and abs(r["truth"]) < 0.8),
         "inconclusive": sum(1 for r in rows if r["status"] == "INCONCLUSIVE"),
         "not_measured": len(rows) - len(got)}
    return s


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    n, seed = 200, 1
    if "--sessions" in sys.argv:
        n = int(sys.argv[sys.argv.index("--sessions") + 1])
    if "--seed" in sys.argv:
        seed = int(sys.argv[sys.argv.index("--seed") + 1])
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        rows = sessions(build, n, seed, tmp)
    s = summary(rows)
    s["seconds"] = round(time.time() - t0, 1)
    print("bench_yaw: " + json.dumps(s))
    ok = [s["measured"] == n, s["rms_error_deg"] <= 0.1, 0.8 <= s["rms_z"] <= 1.25,
          s["pass_outside_1.2"] == 0, s["fail_inside_0.8"] == 0]
    print("%d passed, %d failed" % (sum(ok), len(ok) - sum(ok)))


if __name__ == "__main__":
    main()
