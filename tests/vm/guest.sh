#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Runs inside the VM (tests/vm/run.sh): real vcan, real can-utils.
# usage: guest.sh BUILD_DIR
set -u
B=$1
R=$B/radalign
pass=0 fail=0
# this machine's test Python (tests/vm/run.sh: RA_PYTHON, make deps's virtual
# environment), which has the test-side packages, first on the PATH
[ -s "$B/vm-python" ] && PATH=$(dirname "$(cat "$B/vm-python")"):$PATH
# The timing bounds: natively (KVM) every UDS request is answered (or 0x78)
# within P2 = 50 ms and the status frame (period 100 ms) never misses more
# than one period (a gap of 2 periods); under TCG, which runs the guest
# several times slower, 250 ms and 350 ms. RA_VM_*_BOUND_S in the guest's
# environment override them.
if [ "$(cat "$B/vm-accel" 2>/dev/null)" = kvm ]; then
	export RA_VM_UDS_BOUND_S=${RA_VM_UDS_BOUND_S:-0.050} RA_VM_GAP_BOUND_S=${RA_VM_GAP_BOUND_S:-0.200}
else
	export RA_VM_UDS_BOUND_S=${RA_VM_UDS_BOUND_S:-0.250} RA_VM_GAP_BOUND_S=${RA_VM_GAP_BOUND_S:-0.350}
fi
echo "vm: bounds ($(cat "$B/vm-accel" 2>/dev/null || echo tcg)): UDS answer ${RA_VM_UDS_BOUND_S} s, status-frame gap ${RA_VM_GAP_BOUND_S} s"
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
T=$(mktemp -d)

ip link add dev vcan0 type vcan && ip link set vcan0 up && ok || bad "vcan0 up"
# RADALIGN_VM_ONLY=NAME (tests/vm/run.sh): only the part tests/vm/guest_NAME.sh, for work on it
ONLY=$(cat "$B/vm-only" 2>/dev/null)
if [ -z "$ONLY" ]; then

# 1. the driver: filters, timestamps, the kernel drop counter, bring-up, down/up
if [ -x "$B/tests/vm/test_socketcan" ]; then
	timeout 120 "$B/tests/vm/test_socketcan" vcan0 >"$T/sc.log" 2>&1
	st=$?
	cat "$T/sc.log"
	line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$T/sc.log" | tail -n 1)
	p=${line%% passed*}; f=${line#*, }; f=${f%% failed}
	[ -n "$line" ] || { p=0; f=1; }
	[ "$st" != 0 ] && [ "$f" = 0 ] && f=1
	pass=$((pass + p)); fail=$((fail + f))
else
	bad "test_socketcan not built"
fi

# wait until radalign dump says it is listening on vcan0, or a UDP socket is
# bound to the port: radalign loads PCL and OpenCV, which takes seconds under TCG
wait_can() { for _ in $(seq 100); do grep -q "listening on vcan0" "$1" 2>/dev/null && return 0; sleep 0.2; done; return 1; }
wait_udp() { for _ in $(seq 100); do grep -qi ":$(printf %04X "$1") " /proc/net/udp 2>/dev/null && return 0; sleep 0.2; done; return 1; }

# 2. radalign dump on the live bus fed by canplayer (can-utils) decodes what
#    the same log decodes from the file, with other traffic filtered out
LOG=$B/vm-srr208.log
if [ -f "$LOG" ]; then
	"$R" dump --can "$LOG" --radar srr208 --json | grep -v summary >"$T/file.json"
	"$R" dump --can vcan0 --radar srr208 --json --seconds 20 >"$T/live.json" 2>"$T/live.err" &
	dp=$!
	wait_can "$T/live.err" || bad "dump --can never opened vcan0"
	sleep 0.5
	cangen vcan0 -I 123 -n 50 -g 1 &
	canplayer -I "$LOG" vcan0=can0
	sleep 1
	kill -INT $dp 2>/dev/null
	wait $dp
	python3 - "$T/file.json" "$T/live.json" <<'PY' && ok || bad "live decode differs from file decode: $(tail -3 "$T/live.err")"
import json, sys
f = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
lv = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
live = [c for c in lv if "detections" in c]
summ = [c["summary"] for c in lv if "summary" in c][0]
strip = lambda cs: [(c["counter"], c["complete"], [(d["key"], d["range_m"], d["azimuth_deg"], d["rcs_dbsm"]) for d in c["detections"]]) for c in cs]
assert strip(f) == strip(live), (len(f), len(live), summ)
assert summ["rejected"]["unknown_id"] == 0, summ   # the kernel filter kept 0x123 away
assert summ["kernel_drops"] == 0, summ
print("live: %d cycles, same as the file" % len(live))
PY
else
	bad "no $LOG"
fi

# 3. radalign simulate --live: the session on a real bus and real UDP, read
#    back live by radalign dump
ip link set lo up
printf '{"session": {"heights": 2, "positions_per_height": 1, "rest_s": 1, "move_s": 0.5}, "drive": {"duration_s": 2}}' >"$T/tiny.json"
"$R" simulate --scenario "$T/tiny.json" --out "$T/tiny" --quiet
"$R" dump --can vcan0 --radar srr208 --json --seconds 60 >"$T/lcan.json" 2>"$T/lcan.err" &
p1=$!
"$R" dump --lidar udp:2368 --json --seconds 60 >"$T/llidar.json" 2>"$T/llidar.err" &
p2=$!
wait_can "$T/lcan.err" || bad "dump --can never opened vcan0"
wait_udp 2368 || bad "dump --lidar never bound 2368"
sleep 0.5
"$R" simulate --scenario "$T/tiny.json" --live --can vcan0 --udp 127.0.0.1:2368 --quiet --out "$T/tiny2"
sleep 1
kill -INT $p1 $p2 2>/dev/null
wait $p1 $p2
python3 - "$T/tiny/truth.json" "$T/lcan.json" "$T/llidar.json" <<'PY' && ok || bad "simulate --live: $(tail -n 2 "$T/lcan.err" "$T/llidar.err")"
import json, sys
truth = json.load(open(sys.argv[1]))
can = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
lid = [json.loads(l) for l in open(sys.argv[3]) if l.strip()]
cycles = [c for c in can if "detections" in c]
lsum = [l["summary"] for l in lid if "summary" in l][0]
want_c, want_p = truth["counts"]["radar_cycles"], truth["counts"]["lidar_packets"]
got_p = lsum.get("data_packets", lsum.get("packets"))
print("live: %d of %d radar cycles, %s of %d LiDAR packets" % (len(cycles), want_c, got_p, want_p))
assert len(cycles) == want_c, (len(cycles), want_c)
assert got_p >= 0.9 * want_p, (got_p, want_p)   # UDP under TCG on a loaded machine drops some
PY

fi

# the other parts of the tier (daemon, UDS, GPIO), each a tests/vm/guest_*.sh
# sourced here: they share ok/bad, $B, $R and $T
for part in "$(dirname "$0")"/guest_*.sh; do
	[ -f "$part" ] || continue
	[ -n "$ONLY" ] && [ "${part##*/}" != "guest_$ONLY.sh" ] && continue
	echo "== ${part##*/}"
	part_t0=$SECONDS
	. "$part"
	echo "vm: part ${part##*/}: $((SECONDS - part_t0)) s"
done

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
