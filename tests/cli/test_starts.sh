#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Registration from other starts (reg_starts.h) end to end: a 45 deg corner
# radar (mount yaw -45, the poses around its boresight) with the shipped
# calibration.initial registers 0 poses from it; radalign check registers
# the session again from theta_z every 45 deg, adopts configured + 45, and
# gives a verdict near the truth with the warning in the terminal, the
# report.json and report.html; radalign register the same on stderr and in
# registration.json; radalignd (live, no other starts) says the rough
# calibration may be far off; the config corrected as the warning says
# registers once (tried 1, won 0).
# usage: test_starts.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"

python3 - "$T/corner.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 8, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4,
                     "azimuth_center_deg": -45, "rest_s": 2})
s["drive"]["duration_s"] = 15
s["radar"]["mount"].update({"yaw_deg": -45, "pitch_deg": 0.3})
json.dump(s, open(sys.argv[1], "w"))
PY
"$SIM" simulate --quiet --scenario "$T/corner.json" --out "$T/s" || bad "simulate"
S=$T/s

# radalign check with the shipped configuration
"$R" check --config systemd/radalign.json --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/check" \
	--bootstrap 50 >"$T/check.txt" 2>"$T/check.err"
rc=$?
case $rc in 0 | 1 | 3) ok ;; *) bad "check: exit status $rc, want a verdict: $(cat "$T/check.err")" ;; esac
grep -q "^radalign check: 0 target poses registered" "$T/check.err" && ok || bad "check: the configured start registered poses: $(head -1 "$T/check.err")"
warn="the rough calibration's theta_z was 45 deg off: poses registered from theta_z -45; set calibration.initial.theta_z to -45"
grep -qF "  Warning: $warn" "$T/check.txt" && ok || bad "check: terminal warning: $(cat "$T/check.txt")"
grep -q "theta_z: -90 deg: 0, -45 deg: [1-9][0-9]*, 0 deg: 0" "$T/check.err" && ok || bad "check: poses by start: $(cat "$T/check.err")"
python3 - "$T/check/report.json" "$S/truth.json" "$warn" <<'PY' && ok || bad "check: report.json"
import json, sys
r, t, warn = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
st = r["registration"]["start"]
assert st["tried"] == 8 and st["won"] == 1 and st["warning"] == warn, st
assert abs(st["theta_z_deg"] - (st["configured_theta_z_deg"] + 45)) < 1e-9 and st["configured_theta_z_deg"] == -90, st
assert abs(st["theta_z_deg"] - t["radar_from_lidar"]["theta_z"]) < 1, (st, t["radar_from_lidar"])
assert st["poses"][0] == 0 and st["poses"][1] >= 12 and len(st["poses"]) == 8, st
assert r["result"] == "verdict" and r["correspondences"] == st["poses"][1], r["correspondences"]
v, m = r["verdict"], t["radar_misalignment"]
dp, dr = abs(v["pitch_deg"] - m["pitch_deg"]), abs(v["roll_deg"] - m["roll_deg"])
assert dp < 3 * v["pitch_sigma_deg"] + 0.15 and dr < 3 * v["roll_sigma_deg"] + 0.15, (v, m)
# the calibration itself: theta_z near the truth, from the adopted start
tz = r["calibration"]["final"]["theta_z"]["value"]
assert abs(tz - t["radar_from_lidar"]["theta_z"]) < 0.5, tz
# the radar's counts are one run's, not the nine runs'
assert r["inputs"]["radar"]["frames_read"] == sum(1 for _ in open(sys.argv[2].replace("truth.json", "radar.log"))), r["inputs"]["radar"]
print("corner: %d poses from theta_z %.0f (configured %.0f); pitch %.2f +- %.2f (truth %.2f), roll %.2f +- %.2f (truth %.2f)" % (
    st["poses"][1], st["theta_z_deg"], st["configured_theta_z_deg"], v["pitch_deg"], v["pitch_sigma_deg"], m["pitch_deg"],
    v["roll_deg"], v["roll_sigma_deg"], m["roll_deg"]))
PY
python3 -c 'import sys; p = open(sys.argv[1]).read()
assert "id=\x27registration-start\x27" in p and "<b>Warning:</b> " + sys.argv[2].replace("\x27", "&#39;") + "." in p' \
	"$T/check/report.html" "$warn" && ok || bad "check: report.html has not the warning"

# radalign register: the same start, said on stderr and in registration.json
"$R" register --quiet --config systemd/radalign.json --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/reg" 2>"$T/reg.err"
rc=$?
[ "$rc" = 0 ] && ok || bad "register: exit status $rc: $(cat "$T/reg.err")"
grep -qF "radalign register: warning: $warn" "$T/reg.err" && ok || bad "register: stderr: $(cat "$T/reg.err")"
python3 - "$T/reg/registration.json" "$T/check/report.json" <<'PY' && ok || bad "register: registration.json"
import json, sys
g, r = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert g["start"] == r["registration"]["start"], (g["start"], r["registration"]["start"])
# the guidance of the run that stands only, one entry a pose
assert g["stats"]["accepted"] == g["start"]["poses"][1] == len(g["guidance"]), (g["stats"], len(g["guidance"]))
PY

# radalignd replays it live: no other starts, the reason says why
python3 -c 'import json, sys; c = json.load(open("systemd/radalign.json"))
c["daemon"] = {"drive_s": 5, "collect_idle_s": 3, "bootstrap": 50}
json.dump(c, open(sys.argv[1], "w"))' "$T/d.json"
mkdir -p "$T/state"
"$D" --config "$T/d.json" --state-dir "$T/state" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
	--start workshop --exit-when-done >/dev/null 2>"$T/d.err"
rc=$?
[ "$rc" = 4 ] && ok || bad "radalignd: exit status $rc, want 4"
grep "the alignment routine failed" "$T/d.err" | grep -q "only 0 target poses were registered (at least 7 are needed).*the rough calibration far off (a corner radar's theta_z?); radalign check on a recording of the session tries theta_z every 45 deg" &&
	ok || bad "radalignd: the reason: $(grep failed "$T/d.err")"

# the configuration corrected as the warning says: one registration, the same poses
python3 -c 'import json, sys; c = json.load(open("systemd/radalign.json"))
c["calibration"]["initial"]["theta_z"] = -45
json.dump(c, open(sys.argv[1], "w"))' "$T/fixed.json"
"$R" check --quiet --config "$T/fixed.json" --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/fixed" \
	--bootstrap 0 >"$T/fixed.txt" 2>"$T/fixed.err"
grep -q "Warning" "$T/fixed.txt" && bad "fixed: a warning: $(cat "$T/fixed.txt")" || ok
python3 - "$T/fixed/report.json" "$T/check/report.json" <<'PY' && ok || bad "fixed: report.json"
import json, sys
f, r = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
st = f["registration"]["start"]
assert st == {"tried": 1, "won": 0, "theta_z_deg": -45, "configured_theta_z_deg": -45, "poses": [st["poses"][0]],
              "warning": None}, st
assert st["poses"][0] == r["registration"]["start"]["poses"][1] == f["correspondences"], (st, f["correspondences"])
PY

echo "$pass passed, $fail failed"
