# SPDX-License-Identifier: Apache-2.0
# Sourced by guest.sh inside the VM: `radalign tester`, our own tester over
# the kernel's ISO-TP, drives a whole workshop routine against radalignd on
# vcan0 while the simulated session (tests/vm/routine_session.json) plays
# live; its exit status is the stored verdict's (radalign check's mapping),
# its output names the verdict, the angles with sigma and the DTCs; result,
# status and dtc agree with the daemon's stored result; a tester on ids no
# one serves says so and exits 2; report says what the daemon serves.
TS=$T/tester-state
mkdir -p "$TS"
# SecurityAccess required (the default services: the routine and the clear)
head -c 32 /dev/urandom >"$T/tkey" && chmod 600 "$T/tkey"
python3 - "$T/tcfg.json" "$TS" "$T/tkey" <<'PY'
import json, sys
c = json.load(open("systemd/radalign.json"))
# as guest_daemon.sh: the session plays at 1/4 speed, the daemon's windows 4x
c["daemon"] = {"can_interface": "vcan0", "state_dir": sys.argv[2], "drive_s": 20, "collect_idle_s": 12,
               "bootstrap": 1000, "sensor_timeout_ms": 10000, "uds": {"security_key_file": sys.argv[3]}}
c["registration"].update({"window_s": 0.24, "lost_s": 2.0})
json.dump(c, open(sys.argv[1], "w"))
PY
DS=$B/vm-rsess
ip link set lo up
"$B/radalignd" --config "$T/tcfg.json" >"$T/td.out" 2>"$T/td.err" &
tdp=$!
for _ in $(seq 300); do grep -q "radalignd [0-9.]*: radar on vcan0" "$T/td.err" 2>/dev/null && break; sleep 0.2; done
grep -q "radalignd [0-9.]*: radar on vcan0" "$T/td.err" && ok || bad "tester: radalignd did not start: $(tail -3 "$T/td.err")"

# nothing streams yet: status answers and says so
"$R" tester --can vcan0 --timeout 2000 status >"$T/ts.out" 2>"$T/ts.err"
rc=$?
[ "$rc" = 0 ] && grep -q "sensors streaming: radar no, LiDAR no" "$T/ts.out" && ok ||
	bad "tester status before the session: exit $rc: $(cat "$T/ts.out" "$T/ts.err")"

# a tester on ids nobody serves: the sentence, exit status 2
"$R" tester --can vcan0 --request-id 0x7A0 --response-id 0x7A8 --timeout 300 status >"$T/tn.out" 2>"$T/tn.err"
rc=$?
[ "$rc" = 2 ] && grep -q "no answer from 0x7A8 on vcan0 within 300 ms: is radalignd running?" "$T/tn.err" && ok ||
	bad "tester on unserved ids: exit $rc: $(cat "$T/tn.err")"

# the workshop routine: the tester waits for the sensors, starts, polls, shows the verdict
# without the key the start is refused (0x33, checked before the sensors) with
# the sentence, exit 2; with it the routine runs
timeout 120 "$R" tester --can vcan0 --timeout 2000 --sensor-wait 0 run --mode workshop >"$T/tk.out" 2>"$T/tk.err"
rc=$?
[ "$rc" = 2 ] && grep -q "this vehicle requires SecurityAccess: give --key FILE" "$T/tk.err" && ok ||
	bad "tester run without the key: exit $rc: $(tail -2 "$T/tk.err")"
"$R" simulate --live --from "$DS" --can vcan0 --udp 127.0.0.1:2368 --speed 0.25 --quiet >"$T/tsim.out" 2>&1 &
simp=$!
t0=$SECONDS
timeout 420 "$R" tester --can vcan0 --timeout 2000 --key "$T/tkey" run --mode workshop --out "$T/trep" >"$T/tr.out" 2>"$T/tr.err"
rc=$?
echo "tester: run took $((SECONDS - t0)) s, exit status $rc"
cat "$T/tr.out"
grep -v '^radalign tester: *[0-9]*% ' "$T/tr.err" | head -5
echo "tester: $(grep -c '%' "$T/tr.err") progress lines, e.g.:"
grep '%' "$T/tr.err" | awk 'NR == 1 || /driving/ && !d++ || /100%/' | head -4
# the result as scripts read it, against the stored result (asked while the
# session's last seconds still play: the tester is done before the drive is)
"$R" tester --can vcan0 --json result >"$T/tj.out" 2>"$T/tj.err"
jrc=$?
"$R" tester --can vcan0 dtc >"$T/td2.out" 2>&1 && ok || bad "tester dtc: $(cat "$T/td2.out")"
# one Python (seconds each under TCG): the stored verdict's exit status, and
# tester --json result against the stored result
want=$(python3 - "$T/tj.out" "$TS/result.json" "$jrc" 2>"$T/tj.py" <<'PY'
import json, sys
r = json.load(open(sys.argv[2]))
print({0: 0, 1: 1, 2: 3}.get(r.get("verdict"), 4))
j, rc = json.load(open(sys.argv[1])), int(sys.argv[3])
names = {0: "PASS", 1: "FAIL", 2: "INCONCLUSIVE"}
assert j["verdict"] == names[r["verdict"]], (j, r["verdict"])
assert abs(j["pitch_deg"] - r["pitch_deg"]) <= 0.006 and abs(j["roll_deg"] - r["roll_deg"]) <= 0.006, j
assert j["poses"] == r["n_poses"] and j["exit_status"] == rc == {0: 0, 1: 1, 2: 3}[r["verdict"]], j
print("tester --json result:", json.dumps(j))
PY
)
[ "$?" = 0 ] && ok || bad "tester --json result: $(cat "$T/tj.out" "$T/tj.err" "$T/tj.py")"
echo "$want" | tail -n +2
want=$(echo "$want" | head -n 1)
[ -n "$want" ] || want=none
[ "$rc" = "$want" ] && ok || bad "tester run: exit status $rc, the stored verdict's is $want"
grep -qE "^verdict: (PASS|FAIL|INCONCLUSIVE)$" "$T/tr.out" && grep -qE "^pitch [-+][0-9.]+ \+- [0-9.]+ deg, roll [-+][0-9.]+ \+- [0-9.]+ deg" "$T/tr.out" &&
	ok || bad "tester run: no verdict and angles with sigma in its output"
[ "$want" != 1 ] || grep -q "C1A10-78 radar misaligned" "$T/tr.out" && ok || bad "tester run: a FAIL without the misaligned DTC"
grep -q $'\r' "$T/tr.err" && bad "tester run, stderr to a file: a carriage return" || ok
grep -q "collecting target poses" "$T/tr.err" && grep -q "driving" "$T/tr.err" && ok ||
	bad "tester run: the progress never showed collecting and driving"
# the guidance of DID 0xA103: the next pose in the vehicle's words, hold still
grep -qE "place the target at [0-9.]+ m, ([0-9]+ deg (left|right)|straight ahead), reflector at [0-9.]+ m above" "$T/tr.err" &&
	grep -q "hold still: [0-9]* of [0-9]* radar pairs" "$T/tr.err" && ok ||
	bad "tester run: no next pose or hold-still guidance: $(grep -m2 collecting "$T/tr.err")"
echo "tester: guidance, e.g.: $(grep -m1 'place the target at' "$T/tr.err" | sed 's/^radalign tester: *//')"
n=$(grep -c '%' "$T/tr.err")
# (a line may come back later: the guidance says "hold still" and then the next pose
# again; never twice in a row)
[ "$(grep '%' "$T/tr.err" | uniq -d | wc -l)" = 0 ] && [ "$n" -lt 400 ] && ok ||
	bad "tester run: off a terminal a line per change only ($n lines, repeats: $(grep '%' "$T/tr.err" | uniq -d | head -2))"

# the report: fetched by 0x38, byte for byte the newest routine's in the state directory
newest=$(ls -d "$TS"/reports/routine-* 2>/dev/null | sort | tail -n 1)
if [ -n "$newest" ] && cmp -s "$T/trep/report.json" "$newest/report.json" && cmp -s "$T/trep/report.html" "$newest/report.html"; then
	ok
	echo "tester: report fetched: $(ls -l "$T/trep" | tail -n +2 | awk '{print $5, $9}' | tr '\n' ' ')"
else
	bad "tester: the fetched report is not the daemon's ($newest): $(ls -l "$T/trep" 2>&1 | tail -2) $(tail -2 "$T/tr.err")"
fi
wait $simp
echo "tester: the session ended $((SECONDS - t0)) s after the run's start"
kill -TERM $tdp
wait $tdp
