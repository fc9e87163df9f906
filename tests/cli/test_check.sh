#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalign check end to end on simulated sessions: a radar pitched 4.8° fails,
# a level one passes, both with pitch and roll near the truth; the report's
# JSON has its schema and the HTML its plots; bad invocations are refused.
# usage: test_check.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"

scenario() { # NAME PITCH ROLL
	python3 - "$T/$1.json" "$2" "$3" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 9, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4})
s["drive"]["duration_s"] = 20
s["radar"]["mount"]["pitch_deg"] = float(sys.argv[2])
s["radar"]["mount"]["roll_deg"] = float(sys.argv[3])
json.dump(s, open(sys.argv[1], "w"))
PY
}

for case in "tilted 4.8 -0.8 1 FAIL" "level 0.2 0.1 0 PASS"; do
	set -- $case
	name=$1 want_rc=$4 want=$5
	scenario "$name" "$2" "$3"
	"$SIM" simulate --quiet --scenario "$T/$name.json" --out "$T/$name" || bad "$name: simulate"
	# the level case with the vehicle's keys in the config and the operator given
	cfg=systemd/radalign.json hdr=()
	if [ "$name" = level ]; then
		cfg=$T/vehicle.json hdr=(--operator "A. Tester")
		python3 -c 'import json, sys; c = json.load(open("systemd/radalign.json"))
c["vehicle"] = {"vin": "WVWZZZ1JZXW000001", "radar_part": "SRR208-21", "radar_serial": "S123"}
json.dump(c, open(sys.argv[1], "w"))' "$cfg"
	fi
	"$R" check --quiet --config "$cfg" --can "$T/$name/radar.log" --lidar "$T/$name/lidar.pcap" \
		--out "$T/$name-out" --bootstrap 100 "${hdr[@]}" >"$T/$name.txt" 2>"$T/$name.err"
	rc=$?
	[ "$rc" = "$want_rc" ] && ok || bad "$name: exit status $rc, want $want_rc ($(cat "$T/$name.err"))"
	grep -q "^$want: radar pitch" "$T/$name.txt" && ok || bad "$name: terminal says $(head -1 "$T/$name.txt")"
	python3 - "$T/$name-out/report.json" "$T/$name/truth.json" "$want" "$cfg" <<'PY' && ok || bad "$name: report.json"
import hashlib, json, re, sys
r, t, want = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
assert r["schema_version"] == 3 and r["program"] == "radalign check" and r["result"] == "verdict"
# the header: the config's SHA-256 of its bytes, the vehicle's keys, the operator, the times
h = r["header"]
assert h["config_sha256"] == hashlib.sha256(open(sys.argv[4], "rb").read()).hexdigest(), h
assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", h["time_utc"]) and h["time_local"], h
assert h["software_version"] == r["version"] and h["config"] == sys.argv[4], h
if want == "PASS":
    assert (h["vehicle"], h["radar_part"], h["radar_serial"], h["operator"]) == (
        "WVWZZZ1JZXW000001", "SRR208-21", "S123", "A. Tester"), h
else:
    assert h["vehicle"] is None and h["operator"] is None and h["radar_part"] is None, h
# the MAN baseline: pitch and roll for comparison, no status, not under a verdict's name
assert "verdict_man_baseline" not in r
m = r.get("baseline_man")
assert m is None or ("status" not in m and "pitch_deg" in m and "roll_deg" in m), m
v = r["verdict"]
assert v["status"] == want, v
# an ordinary session registers once, from calibration.initial (no other start tried)
st = r["registration"]["start"]
assert st == {"tried": 1, "won": 0, "theta_z_deg": -90, "configured_theta_z_deg": -90,
              "poses": [r["correspondences"]], "warning": None}, st
tp, tr = t["radar_misalignment"]["pitch_deg"], t["radar_misalignment"]["roll_deg"]
assert abs(v["pitch_deg"] - tp) < 0.5 and abs(v["roll_deg"] - tr) < 0.5, (v, tp, tr)
assert v["pitch_sigma_deg"] > 0 and v["roll_sigma_deg"] > 0
for k in ("calibration", "identifiability", "bootstrap", "ground", "correspondences"):
    assert k in r, k
assert r["calibration"]["sigma_source"] == "bootstrap" and r["bootstrap"]["used"] > 50
# the drive found from the data: its window starts with the simulated drive (the poses' end)
g, d0 = r["ground"], t["start_time"] + t["duration_s"] - 20
assert abs(g["drive_from"] - d0) < 1.0 and g["drive_to"] > d0 + 19, (g["drive_from"] - d0, g["drive_to"] - d0)
dr = g["drive"]
assert dr["found_from_data"] and dr["moving_revolutions"] >= 190 and dr["normal_spread_deg"] > 0.1, dr
print("%s: pitch %.2f (truth %.2f) roll %.2f (truth %.2f)" % (want, v["pitch_deg"], tp, v["roll_deg"], tr))
PY
	[ "$(grep -c '<svg' "$T/$name-out/report.html")" -ge 12 ] && ok || bad "$name: report.html has not its 12 plots"
	grep -q "id='header'" "$T/$name-out/report.html" && grep -q '@media print{@page{size:A4' "$T/$name-out/report.html" &&
		ok || bad "$name: report.html has no header or no print style sheet"
	# the correspondences beside the report: radalign solve on them gives the report's calibration
	"$R" solve --in "$T/$name-out/correspondences.csv" --init=-0.05,-0.1,0.2,-90,0,0 --weighted --json \
		>"$T/$name-solve.json" 2>"$T/$name-solve.err" || bad "$name: solve on correspondences.csv: $(cat "$T/$name-solve.err")"
	python3 - "$T/$name-out/report.json" "$T/$name-solve.json" <<'PY' && ok || bad "$name: correspondences.csv"
import json, sys
r, s = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert s["input"]["correspondences"] == r["correspondences"], (s["input"], r["correspondences"])
for k, v in s["calibration"].items():
    if k in r["calibration"]["final"]:
        tol = 1e-3 if k.startswith("theta") else 1e-4
        assert abs(v - r["calibration"]["final"][k]["value"]) < tol, (k, v, r["calibration"]["final"][k])
PY
done

"$R" check --config systemd/radalign.json --can "$T/none.log" --lidar "$T/level/lidar.pcap" --out "$T/x" 2>"$T/e1"
[ $? = 2 ] && grep -q "none.log" "$T/e1" && ok || bad "missing log: $(cat "$T/e1")"
printf '{"radar": {"layout": "srr209"}}' >"$T/badcfg.json"
"$R" check --config "$T/badcfg.json" --can "$T/level/radar.log" --lidar "$T/level/lidar.pcap" --out "$T/x" 2>"$T/e2"
[ $? = 2 ] && grep -q "srr209" "$T/e2" && ok || bad "bad layout: $(cat "$T/e2")"
"$R" check --config systemd/radalign.json --can "$T/level/radar.log" 2>"$T/e3"
[ $? = 2 ] && grep -q "are required" "$T/e3" && ok || bad "missing options: $(cat "$T/e3")"

# the header's inputs refused with their reasons
printf '{"vehicle": {"vin": "WVWZZZ1JZXW00000I"}}' >"$T/badvin.json"
"$R" check --config "$T/badvin.json" --can "$T/level/radar.log" --lidar "$T/level/lidar.pcap" --out "$T/x" 2>"$T/e4"
[ $? = 2 ] && grep -q "vehicle.vin" "$T/e4" && ok || bad "bad VIN: $(cat "$T/e4")"
printf '{"vehicle": {"colour": "red"}}' >"$T/badkey.json"
"$R" check --config "$T/badkey.json" --can "$T/level/radar.log" --lidar "$T/level/lidar.pcap" --out "$T/x" 2>"$T/e5"
[ $? = 2 ] && grep -q "vehicle.colour" "$T/e5" && ok || bad "unknown vehicle key: $(cat "$T/e5")"
"$R" check --config systemd/radalign.json --can "$T/level/radar.log" --lidar "$T/level/lidar.pcap" --out "$T/x" \
	--operator "$(printf 'a\tb')" 2>"$T/e6"
[ $? = 2 ] && grep -q "\-\-operator" "$T/e6" && ok || bad "operator with a control character: $(cat "$T/e6")"
# --vehicle overrides the config's VIN: in the header of any report, so on
# the level session's first 40 CAN frames and 2 s of capture (a report of too
# few poses; the whole session cost a whole check more)
head -n 40 "$T/level/radar.log" >"$T/short.log"
python3 "$(dirname "$0")/../tools/cut_pcap.py" "$T/level/lidar.pcap" "$T/short.pcap" 2
"$R" check --quiet --config "$T/vehicle.json" --can "$T/short.log" --lidar "$T/short.pcap" --out "$T/v" \
	--bootstrap 0 --vehicle "fleet 17" >/dev/null 2>"$T/e7"
python3 -c 'import json, sys; h = json.load(open(sys.argv[1]))["header"]; assert h["vehicle"] == "fleet 17", h' \
	"$T/v/report.json" && ok || bad "--vehicle: $(cat "$T/e7")"

# The drive must be a drive (#14). A vehicle that never moved after the
# poses: no verdict, "no drive found" with the numbers (it passed before).
# Top poses the radar does not see (heights to 2 m): the parked time after
# the last registered pose is not the drive (it started 10 s early before).
still_and_parked() { # NAME SPEED ROCK HEIGHT_MAX
	python3 - "$T/$1.json" "$2" "$3" "$4" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["seed"] = 3
s["session"].update({"heights": 9, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": float(sys.argv[4]),
                     "rest_s": 2})
s["drive"].update({"duration_s": 20, "speed_mps": float(sys.argv[2]), "pitch_deg": float(sys.argv[3]),
                   "roll_deg": float(sys.argv[3])})
s["radar"]["mount"].update({"pitch_deg": 0.3, "roll_deg": -0.2})
json.dump(s, open(sys.argv[1], "w"))
PY
}
still_and_parked still 0 0 1.4
"$SIM" simulate --quiet --scenario "$T/still.json" --out "$T/still" || bad "still: simulate"
"$R" check --quiet --config systemd/radalign.json --can "$T/still/radar.log" --lidar "$T/still/lidar.pcap" \
	--out "$T/still-out" --bootstrap 0 >"$T/still.txt" 2>"$T/still.err"
rc=$?
[ "$rc" != 0 ] && ! grep -q "PASS" "$T/still.txt" && ok || bad "still: exit $rc, $(cat "$T/still.txt")"
grep -q "no drive found: [0-9]* revolutions after the target poses, [0-9]* moving" "$T/still.err" && ok ||
	bad "still: $(cat "$T/still.err")"
rm -f "$T/still/lidar.pcap"
still_and_parked parked 1.5 0.4 2.0
"$SIM" simulate --quiet --scenario "$T/parked.json" --out "$T/parked" || bad "parked: simulate"
"$R" check --quiet --config systemd/radalign.json --can "$T/parked/radar.log" --lidar "$T/parked/lidar.pcap" \
	--out "$T/parked-out" --bootstrap 0 >"$T/parked.txt" 2>"$T/parked.err" || bad "parked: $(cat "$T/parked.err")"
python3 - "$T/parked-out/report.json" "$T/parked/truth.json" <<'PY' && ok || bad "parked: the parked time in the drive"
import json, sys
r, t = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
g, d0 = r["ground"], t["start_time"] + t["duration_s"] - 20
# the last registered pose ends well before the drive: the top poses were not seen
assert g["drive"]["search_from"] < d0 - 5, g["drive"]["search_from"] - d0
assert abs(g["drive_from"] - d0) < 1.0 and g["used"] <= 201, (g["drive_from"] - d0, g["used"])
assert g["drive"]["scene_change_standing"] < 0.05 < 0.1 < g["drive"]["scene_change_moving"], g["drive"]
print("parked: search from %+.1f s, drive from %+.2f s, %d revolutions" % (g["drive"]["search_from"] - d0,
      g["drive_from"] - d0, g["used"]))
PY
rm -f "$T/parked/lidar.pcap"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
