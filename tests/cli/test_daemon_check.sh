#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The daemon's routine in replay and radalign check give the same answer on
# the same recording: pitch, roll and the six calibration parameters to 1e-9
# (issue 12). The sessions are chosen so that the registrar's RCS detection
# floor corrects some rests (report.json's rcs_floor.corrected > 0; asserted):
# that correction is applied when the registrar is sealed, which the daemon
# once skipped. Both programs use the shipped configuration unchanged.
# usage: test_daemon_check.sh BUILD_DIR
set -u
B=${1:?build dir}
D=$B/radalignd
R=$B/radalign
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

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
	"$R" simulate --quiet --scenario "$T/scn.json" --seed "$seed" --out "$S" || { bad "seed $seed: simulate"; continue; }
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
	python3 - "$S/check/report.json" "$S/state"/reports/routine-*/report.json <<'PY' && ok || bad "seed $seed: the daemon's report.json differs from radalign check's"
import json, sys
assert len(sys.argv) == 3, "one routine, one report: %s" % sys.argv[2:]
c, d = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
differ = []
def walk(x, y, p):
    if isinstance(x, dict) and isinstance(y, dict):
        for k in sorted(set(x) | set(y)):
            if k not in x or k not in y:
                differ.append(p + k)
            else:
                walk(x[k], y[k], p + k + ".")
    elif x != y:
        differ.append(p[:-1])
walk(c, d, "")
allowed = {"run_id", "program", "header.time_utc", "header.time_local"}
assert d["program"] == "radalignd" and c["program"] == "radalign check", (d["program"], c["program"])
assert set(differ) <= allowed, sorted(set(differ) - allowed)
print("the daemon's report.json is radalign check's but for %s" % ", ".join(sorted(differ)))
PY
	ls "$S/state"/reports/routine-*/report.html >/dev/null 2>&1 && ok || bad "seed $seed: no report.html"
	rm -f "$S/lidar.pcap" # 300 MB each
done

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
