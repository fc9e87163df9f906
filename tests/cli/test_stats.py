#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The handful of the session statistics for make check (the full run is
tests/bench/bench_stats.py, make bench).

Five small simulated sessions with fixed seeds and fixed true pitch/roll: two inside
+-0.8 deg, one between 0.8 and 1.2, two outside +-1.2. Each must keep the verdict rules
(no PASS with a true angle outside +-1.2 deg, no FAIL with both inside +-0.8 deg; a
true angle beyond 2 deg must FAIL) and a loose error bound (|error| <= 3 sigma + 0.15
deg, pitch and roll). Then the bad sessions, none of which may PASS, each with its
reason: no drive after the target poses, a drive on a slope, too few target poses, a
radar that never sees the target. A plane slope is level ground to the vehicle driving on
it, so that session must also be measured as well as a level one.

usage: test_stats.py BUILD_DIR        (ends "N passed, N failed"; exit 1 on a failure)
"""
import os
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "bench"))
import bench_stats as bs  # noqa: E402
from tally import Tally  # noqa: E402  (tests/cli/tally.py)

# small sessions, as tests/cli/test_check.sh: 9 heights x 2 (0.3-1.4 m), a 20 s drive
SMALL = dict(heights=9, positions=2, hmin=0.3, hmax=1.4, drive_s=20.0)

# name, true pitch, true roll, scenario seed
GOOD = [
    ("inside-a", 0.3, -0.4, 601),
    ("inside-b", -0.5, 0.2, 602),
    ("middle", 1.0, -0.3, 603),
    ("outside-a", -1.6, 0.9, 604),
    ("outside-b", 2.6, -2.2, 605),
]

# name, pitch, roll, seed, scenario changes, what the reason must say (stderr or advice)
BAD = [
    # the session ends 0.5 s after the last pose: no drive (it was "no usable ground plane" before
    # the drive was found from the data)
    ("no-drive", 1.5, 0.3, 611, dict(drive_s=0.0), [], "no drive found"),
    # the whole yard (and so the drive) on an 8 deg slope, the radar pitched 1.6 deg. The vehicle
    # lies on the plane at every heading (src/sim/sim_world.c), so the ground is level in the vehicle
    # frame: the check must measure the truth as on level ground (checked below: a verdict, never
    # a PASS, the errors within the good sessions' bound and the ground's share of them small).
    # Before the simulator's roll sign was fixed the vehicle tilted up to 16 deg against the plane
    # it drove on and the robust average took every revolution (its 3-MAD limit grew with the
    # spread): roll came out 2.4 deg wrong.
    ("slope", 1.6, 0.4, 612, {}, [("ground.slope_deg", 8.0)], None),
    # 2 x 2 poses: fewer than the 7 radalign check needs
    ("few-poses", 0.2, 0.1, 613, dict(heights=2, positions=2, drive_s=10.0), [], "target poses"),
    # the target's RCS far below the detection threshold: the radar never reports it
    ("radar-blind", 0.2, 0.1, 614, dict(drive_s=10.0), [("radar.rcs_c0_dbsm", -10.0)], "target poses"),
]

TALLY = Tally(sys.stdout)
check = TALLY.check


def good_session(build, work, case):
    name, p, r, seed = case
    s = bs.make_scenario(p, r, seed, **SMALL)
    return case, bs.run_session(build, s, work, name=name, bootstrap=100)


def bad_session(build, work, case):
    name, p, r, seed, size, sets, _ = case
    kw = dict(SMALL)
    kw.update(size)
    s = bs.make_scenario(p, r, seed, sets=sets, **kw)
    return case, bs.run_session(build, s, work, name=name, bootstrap=100)


def fmt(row):
    if "pitch" not in row:
        # the job's own message (the first line), not the report's path after it
        return "%s (exit %s, %s): %s" % (row.get("status"), row.get("exit"), row.get("reason"),
                                         (row.get("error") or "").splitlines()[:1])
    return "%s: pitch %+.2f +- %.2f (truth %+.2f, error %+.3f), roll %+.2f +- %.2f (truth %+.2f, error %+.3f)" % (
        row["status"], row["pitch"], row["pitch_sigma"], row["true_pitch"], row["pitch_err"], row["roll"],
        row["roll_sigma"], row["true_roll"], row["roll_err"])


def main():
    build = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "build")
    if not os.access(os.path.join(build, "radalign"), os.X_OK):
        check(False, "test_stats: %s/radalign is not built" % build)
        return TALLY.done()
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="radalign-test-stats-") as work, ThreadPoolExecutor(2) as pool:
        futs = [pool.submit(good_session, build, work, c) for c in GOOD]
        futs += [pool.submit(bad_session, build, work, c) for c in BAD]
        results = [f.result() for f in futs]

    for case, row in results[:len(GOOD)]:
        name = case[0]
        print("%-10s %s" % (name, fmt(row)))
        check("pitch_err" in row, "%s: no verdict: %s" % (name, fmt(row)))
        if "pitch_err" not in row:
            continue
        b = bs.band(row["true_pitch"], row["true_roll"])
        check(not (b == "outside" and row["status"] == "PASS"), "%s: PASS with a true angle outside +-1.2" % name)
        check(not (b == "inside" and row["status"] == "FAIL"), "%s: FAIL with both true angles inside +-0.8" % name)
        if max(abs(row["true_pitch"]), abs(row["true_roll"])) > 2.0:
            check(row["status"] == "FAIL", "%s: a true angle beyond 2 deg is %s" % (name, row["status"]))
        for a in ("pitch", "roll"):
            lim = 3 * row[a + "_sigma"] + 0.15
            check(abs(row[a + "_err"]) <= lim, "%s: %s error %+.3f beyond 3 sigma + 0.15 = %.3f" % (
                name, a, row[a + "_err"], lim))
        check(row.get("identifiability") == "identifiable", "%s: %s" % (name, row.get("identifiability")))

    for case, row in results[len(GOOD):]:
        name, reason = case[0], case[6]
        print("%-10s %s" % (name, fmt(row)))
        check(row.get("status") not in ("PASS", "SIM_ERROR", None), "%s: %s" % (name, fmt(row)))
        # a verdict that is not PASS exits 1 (FAIL) or 3 (INCONCLUSIVE); a run that stops short 4 (no result)
        want = (1, 3) if "pitch" in row else (4,)
        check(row.get("exit") in want, "%s: exit status %s, want %s (no PASS)" % (name, row.get("exit"), want))
        if name == "slope":
            # a plane slope is level ground to the vehicle: a verdict measured as on the flat
            check("pitch" in row, "slope: no verdict: %s" % fmt(row))
        if name == "slope" and "pitch" in row:
            for a in ("pitch", "roll"):
                lim = 3 * row[a + "_sigma"] + 0.15
                check(abs(row[a + "_err"]) <= lim, "slope: %s error %+.3f beyond 3 sigma + 0.15 = %.3f" % (
                    a, row[a + "_err"], lim))
                # the true calibration with the measured ground normal: the ground's own error
                check(abs(row[a + "_err_ground"]) <= 0.1, "slope: the ground alone puts %s %+.3f deg off" % (
                    a, row[a + "_err_ground"]))
            check(row["ground_outliers"] <= 0.1 * (row["ground_used"] + row["ground_outliers"]),
                  "slope: %d of %d revolutions left out of the ground average" % (
                      row["ground_outliers"], row["ground_used"] + row["ground_outliers"]))
        if "pitch" in row:
            # a verdict: it must keep the rules against the truth and say why
            b = bs.band(row["true_pitch"], row["true_roll"])
            check(not (b == "outside" and row["status"] == "PASS"), "%s: PASS outside +-1.2" % name)
            check(bool(row.get("advice")), "%s: a verdict without advice" % name)
        else:
            err = row.get("error") or ""
            check(err.startswith("radalign check: ") and (reason is None or reason in err),
                  "%s: the reason should mention '%s': %r" % (name, reason, err))
    print("test_stats: %.0f s" % (time.monotonic() - t0))
    return TALLY.done()


if __name__ == "__main__":
    sys.exit(main())
