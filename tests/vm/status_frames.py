#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The status frames candump recorded on vcan0 in the VM (guest_daemon.sh),
decoded with cantools from the shipped DBC, here on the host (natively:
importing cantools under TCG took 15-90 s of the guest's time) against the
daemon's stored result. Prints "vm: status frame ..." lines and exits 0 when
every assertion holds.

usage: status_frames.py STATUS_LOG RESULT_JSON GAP_BOUND_S"""
import json, sys

import cantools

db = cantools.database.load_file("systemd/radalign-status.dbc")
res = json.load(open(sys.argv[2]))
bound = float(sys.argv[3])
frames = []
for l in open(sys.argv[1]):
    p = l.split()
    if len(p) < 3:
        continue
    t = float(p[0].strip("()"))
    cid, data = p[2].split("#")
    frames.append((t, int(cid, 16), bytes.fromhex(data)))
assert len(frames) > 50, len(frames)
dec = [db.decode_message(cid, d, decode_choices=False) for _, cid, d in frames]
gaps = sorted(b[0] - a[0] for a, b in zip(frames, frames[1:]))
med = gaps[len(gaps) // 2]
assert 0.05 < med < 0.3, med                      # 100 ms, loosely (TCG)
states = {m["State"] for m in dec}
assert {1, 3, 4} <= states, states
last = dec[-1]
assert last["State"] == 4 and last["Verdict"] == 1, last
assert abs(last["Pitch"] - res["pitch_deg"]) < 0.006 and abs(last["Roll"] - res["roll_deg"]) < 0.006, (last, res["pitch_deg"])
# the status frame keeps its period in every state: the largest gap per state
# (natively <= 2 periods; under TCG the bound given; before the core worker,
# #13: 1.95 s while collecting, 2.69 s during the DTC clear's write)
names = {0: "idle", 1: "collecting", 2: "solving", 3: "driving", 4: "done", 5: "fault"}
per = {}
for (a, _, _), (b, _, _), m in zip(frames, frames[1:], dec[1:]):
    per.setdefault(names.get(m["State"], "?"), []).append(b - a)
for k, v in sorted(per.items()):
    print("vm: status frame %-11s %4d gaps, max %4.0f ms" % (k, len(v), max(v) * 1e3))
assert max(gaps) <= bound, "status frames stalled %.0f ms (bound %.0f ms)" % (max(gaps) * 1e3, bound * 1e3)
counters = [m["AliveCounter"] for m in dec]
assert all((b - a) % 16 == 1 for a, b in zip(counters, counters[1:])), "alive counter skips"
print("vm: status frames: %d, median period %.0f ms, states %s, last %s" % (len(frames), med * 1e3, sorted(states), last))
