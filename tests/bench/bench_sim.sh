#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Simulator speed (make bench): a 10-minute session (the bundled workshop with
# a longer drive), timed; the factor against real time. Target: >= 20x.
set -eu
B=${1:-build}
T=$(mktemp -d "${TMPDIR:-/tmp}/radalign-bench-sim.XXXXXX")
trap 'rm -rf "$T"' EXIT
python3 - "$T/ten.json" <<'PY'
import json, sys
s = json.load(open("tests/data/scenarios/workshop.json"))
s["drive"]["duration_s"] = 600 - 17 * 4 * 3   # 204 s of target poses + 396 s of drive = 600 s
json.dump(s, open(sys.argv[1], "w"))
PY
start=$(date +%s.%N)
"$B/radalign" simulate --quiet --scenario "$T/ten.json" --out "$T/out"
end=$(date +%s.%N)
python3 - "$start" "$end" "$T/out" <<'PY'
import json, os, sys
t = float(sys.argv[2]) - float(sys.argv[1])
tr = json.load(open(os.path.join(sys.argv[3], "truth.json")))
d = tr["duration_s"]
size = os.path.getsize(os.path.join(sys.argv[3], "lidar.pcap")) / 1e6
print("radalign bench: simulate a %.0f s session (%d LiDAR packets, %.0f MB pcap, %d radar cycles) in %.1f s: "
      "%.1fx real time (target >= 20x; %d cores)" % (d, tr["counts"]["lidar_packets"], size,
                                                     tr["counts"]["radar_cycles"], t, d / t, os.cpu_count()))
PY
