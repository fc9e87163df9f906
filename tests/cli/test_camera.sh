#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The camera through radalign register and radalign check on a short
# simulated session (a 5 Hz, 640 x 360 camera to keep it quick): the camera
# rows and stats, the report's camera section near the truth; bad camera
# input refused or counted with its reason.
# usage: test_camera.sh BUILD_DIR
set -u
B=${1:?build dir}
R=$B/radalign
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

python3 - "$T/s.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 4, "positions_per_height": 3, "height_min_m": 0.3, "height_max_m": 1.0,
                     "range_min_m": 2.5, "range_max_m": 6, "azimuth_max_deg": 20, "rest_s": 1.2, "move_s": 0.6})
s["drive"]["duration_s"] = 12
s["camera"] = {"rate_hz": 5, "width": 640, "height": 360}
json.dump(s, open(sys.argv[1], "w"))
PY
"$R" simulate --quiet --scenario "$T/s.json" --out "$T/s" || bad "simulate"
C=systemd/radalign.json

# check with the camera: the LiDAR verdict, and the camera's calibration
"$R" check --quiet --config $C --can "$T/s/radar.log" --lidar "$T/s/lidar.pcap" --camera "$T/s" --out "$T/chk" \
	--bootstrap 20 >"$T/chk.txt" 2>"$T/chk.err"
rc=$?
case $rc in 0 | 1 | 3) ok ;; *) bad "check --camera: exit status $rc ($(cat "$T/chk.err"))" ;; esac
grep -q "^  camera (" "$T/chk.txt" && ok || bad "check --camera: terminal has no camera line: $(cat "$T/chk.txt")"
python3 - "$T/chk/report.json" "$T/s/truth.json" <<'PY' && ok || bad "check --camera: report.json"
import json, sys
r, t = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert r["schema_version"] == 3 and r["inputs"]["camera"].endswith("/s"), r["inputs"]
c = r["camera"]
assert c["status"] == "solved", c
assert c["poses"] >= 7 and c["accepted"] == c["poses"], c
f = c["frames"]
assert f["total"] == t["counts"]["camera_frames"] and f["found"] >= 0.9 * f["total"], f
assert f["by_status"]["unreadable"] == 0 and f["detect_ms_max"] > 0 and abs(f["period_s"] - 0.2) < 1e-6, f
assert 0 < c["time_offset_max_s"] <= 0.12 + 1e-9, c
tc = t["radar_from_camera"]
for k in ("p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"):
    p = c["calibration"]["final"][k]
    assert p["sigma"] > 0, (k, p)
    # loose: the unit test holds the 3-sigma bound; this one checks the plumbing
    assert abs(p["value"] - tc[k]) < max(5 * p["sigma"], 0.02), (k, p, tc[k])
assert c["identifiability"]["rank"] == 6, c["identifiability"]
assert r["verdict"]["status"] in ("PASS", "FAIL", "INCONCLUSIVE") and r["correspondences"] >= 7
print("camera: %d poses, %d of %d frames found; theta_y %.3f +- %.3f (truth %.3f), theta_x %.3f +- %.3f (truth %.3f)" % (
    c["poses"], f["found"], f["total"], c["calibration"]["final"]["theta_y"]["value"],
    c["calibration"]["final"]["theta_y"]["sigma"], tc["theta_y"], c["calibration"]["final"]["theta_x"]["value"],
    c["calibration"]["final"]["theta_x"]["sigma"], tc["theta_x"]))
PY
grep -q "<h2>Camera (in the radar frame)</h2>" "$T/chk/report.html" && ok || bad "report.html has no camera section"

# register, the camera alone: camera rows and the camera object
"$R" register --quiet --config $C --can "$T/s/radar.log" --camera "$T/s/camera" --out "$T/reg" 2>"$T/reg.err"
rc=$?
[ "$rc" = 0 ] && ok || bad "register --camera: exit status $rc ($(cat "$T/reg.err"))"
python3 - "$T/reg" "$T/chk/report.json" <<'PY' && ok || bad "register --camera: outputs"
import csv, json, sys
rows = [r for r in csv.DictReader(l for l in open(sys.argv[1] + "/correspondences.csv") if not l.startswith("#"))]
j = json.load(open(sys.argv[1] + "/registration.json"))
rep = json.load(open(sys.argv[2]))
assert rows and all(r["sensor"] == "camera" for r in rows), rows[:2]
st = j["camera"]["stats"]
assert len(rows) == st["accepted"] == rep["camera"]["poses"], (len(rows), st["accepted"])
for k in ("frames", "target_found", "frames_by_status", "detect_ms_mean", "detect_ms_max", "time_offset_max_s",
          "time_offset_mean_s", "groups", "pairs", "cycles_not_paired", "frame_period_s", "window_s", "min_fixes"):
    assert k in st, k
assert st["min_fixes"] == 3 and abs(st["window_s"] - 0.12) < 1e-6, st
assert sum(1 for g in j["camera"]["groups"] if g["status"] == "accepted") == len(rows)
assert j["stats"]["revolutions"] == 0 and all(g["sensor"] == "camera" for g in j["guidance"])
PY

# radalign solve takes one sensor's rows: a mixed file is refused unless --sensor picks one
grep -v '^#' "$T/reg/correspondences.csv" >"$T/cam.csv"
{ cat "$T/cam.csv"; tail -n +2 "$T/cam.csv" | sed 's/,camera$/,lidar/'; } >"$T/mixed.csv"
"$R" solve --in "$T/mixed.csv" --weighted --json >/dev/null 2>"$T/err"; rc=$?
[ $rc = 2 ] && grep -q "LiDAR and .* camera rows: choose one with --sensor" "$T/err" && ok || bad "mixed rows: $rc $(cat "$T/err")"
"$R" solve --in "$T/mixed.csv" --sensor camera --weighted --json >"$T/s_mixed.json" 2>"$T/err" &&
	"$R" solve --in "$T/cam.csv" --weighted --json >"$T/s_cam.json" 2>>"$T/err" &&
	python3 -c "
import json, sys; a, b = (json.load(open(f)) for f in sys.argv[1:])
assert a['calibration'] == b['calibration'] and a['input']['correspondences'] == b['input']['correspondences'], (a, b)" \
		"$T/s_mixed.json" "$T/s_cam.json" && ok || bad "--sensor camera differs from the camera rows alone: $(cat "$T/err")"
"$R" solve --in "$T/cam.csv" --sensor radar >/dev/null 2>"$T/err"; rc=$?
[ $rc = 2 ] && grep -q "sensor: expected 'lidar' or 'camera'" "$T/err" && ok || bad "--sensor radar: $rc $(cat "$T/err")"

# bad camera input, on copies of a few frames
mk() { # DIR: intrinsics and the first four frames
	mkdir -p "$1" && cp "$T/s/camera/intrinsics.json" "$T/s/camera"/frame_00000[0-3].png "$1"/ &&
		head -5 "$T/s/camera/frames.csv" >"$1/frames.csv"
}
reg() { "$R" register --quiet --config "${CFG:-$C}" --can "$T/s/radar.log" --camera "$1" --out "$T/x" 2>"$T/err"; }
mk "$T/c1" && rm "$T/c1/intrinsics.json"
reg "$T/c1"; rc=$?
[ $rc = 2 ] && grep -q "c1/intrinsics.json: No such file" "$T/err" && ok || bad "missing intrinsics: $rc $(cat "$T/err")"
mk "$T/c2" && sed -i '3s/,/;/' "$T/c2/frames.csv"
reg "$T/c2"; rc=$?
[ $rc = 2 ] && grep -q "frames.csv:3: expected 't,file'" "$T/err" && ok || bad "broken frames.csv line: $rc $(cat "$T/err")"
mk "$T/c3" && echo "not a png" >"$T/c3/frame_000002.png"
reg "$T/c3"
python3 -c "
import json, sys; s = json.load(open('$T/x/registration.json'))['camera']['stats']
assert s['frames'] == 4 and s['frames_by_status']['unreadable'] == 1 and 'frame_000002.png' in s['last_miss_reason'], s" \
	&& ok || bad "corrupt PNG not counted: $(cat "$T/err")"
python3 -c "
import json; c = json.load(open('$C')); c['target'] = {'pattern_rows': 6, 'pattern_cols': 7, 'square_m': 0.04}
json.dump(c, open('$T/wrongpattern.json', 'w'))"
mk "$T/c4"
CFG=$T/wrongpattern.json reg "$T/c4"; rc=$?
[ $rc = 4 ] && grep -q "the camera never saw the target in 4 frames (4 without the pattern" "$T/err" && ok ||
	bad "no target seen: $rc $(cat "$T/err")"
python3 -c "
import json; c = json.load(open('$C')); del c['calibration']['initial_camera']; json.dump(c, open('$T/nocam.json', 'w'))"
CFG=$T/nocam.json reg "$T/c4"; rc=$?
[ $rc = 2 ] && grep -q "needs calibration.initial_camera" "$T/err" && ok || bad "no initial_camera: $rc $(cat "$T/err")"
"$R" register --config $C --can "$T/s/radar.log" --out "$T/x" 2>"$T/err"
[ $? = 2 ] && grep -q "lidar or --camera" "$T/err" && ok || bad "neither sensor: $(cat "$T/err")"

# simulate --live without --out: the session is made in a temporary directory
# under TMPDIR and all of it (the camera's frames too) is gone afterwards; it
# used /tmp whatever TMPDIR said and left the camera's frames there
python3 - "$T/s.json" "$T/short.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["session"].update({"heights": 2, "positions_per_height": 2})
s["drive"]["duration_s"] = 3
json.dump(s, open(sys.argv[2], "w"))
PY
mkdir "$T/tmpd"
before=$(ls -d /tmp/radalign-live.* 2>/dev/null | sort)
TMPDIR=$T/tmpd "$R" simulate --quiet --scenario "$T/short.json" --live --udp 127.0.0.1:9 --speed 100 2>"$T/live.err"
rc=$?
after=$(ls -d /tmp/radalign-live.* 2>/dev/null | sort)
left=$(find "$T/tmpd" -mindepth 1 | head -3)
[ $rc = 0 ] && [ -z "$left" ] && [ "$before" = "$after" ] && ok ||
	bad "simulate --live: exit $rc, left in TMPDIR: '$left', new in /tmp: '$(comm -13 <(echo "$before") <(echo "$after"))' $(cat "$T/live.err")"

# a symbolic link planted as DIR/camera: nothing removed through it (the
# frames it points at stay), the session refused with the reason, no
# temporary directory left behind
mkdir -p "$T/victim" "$T/planted"
echo keep >"$T/victim/frame_000000.png"
ln -s "$T/victim" "$T/planted/camera"
"$R" simulate --quiet --scenario "$T/short.json" --out "$T/planted" 2>"$T/planted.err"
rc=$?
[ $rc != 0 ] && [ -f "$T/victim/frame_000000.png" ] && grep -q "camera: not a directory" "$T/planted.err" &&
	[ -z "$(find "$T/planted" -name '.camera*')" ] && ok ||
	bad "planted camera link: exit $rc, victim: $(ls "$T/victim"), $(cat "$T/planted.err"), $(ls -a "$T/planted")"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
