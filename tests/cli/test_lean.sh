#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalignd links only what it uses (issue 13, "Lean enough for an ECU"): at
# most 20 shared objects (ldd), no OpenCV, GDAL, poppler, PCL or VTK among
# them nor in the maps of a running radalignd, and none of the camera's code
# in the binary (the camera is radalign's: libradalign-camera.a). The
# figures (RSS, --check-config time, a routine's cost) are
# tests/bench/bench_lean.py's (make bench), not asserted here.
# usage: test_lean.sh BUILD_DIR
set -u
B=${1:?build dir}
D=$B/radalignd
T=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
HEAVY='opencv|gdal|poppler|pcl_|vtk|boost'

n=$(ldd "$D" | wc -l)
# the sanitizers' runtimes come on top in a SAN build
max=20
case "$B" in *san*) max=23 ;; esac
echo "radalignd: $n lines of ldd (at most $max): $(ldd "$D" | awk '{print $1}' | tr '\n' ' ')"
[ "$n" -le "$max" ] && ok || bad "radalignd needs $n shared objects, at most $max"
! ldd "$D" | grep -Eq "$HEAVY" && ok || bad "radalignd links $(ldd "$D" | grep -Eo "lib($HEAVY)[^ ]*" | sort -u | tr '\n' ' ')"
! readelf -d "$D" | grep NEEDED | grep -Eq "$HEAVY" && ok || bad "radalignd's NEEDED: $(readelf -d "$D" | grep NEEDED)"
# the camera's code stays out (ra_camera_target_detect, the core's and the feeder's camera halves)
syms=$(nm "$D" 2>/dev/null | grep -E ' [Tt] (ra_camera_target_detect|ra_core_camera_init|ra_feed_camera_open|ra_camera_image_read)$')
[ -z "$syms" ] && ok || bad "radalignd holds camera code: $syms"
# radalign keeps its camera
nm "$B/radalign" | grep -q ' T ra_camera_target_detect$' && ok || bad "radalign lost the camera"

# a running radalignd: a paced replay that waits 60 s for its second radar frame
printf '(1000.000000) can0 123#0011223344556677\n(1060.000000) can0 123#0011223344556677\n' >"$T/r.log"
mkdir -p "$T/s"
"$D" --config systemd/radalign.json --state-dir "$T/s" --replay-can "$T/r.log" \
	--replay-lidar tests/data/velodyne/monterey-first-100-packets.pcap --realtime >"$T/out" 2>"$T/err" &
p=$!
for _ in $(seq 50); do grep -q replaying "$T/err" 2>/dev/null && break; sleep 0.1; done
sleep 0.3
if [ -r /proc/$p/maps ]; then
	maps=$(awk '$6 ~ /\.so/ {print $6}' /proc/$p/maps | sort -u)
	m=$(echo "$maps" | grep -c .)
	echo "a running radalignd maps $m shared objects, RSS $(awk '/VmRSS/ {print $2, $3}' /proc/$p/status)"
	[ "$m" -le "$max" ] && ok || bad "a running radalignd maps $m shared objects"
	! echo "$maps" | grep -Eq "$HEAVY" && ok || bad "a running radalignd maps $(echo "$maps" | grep -E "$HEAVY" | tr '\n' ' ')"
else
	bad "radalignd did not run: $(cat "$T/err")"
fi
kill -TERM $p 2>/dev/null
wait $p
[ $? = 0 ] && ok || bad "radalignd SIGTERM: $(tail -2 "$T/err")"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
