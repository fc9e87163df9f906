#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Command-line tests of `radalign dump --lidar`: the real captures give
# VeloView's revolution counts (read from its .test files by python3, not by
# our code), real-time replay takes the recording's time, a live UDP stream
# sent by python3 over loopback is counted like the file, and bad input gets
# one message and exit status 2.
# usage: test_dump_lidar.sh BUILD_DIR
set -u
# the Python with the test tools (cantools, dpkt: make deps puts them in a
# virtual environment, tests/run.sh passes it as RA_PYTHON), else the system's
PY=${RA_PYTHON:-python3}
B=${1:?build dir}
R=$B/radalign
D=tests/data/velodyne
HDL=$D/monterey-first-100-packets.pcap
VLP=$D/vlp-16-test-90deg-1-50-frames.pcap
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

if $R dump --lidar "$HDL" 2>&1 >/dev/null | grep -q 'not built yet'; then
	echo "SKIP: $R has no dump --lidar linked in yet (src/cli/cli_dump.c still declares ra_dump_lidar weak)"
	echo "0 passed, 0 failed"
	exit 0
fi

# expect_error NAME EXPECTED_STATUS 'MESSAGE FRAGMENT' CMD...
expect_error() {
	local name=$1 want=$2 frag=$3
	shift 3
	"$@" >"$T/out" 2>"$T/err"
	local rc=$?
	[ "$rc" = "$want" ] && ok || bad "$name: exit status $rc, want $want"
	grep -qF -- "$frag" "$T/err" && ok || bad "$name: stderr lacks '$frag': $(cat "$T/err")"
	[ ! -s "$T/out" ] && ok || bad "$name: something was written on stdout"
	[ "$(wc -l <"$T/err")" -le 2 ] && ok || bad "$name: more than one message"
}

# check_json NAME FILE GOLDEN.test MODEL DATA_PACKETS MIN_HZ MAX_HZ
check_json() {
	python3 - "$@" <<'PY'
import json, sys
name, path, golden, model, packets, lo, hi = sys.argv[1:8]
lines = [json.loads(l) for l in open(path)]
revs = [l for l in lines if "revolution" in l]
summ = [l["summary"] for l in lines if "summary" in l]
assert len(summ) == 1 and "summary" in lines[-1], "one summary, last"
s = summ[0]
# VeloView's expectations: "frame_count N", "frame F" then "point_count C"
want, frame, count = {}, None, None
for l in open(golden):
    t = l.split()
    if t and t[0] == "frame_count": count = int(t[1])
    if t and t[0] == "frame": frame = int(t[1])
    if t and t[0] == "point_count": want[frame] = int(t[1])
assert len(revs) == count, (name, len(revs), count)
assert [r["revolution"] for r in revs] == list(range(count))
for f, c in want.items():
    assert revs[f]["points"] == c, (name, f, revs[f]["points"], c)
assert sum(r["points"] for r in revs) == s["points"], "points add up"
assert sum(r["packets"] for r in revs) >= s["data_packets"], "packets add up"
assert s["data_packets"] == int(packets), s["data_packets"]
assert s["model"] == model and all(r["model"] == model for r in revs), s["model"]
assert not revs[0]["complete"] and not revs[-1]["complete"], "first and last are partial"
assert revs[0]["rate_hz"] is None and revs[-1]["rate_hz"] is None
full = revs[1:-1]
assert all(r["complete"] and r["coverage_deg"] == 360 for r in full), "full revolutions cover 360 deg"
assert all(float(lo) < r["rate_hz"] < float(hi) for r in full), [r["rate_hz"] for r in full]
assert float(lo) < s["mean_rate_hz"] < float(hi) and s["complete_revolutions"] == len(full)
assert s["lost_packets"] == 0 and all(r["lost_packets"] == 0 for r in revs)
assert all(v == 0 for v in s["rejected"].values()), s["rejected"]
print(name, "ok:", len(revs), "revolutions,", s["points"], "points, mean", round(s["mean_rate_hz"], 3), "Hz")
PY
}

# the HDL-32E capture, model from the packets
$R dump --lidar "$HDL" --json >"$T/hdl.json" 2>"$T/err"
[ $? = 0 ] && ok || bad "hdl json: exit status ($(cat "$T/err"))"
check_json monterey "$T/hdl.json" $D/veloview-golden/monterey.test hdl32e 2702 11.5 12.0 && ok || bad "monterey JSON"
python3 -c "import json,sys; s=json.loads(open(sys.argv[1]).readlines()[-1])['summary']; \
	assert s['position_packets'] == 299 and s['last_nmea'].startswith('\$GPRMC,'), s" "$T/hdl.json" && ok ||
	bad "monterey position packets"

# the VLP-16 capture says it is an HDL-32E: the model must be forced
$R dump --lidar "$VLP" --model vlp16 --json >"$T/vlp.json" 2>"$T/err"
[ $? = 0 ] && ok || bad "vlp json: exit status ($(cat "$T/err"))"
check_json vlp-16 "$T/vlp.json" $D/veloview-golden/vlp-16.test vlp16 1902 19.5 20.5 && ok || bad "vlp-16 JSON"

# with VeloView's calibration files: the same revolutions
$R dump --lidar "$HDL" --calibration $D/HDL-32.xml --json >"$T/hdlx.json" 2>"$T/err"
[ $? = 0 ] && ok || bad "hdl with calibration: exit status ($(cat "$T/err"))"
cmp -s <(grep -v summary "$T/hdl.json") <(grep -v summary "$T/hdlx.json") && ok ||
	bad "HDL-32.xml changes the revolutions"

# text output: one line per revolution and a summary
$R dump --lidar "$HDL" >"$T/hdl.txt" 2>"$T/err"
[ $? = 0 ] && ok || bad "text: exit status"
[ "$(grep -c '^revolution ' "$T/hdl.txt")" = 19 ] && ok || bad "text: 19 revolution lines"
grep -q '^revolution 8 t [0-9.]*: 49737 points, .* coverage 360 deg, 11\.[0-9]* Hz, 0 lost$' "$T/hdl.txt" && ok ||
	bad "text: revolution 8: $(grep '^revolution 8 ' "$T/hdl.txt")"
grep -q '^summary (hdl32e, strongest, pcap): 2702 data packets, 299 position, 0 other; 872800 points; 19 revolutions (17 complete' \
	"$T/hdl.txt" && ok || bad "text summary: $(grep summary "$T/hdl.txt")"

# real-time replay: the first 400 records (0.2 s of recording) take at least that long
python3 - "$HDL" "$T/short.pcap" "$T/cut.pcap" <<'PY'
import sys
d = open(sys.argv[1], "rb").read()
off, n = 24, 0
while n < 400:
    cap = int.from_bytes(d[off + 8:off + 12], "little")
    off += 16 + cap
    n += 1
open(sys.argv[2], "wb").write(d[:off])
open(sys.argv[3], "wb").write(d[:off - 500])  # the last record cut short
PY
span=$("$PY" -c "
import dpkt, sys
ts = [t for t, _ in dpkt.pcap.Reader(open(sys.argv[1], 'rb'))]
print(ts[-1] - ts[0])" "$T/short.pcap")
t0=$(date +%s%N)
$R dump --lidar "$T/short.pcap" --realtime --json >"$T/rt.json" 2>"$T/err"
rc=$?
t1=$(date +%s%N)
[ $rc = 0 ] && ok || bad "realtime: exit status $rc"
python3 -c "import sys; took=(int(sys.argv[2])-int(sys.argv[1]))/1e9; span=float(sys.argv[3]); \
	assert span - 0.005 <= took < span + 1.0, (took, span)" "$t0" "$t1" "$span" && ok ||
	bad "realtime replay took $(((t1 - t0) / 1000000)) ms for a ${span} s recording"
t0=$(date +%s%N)
$R dump --lidar "$T/short.pcap" --json >"$T/fast.json" 2>"$T/err"
t1=$(date +%s%N)
cmp -s "$T/rt.json" "$T/fast.json" && ok || bad "realtime and fast replays differ"
# (no bound on the fast replay's time here: the machines are shared, and a
# sanitizer build decodes 10x slower; that the fast source never waits is a
# unit test of the pcap replay)
echo "fast replay: $(((t1 - t0) / 1000000)) ms for a ${span} s recording"

# a file cut inside a record: everything before it, the reason, exit status 1
$R dump --lidar "$T/cut.pcap" >"$T/out" 2>"$T/err"
rc=$?
[ $rc = 1 ] && ok || bad "cut file: exit status $rc, want 1"
grep -q "radalign dump: $T/cut.pcap: " "$T/err" && ok || bad "cut file: no message: $(cat "$T/err")"
grep -q ', 1 unreadable records' "$T/out" && ok || bad "cut file: summary: $(tail -1 "$T/out")"

# live: python sends the capture's payloads to udp:PORT on loopback
port=$(python3 -c "import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
$R dump --lidar "udp:$port" --seconds 3 --json >"$T/live.json" 2>"$T/err" &
pid=$!
"$PY" - "$HDL" "$port" <<'PY'
import dpkt, socket, sys, time
time.sleep(0.5)
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for i, (ts, frame) in enumerate(dpkt.pcap.Reader(open(sys.argv[1], "rb"))):
    s.sendto(dpkt.ethernet.Ethernet(frame).data.data.data, ("127.0.0.1", int(sys.argv[2])))
    if i % 50 == 49:
        time.sleep(0.002)
PY
wait $pid
rc=$?
[ $rc = 0 ] && ok || bad "live: exit status $rc ($(cat "$T/err"))"
python3 - "$T/live.json" "$T/hdl.json" <<'PY' && ok || bad "live UDP differs from the file"
import json, sys
live = [json.loads(l) for l in open(sys.argv[1])]
file = [json.loads(l) for l in open(sys.argv[2])]
s, f = live[-1]["summary"], file[-1]["summary"]
assert s["driver"] == "udp" and s["data_packets"] == f["data_packets"] == 2702, s
assert s["position_packets"] == 299 and s["lost_packets"] == 0, s
key = lambda r: (r["revolution"], r["points"], r["packets"], r["azimuth_first_deg"], r["azimuth_last_deg"], r["rate_hz"])
assert [key(r) for r in live[:-1]] == [key(r) for r in file[:-1]], "revolutions"
PY

# --seconds N on a live source counts elapsed time: --seconds 1 with nothing
# arriving lasts a second (it ended at the next whole second's turn before,
# after 0 to 1 s)
port=$(python3 -c "import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
t0=$(date +%s.%N)
$R dump --lidar "udp:$port" --seconds 1 --json >/dev/null 2>"$T/err"
t1=$(date +%s.%N)
python3 -c "import sys; d = float(sys.argv[2]) - float(sys.argv[1]); sys.exit(0 if 0.99 <= d < 2.5 else 1)" "$t0" "$t1" && ok ||
	bad "live --seconds 1 lasted $(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$t0" "$t1") s"

# bad input: one message, exit status 2, nothing on stdout
expect_error "missing file" 2 "nope.pcap: No such file or directory" $R dump --lidar "$T/nope.pcap"
printf 'not a capture\n' >"$T/junk.pcap"
expect_error "not a pcap" 2 "$T/junk.pcap: " $R dump --lidar "$T/junk.pcap"
expect_error "bad port" 2 "expected udp:PORT with PORT 1..65535" $R dump --lidar udp:http
expect_error "port 0" 2 "expected udp:PORT with PORT 1..65535" $R dump --lidar udp:0
expect_error "bad model" 2 "--model: expected hdl32e or vlp16" $R dump --lidar "$HDL" --model hdl64
expect_error "missing calibration" 2 "nope.xml: cannot open: No such file or directory" \
	$R dump --lidar "$HDL" --calibration "$T/nope.xml"
printf '<boost_serialization><DB><points_><item><px><id_>0</id_><vertCorrection_>abc</vertCorrection_></px></item></points_></DB></boost_serialization>\n' >"$T/bad.xml"
expect_error "bad calibration" 2 "$T/bad.xml:1: <vertCorrection_>: not a number: 'abc'" \
	$R dump --lidar "$HDL" --calibration "$T/bad.xml"
head -c 20000 $D/VLP-16.xml >"$T/cut.xml"
expect_error "cut calibration" 2 "$T/cut.xml: no <points_> element" $R dump --lidar "$HDL" --calibration "$T/cut.xml"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
