#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The daemon's routine in replay and radalign check give the same answer on
# the same recording: pitch, roll and the six calibration parameters to 1e-9
# (issue 12). The sessions are chosen so that the registrar's RCS detection
# floor corrects some rests (report.json's rcs_floor.corrected > 0; asserted):
# that correction is applied when the registrar is sealed, which the daemon
# once skipped. Both programs use the shipped configuration unchanged.
# Then the yaw against the thrust line (issue 17; plain build only, as
# tests/cli/test_yaw.py): three short yaw sessions (a yaw in tolerance, one
# out of it, a turn) and a layout without a radial velocity, each through
# radalign check and radalignd's replay: the report's yaw section the same,
# result.json's yaw check's, and the two CAN frames radalignd sends over its
# state directory (gen_status_frames --state: the daemon's own view and
# encoders) decoded by cantools from the shipped DBC against result.json.
# tests/bench/bench_yaw.py (make bench) is the long version.
# usage: test_daemon_check.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"

# SEED:PITCH:DRIVE (the demo scenario; "-" keeps its 4.8 deg pitch and its
# 40 s drive). Seed 2 unchanged is the demo session itself (make demo); the
# others' drives are shorter, to keep the test quick.
sessions="2:-:- 11:-:20 12:-:20 14:-:20 21:2.5:20"
case "$B" in *san*) sessions="2:-:-" ;; esac

for s in $sessions; do
	IFS=: read -r seed pitch drive <<<"$s"
	S=$T/s$seed
	python3 - "$T/scn.json" "$pitch" "$drive" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/demo.json"))
if sys.argv[2] != "-":
    s["radar"]["mount"]["pitch_deg"] = float(sys.argv[2])
if sys.argv[3] != "-":
    s["drive"]["duration_s"] = float(sys.argv[3])
json.dump(s, open(sys.argv[1], "w"))
PY
	"$SIM" simulate --quiet --scenario "$T/scn.json" --seed "$seed" --out "$S" || { bad "seed $seed: simulate"; continue; }
	"$R" check --quiet --config systemd/radalign.json --can "$S/radar.log" --lidar "$S/lidar.pcap" \
		--out "$S/check" >"$S/check.txt" 2>"$S/check.err"
	[ -f "$S/check/report.json" ] && ok || bad "seed $seed: check wrote no report: $(cat "$S/check.err")"
	mkdir -p "$S/state"
	"$D" --config systemd/radalign.json --state-dir "$S/state" --replay-can "$S/radar.log" \
		--replay-lidar "$S/lidar.pcap" --start workshop --exit-when-done >"$S/d.out" 2>"$S/d.err"
	[ -f "$S/state/result.json" ] && ok || bad "seed $seed: the daemon stored no result: $(cat "$S/d.err")"
	python3 - "$S/check/report.json" "$S/state/result.json" "$seed" "$pitch" <<'PY' && ok || bad "seed $seed: radalignd and radalign check differ"
import json, math, sys
c, r = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
fl = c["rcs_floor"]
fin = c["calibration"]["final"]
want = [fin[k]["value"] * (math.pi / 180 if k.startswith("theta") else 1)
        for k in ("p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x")]
v = c["verdict"]
dc = max(abs(a - b) for a, b in zip(r["calibration"], want))
dp, dr = abs(r["pitch_deg"] - v["pitch_deg"]), abs(r["roll_deg"] - v["roll_deg"])
print("seed %s (pitch %s): rcs_floor corrected %d; check pitch %+.6f roll %+.6f, daemon pitch %+.6f roll %+.6f; "
      "calibration differs by %.1e" % (sys.argv[3], sys.argv[4], fl["corrected"], v["pitch_deg"], v["roll_deg"],
                                      r["pitch_deg"], r["roll_deg"], dc))
assert fl["corrected"] > 0, "the session's floor corrects nothing: it cannot tell"
assert dp < 1e-9 and dr < 1e-9, (dp, dr)
assert dc < 1e-9, dc
assert r["n_poses"] == c["correspondences"] and r["n_ground"] == c["ground"]["used"], (r["n_poses"], r["n_ground"])
PY
	# the daemon's report (STATE_DIR/reports/routine-*/) is radalign check's on
	# the same files: only the run's id, the program and the times differ
	python3 tests/tools/same_report.py "$S/check/report.json" "$S/state"/reports/routine-*/report.json && ok ||
		bad "seed $seed: the daemon's report.json differs from radalign check's"
	ls "$S/state"/reports/routine-*/report.html >/dev/null 2>&1 && ok || bad "seed $seed: no report.html"
	rm -f "$S/lidar.pcap" # 300 MB each
done

case "$B" in
*san*) ;;
*)
	out=$("${RA_PYTHON:-python3}" - "$B" "$T" <<'PY'
import glob, json, os, subprocess, sys
sys.path.insert(0, "tests/bench")
import bench_yaw as by
import cantools

B, T = sys.argv[1], sys.argv[2]
db = cantools.database.load_file("systemd/radalign-status.dbc", strict=True)
tool = os.path.join(B, "tests", "tools", "gen_status_frames")
passed = failed = 0


def check(cond, what):
    global passed, failed
    passed += bool(cond)
    failed += not cond
    if not cond:
        print("FAIL: yaw: " + what, file=sys.stderr)
    return cond


def centi(x):
    return int(round(x * 100))


def frames(state, config, res, name):
    """radalignd's two frames over state, decoded, against its result.json res."""
    got = subprocess.run([tool, "--state", state, "--config", config], capture_output=True, text=True)
    fr = dict(l.split() for l in got.stdout.splitlines() if l.strip())
    if not check(got.returncode == 0 and set(fr) == {"status", "yaw"}, "%s: gen_status_frames: %s" % (name, got.stderr)):
        return None
    st = db.decode_message("RadalignStatus", bytes.fromhex(fr["status"]), decode_choices=False, scaling=False)
    yw = db.decode_message("RadalignYaw", bytes.fromhex(fr["yaw"]), decode_choices=False, scaling=False)
    check(st["Verdict"] == res["verdict"] and st["Pitch"] == centi(res["pitch_deg"]) and
          st["Roll"] == centi(res["roll_deg"]) and st["ResultState"] == 0, "%s: status frame %s, result %s" % (name, st, res))
    y = res.get("yaw")
    if y is None:
        want = {"YawStatus": 2, "YawVerdict": 3, "Yaw": -32768, "YawSigma": 65535}
    elif "yaw_deg" in y:
        want = {"YawStatus": 0, "YawVerdict": y["status"], "Yaw": centi(y["yaw_deg"]), "YawSigma": centi(y["sigma_deg"])}
    else:
        want = {"YawStatus": 1, "YawVerdict": y["status"], "Yaw": -32768, "YawSigma": 65535}
    want.update(YawResultState=0, YawAliveCounter=st["AliveCounter"])
    check(yw == want, "%s: yaw frame %s, want %s (result.json yaw %s)" % (name, yw, want, y))
    return yw


cfg = by.daemon_config(T)
rows = []
for name, seed, yaw, thrust, drive, want in (("in-tolerance", 101, 0.3, 0.1, {}, "PASS"),
                                             ("misaligned", 102, -1.8, -0.2, {}, "FAIL"),
                                             ("turn", 103, 1.0, 0.0, {"path": "circle", "speed_mps": 1.5}, "INCONCLUSIVE")):
    s = by.base()
    s["seed"] = seed
    s["session"]["heights"] = 6
    s["radar"]["mount"].update({"pitch_deg": 0.2, "roll_deg": 0.1, "yaw_deg": yaw})
    s["drive"].update({"duration_s": 14, "thrust_angle_deg": thrust}, **drive)
    d, truth = by.simulate(B, T, "yaw-" + name, s)
    cy = by.check_session(B, d)["yaw"]
    ry, jy, res, err = by.daemon_session(B, d, cfg)
    t = truth["radar_yaw"]["yaw_thrust_deg"]
    check(cy["status"] == want, "%s: check's yaw %s, want %s (%s)" % (name, cy["status"], want, cy.get("reason")))
    check(ry == cy, "%s: radalignd's report yaw section differs from check's: %s" % (name, err[-300:]))
    check(res is not None and jy is not None and by.STATUS[jy["status"]] == cy["status"],
          "%s: result.json's yaw %s, check's %s" % (name, jy, cy["status"]))
    jy = jy or {}
    if cy["measured"]:
        check(abs(cy["yaw_deg"] - t) <= 4 * cy["yaw_sigma_deg"] + 0.05, "%s: yaw %.3f, truth %.3f" % (name, cy["yaw_deg"], t))
        # report.json is cJSON's print (15 digits when they read back within
        # DBL_EPSILON of the double), result.json %.17g: equal within 1 ulp
        d_yaw = max(abs(cy["yaw_deg"] - jy.get("yaw_deg", 1e9)) / abs(cy["yaw_deg"]),
                    abs(cy["yaw_sigma_deg"] - jy.get("sigma_deg", 1e9)) / cy["yaw_sigma_deg"])
        check(d_yaw <= sys.float_info.epsilon, "%s: result.json's yaw %s against check's %s" % (name, jy, cy))
    else:
        check("yaw_deg" not in jy, "%s: result.json holds an unmeasured yaw: %s" % (name, jy))
    yw = frames(os.path.join(d, "state"), cfg, res, name) if res else None
    rows.append("yaw %s: check %s %s, radalignd %s, frame YawStatus %s YawVerdict %s Yaw %s" % (
        name, cy["status"], cy.get("yaw_deg"), ry and ry.get("yaw_deg"), yw and yw["YawStatus"],
        yw and yw["YawVerdict"], yw and yw["Yaw"]))
    if name != "in-tolerance":
        os.remove(os.path.join(d, "lidar.pcap"))

# a layout without a radial velocity: the LiDAR's path alone judges the yaw,
# and result.json holds it as the report says; with the LiDAR path off too, no
# yaw in result.json and the frame says not measured
lay = json.load(open("tests/data/layouts/srr208.json"))
del lay["detection"]["fields"]["range_rate"]
lf = os.path.join(T, "no-velocity.json")
json.dump(lay, open(lf, "w"))
d = os.path.join(T, "yaw-in-tolerance")
for lidar in (True, False):
    c = json.load(open(cfg))
    c["radar"]["layout"] = lf
    c.setdefault("check", {})["yaw_lidar"] = lidar
    tag = "no radial velocity, LiDAR path %s" % ("on" if lidar else "off")
    cf = os.path.join(T, "config-nv-%d.json" % lidar)
    json.dump(c, open(cf, "w"))
    st = os.path.join(d, "state-nv-%d" % lidar)
    ry, jy, res, err = by.daemon_session(B, d, cf, st)
    if lidar:
        check(res is not None and jy is not None and ry and ry.get("judged") == "lidar" and
              by.STATUS[jy["status"]] == ry.get("status") and ("yaw_deg" in jy) == bool(ry.get("measured")),
              "%s: result %s, report %s judged %s: %s" % (tag, jy, ry and ry.get("status"), ry and ry.get("judged"),
                                                          err[-300:]))
    else:
        check(res is not None and "yaw" not in res and ry and ry.get("status") == "not_measured",
              "%s: result %s, report %s: %s" % (tag, res and res.get("yaw"), ry and ry.get("status"), err[-300:]))
    yw = frames(st, cf, res, tag) if res else None
    rows.append("yaw %s: radalignd %s, frame YawStatus %s YawVerdict %s" % (
        tag, ry and ry.get("status"), yw and yw["YawStatus"], yw and yw["YawVerdict"]))
os.remove(os.path.join(d, "lidar.pcap"))

# poses that leave the calibration not identifiable (all 8 at one height: a
# plane, so p_z, theta_y and theta_x are unresolved, FIM rank 3 of 6): no
# result from either program, for the same reason, and the daemon's routine
# report is check's. Before, check judged such a garbage calibration (bench_yaw's
# session 38 of seed 1 then: pitch -47.7 deg, INCONCLUSIVE) while radalignd's
# routine failed, so their reports differed. (That session's 7 poses are
# identifiable since the rests' variances are honest: a chosen plane, not a
# found one, keeps the case.)
s = by.base()
s["session"].update({"heights": 1, "positions_per_height": 8, "height_min_m": 0.6, "height_max_m": 0.6})
d, truth = by.simulate(B, T, "yaw-not-identifiable", s)
c = by.check_session(B, d)
ry, jy, res, err = by.daemon_session(B, d, cfg)
reps = glob.glob(os.path.join(d, "state", "reports", "routine-*", "report.json"))
dr = json.load(open(reps[0])) if len(reps) == 1 else {}
check(c.get("result") == "none" and c.get("reason") == "not_identifiable",
      "not identifiable: check's result %s reason %s verdict %s" % (c.get("result"), c.get("reason"),
                                                                   c.get("verdict", {}).get("status")))
check(res is None and "not identifiable" in err, "not identifiable: radalignd: %s" % err[-300:])
# inputs and seen say what each program read: the routine stops reading at
# its failure, check reads the recordings to their end (the drive too)
same = {k: c.get(k) == dr.get(k) for k in set(c) | set(dr) if k not in ("run_id", "program", "header", "inputs", "seen")}
same["keys"] = set(c) == set(dr)
check(dr and all(same.values()), "not identifiable: the daemon's report differs from check's in %s" %
      sorted(k for k, v in same.items() if not v))
rows.append("not identifiable: check %s (%s), radalignd's report %s (%s)" % (
    c.get("result"), c.get("reason"), dr.get("result"), dr.get("reason")))
os.remove(os.path.join(d, "lidar.pcap"))
print("\n".join(rows))
print("yaw: %d %d" % (passed, failed))
PY
)
	echo "$out" | grep -v '^yaw: [0-9]* [0-9]*$'
	n=$(echo "$out" | sed -n 's/^yaw: \([0-9]*\) \([0-9]*\)$/\1 \2/p')
	if [ -n "$n" ]; then
		pass=$((pass + ${n% *}))
		fail=$((fail + ${n#* }))
	else
		bad "the yaw sessions did not finish"
	fi
	;;
esac

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
