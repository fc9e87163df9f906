#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalignd on this machine's kernel (no CAN): its options, --check-config,
# the workshop routine replayed from a simulated session through the same
# event loop and state machine as on the vehicle (fast and at the recorded
# pace give the same stored result byte for byte), the drive-only routine
# with the stored calibration, the self-test, a broken stored result,
# errors in the state directory (each logged; a FIFO, a file for the
# directory, a second daemon on it),
# sd_notify (READY, STATUS, WATCHDOG, RELOADING, STOPPING), SIGHUP with a bad
# and a good config, SIGTERM. The live interfaces are tested in tests/vm.
# usage: test_radalignd.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$T"' EXIT
UNDER_TSAN=0
case "$B" in *tsan) UNDER_TSAN=1 ;; esac
# radalign check, the reference the daemon's routine is compared with: under
# ThreadSanitizer the plain build's beside it (check runs no threads of its
# own, its memory is checked under ASan in BUILD/san; under TSan it took 15 s
# of CPU against 0.7 s, and its report is the plain one's byte for byte)
RC=$R
[ "$UNDER_TSAN" = 1 ] && [ -x "${B%/*}/radalign" ] && RC=${B%/*}/radalign
# the routines one process runs on the replayed recording: under TSan two (the
# second is the one that shows a routine's leftovers; each costs ~22 s of CPU)
REPEAT=3
[ "$UNDER_TSAN" = 1 ] && REPEAT=2
expect_rc() { # WANT WHAT CMD...
	local want=$1 what=$2
	shift 2
	"$@" >"$T/out" 2>"$T/err"
	local rc=$?
	[ "$rc" = "$want" ] && ok || bad "$what: exit status $rc, want $want: $(head -c 300 "$T/err")"
}

# options and the configuration check
expect_rc 0 "--help" "$D" --help
grep -q -- "--self-test" "$T/out" && ok || bad "--help lists --self-test"
expect_rc 0 "--version" "$D" --version
grep -q "^radalignd [0-9]" "$T/out" && ok || bad "--version: $(cat "$T/out")"
expect_rc 2 "unknown option" "$D" --frobnicate
expect_rc 2 "--realtime without a replay" "$D" --realtime
expect_rc 2 "one replay file" "$D" --replay-can x.log
expect_rc 2 "bad --start" "$D" --start everything
expect_rc 0 "--check-config on the shipped config" "$D" --check-config --config systemd/radalign.json
grep -q "valid" "$T/out" && ok || bad "--check-config says valid"
python3 - "$T" <<'PY'
import json, sys
t = sys.argv[1]
c = json.load(open("systemd/radalign.json"))
c["daemon"] = {"drive_s": 5, "collect_idle_s": 3, "bootstrap": 50}
json.dump(c, open(t + "/cfg.json", "w"))
c["daemon"] = {"uds": {"physical_request_id": "0x8000000000"}}
json.dump(c, open(t + "/bad.json", "w"))
PY
expect_rc 2 "--check-config on a bad id" "$D" --check-config --config "$T/bad.json"
grep -q "daemon.uds.physical_request_id: not a CAN identifier" "$T/err" && ok || bad "bad config message: $(cat "$T/err")"
# a layout that does not exist: refused by --check-config as by start-up
python3 - "$T" <<'PY'
import json, sys
c = json.load(open(sys.argv[1] + "/cfg.json"))
c["radar"]["layout"] = "srr999"
json.dump(c, open(sys.argv[1] + "/badlayout.json", "w"))
c["radar"]["layout"] = "srr208"
c["radar"]["sensor_id"] = 7
json.dump(c, open(sys.argv[1] + "/badsensor.json", "w"))
PY
expect_rc 2 "--check-config on an unknown radar layout" "$D" --check-config --config "$T/badlayout.json"
grep -q 'radar.layout "srr999"' "$T/err" && ok || bad "bad layout message: $(cat "$T/err")"
mkdir -p "$T/sl"
expect_rc 2 "start-up on an unknown radar layout" "$D" --config "$T/badlayout.json" --state-dir "$T/sl" --no-uds
for f in cfg badlayout badsensor; do # --check-config and start-up agree
	"$D" --check-config --config "$T/$f.json" >/dev/null 2>&1
	a=$?
	timeout 5 "$D" --config "$T/$f.json" --state-dir "$T/sl" --replay-can /dev/null --replay-lidar /dev/null --self-test >/dev/null 2>&1
	b=$?
	[ "$a" = 0 ] && [ "$b" != 2 ] || { [ "$a" = 2 ] && [ "$b" = 2 ]; } && ok || bad "$f: --check-config $a, start-up $b"
done
printf '{"daemon": {"gpio": {"line": 3, "name": "X"}}' >"$T/broken.json"
expect_rc 2 "--check-config on broken JSON" "$D" --check-config --config "$T/broken.json"
grep -q "not valid JSON" "$T/err" && ok || bad "broken JSON message: $(cat "$T/err")"
expect_rc 2 "missing config" "$D" --config "$T/none.json" --state-dir "$T"
expect_rc 4 "missing state directory" "$D" --config "$T/cfg.json" --state-dir "$T/nowhere"
grep -q "state directory $T/nowhere" "$T/err" && ok || bad "state dir message: $(cat "$T/err")"
mkdir -p "$T/s0"
expect_rc 4 "missing replay file" "$D" --config "$T/cfg.json" --state-dir "$T/s0" --replay-can "$T/x.log" --replay-lidar "$T/x.pcap"

# a short simulated session: a radar pitched 4.8°, roll -0.8°
python3 - "$T/small.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 5, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4, "rest_s": 1.5, "move_s": 0.7})
s["drive"]["duration_s"] = 6
json.dump(s, open(sys.argv[1], "w"))
PY
"$SIM" simulate --quiet --scenario "$T/small.json" --out "$T/small" || bad "simulate"
S=$T/small
replay() { # STATE_DIR MODE [more options]
	local dir=$1 mode=$2
	shift 2
	mkdir -p "$dir"
	"$D" --config "$T/cfg.json" --state-dir "$dir" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
		--start "$mode" --exit-when-done "$@"
}

# the workshop routine, fast
expect_rc 1 "workshop replay (a misaligned radar)" replay "$T/fast" workshop
grep -q "calibrated from [0-9]* target poses" "$T/err" && ok || bad "workshop log: $(cat "$T/err")"
grep -q "^radalignd: FAIL: radar pitch" "$T/err" && ok || bad "workshop verdict: $(cat "$T/err")"
python3 - "$T/fast/result.json" "$S/truth.json" "$T/fast/dtc.json" <<'PY' && ok || bad "stored result"
import json, sys
r, t, d = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
m = t["radar_misalignment"]
assert r["schema_version"] == 1 and r["mode"] == 1 and r["verdict"] == 1, r
assert abs(r["pitch_deg"] - m["pitch_deg"]) < 3 * r["pitch_sigma_deg"] + 0.1, (r["pitch_deg"], m)
assert abs(r["roll_deg"] - m["roll_deg"]) < 3 * r["roll_sigma_deg"] + 0.1, (r["roll_deg"], m)
assert r["n_poses"] >= 7 and r["n_ground"] > 20, r
assert len(r["calibration"]) == 6 and len(r["covariance"]) == 36
assert "up" in r["correction"], r["correction"]
s = d["status"]
assert len(s) == 5 and s[0] & 0x09 == 0x09, s      # misaligned: testFailed and confirmed
assert s[1] & 0x01 == 0, s                          # calibrated now: not failed
print("workshop: pitch %.2f (truth %.2f) roll %.2f (truth %.2f), %d poses" % (r["pitch_deg"], m["pitch_deg"], r["roll_deg"], m["roll_deg"], r["n_poses"]))
PY
ls -a "$T/fast" | grep -q '\.tmp$' && bad "a temporary file was left" || ok

# the same as radalign check on the same recording (same core, same estimator)
"$RC" check --quiet --config "$T/cfg.json" --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/check" --bootstrap 50 >/dev/null 2>&1
python3 - "$T/fast/result.json" "$T/check/report.json" <<'PY' && ok || bad "radalignd and radalign check differ"
import json, math, sys
r, c = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
s2 = c["calibration"]["step2"]
want = [s2[k]["value"] * (math.pi / 180 if k.startswith("theta") else 1) for k in ("p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x")]
d = max(abs(a - b) for a, b in zip(r["calibration"], want))
assert d < 1e-9, (r["calibration"], want)
v = c["verdict"]   # the same collection and the same drive (ra_core_collect_over, the drive finder)
assert abs(r["pitch_deg"] - v["pitch_deg"]) < 1e-9 and abs(r["roll_deg"] - v["roll_deg"]) < 1e-9, (r["pitch_deg"], v)
print("check: the same calibration (largest difference %.1e); pitch %.3f vs the daemon's %.3f" % (d, v["pitch_deg"], r["pitch_deg"]))
PY

# one process, three routines (REPEAT) on the recording replayed three times
# (the data's clock going on): each routine is the first's, result and report
# alike, so nothing of one routine leaks into the next
expect_rc 1 "$REPEAT passes of the workshop replay" replay "$T/rep" workshop --replay-repeat "$REPEAT"
[ "$(grep -c '^radalignd: FAIL: radar pitch' "$T/err")" = "$REPEAT" ] && grep -q "replay pass $REPEAT of $REPEAT" "$T/err" && ok ||
	bad "$REPEAT passes: $(grep -E 'pass|FAIL' "$T/err" | head -5)"
python3 - "$T/fast/result.json" "$T/rep/result.json" "$T/rep/reports" "$REPEAT" <<'PY' && ok || bad "a later routine differs from the first"
import glob, json, os, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
for k in ("verdict", "pitch_deg", "roll_deg", "pitch_sigma_deg", "roll_sigma_deg", "calibration", "n_poses", "n_ground"):
    assert a[k] == b[k], (k, a[k], b[k])
reps = sorted(glob.glob(os.path.join(sys.argv[3], "routine-*", "report.json")))
assert len(reps) == int(sys.argv[4]), reps
v = [json.load(open(r))["verdict"] for r in reps]
for x in v[1:]:
    assert (x["pitch_deg"], x["roll_deg"], x["status"]) == (v[0]["pitch_deg"], v[0]["roll_deg"], v[0]["status"]), (x, v[0])
print("%s passes: the same verdict %s, pitch %.6f, roll %.6f each time" % (sys.argv[4], v[0]["status"], v[0]["pitch_deg"], v[0]["roll_deg"]))
PY
expect_rc 2 "--replay-repeat without --start" "$D" --config "$T/cfg.json" --state-dir "$T/rep2" --replay-can "$S/radar.log" \
	--replay-lidar "$S/lidar.pcap" --replay-repeat 2
grep -q "replay-repeat is for a replay with --start workshop or drive" "$T/err" && ok || bad "--replay-repeat refusal: $(cat "$T/err")"

# at the recorded pace: the same result, byte for byte
expect_rc 1 "workshop replay at the recorded pace" replay "$T/paced" workshop --realtime
cmp -s "$T/fast/result.json" "$T/paced/result.json" && ok || bad "paced and fast replay stored different results"

# kill -9 mid-routine over a stored PASS: on the next start the result is
# "previous result, re-check interrupted", never the old PASS as current
mkdir -p "$T/k9"
python3 - "$T/fast/result.json" "$T/k9/result.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
r["verdict"] = 0
json.dump(r, open(sys.argv[2], "w"))
PY
expect_rc 0 "self-test over a stored PASS" "$D" --config "$T/cfg.json" --state-dir "$T/k9" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
grep -q "self-test: both sensors stream; stored result PASS" "$T/err" && ok || bad "self-test PASS log: $(cat "$T/err")"
"$D" --config "$T/cfg.json" --state-dir "$T/k9" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
	--realtime --start workshop >"$T/k9.out" 2>"$T/k9.err" &
kp=$!
sleep 1.5
kill -9 $kp
wait $kp 2>/dev/null
python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert r.get('validity')=='previous' and r['verdict']==0, r" \
	"$T/k9/result.json" && ok || bad "kill -9 mid-routine: result.json not marked previous: $(tail -c 200 "$T/k9/result.json")"
# no current result (the re-check was interrupted): no result, 4
expect_rc 4 "self-test after kill -9 mid-routine: no current result" "$D" --config "$T/cfg.json" --state-dir "$T/k9" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
grep -q "self-test: both sensors stream; previous result PASS, re-check interrupted" "$T/err" && ok ||
	bad "self-test after kill -9: $(cat "$T/err")"

# the drive-only routine with the stored calibration
cp -r "$T/fast" "$T/drive"
expect_rc 1 "drive-only replay" replay "$T/drive" drive
python3 - "$T/fast/result.json" "$T/drive/result.json" <<'PY' && ok || bad "drive-only result"
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert b["calibration"] == a["calibration"] and b["n_poses"] == a["n_poses"], "the calibration is kept"
assert b["verdict"] == 1 and abs(b["pitch_deg"] - a["pitch_deg"]) < 0.3, (a["pitch_deg"], b["pitch_deg"])
PY
# the self-test: sensors stream (in the replay), the stored result says misaligned
expect_rc 1 "self-test on a misaligned radar" "$D" --config "$T/cfg.json" --state-dir "$T/drive" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
grep -q "self-test: both sensors stream; stored result FAIL" "$T/err" && ok || bad "self-test log: $(cat "$T/err")"

# a broken stored result: refused with its reason, the daemon starts uncalibrated
mkdir -p "$T/broken"
head -c 200 "$T/fast/result.json" >"$T/broken/result.json"
# the routine cannot start without a calibration: no result, 4
expect_rc 4 "drive-only without a usable calibration" replay "$T/broken" drive
grep -q "stored result is unusable" "$T/err" && ok || bad "broken result message: $(cat "$T/err")"
grep -q "no stored workshop calibration" "$T/err" && ok || bad "drive-only refusal: $(cat "$T/err")"
cmp -s "$T/broken/result.json" <(head -c 200 "$T/fast/result.json") && ok || bad "the broken file was overwritten"

# every error reaches the log, each at error priority (issue 18): a corrupt
# result.json and a dtc.json that can be neither read nor written (a
# directory: as root, a read-only directory is writable) are three errors
mkdir -p "$T/errs/dtc.json"
head -c 100 "$T/fast/result.json" >"$T/errs/result.json"
JOURNAL_STREAM=1 expect_rc 4 "self-test, corrupt result.json and dtc.json" "$D" --config "$T/cfg.json" \
	--state-dir "$T/errs" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
for m in "the stored result is unusable" "the stored DTCs are unusable" "cannot store the DTCs: $T/errs/dtc.json"; do
	grep -q "^<3>$m" "$T/err" && ok || bad "not logged as an error: '$m': $(cat "$T/err")"
done
# (file logic, not threads: not under ThreadSanitizer, where a routine costs ~40 s)
if [ "$UNDER_TSAN" = 0 ]; then
# a verdict that cannot be stored: logged, and in the status
mkdir -p "$T/nostore/result.json"
JOURNAL_STREAM=1 expect_rc 4 "workshop replay, result.json a directory" replay "$T/nostore" workshop
grep -q "^<3>the result could not be stored: $T/nostore/result.json: is a directory" "$T/err" && ok ||
	bad "the unstored verdict is not logged: $(cat "$T/err")"
grep -q "status at the stop: idle: not calibrated; the result could not be stored (storage error): FAIL, pitch .*, not stored" "$T/err" && ok ||
	bad "the unstored verdict is not in the status: $(cat "$T/err")"
fi
# a FIFO at result.json (nobody writes it): refused at once, logged, no hang
mkdir -p "$T/fifo" && mkfifo "$T/fifo/result.json"
expect_rc 4 "self-test, result.json a FIFO" timeout 20 "$D" --config "$T/cfg.json" --state-dir "$T/fifo" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
grep -q "stored result is unusable.*$T/fifo/result.json: not a regular file (a FIFO)" "$T/err" && ok ||
	bad "FIFO result.json: $(cat "$T/err")"
# a state directory that is a file
touch "$T/afile"
expect_rc 4 "state directory a file" "$D" --config "$T/cfg.json" --state-dir "$T/afile" --self-test \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap"
grep -q "state directory $T/afile: not a directory" "$T/err" && ok || bad "state dir a file: $(cat "$T/err")"
# one daemon per state directory: a second exits 4 naming the first's pid;
# once the first has gone, the next starts (and sweeps a crash's temporary)
mkdir -p "$T/lock"
"$D" --config "$T/cfg.json" --state-dir "$T/lock" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
	--realtime >/dev/null 2>"$T/lock1.err" &
lk=$!
for _ in $(seq 50); do [ -s "$T/lock/radalignd.lock" ] && break; sleep 0.1; done
expect_rc 4 "a second daemon on one state directory" "$D" --config "$T/cfg.json" --state-dir "$T/lock" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
grep -q "state directory $T/lock is in use by another radalignd (pid $lk," "$T/err" && ok ||
	bad "second daemon: $(cat "$T/err") (first: pid $lk)"
grep -q "self-test started" "$T/err" && bad "the second daemon ran its self-test" || ok
kill -TERM $lk
wait $lk
echo x >"$T/lock/.result.json.0123456789ab.tmp"
expect_rc 4 "the next daemon once the first stopped" "$D" --config "$T/cfg.json" --state-dir "$T/lock" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test
grep -q "removed 1 temporary of result.json left by a crash" "$T/err" && [ ! -e "$T/lock/.result.json.0123456789ab.tmp" ] &&
	ok || bad "the crash's temporary: $(cat "$T/err")"

# sd_notify, SIGHUP and SIGTERM on a paced replay
python3 - "$T/notify.sock" "$T/notify.log" <<'PY' &
import socket, sys, time
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(sys.argv[1])
s.settimeout(60)
with open(sys.argv[2], "w") as f:
    try:
        while True:
            m = s.recv(4096).decode()
            f.write(m.replace("\n", "|") + "\n")
            f.flush()
            if "STOPPING=1" in m:
                break
    except socket.timeout:
        pass
PY
lp=$!
for _ in $(seq 50); do [ -S "$T/notify.sock" ] && break; sleep 0.1; done
mkdir -p "$T/live"
NOTIFY_SOCKET=$T/notify.sock WATCHDOG_USEC=300000 "$D" --config "$T/cfg.json" --state-dir "$T/live" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --realtime >"$T/live.out" 2>"$T/live.err" &
dp=$!
sleep 2
cp "$T/cfg.json" "$T/cfg.keep"
cp "$T/bad.json" "$T/cfg.json"
kill -HUP $dp
sleep 1
python3 - "$T/cfg.keep" "$T/cfg.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["daemon"].update({"lidar_port": 2369, "status_frame": {"period_ms": 50}, "uds": {"s3_timeout_ms": 4000}})
json.dump(c, open(sys.argv[2], "w"))
PY
kill -HUP $dp
sleep 1
kill -TERM $dp
wait $dp
rc=$?
wait $lp
[ "$rc" = 0 ] && ok || bad "SIGTERM: exit status $rc: $(tail -3 "$T/live.err")"
grep -q "reload refused, the running configuration is kept: .*daemon.uds.physical_request_id" "$T/live.err" && ok ||
	bad "bad reload: $(cat "$T/live.err")"
grep -q "configuration reloaded from .*; applied: daemon.status_frame.period_ms, daemon.uds.s3_timeout_ms" "$T/live.err" && ok ||
	bad "good reload: the live keys not named: $(cat "$T/live.err")"
grep -q "reload: daemon.lidar_port changed, taking effect at the next restart" "$T/live.err" && ok ||
	bad "good reload: the restart key not named: $(cat "$T/live.err")"
grep -q "stopping: [1-9][0-9]* radar cycles" "$T/live.err" && ok || bad "clean stop: $(tail -2 "$T/live.err")"
grep -q "^READY=1$" "$T/notify.log" && ok || bad "no READY=1: $(head -5 "$T/notify.log")"
grep -q "^STATUS=done: not calibrated\|^STATUS=idle: not calibrated" "$T/notify.log" && ok || bad "no STATUS: $(head -5 "$T/notify.log")"
w=$(grep -c "^WATCHDOG=1$" "$T/notify.log")
[ "$w" -ge 8 ] && ok || bad "WATCHDOG=1 sent $w times in ~4 s at 300 ms"
grep -q "^RELOADING=1|MONOTONIC_USEC=[0-9]*$" "$T/notify.log" && ok || bad "no RELOADING=1 with MONOTONIC_USEC"
grep -q "^READY=1|STATUS=.*reload refused, the running configuration is kept: .*physical_request_id" "$T/notify.log" && ok ||
	bad "the refused reload is not in STATUS=: $(grep READY "$T/notify.log")"
grep -q "^READY=1|STATUS=.*configuration reloaded$" "$T/notify.log" && ok || bad "the reload is not in STATUS="
tail -n 1 "$T/notify.log" | grep -q "^STOPPING=1$" && ok || bad "STOPPING=1 not last: $(tail -2 "$T/notify.log")"
echo "sd_notify: $(wc -l <"$T/notify.log") messages, $w watchdog"

# each routine's report in STATE_DIR/reports/routine-<UTC start>/ (issue 16):
# the workshop run left one, the drive-only run (a copy of its state) a second
n=$(ls -d "$T/fast"/reports/routine-* 2>/dev/null | wc -l)
[ "$n" = 1 ] && ok || bad "the workshop run left $n report directories"
ls "$T/fast"/reports/routine-*/report.json "$T/fast"/reports/routine-*/report.html >/dev/null 2>&1 && ok ||
	bad "the workshop run's report.json and report.html"
ls -d "$T/fast"/reports/routine-* | grep -Eq '/routine-[0-9]{8}T[0-9]{6}Z$' && ok || bad "the report directory's name"
n=$(ls -d "$T/drive"/reports/routine-* 2>/dev/null | wc -l)
[ "$n" = 2 ] && ok || bad "the drive-only run did not add its report ($n)"
ls -a "$T/fast/reports" | grep -q '^\.tmp-' && bad "a temporary report directory was left" || ok
# daemon.reports_keep: the last 2 of 3 routines; 0: none written
python3 - "$T" <<'PY'
import json, sys
c = json.load(open(sys.argv[1] + "/cfg.json"))
c["daemon"]["reports_keep"] = 2
json.dump(c, open(sys.argv[1] + "/keep2.json", "w"))
c["daemon"]["reports_keep"] = 0
json.dump(c, open(sys.argv[1] + "/keep0.json", "w"))
c["daemon"]["reports_keep"] = 5
c["daemon"]["min_poses"] = 500
json.dump(c, open(sys.argv[1] + "/short.json", "w"))
PY
mkdir -p "$T/keep" "$T/keep0" "$T/short"
# (report logic, not threads: not under ThreadSanitizer, where a routine costs
# ~22 s of CPU, and even the tiny session's four cost more than the rest of
# the test's file logic)
if [ "$UNDER_TSAN" = 0 ]; then
# (the reports' rotation needs routines that leave a report, not a verdict:
# a session of two poses, each routine a fraction of the small one's)
python3 - "$T/tiny.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 2, "positions_per_height": 1, "rest_s": 1.5, "move_s": 0.7})
s["drive"]["duration_s"] = 2
json.dump(s, open(sys.argv[1], "w"))
PY
"$SIM" simulate --quiet --scenario "$T/tiny.json" --out "$T/tiny" || bad "simulate the tiny session"
for i in 1 2 3; do
	"$D" --config "$T/keep2.json" --state-dir "$T/keep" --replay-can "$T/tiny/radar.log" --replay-lidar "$T/tiny/lidar.pcap" \
		--start workshop --exit-when-done >/dev/null 2>"$T/err"
	[ "$i" = 1 ] && first=$(ls "$T/keep/reports")
done
n=$(ls -d "$T/keep"/reports/routine-* 2>/dev/null | wc -l)
[ "$n" = 2 ] && ok || bad "reports_keep 2 after 3 routines: $n kept"
[ -n "$first" ] && [ ! -e "$T/keep/reports/$first" ] && ok || bad "the oldest report ($first) was not the one removed"
"$D" --config "$T/keep0.json" --state-dir "$T/keep0" --replay-can "$T/tiny/radar.log" --replay-lidar "$T/tiny/lidar.pcap" \
	--start workshop --exit-when-done >/dev/null 2>"$T/err"
[ ! -e "$T/keep0/reports" ] && ok || bad "reports_keep 0 wrote a report"
# a routine that stops short leaves the reason, as radalign check's report does
expect_rc 4 "workshop replay with too few poses" "$D" --config "$T/short.json" --state-dir "$T/short" \
	--replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --start workshop --exit-when-done
"$R" check --quiet --config "$T/short.json" --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/shortcheck" >/dev/null 2>&1
python3 - "$T/shortcheck/report.json" "$T/short"/reports/routine-*/report.json <<'PY' && ok || bad "the short routine's report"
import json, sys
c, d = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert d["result"] == "none" and d["reason"] == "too_few_poses" and "verdict" not in d, d.get("reason")
for k in ("result", "reason", "message", "next_step", "seen", "inputs", "correspondences", "rcs_floor"):
    assert c.get(k) == d.get(k), (k, c.get(k), d.get(k))
print("a short routine's report: %s: %s" % (d["reason"], d["message"]))
PY
fi

# daemon.uds.security_key_file: read at start, a regular file only its owner may use
printf 'the workshop secret' >"$T/key"
chmod 644 "$T/key"
python3 - "$T" <<'PY'
import json, sys
c = json.load(open(sys.argv[1] + "/cfg.json"))
c["daemon"]["uds"] = {"security_key_file": sys.argv[1] + "/key", "security": {"routine_control": True, "clear_dtc": False}}
json.dump(c, open(sys.argv[1] + "/sec.json", "w"))
c["daemon"]["uds"] = {"security_key_file": sys.argv[1]}
json.dump(c, open(sys.argv[1] + "/secdir.json", "w"))
c["daemon"]["uds"] = {"security_key_file": "key"}
json.dump(c, open(sys.argv[1] + "/secrel.json", "w"))
c["daemon"]["uds"] = {"security": {"routine_control": 1}}
json.dump(c, open(sys.argv[1] + "/secbool.json", "w"))
PY
mkdir -p "$T/sec"
sec_run() { "$D" --config "$1" --state-dir "$T/sec" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --self-test; }
expect_rc 2 "a key file others can read" sec_run "$T/sec.json"
grep -q "daemon.uds.security_key_file $T/key: mode 0644: group or others may use it (chmod 600); not started" "$T/err" && ok ||
	bad "the refusal's reason: $(cat "$T/err")"
chmod 600 "$T/key"
expect_rc 4 "a key file of mode 0600 (the self-test: not calibrated)" sec_run "$T/sec.json"
grep -q "security_key_file" "$T/err" && bad "a 0600 key file refused: $(cat "$T/err")" || ok
expect_rc 2 "a key file that is a directory" sec_run "$T/secdir.json"
grep -q "not a regular file; not started" "$T/err" && ok || bad "directory key file: $(cat "$T/err")"
: >"$T/key"
expect_rc 2 "an empty key file" sec_run "$T/sec.json"
expect_rc 2 "a relative key file path" "$D" --check-config --config "$T/secrel.json"
expect_rc 2 "daemon.uds.security.routine_control not a boolean" "$D" --check-config --config "$T/secbool.json"
grep -q "daemon.uds.security.routine_control: expected true or false" "$T/err" "$T/out" && ok || bad "the boolean's message"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
