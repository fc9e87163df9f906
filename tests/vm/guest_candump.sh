# SPDX-License-Identifier: Apache-2.0
# Sourced by guest.sh inside the VM (ok/bad, $B, $R, $T): logs written by the
# real candump (can-utils) while canplayer plays an SRR208 log on vcan0, in
# the dialects a workshop brings: `candump -l` (a log file), `candump -l -x`
# (with the direction and flags) and `candump -L -x` (the same on stdout).
# radalign dump must decode from each exactly the cycles it decodes from the
# log that was played, and count the CAN FD and 29-bit frames cangen sent
# beside them as other kinds, not as bad lines.
LOG=$B/vm-srr208.log
CD=$T/candump
mkdir -p "$CD/l" "$CD/lx"
ip link show vcan0 >/dev/null 2>&1 || { ip link add dev vcan0 type vcan && ip link set vcan0 up; }
# CAN FD frames need an FD-capable MTU on the interface
ip link set vcan0 down && ip link set vcan0 mtu 72 && ip link set vcan0 up
if [ -f "$LOG" ]; then
	"$R" dump --can "$LOG" --radar srr208 --json | grep -v summary >"$CD/file.json"
	(cd "$CD/l" && exec candump -l vcan0) &
	p1=$!
	(cd "$CD/lx" && exec candump -l -x vcan0) &
	p2=$!
	candump -L -x vcan0 >"$CD/Lx.log" 2>/dev/null &
	p3=$!
	sleep 1
	canplayer -I "$LOG" vcan0=can0
	# beside the radar: 29-bit frames and CAN FD frames (with bit-rate switch)
	cangen vcan0 -e -I 18FF070C -n 5 -g 1
	cangen vcan0 -f -b -I 123 -L 12 -n 5 -g 1
	sleep 1
	kill -INT $p1 $p2 $p3 2>/dev/null
	wait $p1 $p2 $p3 2>/dev/null
	logs=()
	for f in "$CD"/l/candump-*.log "$CD"/lx/candump-*.log "$CD/Lx.log"; do
		[ -s "$f" ] || { bad "candump wrote no log at $f"; continue; }
		echo "   $(basename "$(dirname "$f")")/$(basename "$f"): $(wc -l <"$f") lines, e.g. $(grep -m1 '##\|#' "$f")"
		"$R" dump --can "$f" --radar srr208 --json >"$f.json" 2>"$f.err"
		logs+=("$f")
	done
	# one Python for the three (a Python start costs seconds under TCG): a
	# line "ok LOG" for each log that decodes as the played one
	python3 - "$CD/file.json" "${logs[@]}" >"$CD/check.out" 2>&1 <<'PY'
import json, sys
f = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
strip = lambda cs: [(c["counter"], c["complete"], [(d["key"], d["range_m"], d["azimuth_deg"], d["rcs_dbsm"]) for d in c["detections"]]) for c in cs]
for log in sys.argv[2:]:
    try:
        lv = [json.loads(l) for l in open(log + ".json") if l.strip()]
        cyc = [c for c in lv if "detections" in c]
        summ = [c["summary"] for c in lv if "summary" in c][0]
        assert strip(f) == strip(cyc), (len(f), len(cyc), summ)
        assert summ.get("bad_lines") == 0, summ
        # cangen sent 5 CAN FD and 5 29-bit frames: counted by kind
        assert summ["rejected"]["can_fd"] == 5 and summ["rejected"]["frame_type"] == 5, summ
        print("   summary: frames", summ["frames"], "cycles", summ["cycles"], "rejected", summ["rejected"])
        print("ok", log)
    except Exception as e:
        print("   differs:", log, repr(e)[:300])
PY
	grep -v '^ok ' "$CD/check.out"
	for f in "${logs[@]}"; do
		grep -qxF "ok $f" "$CD/check.out" && ok || bad "$f: decoded differently from the played log: $(tail -3 "$f.err")"
	done
else
	bad "no $LOG to play"
fi
ip link set vcan0 down && ip link set vcan0 mtu 16 && ip link set vcan0 up
