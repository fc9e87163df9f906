#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The top of a session above a pitched radar's beam: the technician goes on
# placing the target where the LiDAR sees it at rest and the radar does not
# (rest groups with no radar pair), then drives. Those rests count as poses
# for the collection's end, so the drive is looked for after them, in
# radalign check and radalignd's replay alike. Before, the search began at
# the last pose the radar saw, and a drive later than daemon.drive_wait_s
# after it was not found: the bundled workshop session (22 poses above the
# beam, about 110 s) gave "no drive found" with the shipped configuration.
# Here: 16 poses to 2.4 m (the radar pitched 4.8 deg sees up to about
# 1.4 m), 4 s each, then a 20 s drive; drive_wait_s 35 s (the last rest
# the radar saw ends about 32 s before the drive, the last rest at all 20 s).
# usage: test_drive_window.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"

python3 - "$T/scn.json" "$T/cfg.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/demo.json"))
s["session"].update({"heights": 8, "positions_per_height": 2, "height_min_m": 0.15, "height_max_m": 2.4,
                     "rest_s": 3, "move_s": 1})
s["drive"]["duration_s"] = 20
json.dump(s, open(sys.argv[1], "w"))
c = json.load(open("systemd/radalign.json"))
c["daemon"]["drive_wait_s"] = 35
json.dump(c, open(sys.argv[2], "w"))
PY
S=$T/s
"$SIM" simulate --quiet --scenario "$T/scn.json" --out "$S" || bad "simulate"
"$R" check --quiet --config "$T/cfg.json" --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/check" \
	>"$T/check.txt" 2>"$T/check.err"
rc=$?
# the session holds rests the radar never saw after its last accepted one
python3 - "$T/check/report.json" "$S/truth.json" <<'PY' && ok || bad "check: $(tail -c 400 "$T/check.err")"
import json, sys
r, t = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert r["result"] == "verdict", (r["result"], r.get("reason"))
g = r["ground"]
t0 = t["target_poses"][0]["move_start"]
last_seen = max(p["rest_end"] for p in t["target_poses"][:8])  # the poses up to 1.1 m: in the beam
assert g["drive"]["search_from"] > last_seen + 3, ("searched from the last pose the radar saw",
                                                   g["drive"]["search_from"] - t0, last_seen - t0)
assert abs(g["drive_from"] - t["drive"]["start"]) < 1, (g["drive_from"] - t0, t["drive"]["start"] - t0)
print("check: %s, pitch %+.3f; the drive searched from %.1f s (the last pose the radar saw ends at %.1f s), "
      "found at %.1f s (truth %.1f s)" % (r["verdict"]["status"], r["verdict"]["pitch_deg"],
                                          g["drive"]["search_from"] - t0, last_seen - t0, g["drive_from"] - t0,
                                          t["drive"]["start"] - t0))
PY
case $rc in 0 | 1 | 3) ok ;; *) bad "check: exit status $rc" ;; esac
mkdir -p "$T/state"
"$D" --config "$T/cfg.json" --state-dir "$T/state" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
	--start workshop --exit-when-done >"$T/d.out" 2>"$T/d.err"
python3 tests/tools/same_report.py "$T/check/report.json" "$T/state"/reports/routine-*/report.json && ok ||
	bad "radalignd: $(tail -c 400 "$T/d.err")"
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
