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
# status frames of a candump -L log: count, first time, RadarOk (byte 0 bit 6) of each
status_of() { # LOG
	python3 - "$1" <<'PY'
import sys
fr = []
for l in open(sys.argv[1]):
    p = l.split()
    if len(p) >= 3 and p[2].upper().startswith("5A0#"):
        fr.append((float(p[0].strip("()")), (int(p[2][4:6], 16) >> 6) & 1))
print(len(fr), fr[0][0] if fr else 0, "".join(str(r) for _, r in fr))
PY
}

"$D" --config "$T/rcfg.json" >"$T/r.out" 2>"$T/r.err" &
rp=$!
for _ in $(seq 300); do grep -q "radar on vcan0" "$T/r.err" && break; sleep 0.2; done
grep -q "radar on vcan0" "$T/r.err" && ok || bad "reopen: radalignd did not start: $(tail -3 "$T/r.err")"

# before: the radar streams, the status frame says radar OK
timeout 10 $PY "$T/radar_feed.py" "$DS/radar.log" 5 >"$T/feed1.log" 2>&1 &
fp=$!
sleep 2
timeout 2 candump -L vcan0,5A0:7FF >"$T/st-a.log" 2>/dev/null
wait $fp
read -r na _ ra < <(status_of "$T/st-a.log")
[ "${na:-0}" -gt 5 ] && [[ "$ra" == *1* ]] && ok || bad "reopen: before: $na status frames, RadarOk $ra"

# the interface goes away and comes back
ip link del vcan0
sleep 2
ip link add dev vcan0 type vcan && ip link set vcan0 up
t_up=$(date +%s.%N)
timeout 4 candump -L vcan0,5A0:7FF >"$T/st-b.log" 2>/dev/null
read -r nb tb rb < <(status_of "$T/st-b.log")
gap=$(python3 -c "print('%.2f' % ($tb - $t_up) if $nb else 'none')")
echo "reopen: after the interface came back: $nb status frames in 4 s, the first after $gap s, RadarOk $rb"
[ "${nb:-0}" -gt 10 ] && python3 -c "import sys; sys.exit(not ($tb - $t_up < 1.5))" && ok ||
	bad "reopen: the status frame did not come back within 1.5 s: $nb frames, first after $gap s"
[ -n "$rb" ] && [[ "$rb" != *1* ]] && ok || bad "reopen: the radar is gone, yet RadarOk says $rb"

# the radar again: its frames reach the routine
timeout 10 $PY "$T/radar_feed.py" "$DS/radar.log" 5 >"$T/feed2.log" 2>&1 &
fp=$!
sleep 2.5
timeout 2 candump -L vcan0,5A0:7FF >"$T/st-c.log" 2>/dev/null
wait $fp
read -r nc _ rc_ < <(status_of "$T/st-c.log")
[ "${nc:-0}" -gt 5 ] && [[ "$rc_" == *1* ]] && ok || bad "reopen: radar frames do not reach radalignd again: $nc frames, RadarOk $rc_"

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
grep -E "reopen|gone|No such device" "$T/r.err" | head -8
for w in "radar CAN on vcan0: reopened" "status frame on vcan0: reopened" "UDS physical channel on vcan0: reopened" \
	"UDS functional channel on vcan0: reopened"; do
	grep -q "$w" "$T/r.err" && ok || bad "reopen: the log lacks '$w'"
done
