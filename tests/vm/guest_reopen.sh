# SPDX-License-Identifier: Apache-2.0
# Sourced by guest.sh inside the VM (ok/bad, $B, $R, $T): the CAN interface
# goes away and comes back while radalignd runs (ip link del vcan0; ip link
# add vcan0 type vcan; ip link set vcan0 up). The radar socket, the status
# frame's and both ISO-TP sockets must be reopened and registered with the
# event loop again: the status frame comes back within a bound, saying the
# radar is missing until radar frames flow again, then radar OK (the frames
# reach the routine), and a UDS request is answered on both channels.
PY=${RA_PYTHON:-python3}
D=$B/radalignd
DS=$B/vm-dsess
RS=$T/reopen-state
mkdir -p "$RS"
ip link show vcan0 >/dev/null 2>&1 || { ip link add dev vcan0 type vcan && ip link set vcan0 up; }
[ -f "$DS/radar.log" ] || "$R" simulate --quiet --scenario tests/vm/daemon_session.json --out "$DS"
python3 - "$T/rcfg.json" "$RS" <<'PY'
import json, sys
c = json.load(open("systemd/radalign.json"))
c["daemon"] = {"can_interface": "vcan0", "state_dir": sys.argv[2], "sensor_timeout_ms": 1000}
json.dump(c, open(sys.argv[1], "w"))
PY
# the radar: the session's first 3 s of frames, looped at the recorded pace for SECONDS
cat >"$T/radar_feed.py" <<'PY'
import socket, struct, sys, time
fr = []
for l in open(sys.argv[1]):
    p = l.split()
    if len(p) < 3:
        continue
    cid, data = p[2].split("#")
    fr.append((float(p[0].strip("()")), int(cid, 16) | (0x80000000 if len(cid) > 3 else 0), bytes.fromhex(data)))
    if fr[-1][0] - fr[0][0] > 3:
        break
s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
s.bind(("vcan0",))
t0, n = time.monotonic(), 0
while time.monotonic() - t0 < float(sys.argv[2]):
    base = time.monotonic()
    for t, cid, d in fr:
        while time.monotonic() - base < t - fr[0][0]:
            time.sleep(0.002)
        s.send(struct.pack("=IB3x8s", cid, len(d), d.ljust(8, b"\0")))
        n += 1
print("radar_feed: %d frames" % n)
PY
# the status frames candump -L logged after time AFTER: count, the first's time, RadarOk
# (byte 0 bit 6: the high hex digit is 4-7 or C-F) of each
status_after() { # LOG AFTER
	awk -v after="$2" '$3 ~ /^5A0#/ { t = substr($1, 2, length($1) - 2) + 0; if (t <= after) next
		n++; if (n == 1) first = t; r = r (index("4567CDEFcdef", substr($3, 5, 1)) ? 1 : 0) }
		END { printf "%d %.6f %s\n", n, first, r }' "$1"
}
# wait until a frame after AFTER says RadarOk=1, DEADLINE seconds of wall clock at most
wait_radar_ok() { # LOG AFTER DEADLINE
	local n t r end=$(($(date +%s) + $3))
	while [ "$(date +%s)" -lt $end ]; do
		read -r n t r <<<"$(status_after "$1" "$2")"
		[[ "$r" == *1* ]] && return 0
		sleep 0.25
	done
	return 1
}

# one candump on every CAN interface for the whole test: bound to "any", it
# outlives vcan0's removal
stdbuf -oL candump -L any,5A0:7FF >"$T/st.log" 2>/dev/null &
cp=$!
"$D" --config "$T/rcfg.json" >"$T/r.out" 2>"$T/r.err" &
rp=$!
na=0 ta=0 ra="" nb=0 tb=0 rb="" nc=0 tc=0 rc_=""
for _ in $(seq 300); do grep -q "radar on vcan0" "$T/r.err" && break; sleep 0.2; done
grep -q "radar on vcan0" "$T/r.err" && ok || bad "reopen: radalignd did not start: $(tail -3 "$T/r.err")"

# before: the radar streams, the status frame says radar OK
t0=$(date +%s.%N)
timeout 120 $PY "$T/radar_feed.py" "$DS/radar.log" 100 >"$T/feed1.log" 2>&1 &
fp=$!
wait_radar_ok "$T/st.log" "$t0" 60 && ok || bad "reopen: before: no status frame says radar OK: $(status_after "$T/st.log" "$t0" | cut -c1-80)"
kill $fp 2>/dev/null
wait $fp 2>/dev/null

# the interface goes away and comes back
ip link del vcan0
sleep 2
ip link add dev vcan0 type vcan && ip link set vcan0 up
t_up=$(date +%s.%N)
end=$(($(date +%s) + 10))
while [ "$(date +%s)" -lt $end ]; do
	read -r nb tb rb <<<"$(status_after "$T/st.log" "$t_up")"
	[ "$nb" -gt 0 ] && break
	sleep 0.25
done
sleep 3
read -r nb tb rb <<<"$(status_after "$T/st.log" "$t_up")"
gap=$(awk -v a="$tb" -v b="$t_up" -v n="$nb" 'BEGIN { if (n > 0) printf "%.2f", a - b; else print "none" }')
echo "reopen: the interface came back: the first status frame $gap s later; then $nb frames, RadarOk $rb"
# the daemon retries every 250 ms and sends every 100 ms: 0.35 s natively;
# the bound is for TCG on a loaded machine
[ "$nb" -gt 5 ] && awk -v g="$gap" 'BEGIN { exit !(g + 0 < 2.0) }' && ok ||
	bad "reopen: the status frame did not come back within 2 s: $nb frames, first after $gap s"
[ -n "$rb" ] && [[ "$rb" != *1* ]] && ok || bad "reopen: the radar is gone, yet RadarOk says '$rb'"

# the radar again: its frames reach the routine
t2=$(date +%s.%N)
timeout 120 $PY "$T/radar_feed.py" "$DS/radar.log" 100 >"$T/feed2.log" 2>&1 &
fp=$!
wait_radar_ok "$T/st.log" "$t2" 30 && ok || bad "reopen: radar frames do not reach radalignd again: $(status_after "$T/st.log" "$t2" | cut -c1-80)"
kill $fp 2>/dev/null
wait $fp 2>/dev/null

# UDS on both channels: TesterPresent answered
$PY - <<'PY' && ok || bad "reopen: UDS is not answered after the interface came back"
import socket, sys
got = []
for rx, tx in ((0x7B8, 0x7B0), (0x7B8, 0x7DF)):
    s = socket.socket(socket.AF_CAN, socket.SOCK_DGRAM, socket.CAN_ISOTP)
    s.bind(("vcan0", rx, tx))
    s.settimeout(2)
    s.send(bytes([0x3E, 0x00]))
    try:
        got.append(s.recv(64).hex())
    except OSError as e:
        got.append(str(e))
print("reopen: UDS 3E 00 physical -> %s, functional -> %s" % tuple(got))
sys.exit(got != ["7e00", "7e00"])
PY
kill -TERM $rp
wait $rp
kill -INT $cp 2>/dev/null
wait $cp 2>/dev/null
grep -E "reopen|gone|No such device" "$T/r.err" | head -8
for w in "radar CAN on vcan0: reopened" "status frame on vcan0: reopened" "UDS physical channel on vcan0: reopened" \
	"UDS functional channel on vcan0: reopened"; do
	grep -q "$w" "$T/r.err" && ok || bad "reopen: the log lacks '$w'"
done
