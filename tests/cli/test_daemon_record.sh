#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalignd --record (#13, the same answer live): the routine's input is
# recorded as the core was fed it (radar.log, lidar.pcap, result.json in
# DIR/routine-<start>/), and radalign check on the recording gives the
# daemon's result.json to 1e-9. In replay the recording is the input itself
# (the same frames, the same stamps: counted, and here even byte-identical,
# the simulator writing the same formats). daemon.record_dir does the same
# from the configuration; a write error stops the recording, not the routine.
# The live case is the VM tier's (tests/vm/run.sh).
# usage: test_daemon_record.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"
CFG=systemd/radalign.json

S=$T/sess
# the VM tier's session, with a drive the job finds (at least daemon.min_drive_s = 10 s
# of motion; the VM plays its 10 s at a quarter of the pace, so the daemon sees 40 s)
python3 -c 'import json, sys; s = json.load(open("tests/vm/daemon_session.json")); s["drive"]["duration_s"] = 14
json.dump(s, open(sys.argv[1], "w"))' "$T/sess.json"
"$SIM" simulate --quiet --scenario "$T/sess.json" --out "$S" || bad "simulate"
replay() { # STATE_DIR EXTRA...
	local sd=$1
	shift
	mkdir -p "$sd"
	"$D" --state-dir "$sd" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" --start workshop \
		--exit-when-done "$@" >"$sd.out" 2>"$sd.err"
}

# --record DIR
mkdir -p "$T/rec"
replay "$T/st1" --config "$CFG" --record "$T/rec"
recs=("$T"/rec/routine-*)
[ "${#recs[@]}" = 1 ] && [ -d "${recs[0]}" ] && ok || bad "--record: not one routine directory: ${recs[*]}: $(cat "$T/st1.err")"
Q=${recs[0]}
grep -q "recorded the routine: [0-9]* radar frames, [0-9]* LiDAR packets and its result in $Q" "$T/st1.err" && ok ||
	bad "no 'recorded the routine' line: $(cat "$T/st1.err")"
cmp -s "$Q/result.json" "$T/st1/result.json" && ok || bad "the recording's result.json is not the stored one"
perm=$(stat -c %a "$Q/radar.log" "$Q/lidar.pcap" "$Q/result.json" | sort -u)
[ "$perm" = 640 ] && ok || bad "the recording's files are mode $perm, want 640"
# the frames: as many, and the same
python3 - "$S/radar.log" "$S/lidar.pcap" "$Q/radar.log" "$Q/lidar.pcap" <<'PY' && ok || bad "the recording's frames differ from the input's"
import struct, sys
def pcap(p):
    b = open(p, "rb").read()
    assert struct.unpack_from("<I", b)[0] == 0xA1B2C3D4
    out, o = [], 24
    while o < len(b):
        s, us, incl, _ = struct.unpack_from("<IIII", b, o)
        out.append((s, us, b[o + 16 + 42:o + 16 + incl]))
        o += 16 + incl
    return out
can_in, can_rec = open(sys.argv[1]).read().split("\n"), open(sys.argv[3]).read().split("\n")
pk_in, pk_rec = pcap(sys.argv[2]), pcap(sys.argv[4])
print("recording: %d of %d radar frames, %d of %d LiDAR packets" % (len(can_rec) - 1, len(can_in) - 1, len(pk_rec), len(pk_in)))
assert len(can_rec) == len(can_in) and len(pk_rec) == len(pk_in)
assert can_rec == can_in
assert pk_rec == pk_in
PY
cmp -s "$S/radar.log" "$Q/radar.log" && cmp -s "$S/lidar.pcap" "$Q/lidar.pcap" && ok ||
	bad "the replay's recording is not byte-identical to its input"
"$R" check --quiet --config "$CFG" --can "$Q/radar.log" --lidar "$Q/lidar.pcap" --out "$T/chk" >"$T/chk.out" 2>"$T/chk.err"
[ -f "$T/chk/report.json" ] && ok || bad "check on the recording: $(cat "$T/chk.err")"
python3 tests/cli/same_answer.py "$T/chk/report.json" "$T/st1/result.json" "check on the recording vs radalignd" && ok ||
	bad "radalign check on the recording differs from the routine's result"

# daemon.record_dir from the configuration; a second routine beside the first
python3 - "$CFG" "$T/rcfg.json" "$T/rec" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c.setdefault("daemon", {})["record_dir"] = sys.argv[3]
json.dump(c, open(sys.argv[2], "w"))
PY
replay "$T/st2" --config "$T/rcfg.json"
n=$(ls -d "$T"/rec/routine-* | wc -l)
[ "$n" = 2 ] && ok || bad "daemon.record_dir: $n routine directories, want 2: $(cat "$T/st2.err")"
for q in "$T"/rec/routine-*; do
	[ "$q" = "$Q" ] || cmp -s "$q/result.json" "$T/st2/result.json" && ok || bad "daemon.record_dir: $q/result.json"
done
# a relative record_dir is refused as start-up refuses it
printf '{"daemon": {"record_dir": "rec"}}' >"$T/bad.json"
"$D" --config "$T/bad.json" --check-config >/dev/null 2>"$T/bad.err"
[ $? = 2 ] && grep -q "daemon.record_dir: expected an absolute path" "$T/bad.err" && ok || bad "relative record_dir: $(cat "$T/bad.err")"
# a directory that is not there: the daemon does not start
replay "$T/st3" --config "$CFG" --record "$T/none"
[ $? = 4 ] && grep -q "recording directory $T/none: No such file or directory" "$T/st3.err" && ok ||
	bad "--record to a missing directory: $(cat "$T/st3.err")"

# a write error (the file size limit: EFBIG) stops the recording, not the routine
mkdir -p "$T/rec4" "$T/st4"
(
	trap '' XFSZ
	ulimit -f 256
	exec "$D" --config "$CFG" --state-dir "$T/st4" --replay-can "$S/radar.log" --replay-lidar "$S/lidar.pcap" \
		--start workshop --exit-when-done --record "$T/rec4"
) >"$T/st4.out" 2>"$T/st4.err" <<<"" || true
grep -q "the routine's recording stopped (the routine goes on): .*lidar.pcap: write: File too large" "$T/st4.err" && ok ||
	bad "no write error said: $(cat "$T/st4.err")"
cmp -s "$T/st4/result.json" "$T/st1/result.json" && ok || bad "the routine did not complete after the recording's write error"
[ ! -e "$T"/rec4/routine-*/result.json ] && ok || bad "a failed recording has a result.json"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
