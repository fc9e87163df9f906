#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The right cause and the right exit status (#14): a simulated session with
# one thing wrong at a time (the radar layout, the sensor id, no radar
# frames, CAN FD or 29-bit frames only, no Velodyne data on the port, an
# unsupported link type, a link type that reads no UDP, a truncated pcap,
# garbage log lines) is diagnosed with numbers, not blamed on the target,
# by radalign check, radalign register and radalignd's replay, with the
# statuses 0 PASS, 1 FAIL, 2 unusable input, 3 INCONCLUSIVE, 4 no result.
# usage: test_inputs.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"
CFG=systemd/radalign.json

# a short session (2 poses: too few for a result, enough to be read)
python3 - "$T/small.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 2, "positions_per_height": 1})
s["drive"]["duration_s"] = 2
json.dump(s, open(sys.argv[1], "w"))
PY
"$SIM" simulate --quiet --scenario "$T/small.json" --out "$T/s" || bad "simulate"
S=$T/s
fmt() { python3 -c "print(f'{int(\"$1\"):,}')"; } # 7068 -> 7,068
frames=$(fmt "$(grep -c '#' "$S/radar.log")")

check() { # NAME WANT_RC CAN PCAP [CONFIG]: the message in $T/NAME.err
	local name=$1 want=$2
	"$R" check --quiet --config "${5:-$CFG}" --can "$3" --lidar "$4" --out "$T/$name-out" --bootstrap 0 \
		>"$T/$name.out" 2>"$T/$name.err"
	local rc=$?
	[ "$rc" = "$want" ] && ok || bad "$name: exit status $rc, want $want: $(cat "$T/$name.err")"
	if [ "$want" = 2 ] && grep -q "is the target in view" "$T/$name.err"; then
		bad "$name: blames the target: $(cat "$T/$name.err")"
	fi
}
has() { # NAME TEXT: the message says it
	grep -qF -- "$2" "$T/$1.err" && ok || bad "$1: no '$2' in: $(cat "$T/$1.err")"
}
cfg_with() { # FILE PYTHON-STATEMENT-ON-c
	python3 -c "import json, sys; c = json.load(open('$CFG')); $2; json.dump(c, open(sys.argv[1], 'w'))" "$1"
}

# the session as it is: too few poses, the inputs fine: no result (4), the target named
check few 4 "$S/radar.log" "$S/lidar.pcap"
has few "only 1 target poses were registered"

# a wrong layout: the ids seen, and whose they are
cfg_with "$T/ars.json" 'c["radar"]["layout"] = "ars408-clusters"'
check layout 2 "$S/radar.log" "$S/lidar.pcap" "$T/ars.json"
has layout "0 of $frames frames carry the ars408-clusters layout's ids 0x600/0x701"
has layout "ids seen most: 0x70C x"
has layout "they are the srr208 layout's (sensor 0): is radar.layout right?"

# a wrong sensor id: the configuration's, and the one the ids fit
cfg_with "$T/s2.json" 'c["radar"]["sensor_id"] = 2'
check sensor 2 "$S/radar.log" "$S/lidar.pcap" "$T/s2.json"
has sensor "frames carry the srr208 layout's ids 0x72B/0x72C (sensor 2)"
has sensor "for sensor 0: is radar.sensor_id (2) right?"
# ... and the log of sensor 1 with the config's sensor 0
sed 's/ 70B#/ 71B#/; s/ 70C#/ 71C#/' "$S/radar.log" >"$T/sensor1.log"
check sensor1 2 "$T/sensor1.log" "$S/lidar.pcap"
has sensor1 "for sensor 1: is radar.sensor_id (0) right?"

# no radar frames at all
: >"$T/empty.log"
check empty 2 "$T/empty.log" "$S/lidar.pcap"
has empty "empty.log: no CAN frames"

# CAN FD only, 29-bit only
sed 's/#/##1/' "$S/radar.log" >"$T/fd.log"
check fd 2 "$T/fd.log" "$S/lidar.pcap"
has fd "all $frames frames are CAN FD; the srr208 layout is classic CAN"
sed 's/ 70\(.\)#/ 1800070\1#/' "$S/radar.log" >"$T/eff.log"
check eff 2 "$T/eff.log" "$S/lidar.pcap"
has eff "all $frames frames have 29-bit identifiers; the srr208 layout's are 11-bit"
has eff "0x1800070C x"

# every line garbage: counted, the first named
sed 's/^(/garbage (/' "$S/radar.log" >"$T/garbage.log"
check garbage 2 "$T/garbage.log" "$S/lidar.pcap"
has garbage "no CAN frames: none of its $frames non-empty lines is a candump -l frame (line 1: no_timestamp"

# the captures: the port, the link types, a cut
python3 - "$S/lidar.pcap" "$T" <<'PY'
import struct, sys
d = bytearray(open(sys.argv[1], "rb").read())
assert d[:4] in (b"\xd4\xc3\xb2\xa1", b"\x4d\x3c\xb2\xa1"), d[:4]  # little-endian classic pcap
for lt in (113, 105):
    e = bytearray(d)
    struct.pack_into("<I", e, 20, lt)
    open("%s/lt%d.pcap" % (sys.argv[2], lt), "wb").write(e)
e, off, n = bytearray(d), 24, 0
while off + 16 <= len(e):
    incl = struct.unpack_from("<I", e, off + 8)[0]
    rec = off + 16
    if e[rec + 12:rec + 14] == b"\x08\x00" and struct.unpack_from(">H", e, rec + 36)[0] == 2368:
        struct.pack_into(">H", e, rec + 36, 2369)
        n += 1
    off = rec + incl
open(sys.argv[2] + "/port.pcap", "wb").write(e)
open(sys.argv[2] + "/records", "w").write("%d\n" % n)
PY
records=$(fmt "$(cat "$T/records")")
check port 2 "$S/radar.log" "$T/port.pcap"
has port "port.pcap: no UDP datagrams to port 2368 in $records records (ports seen: 2369 x$records): is the LiDAR's data port right?"
check lt105 2 "$S/radar.log" "$T/lt105.pcap"
has lt105 "link type 105 is not supported (Ethernet, raw IP, Linux cooked and BSD loopback are)"
check lt113 2 "$S/radar.log" "$T/lt113.pcap"
has lt113 "none of its $records records is an IPv4 UDP datagram as link type 113 (Linux cooked) reads them"
has lt113 "is the file's link type right?"
# both wrong: both said
check both 2 "$T/fd.log" "$T/port.pcap"
has both "frames are CAN FD"
has both "no UDP datagrams to port 2368"

# radalign register: the same diagnosis, 2; too few correspondences, 4
"$R" register --quiet --config "$T/ars.json" --can "$S/radar.log" --lidar "$S/lidar.pcap" --out "$T/reg" 2>"$T/reg.err"
rc=$?
[ $rc = 2 ] && grep -q "is radar.layout right?" "$T/reg.err" && ok || bad "register, wrong layout: $rc $(cat "$T/reg.err")"
python3 -c 'import json, sys; j = json.load(open(sys.argv[1])); r = j["inputs"]["radar"]
assert r["frames_read"] > 0 and r["frames_used"] == 0 and r["ids_not_decoded"][0]["id"] == "0x70C", r' "$T/reg/registration.json" &&
	ok || bad "registration.json inputs"

# radalignd's replay: the same diagnosis, the same status
mkdir -p "$T/st"
"$D" --config "$T/ars.json" --state-dir "$T/st" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
	--start workshop --exit-when-done >/dev/null 2>"$T/d.err"
rc=$?
[ $rc = 2 ] && grep -q "they are the srr208 layout's (sensor 0): is radar.layout right?" "$T/d.err" && ok ||
	bad "radalignd replay, wrong layout: $rc $(tail -5 "$T/d.err")"
"$D" --config "$CFG" --state-dir "$T/st" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
	--start workshop --exit-when-done >/dev/null 2>"$T/d2.err"
rc=$?
[ $rc = 4 ] && ok || bad "radalignd replay, too few poses: exit status $rc, want 4: $(tail -3 "$T/d2.err")"

# a session long enough for a verdict: garbage lines counted in inputs
# (within the limit: the verdict stands), then beyond it, then a cut
# capture: INCONCLUSIVE (3) with the reason
python3 - "$T/full.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["session"].update({"heights": 9, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4})
s["drive"]["duration_s"] = 20
json.dump(s, open(sys.argv[1], "w"))
PY
"$SIM" simulate --quiet --scenario "$T/full.json" --out "$T/f" || bad "simulate the full session"
F=$T/f
awk 'NR % 500 == 7 {print "this is not a candump line"} {print}' "$F/radar.log" >"$T/few-garbage.log"
awk 'NR % 50 == 7 {print "(garbage) can0 XYZ#"} {print}' "$F/radar.log" >"$T/much-garbage.log"
check fewgarb 1 "$T/few-garbage.log" "$F/lidar.pcap"
grep -q "^FAIL: radar pitch" "$T/fewgarb.out" && ok || bad "few garbage lines: $(cat "$T/fewgarb.out")"
python3 - "$T/fewgarb-out/report.json" <<'PY' && ok || bad "few garbage lines: report.json inputs"
import json, sys
j = json.load(open(sys.argv[1]))
r = j["inputs"]["radar"]
assert r["lines_skipped"] == 13 and r["lines_skipped_by_reason"] == {"no_timestamp": 13}, r
assert [f["line"] for f in r["lines_skipped_first"]] == [7, 508, 1009, 1510], r["lines_skipped_first"]
w = j["inputs"]["warnings"]
assert len(w) == 1 and not w[0]["beyond_limit"] and "13 of 6,249 lines skipped (0.2%; limit 1%)" in w[0]["text"], w
l = j["inputs"]["lidar_data"]
assert l["model"]["configured"] == "auto" and l["model"]["decided"] == "hdl32e" and "product byte" in l["model"]["evidence"], l
assert 9.5 < l["revolution_rate_hz"] < 10.5 and l["lost"] == 0 and not l["truncated_file"], l
PY
grep -q "id='input-warnings'" "$T/fewgarb-out/report.html" && ok || bad "few garbage lines: no warnings in report.html"
check muchgarb 3 "$T/much-garbage.log" "$F/lidar.pcap"
grep -q "^INCONCLUSIVE: radar pitch" "$T/muchgarb.out" && grep -q "lines skipped (2.0%; limit 1%)" "$T/muchgarb.out" &&
	ok || bad "many garbage lines: $(cat "$T/muchgarb.out")"
python3 -c "d = open('$F/lidar.pcap', 'rb').read(); open('$T/cut.pcap', 'wb').write(d[:len(d) - 500])"
check cut 3 "$F/radar.log" "$T/cut.pcap"
grep -q "Inconclusive because of the input: .*cut.pcap: the capture is cut short after .* records (truncated dump file" \
	"$T/cut.out" && ok || bad "cut capture: $(cat "$T/cut.out")"
python3 - "$T/cut-out/report.json" <<'PY' && ok || bad "cut capture: report.json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["verdict"]["status"] == "INCONCLUSIVE", j["verdict"]
l = j["inputs"]["lidar_data"]
assert l["truncated_file"] and "truncated dump file" in l["truncated_reason"], l
assert any(w["beyond_limit"] and "cut short" in w["text"] for w in j["inputs"]["warnings"]), j["inputs"]["warnings"]
PY
grep -q "class='beyond-limit'" "$T/cut-out/report.html" && ok || bad "cut capture: report.html shows no warning"

# a capture from another tool: pcapng (Wireshark's and dumpcap's default
# format) with nanosecond timestamps, the same records: the same answer as
# the classic pcap, in radalign check and in radalignd's replay
python3 - "$F/lidar.pcap" "$T/f.pcapng" <<'PY'
import struct, sys
src = open(sys.argv[1], "rb").read()
nano = src[:4] == b"\x4d\x3c\xb2\xa1"
assert nano or src[:4] == b"\xd4\xc3\xb2\xa1", src[:4]


def block(kind, body):
    body += b"\0" * (-len(body) % 4)
    return struct.pack("<II", kind, 12 + len(body)) + body + struct.pack("<I", 12 + len(body))


def opt(code, val):
    return struct.pack("<HH", code, len(val)) + val + b"\0" * (-len(val) % 4)


# section header (byte-order magic, version 1.0, length unknown), one
# interface with if_tsresol 9 (ns), then one enhanced packet block per record
out = bytearray(block(0x0A0D0D0A, struct.pack("<IHHq", 0x1A2B3C4D, 1, 0, -1) + opt(4, b"test_inputs") + opt(0, b"")))
out += block(1, struct.pack("<HHI", struct.unpack("<I", src[20:24])[0], 0, 65535) + opt(9, b"\x09") + opt(0, b""))
o = 24
while o + 16 <= len(src):
    sec, frac, cap, wire = struct.unpack("<IIII", src[o:o + 16])
    ns = sec * 10**9 + (frac if nano else frac * 1000)
    out += block(6, struct.pack("<IIIII", 0, ns >> 32, ns & 0xFFFFFFFF, cap, wire) + src[o + 16:o + 16 + cap])
    o += 16 + cap
open(sys.argv[2], "wb").write(out)
PY
# (the classic pcap's answer is the few-garbage run's above, not one more
# check of the whole session: radalign check on pcapng reads the same CAN log;
# radalignd's replay the clean one, whose frames are the same, the 13 lines
# skipped within the limit)
check fpng 1 "$T/few-garbage.log" "$T/f.pcapng"
python3 - "$T/fewgarb-out/report.json" "$T/fpng-out/report.json" <<'PY' && ok || bad "pcapng: not the classic pcap's answer"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
for k in ("verdict", "calibration", "seen", "correspondences"):
    assert a[k] == b[k], (k, a[k], b[k])
la, lb = a["inputs"]["lidar_data"], b["inputs"]["lidar_data"]
assert la["data_packets"] == lb["data_packets"] > 0 and la["link_type"] == lb["link_type"], (la, lb)
assert lb["records_malformed"] == 0 and not lb["truncated_file"], lb
PY
mkdir -p "$T/stng"
"$D" --config "$CFG" --state-dir "$T/stng" --replay-can "$F/radar.log" --replay-lidar "$T/f.pcapng" \
	--start workshop --exit-when-done >/dev/null 2>"$T/dng.err"
[ -f "$T/stng/result.json" ] && python3 - "$T/stng/result.json" "$T/fewgarb-out/report.json" <<'PY' && ok || bad "pcapng: radalignd's replay differs: $(tail -n 3 "$T/dng.err")"
import json, sys
r, c = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
v = c["verdict"]
assert r["n_poses"] == c["correspondences"], (r["n_poses"], c["correspondences"])
assert ["PASS", "FAIL", "INCONCLUSIVE"][r["verdict"]] == v["status"], (r["verdict"], v["status"])
# the daemon's bootstrap is 200, check's here 0: the angles are the calibration's, not the sigmas
assert abs(r["pitch_deg"] - v["pitch_deg"]) < 1e-9 and abs(r["roll_deg"] - v["roll_deg"]) < 1e-9, (r, v)
PY
rm -f "$T/f.pcapng"

# two LiDARs in one capture (#14): each datagram again from a second source 50 us
# later. Without daemon.lidar_source: refused with both sources and their counts
# (before: merged into one stream at twice the rate); with it: the answer of the
# capture with the one LiDAR, and the other source counted as left out
# (on the short session's first 2 s, its CAN log and capture cut alike: too
# few poses, so check registers it again from 8 starts, each a pass over the
# capture; over the whole one each of these checks cost as much as a check of
# the full session)
C=$T/c2
mkdir -p "$C"
awk 'NR == 1 {t0 = substr($1, 2) + 0} substr($1, 2) + 0 < t0 + 2' "$S/radar.log" >"$C/radar.log"
python3 "$(dirname "$0")/../tools/cut_pcap.py" "$S/lidar.pcap" "$C/lidar.pcap" 2
python3 - "$C/lidar.pcap" "$T/two.pcap" <<'PY'
import struct, sys
src = open(sys.argv[1], "rb").read()
out = bytearray(src[:24])
le = src[:4] == b"\xd4\xc3\xb2\xa1" or src[:4] == b"\x4d\x3c\xb2\xa1"
E = "<" if le else ">"
link = struct.unpack(E + "I", src[20:24])[0]
ip = {1: 14, 113: 16, 101: 0, 12: 0, 276: 20}[link]
o = 24
while o + 16 <= len(src):
    ts, tf, cap, ln = struct.unpack(E + "IIII", src[o:o + 16])
    rec = src[o + 16:o + 16 + cap]
    out += src[o:o + 16 + cap]
    two = bytearray(rec)
    if len(two) > ip + 20:
        two[ip + 15] ^= 1          # the source's last byte: another host
        two[ip + 10:ip + 12] = b"\0\0"  # no IP checksum to keep right
    out += struct.pack(E + "IIII", ts, tf + 50, cap, ln) + two
    o += 16 + cap
open(sys.argv[2], "wb").write(out)
PY
cfg_with "$T/any.json" "c['daemon'].pop('lidar_source')"
check two 2 "$C/radar.log" "$T/two.pcap" "$T/any.json"
has two "UDP datagrams to port 2368 from 2 sources ("
has two "two LiDARs in one capture; set daemon.lidar_source"
src=$(grep -o "from 2 sources ([0-9.]*" "$T/two.err" | grep -o "[0-9.]*$")
[ -n "$src" ] && ok || bad "two: no source address in: $(cat "$T/two.err")"
cfg_with "$T/src.json" "c['daemon']['lidar_source'] = '$src'"
check one 4 "$C/radar.log" "$T/two.pcap" "$T/src.json"
check orig 4 "$C/radar.log" "$C/lidar.pcap" "$T/src.json"
python3 - "$T/one-out/report.json" "$T/orig-out/report.json" <<'PY' && ok || bad "lidar_source: not the one LiDAR's answer"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
assert a["seen"] == b["seen"], (a["seen"], b["seen"])
PY
# the shipped configuration names the LiDAR (daemon.lidar_source 192.168.1.201):
# the copy from .200 is refused, and counted by source in the report's inputs
n=$("${RA_PYTHON:-python3}" -c 'import dpkt, sys; print(sum(1 for _ in dpkt.pcap.Reader(open(sys.argv[1], "rb"))))' "$C/lidar.pcap")
check shipped 4 "$C/radar.log" "$T/two.pcap"
python3 - "$T/shipped-out/report.json" "$T/orig-out/report.json" "$n" <<'PY' && ok || bad "shipped config: the other source not counted in inputs"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
n = int(sys.argv[3])
l = a["inputs"]["lidar_data"]
assert l["source_filter"] == "192.168.1.201", l
assert l["datagrams_other_sources"] == n and l["other_sources"] == [{"address": "192.168.1.200", "datagrams": n}], l
assert l["datagrams_other_ports"] == 0 and l["datagrams_wrong_size"] == 0, l
assert a["seen"] == b["seen"], (a["seen"], b["seen"])
PY
# radalignd's replay: the refusal logged once and counted in the stop line
mkdir -p "$T/st3"
"$D" --config "$CFG" --state-dir "$T/st3" --replay-can "$C/radar.log" --replay-lidar "$T/two.pcap" \
	--start workshop --exit-when-done >/dev/null 2>"$T/d3.err"
has d3 "LiDAR: a datagram from 192.168.1.200 refused: daemon.lidar_source is 192.168.1.201"
has d3 "LiDAR datagrams refused: $n from other sources (most from 192.168.1.200)"
[ "$(grep -c "LiDAR: a datagram from" "$T/d3.err")" = 1 ] && ok || bad "d3: the refusal logged more than once"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
