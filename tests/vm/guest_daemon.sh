# SPDX-License-Identifier: Apache-2.0
# Sourced by guest.sh inside the VM: radalignd on real vcan0 (radar in,
# status frames out, UDS over the kernel's ISO-TP), loopback UDP (LiDAR)
# and a gpio-sim line, with python udsoncan as the tester, candump +
# cantools reading the status frames, and kill -9 in the middle of writes.
PY=${RA_PYTHON:-python3}
vt() { echo "vm: daemon: $* at $((SECONDS - part_t0)) s"; }
cpu() { awk '{n = 0; for (i = 2; i <= 8; i++) n += $i; print n - $5}' /proc/stat | head -n 1; }
D=$B/radalignd
SD=$T/daemon-state
mkdir -p "$SD"
ip link set lo up

# gpio-sim: a chip with the status line, when the module is there
GV=""
GS=/sys/kernel/config/gpio-sim
if [ -d "$GS" ]; then
	mkdir -p $GS/radalignd/bank0/line3
	echo 8 >$GS/radalignd/bank0/num_lines
	echo RADALIGND_STATUS >$GS/radalignd/bank0/line3/name
	echo 1 >$GS/radalignd/live
	dev=$(cat $GS/radalignd/dev_name) chip=$(cat $GS/radalignd/bank0/chip_name)
	GV=/sys/devices/platform/$dev/$chip/sim_gpio3/value
	[ -f "$GV" ] && ok || { bad "gpio-sim: no $GV"; GV=""; }
else
	bad "gpio-sim is not loaded: the status GPIO is not tested"
fi

# SecurityAccess's key, only the daemon's user may read it (#16)
head -c 32 /dev/urandom >"$T/uds.key"
chmod 600 "$T/uds.key"
python3 - "$T/dcfg.json" "$SD" "$GV" "$T/uds.key" <<'PY'
import json, sys
c = json.load(open("systemd/radalign.json"))
c["vehicle"] = {"vin": "WVWZZZ1KZAW000001", "radar_part": "4G0907561", "radar_serial": "SN-0042"}
# the session plays at 1/4 speed (the target finder under TCG takes ~0.3 s a
# revolution): the daemon sees a world 4x slower, so its windows in time are 4x
# The sensor timeout outlasts the checks after the routine (DTCs, the clear,
# the report's fetch: 17 s at load 10), which may begin as the session ends
# (the daemon, behind under load, completes the routine on the data's clock):
# at 10 s the radar and LiDAR were reported missing before the clear and the
# last status frame at load 9-10
c["daemon"] = {"can_interface": "vcan0", "state_dir": sys.argv[2], "drive_s": 20, "collect_idle_s": 12,
               "bootstrap": 1000, "sensor_timeout_ms": 30000}
c["daemon"]["uds"] = {"security_key_file": sys.argv[4]}
c["registration"].update({"window_s": 0.24, "lost_s": 2.0})
if sys.argv[3]:   # the line by name on the chip gpio-sim made (.../CHIP/sim_gpio3/value)
    c["daemon"]["gpio"] = {"name": "RADALIGND_STATUS", "chip": sys.argv[3].split("/")[-3], "blink_ms": 400}
json.dump(c, open(sys.argv[1], "w"))
# the kill -9 loop below clears DTCs without unlocking: only the routine guarded
c["daemon"]["uds"]["security"] = {"routine_control": True, "clear_dtc": False}
json.dump(c, open(sys.argv[1].replace(".json", "-kill.json"), "w"))
# the self-test with nothing streaming waits the sensor timeout: the default 1 s
c["daemon"]["sensor_timeout_ms"] = 1000
json.dump(c, open(sys.argv[1].replace(".json", "-st.json"), "w"))
PY
vt "config"
echo "daemon: config written (gpio ${GV:-none})"
# the session (tests/vm/routine_session.json), simulated on the host by run.sh:
# generating it under TCG takes a minute
DS=$B/vm-rsess
[ -f "$DS/lidar.pcap" ] || { bad "no $DS: run.sh simulates it"; "$R" simulate --quiet --scenario tests/vm/routine_session.json --out "$DS"; }

echo "daemon: session: $(ls "$DS" 2>&1 | tr '\n' ' ')"
wait_ready() { for _ in $(seq 300); do grep -q "radalignd [0-9.]*: radar on vcan0" "$1" 2>/dev/null && return 0; sleep 0.2; done; return 1; }

candump -L vcan0,5A0:7FF >"$T/status.log" 2>/dev/null &
cdp=$!
# the live routine is recorded (--record): run.sh checks the recording on the
# host with radalign check, which must give the live answer (#13)
mkdir -p "$T/rec"
"$D" --config "$T/dcfg.json" --record "$T/rec" >"$T/d1.out" 2>"$T/d1.err" &
dp=$!
t=$SECONDS
wait_ready "$T/d1.err" && ok || bad "radalignd did not start: $(tail -3 "$T/d1.err")"
echo "vm: daemon: start-up $((SECONDS - t)) s"
if [ -n "$GV" ]; then
	gpioinfo 2>/dev/null | grep -q '"RADALIGND_STATUS" *"radalignd" *output' && ok || bad "gpioinfo: $(gpioinfo 2>&1 | grep RADAR)"
fi

# ISO 15765-2: a First Frame on the functional id gets no Flow Control
timeout 5 candump -T 400 -L vcan0,7B8:7FF >"$T/ff.log" 2>/dev/null &
ffp=$!
sleep 0.2
cansend vcan0 7DF#100B22F186A100A1
wait $ffp
[ ! -s "$T/ff.log" ] && ok || bad "radalignd answered a functional First Frame: $(head -2 "$T/ff.log")"
echo "daemon: functional First Frame: $(wc -l <"$T/ff.log") frames on 0x7B8 within 400 ms"

# the LiDAR's port is the daemon's alone: a second binder fails even asking to
# share it (before: SO_REUSEADDR let another user take every datagram); three
# datagrams of no Velodyne size are refused and counted (the stop line below)
python3 - <<'PY' && ok || bad "a second socket could bind the daemon's LiDAR port 2368"
import errno, socket
for opt in (None, socket.SO_REUSEADDR, socket.SO_REUSEPORT):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    if opt:
        s.setsockopt(socket.SOL_SOCKET, opt, 1)
    try:
        s.bind(("0.0.0.0", 2368))
        raise SystemExit("bound beside the daemon (option %s)" % opt)
    except OSError as e:
        assert e.errno == errno.EADDRINUSE, e
    s.close()
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for _ in range(3):
    s.sendto(b"x" * 100, ("127.0.0.1", 2368))
PY
grep -q "daemon.lidar_source is not set: LiDAR datagrams from any source are accepted on UDP port 2368" "$T/d1.err" && ok ||
	bad "no warning for an unset daemon.lidar_source: $(head -3 "$T/d1.err")"
echo "daemon: radalignd ready; the tester starts"
# the tester drives the workshop routine while the session plays live
t=$SECONDS c0=$(cpu)
timeout 400 $PY tests/vm/uds_daemon.py --iface vcan0 --state-dir "$SD" ${GV:+--gpio-value "$GV"} \
	--key "$T/uds.key" --vin WVWZZZ1KZAW000001 --part 4G0907561 --serial SN-0042 \
	--sim "$R" simulate --live --from "$DS" --can vcan0 --udp 127.0.0.1:2368 --speed 0.25 --quiet \
	>"$T/tester.log" 2>&1
cat "$T/tester.log"
echo "vm: daemon: uds_daemon.py $((SECONDS - t)) s, guest busy $(( ($(cpu) - c0) / (SECONDS - t) )) % (of 200), radalignd cpu $(awk '{print ($14 + $15) / 100}' /proc/$dp/stat) s"
line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$T/tester.log" | tail -n 1)
p=${line%% passed*} f=${line#*, }
f=${f%% failed}
[ -n "$line" ] || { p=0 f=1; echo "uds_daemon.py: no result line"; }
pass=$((pass + p)) fail=$((fail + f))
[ "$f" = 0 ] || { echo "radalignd said:"; cat "$T/d1.err"; }

sleep 1
kill -TERM $dp
wait $dp
rc=$?
[ "$rc" = 0 ] && ok || bad "radalignd SIGTERM: exit status $rc: $(tail -3 "$T/d1.err")"
wrong=$(grep -oE "stopping: .*LiDAR datagrams refused: [0-9]+ of the wrong size" "$T/d1.err" | grep -oE "[0-9]+ of the wrong" | grep -oE "^[0-9]+")
[ "${wrong:-0}" -ge 3 ] && grep -q "LiDAR: a datagram of the wrong size refused" "$T/d1.err" && ok ||
	bad "the wrong-size datagrams not counted: $(grep -E "stopping|wrong size" "$T/d1.err")"
echo "daemon: LiDAR datagrams of the wrong size refused: ${wrong:-none}"
kill -INT $cdp 2>/dev/null
wait $cdp 2>/dev/null
vt "stopped"
grep stopping "$T/d1.err"
grep -E "routine|FAIL|PASS|calibrated" "$T/d1.err" | head -5

# the live routine's recording: one routine, its three files, its result the
# stored one; handed to the host (run.sh runs radalign check on it there,
# natively: under TCG the target search alone would take minutes)
grep -E "recorded the routine|record|stamped" "$T/d1.err"
recs=("$T"/rec/routine-*)
if [ "${#recs[@]}" = 1 ] && [ -f "${recs[0]}/radar.log" ] && [ -f "${recs[0]}/lidar.pcap" ] &&
	cmp -s "${recs[0]}/result.json" "$SD/result.json"; then
	ok
	rm -rf "$B/vm-rec" && mkdir -p "$B/vm-rec" &&
		cp "${recs[0]}"/radar.log "${recs[0]}"/lidar.pcap "${recs[0]}"/result.json "$B/vm-rec/" &&
		cp "$T/dcfg.json" "$B/vm-rec/config.json" && cp "$SD/result.json" "$B/vm-rec/live-result.json" &&
		grep -E "recorded the routine|stamped" "$T/d1.err" >"$B/vm-rec/daemon.log"
	[ -f "$B/vm-rec/live-result.json" ] && ok || bad "the recording could not be handed to the host"
	rm -rf "$T/rec"
else
	bad "the live routine's recording: $(ls -R "$T/rec" 2>&1 | tr '\n' ' ')"
fi

vt "recording handed over"
# the status frames, decoded with cantools from the shipped DBC on the host
# (tests/vm/status_frames.py, run by run.sh: importing cantools here took
# 15-90 s under TCG), against the stored result
rm -rf "$B/vm-status" && mkdir -p "$B/vm-status" && cp "$T/status.log" "$B/vm-status/status.log" &&
	cp "$SD/result.json" "$B/vm-status/result.json" && echo "$RA_VM_GAP_BOUND_S" >"$B/vm-status/gap_bound" && ok ||
	bad "the status frames could not be handed to the host"

# kill -9 while the daemon writes (each ClearDiagnosticInformation fsyncs
# dtc.json): after every kill the stored files parse and the result is the
# same. One Python runs the five restarts (a Python start costs seconds under
# TCG; before, one flooder started per restart was often killed with the
# daemon before it had sent anything): its client floods each new daemon
# with clears, and each kill comes at a random point after the first clear
# was answered.
cp "$SD/result.json" "$T/result.keep"
t=$SECONDS
$PY - "$D" "$T/dcfg-kill.json" "$SD" "$T/result.keep" "$T/dk" >"$T/kills.log" 2>&1 <<'PY'
import json, random, re, signal, socket, subprocess, sys, threading, time
daemon, cfg, sd, keep, log = sys.argv[1:6]
passed = failed = 0
answered, stop = [0], []


def check(cond, what):
    global passed, failed
    passed, failed = passed + bool(cond), failed + (not cond)
    if not cond:
        print("FAIL:", what)


def flood():
    """10 03 to each new daemon, then 14 FF FF FF as fast as it answers."""
    s = socket.socket(socket.AF_CAN, socket.SOCK_DGRAM, socket.CAN_ISOTP)
    s.bind(("vcan0", 0x7B8, 0x7B0))
    s.settimeout(0.5)
    session = False
    while not stop:
        try:
            if not session:
                s.send(bytes([0x10, 0x03]))
                session = s.recv(64)[:1] == b"\x50"
                continue
            s.send(bytes([0x14, 0xFF, 0xFF, 0xFF]))
            r = s.recv(64)
            while r[:1] == b"\x7f" and r[2:3] == b"\x78":
                r = s.recv(64)
            if r[:1] == b"\x54":
                answered[0] += 1
            else:
                session = False
        except OSError:   # the daemon killed, the next one not up yet
            session = False
            time.sleep(0.02)


threading.Thread(target=flood, daemon=True).start()
want = open(keep, "rb").read()
for i in range(1, 6):
    t0 = time.monotonic()
    with open("%s%d.err" % (log, i), "w") as e:
        p = subprocess.Popen([daemon, "--config", cfg], stdout=subprocess.DEVNULL, stderr=e)
    ready = False
    while not ready and time.monotonic() - t0 < 60 and p.poll() is None:
        time.sleep(0.05)
        ready = re.search(r"radalignd [0-9.]+: radar on vcan0", open("%s%d.err" % (log, i)).read()) is not None
    check(ready, "restart %d: %s" % (i, open("%s%d.err" % (log, i)).read()[-200:]))
    t1, n0 = time.monotonic(), answered[0]
    while answered[0] == n0 and time.monotonic() - t1 < 20 and p.poll() is None:
        time.sleep(0.01)
    check(answered[0] > n0, "restart %d: no clear answered" % i)
    time.sleep(random.uniform(0, 0.5))
    n1 = answered[0]
    p.send_signal(signal.SIGKILL)
    p.wait()
    try:
        ok = json.load(open(sd + "/dtc.json"))["schema_version"] == 1 and open(sd + "/result.json", "rb").read() == want
    except (OSError, ValueError, KeyError) as ex:
        ok = False
    check(ok, "after kill -9 number %d the stored files are broken" % i)
    print("vm: daemon: kill %d: ready %.1f s after the start, killed %.1f s later, after %d clears answered" %
          (i, t1 - t0, time.monotonic() - t1, n1 - n0))
stop.append(1)
print("%d passed, %d failed" % (passed, failed))
PY
cat "$T/kills.log"
line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$T/kills.log" | tail -n 1)
p=${line%% passed*} f=${line#*, }
f=${f%% failed}
[ -n "$line" ] || { p=0 f=1; echo "the kill -9 loop: no result line"; }
pass=$((pass + p)) fail=$((fail + f))
ls -a "$SD"
echo "vm: daemon: 5 kills $((SECONDS - t)) s"
t=$SECONDS
# the restart after the kills reads the result back
"$D" --config "$T/dcfg-st.json" --self-test >"$T/st.out" 2>"$T/st.err"
rc=$?
[ "$rc" = 2 ] && ok || bad "self-test with no sensor streaming (unusable input): exit status $rc, want 2: $(tail -2 "$T/st.err")"
echo "vm: daemon: self-test $((SECONDS - t)) s"
grep -q "self-test: radar data missing" "$T/st.err" && ok || bad "self-test says: $(tail -2 "$T/st.err")"
if [ -d "$GS/radalignd" ]; then
	echo 0 >$GS/radalignd/live
	rmdir $GS/radalignd/bank0/line3 $GS/radalignd/bank0 $GS/radalignd
fi
