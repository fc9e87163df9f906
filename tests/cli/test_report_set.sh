#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalign check's files in --out are one run's set (output/run_set.h): each
# carries the run's id, the previous run's are removed first (report.json,
# the marker, before the others) and report.json is written last. Shown:
#  (a) a passing check, then a failing one (its CAN log cut to a few frames,
#      its capture to 2 s)
#      into the same --out: no file says PASS afterwards, report.json has
#      the reason (result "none", no verdict) and every file the second id;
#  (b) a run that dies between its files (a file's rename made to fail
#      with EIO by an LD_PRELOAD shim, tests/tools/fail_rename.c, after
#      report.json's removal; the temporaries' names are random, so
#      nothing can be planted where one goes): a reader can always tell:
#      report.json absent, or every file with its run id;
#  (c) a short run's report.html shows the reason where the verdict would be;
#  and a run whose configuration cannot be used leaves its own report too.
# usage: test_report_set.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"
PRE= # a prefix to the check's command line (env VAR=... to inject a failure)
SHIM=$B/tests/tools/fail_rename.so # built by make's tests target
[ -f "$SHIM" ] || bad "$SHIM is missing (make tests)"

python3 - "$T/level.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 8, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4})
s["drive"]["duration_s"] = 12  # the job needs 10 s of motion (daemon.min_drive_s)
s["radar"]["mount"]["pitch_deg"] = 0.2
s["radar"]["mount"]["roll_deg"] = 0.1
json.dump(s, open(sys.argv[1], "w"))
PY
"$SIM" simulate --quiet --scenario "$T/level.json" --out "$T/s" || bad "simulate"
# the failing run's input: the CAN log cut to its first 40 frames (0.6 s) and
# the capture to its first 2 s, whole records (too few poses: the session is
# registered again from 8 starts, each a pass over the capture; over the whole
# one that run cost 54 s of CPU under ASan, 7 times the passing run's)
head -n 40 "$T/s/radar.log" >"$T/short.log"
python3 "$(dirname "$0")/../tools/cut_pcap.py" "$T/s/lidar.pcap" "$T/short.pcap" 2

check() { # OUT [CAN PCAP] : radalign check into OUT; its exit status in $rc
	$PRE "$R" check --quiet --config systemd/radalign.json --can "${2:-$T/s/radar.log}" --lidar "${3:-$T/s/lidar.pcap}" \
		--out "$1" --bootstrap 0 >"$T/stdout" 2>"$T/stderr"
	rc=$?
}

# What a reader of DIR sees: each file's run id (None: the file is absent or
# has none), and whether the set is whole (report.json there, every file
# with its id). Printed as JSON.
reader() {
	python3 - "$1" <<'PY'
import json, os, re, sys
d = sys.argv[1]
def text(n):
    p = os.path.join(d, n)
    return open(p, encoding="utf-8").read() if os.path.exists(p) else None
js, html, csv = text("report.json"), text("report.html"), text("correspondences.csv")
rep = json.loads(js) if js else None
ids = {"json": rep.get("run_id") if rep else None,
       "html": (re.search(r"<meta name='radalign-run-id' content='([0-9a-f]*)'>", html or "") or [None, None])[1],
       "csv": (re.search(r"^# run_id ([0-9a-f]+) ", csv or "", re.M) or [None, None])[1]}
present = {"json": js is not None, "html": html is not None, "csv": csv is not None}
say_pass = [n for n, t in (("json", js), ("html", html), ("csv", csv)) if t and "PASS" in t]
whole = rep is not None and all(ids[k] == ids["json"] for k in ids if present[k])
print(json.dumps({"ids": ids, "present": present, "pass": say_pass, "whole": whole,
                  "result": rep.get("result") if rep else None, "reason": rep.get("reason") if rep else None,
                  "verdict": (rep.get("verdict") or {}).get("status") if rep else None}))
PY
}
field() { python3 -c 'import json, sys; v = json.loads(sys.argv[1]); exec("for k in sys.argv[2].split(\".\"): v = v[k]"); print(v)' "$1" "$2"; }

# the first run: PASS, every file with its id
check "$T/out"
[ "$rc" = 0 ] && ok || bad "first check: exit $rc, want 0 ($(cat "$T/stderr"))"
s1=$(reader "$T/out")
id1=$(field "$s1" ids.json)
python3 -c 'import json, re, sys; s = json.loads(sys.argv[1])
assert s["whole"] and s["result"] == "verdict" and s["verdict"] == "PASS", s
assert all(re.fullmatch("[0-9a-f]{32}", s["ids"][k]) for k in ("json", "html", "csv")), s' "$s1" &&
	ok || bad "first check's set: $s1"
python3 -c 'import json, sys; r = json.load(open(sys.argv[1]))
assert r["schema_version"] == 3 and r["seen"]["target_poses"] == r["correspondences"] >= 7, r["seen"]
assert r["seen"]["drive_revolutions"] > 0 and r["seen"]["range_min_m"] <= r["seen"]["range_max_m"], r["seen"]' \
	"$T/out/report.json" && ok || bad "first check's report.json: schema 3, seen"
cp -a "$T/out" "$T/pass1"

# (a) then a failing check into the same --out: nothing of the first run is left looking current
check "$T/out" "$T/short.log" "$T/short.pcap"
[ "$rc" = 4 ] && ok || bad "short check: exit $rc, want 4 (no result) ($(cat "$T/stderr"))"
s2=$(reader "$T/out")
python3 -c 'import json, sys; s = json.loads(sys.argv[1]); id1 = sys.argv[2]
assert not s["pass"], "files that say PASS: %s" % s["pass"]
assert s["whole"] and all(s["present"].values()), s
assert s["ids"]["json"] != id1 and s["result"] == "none" and s["reason"] == "too_few_poses" and s["verdict"] is None, s' \
	"$s2" "$id1" && ok || bad "after a passing then a failing check: $s2 (first run $id1)"
python3 -c 'import json, sys; r = json.load(open(sys.argv[1]))
assert "verdict" not in r and "calibration" not in r, sorted(r)
assert r["message"].startswith("only ") and "target poses" in r["message"] and r["next_step"].startswith("Place the target"), r
s = r["seen"]
assert s["target_poses"] < 7 and s["revolutions"] > 0 and s["radar_cycles"] > 0 and "drive_revolutions" in s, s' \
	"$T/out/report.json" && ok || bad "the short run's report.json: $(head -c 600 "$T/out/report.json")"
grep -q "no result (too_few_poses)" "$T/stderr" && grep -q "report: $T/out/report.html" "$T/stderr" &&
	ok || bad "the short run's terminal: $(cat "$T/stderr")"

# (c) its report.html: the reason where the verdict would be, what was seen
python3 - "$T/out/report.html" "$T/out/report.json" <<'PY' && ok || bad "the short run's report.html"
import html, json, re, sys
h, r = open(sys.argv[1], encoding="utf-8").read(), json.load(open(sys.argv[2]))
box = re.search(r"<div class='box verdict' id='verdict' data-reason='(\w+)'><p class='v'>(.*?)</p>(.*?)</div>", h)
assert box and box.group(1) == r["reason"] and box.group(2) == "NO RESULT", box
assert html.unescape(r["message"]) in html.unescape(box.group(3)), box.group(3)
assert html.unescape(r["next_step"]) in html.unescape(box.group(3)), box.group(3)
assert h.index("id='header'") < h.index("id='verdict'") < h.index("id='seen'"), "order"
assert "<svg" not in h and "PASS" not in h and "FAIL" not in h, "a verdict's words or figures in a short report"
assert "<td>%d</td>" % r["seen"]["target_poses"] in h and "<td>%d</td>" % r["seen"]["radar_cycles"] in h
PY

# (b) killed between the files, each step in turn: a write that fails after
# the old set was removed, from the first run's PASS set each time
for step in correspondences.csv report.html report.json; do
	rm -rf "$T/k" && cp -a "$T/pass1" "$T/k"
	# ASan wants its runtime first among the preloaded; the shim comes
	# first here, and interposes nothing ASan does
	PRE="env LD_PRELOAD=$SHIM RADALIGN_FAIL_RENAME=$step ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0"
	check "$T/k"
	PRE=
	s=$(reader "$T/k")
	python3 -c 'import json, sys; s = json.loads(sys.argv[1]); id1 = sys.argv[2]
assert not s["present"]["json"] and not s["whole"], "report.json there though the run did not finish: %s" % s
assert id1 not in s["ids"].values(), "a file of the first run is left: %s" % s
assert len({v for v in s["ids"].values() if v}) <= 1, "two runs mixed: %s" % s' "$s" "$id1" &&
		ok || bad "run stopped at $step (exit $rc): $s"
	[ "$rc" != 0 ] && grep -q "$step" "$T/stderr" && ok || bad "run stopped at $step: exit $rc, $(cat "$T/stderr")"
done
# and a run that cannot remove the previous report.json writes nothing
rm -rf "$T/k" && mkdir -p "$T/k/report.json"
check "$T/k"
[ "$rc" = 2 ] && grep -q "cannot remove the previous run's file" "$T/stderr" && [ ! -e "$T/k/report.html" ] &&
	ok || bad "report.json a directory: exit $rc, $(cat "$T/stderr")"

# a configuration that cannot be used: its own report, the reason bad_input, exit 2
rm -rf "$T/c" && cp -a "$T/pass1" "$T/c"
printf '{"radar": {"layout": "srr209"}}' >"$T/badcfg.json"
"$R" check --quiet --config "$T/badcfg.json" --can "$T/s/radar.log" --lidar "$T/s/lidar.pcap" --out "$T/c" \
	>/dev/null 2>"$T/stderr"
rc=$?
s=$(reader "$T/c")
python3 -c 'import json, sys; s = json.loads(sys.argv[1]); id1 = sys.argv[2]
assert s["whole"] and s["result"] == "none" and s["reason"] == "bad_input" and not s["pass"], s
assert s["ids"]["json"] != id1 and not s["present"]["csv"], s' "$s" "$id1" && [ "$rc" = 2 ] &&
	grep -q srr209 "$T/c/report.json" && ok || bad "bad configuration: exit $rc, $s"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
