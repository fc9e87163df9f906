#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""What `radalign simulate` writes, read by readers nobody here wrote.

dpkt reads lidar.pcap (Ethernet/IPv4/UDP records, their timestamps and the
HDL-32E payloads) and python-can reads radar.log (candump -l); both must
agree with radalign's own readers (`radalign dump`), and with the truth:
packet count and rate, the sensor's header bytes, the frame count, and the
truth's target detections present in the log as cantools decodes it.

usage: test_sim_readers.py BUILD_DIR
"""
import json
import os
import struct
import subprocess
import sys
import tempfile

import can
import cantools
import dpkt

from radar_dbc import SRR208_DBC
from tally import Tally

BUILD = sys.argv[1]
TALLY = Tally()
check = TALLY.check


SCENARIO = {"seed": 9, "session": {"heights": 3, "positions_per_height": 2, "height_min_m": 0.3,
                                   "height_max_m": 0.9, "rest_s": 1.0, "move_s": 0.5},
            "drive": {"duration_s": 2}, "people": [{"from_m": [8, -4], "to_m": [8, 4]}]}

with tempfile.TemporaryDirectory() as tmp:
    scen = os.path.join(tmp, "s.json")
    json.dump(SCENARIO, open(scen, "w"))
    out = os.path.join(tmp, "out")
    r = subprocess.run([BUILD + "/radalign", "simulate", "--scenario", scen, "--out", out, "--quiet"],
                       capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, "simulate exit %d: %s" % (r.returncode, r.stderr))
    truth = json.load(open(os.path.join(out, "truth.json")))
    start, dur = truth["start_time"], truth["duration_s"]

    # lidar.pcap through dpkt
    n, first, last, bad = 0, None, None, 0
    stamps = []
    with open(os.path.join(out, "lidar.pcap"), "rb") as f:
        for ts, buf in dpkt.pcap.Reader(f):
            eth = dpkt.ethernet.Ethernet(buf)
            ip, udp = eth.data, eth.data.data
            ok = (isinstance(ip, dpkt.ip.IP) and isinstance(udp, dpkt.udp.UDP) and udp.dport == 2368
                  and len(udp.data) == 1206 and udp.data[0:2] == b"\xff\xee" and udp.data[1205] == 0x21
                  and udp.data[1204] == 0x37)
            bad += not ok
            n += 1
            first = ts if first is None else first
            last = ts
            stamps.append(struct.unpack_from("<I", udp.data, 1200)[0])
    check(bad == 0, "dpkt: %d records are not HDL-32E data packets on UDP 2368" % bad)
    check(n == truth["counts"]["lidar_packets"], "dpkt: %d packets, truth %d" % (n, truth["counts"]["lidar_packets"]))
    check(abs(n / dur - 1808.4) < 3, "dpkt: %.1f packets/s" % (n / dur))
    check(abs(first - start) < 0.01 and abs(last - (start + dur)) < 0.01, "dpkt: capture spans %.3f..%.3f" % (first, last))
    gaps = [(b - a) % 3600000000 for a, b in zip(stamps, stamps[1:])]
    check(min(gaps) >= 552 and max(gaps) <= 554, "device timestamps every 552.96 us: %d..%d" % (min(gaps), max(gaps)))

    # the same file through radalign's reader
    d = subprocess.run([BUILD + "/radalign", "dump", "--lidar", os.path.join(out, "lidar.pcap"), "--json"],
                       capture_output=True, text=True, timeout=300)
    check(d.returncode == 0, "dump --lidar exit %d: %s" % (d.returncode, d.stderr[-300:]))
    lines = [json.loads(l) for l in d.stdout.splitlines() if l.strip()]
    summ = [l["summary"] for l in lines if "summary" in l]
    check(summ and summ[0].get("packets", summ[0].get("data_packets")) == n, "dump --lidar packets: %s" % (summ[:1],))

    # radar.log through python-can, decoded with cantools
    db = cantools.database.load_string(SRR208_DBC, "dbc")
    msgs = list(can.io.CanutilsLogReader(os.path.join(out, "radar.log")))
    check(len(msgs) > 100, "python-can: %d frames" % len(msgs))
    cycles, cur = [], None
    for m in msgs:
        v = db.decode_message(m.arbitration_id, m.data)
        if m.arbitration_id == 0x70B:
            cur = {"t": m.timestamp, "n": v["NoOfClusters"], "det": {}}
            cycles.append(cur)
        elif m.arbitration_id == 0x70C and cur is not None:
            cur["det"][v["Cluster_Index"]] = v
    check(all(len(c["det"]) == c["n"] for c in cycles), "python-can: every cycle as long as its header")
    ours = subprocess.run([BUILD + "/radalign", "dump", "--can", os.path.join(out, "radar.log"), "--radar", "srr208",
                           "--json"], capture_output=True, text=True, timeout=300)
    oc = [c for c in (json.loads(l) for l in ours.stdout.splitlines() if l.strip()) if "detections" in c]
    check(len(oc) == len(cycles), "cycles: radalign %d, python-can %d" % (len(oc), len(cycles)))
    same = all(abs(a["t"] - b["t"]) < 1e-6 and len(a["detections"]) == b["n"] and
               all(abs(x["range_m"] - b["det"][x["key"]]["Cluster_Range"]) < 1e-9 and
                   abs(x["rcs_dbsm"] - b["det"][x["key"]]["Cluster_RCSValue"]) < 1e-9 for x in a["detections"])
               for a, b in zip(oc, cycles))
    check(same, "radalign and python-can/cantools decode the log alike")
    bytime = {round(c["t"], 6): c for c in cycles}
    found = 0
    for td in truth["target_detections"]:
        c = bytime.get(round(td["t"], 6))
        if c and td["key"] in c["det"] and abs(c["det"][td["key"]]["Cluster_Range"] - td["range_m"]) < 0.4:
            found += 1
    check(found == len(truth["target_detections"]) and found > 20,
          "truth detections found by python-can: %d of %d" % (found, len(truth["target_detections"])))

sys.exit(TALLY.done())
