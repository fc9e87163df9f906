#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Cross-check of the radar decoder with a decoder nobody here wrote.

python-cantools encodes radar frames from DBC files -- opendbc's ESR.dbc and
FORD_CADS.dbc (MIT, tests/data/dbc) and DBCs written here for the SRR208 and
the ARS408 cluster list from the documented layouts -- into a candump log;
`radalign dump --can LOG --radar LAYOUT --json` decodes it, and every value
must equal what cantools decodes from the same bytes (to rounding).

usage: test_radar_cantools.py BUILD_DIR
"""
import json
import math
import random
import subprocess
import sys
import tempfile

import cantools

from radar_dbc import SRR208_DBC
from tally import Tally

BUILD = sys.argv[1]
TALLY = Tally()
check = TALLY.check


ARS408_DBC = """VERSION ""
BU_: ARS
BO_ 1536 Cluster_0_Status: 5 ARS
 SG_ Cluster_NofClustersNear : 7|8@0+ (1,0) [0|255] "" Vector__XXX
 SG_ Cluster_NofClustersFar : 15|8@0+ (1,0) [0|255] "" Vector__XXX
 SG_ Cluster_MeasCounter : 23|16@0+ (1,0) [0|65535] "" Vector__XXX
 SG_ Cluster_InterfaceVersion : 39|4@0+ (1,0) [0|15] "" Vector__XXX
BO_ 1793 Cluster_1_General: 8 ARS
 SG_ Cluster_ID : 7|8@0+ (1,0) [0|255] "" Vector__XXX
 SG_ Cluster_DistLong : 15|13@0+ (0.2,-500) [-500|1138.2] "m" Vector__XXX
 SG_ Cluster_DistLat : 17|10@0+ (0.2,-102.3) [-102.3|102.3] "m" Vector__XXX
 SG_ Cluster_VrelLong : 39|10@0+ (0.25,-128) [-128|127.75] "m/s" Vector__XXX
 SG_ Cluster_VrelLat : 45|9@0+ (0.25,-64) [-64|63.75] "m/s" Vector__XXX
 SG_ Cluster_DynProp : 50|3@0+ (1,0) [0|7] "" Vector__XXX
 SG_ Cluster_RCS : 63|8@0+ (0.5,-64) [-64|63.5] "dBm2" Vector__XXX
BO_ 1794 Cluster_2_Quality: 5 ARS
 SG_ Cluster_ID : 7|8@0+ (1,0) [0|255] "" Vector__XXX
 SG_ Cluster_DistLong_rms : 15|5@0+ (1,0) [0|31] "" Vector__XXX
 SG_ Cluster_DistLat_rms : 10|5@0+ (1,0) [0|31] "" Vector__XXX
 SG_ Cluster_VrelLong_rms : 21|5@0+ (1,0) [0|31] "" Vector__XXX
 SG_ Cluster_VrelLat_rms : 16|5@0+ (1,0) [0|31] "" Vector__XXX
 SG_ Cluster_PdH0 : 26|3@0+ (1,0) [0|7] "" Vector__XXX
 SG_ Cluster_AmbigState : 34|3@0+ (1,0) [0|7] "" Vector__XXX
 SG_ Cluster_InvalidState : 39|5@0+ (1,0) [0|31] "" Vector__XXX
"""

# Delphi ESR track power (0x540) as ApolloAuto documents it; opendbc only stubs it.
# Written as a multiplexed message: CAN_ID_GROUP selects which 7 tracks follow.
ESR_POWER_DBC = 'VERSION ""\nBU_: ESR\nBO_ 1344 ESR_TrackMotionPower: 8 ESR\n SG_ CAN_ID_GROUP M : 0|4@1+ (1,0) [0|15] "" Vector__XXX\n'
for g in range(10):
    for k in range(7 if g < 9 else 1):
        ESR_POWER_DBC += ' SG_ POWER_%02d m%d : %d|5@1+ (1,-10) [-10|21] "dB" Vector__XXX\n' % (g * 7 + k + 1, g, 8 + 8 * k)


def raw_value(sig, rng):
    """A physical value that is exactly representable: raw·scale + offset."""
    lo = -(1 << (sig.length - 1)) if sig.is_signed else 0
    hi = (1 << (sig.length - 1)) - 1 if sig.is_signed else (1 << sig.length) - 1
    return rng.randint(lo, hi) * sig.scale + sig.offset


def encode(db, name, values):
    msg = db.get_message_by_name(name)
    return msg.frame_id, msg.encode(values, scaling=True, strict=False)


def physical(db, frame_id, data):
    return db.decode_message(frame_id, data, decode_choices=False)


def run_dump(log, layout):
    out = subprocess.run([BUILD + "/radalign", "dump", "--can", log, "--radar", layout, "--json"],
                         capture_output=True, text=True, timeout=120)
    check(out.returncode == 0, "%s: dump exit %d: %s" % (layout, out.returncode, out.stderr))
    lines = [json.loads(l) for l in out.stdout.splitlines() if l.strip()]
    cycles = [l for l in lines if "detections" in l]
    summary = [l["summary"] for l in lines if "summary" in l]
    return cycles, summary[0] if summary else {}


def close(a, b):
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def write_log(path, frames):
    with open(path, "w") as f:
        for t, fid, data in frames:
            f.write("(%.6f) can0 %03X#%s\n" % (t, fid, data.hex().upper()))


def compare(layout, cycles, expected, fields):
    check(len(cycles) == len(expected), "%s: %d cycles decoded, %d sent" % (layout, len(cycles), len(expected)))
    for got, want in zip(cycles, expected):
        check(got["complete"], "%s: cycle %s incomplete" % (layout, got["counter"]))
        check(got["counter"] == want["counter"], "%s: counter %s vs %s" % (layout, got["counter"], want["counter"]))
        gd = {d["key"]: d for d in got["detections"]}
        check(sorted(gd) == sorted(want["det"]), "%s: keys %s vs %s" % (layout, sorted(gd), sorted(want["det"])))
        for key, w in want["det"].items():
            g = gd.get(key, {})
            for f in fields:
                check(f in g and close(g[f], w[f]),
                      "%s key %d %s: ours %s, cantools %s" % (layout, key, f, g.get(f), w[f]))


def case_srr208(tmp, rng):
    db = cantools.database.load_string(SRR208_DBC, "dbc")
    frames, expected, t = [], [], 1000.0
    for cyc in range(6):
        n = rng.randint(0, 12)
        fid, data = encode(db, "Cluster_Status", {"NoOfClusters": n, "RollCount": cyc % 4})
        frames.append((t, fid, data))
        want = {"counter": cyc % 4, "det": {}}
        for i in rng.sample(range(128), n):
            vals = {s.name: raw_value(s, rng) for s in db.get_message_by_name("Cluster_1").signals}
            vals["Cluster_Index"] = i
            fid, data = encode(db, "Cluster_1", vals)
            t += 0.0005
            frames.append((t, fid, data))
            p = physical(db, fid, data)
            want["det"][i] = {"range_m": p["Cluster_Range"], "azimuth_deg": p["Cluster_Azimuth"],
                              "rcs_dbsm": p["Cluster_RCSValue"], "range_rate_mps": p["Cluster_Vrel"]}
        expected.append(want)
        t += 0.05
    log = tmp + "/srr208.log"
    write_log(log, frames)
    cycles, summary = run_dump(log, "srr208")
    compare("srr208", cycles, expected, ["range_m", "azimuth_deg", "rcs_dbsm", "range_rate_mps"])
    check(sum(summary.get("rejected", {}).values()) == 0, "srr208: rejected %s" % summary.get("rejected"))


def case_ars408(tmp, rng):
    db = cantools.database.load_string(ARS408_DBC, "dbc")
    frames, expected, t = [], [], 2000.0
    for cyc in range(5):
        n = rng.randint(1, 40)
        near = min(n, rng.randint(0, n))
        counter = rng.randint(0, 65535)
        fid, data = encode(db, "Cluster_0_Status", {"Cluster_NofClustersNear": near, "Cluster_NofClustersFar": n - near,
                                                    "Cluster_MeasCounter": counter, "Cluster_InterfaceVersion": 1})
        frames.append((t, fid, data))
        want = {"counter": counter, "det": {}}
        ids = rng.sample(range(256), n)
        for i in ids:
            vals = {s.name: raw_value(s, rng) for s in db.get_message_by_name("Cluster_1_General").signals}
            vals["Cluster_ID"] = i
            fid, data = encode(db, "Cluster_1_General", vals)
            t += 0.0003
            frames.append((t, fid, data))
            p = physical(db, fid, data)
            x, y = p["Cluster_DistLong"], p["Cluster_DistLat"]
            want["det"][i] = {"x_m": x, "y_m": y, "range_m": math.hypot(x, y),
                              "azimuth_deg": math.degrees(math.atan2(y, x)), "rcs_dbsm": p["Cluster_RCS"],
                              "vx_mps": p["Cluster_VrelLong"], "vy_mps": p["Cluster_VrelLat"],
                              "status": p["Cluster_DynProp"]}
        for i in ids:
            vals = {s.name: raw_value(s, rng) for s in db.get_message_by_name("Cluster_2_Quality").signals}
            vals["Cluster_ID"] = i
            fid, data = encode(db, "Cluster_2_Quality", vals)
            t += 0.0003
            frames.append((t, fid, data))
            p = physical(db, fid, data)
            want["det"][i]["quality"] = p["Cluster_PdH0"]
            want["det"][i]["invalid"] = p["Cluster_InvalidState"]
        expected.append(want)
        t += 0.07
    log = tmp + "/ars408.log"
    write_log(log, frames)
    cycles, summary = run_dump(log, "ars408-clusters")
    compare("ars408-clusters", cycles, expected,
            ["x_m", "y_m", "range_m", "azimuth_deg", "rcs_dbsm", "vx_mps", "vy_mps", "status", "quality", "invalid"])
    check(sum(summary.get("rejected", {}).values()) == 0, "ars408: rejected %s" % summary.get("rejected"))


def case_esr(tmp, rng):
    db = cantools.database.load_file("tests/data/dbc/ESR.dbc")
    pw = cantools.database.load_string(ESR_POWER_DBC, "dbc")
    frames, expected, t = [], [], 3000.0
    for cyc in range(4):
        scan = rng.randint(0, 65535)
        status = {s.name: raw_value(s, rng) for s in db.get_message_by_name("ESR_Status").signals}
        status["CAN_TX_SCAN_INDEX"] = scan
        fid, data = encode(db, "ESR_Status", status)
        frames.append((t, fid, data))
        want = {"counter": scan, "det": {}}
        power = {}
        for k in range(64):
            vals = {s.name: raw_value(s, rng) for s in db.get_message_by_name("Target%d" % (k + 1)).signals}
            if rng.random() < 0.4:
                vals["CAN_TX_TRACK_STATUS"] = 0  # no target: the decoder drops it
            fid, data = encode(db, "Target%d" % (k + 1), vals)
            t += 0.0002
            frames.append((t, fid, data))
            p = physical(db, fid, data)
            power[k] = rng.randint(0, 31) - 10
            if p["CAN_TX_TRACK_STATUS"] != 0:
                want["det"][k] = {"range_m": p["CAN_TX_TRACK_RANGE"], "azimuth_deg": -p["CAN_TX_TRACK_ANGLE"],
                                  "range_rate_mps": p["CAN_TX_TRACK_RANGE_RATE"],
                                  "status": p["CAN_TX_TRACK_STATUS"], "rcs_dbsm": float(power[k])}
        for g in range(10):
            vals = {"CAN_ID_GROUP": g}
            for k in range(7 if g < 9 else 1):
                vals["POWER_%02d" % (g * 7 + k + 1)] = power[g * 7 + k]
            fid, data = encode(pw, "ESR_TrackMotionPower", vals)
            t += 0.0002
            frames.append((t, fid, data))
            p = physical(pw, fid, data)
            for k in range(7 if g < 9 else 1):
                if g * 7 + k in want["det"]:
                    want["det"][g * 7 + k]["rcs_dbsm"] = p["POWER_%02d" % (g * 7 + k + 1)]
        expected.append(want)
        t += 0.05
    log = tmp + "/esr.log"
    write_log(log, frames)
    cycles, summary = run_dump(log, "esr")
    compare("esr", cycles, expected, ["range_m", "azimuth_deg", "range_rate_mps", "status", "rcs_dbsm"])
    check(sum(summary.get("rejected", {}).values()) == 0, "esr: rejected %s" % summary.get("rejected"))


def case_mrr(tmp, rng):
    db = cantools.database.load_file("tests/data/dbc/FORD_CADS.dbc")
    frames, expected, t = [], [], 4000.0
    for cyc in range(4):
        scan = rng.randint(0, 65535)
        vals = {s.name: raw_value(s, rng) for s in db.get_message_by_name("MRR_Header_InformationDetections").signals}
        vals["CAN_SCAN_INDEX"] = scan
        fid, data = encode(db, "MRR_Header_InformationDetections", vals)
        frames.append((t, fid, data))
        want = {"counter": scan, "det": {}}
        for k in range(64):
            name = "MRR_Detection_%03d" % (k + 1)
            vals = {s.name: raw_value(s, rng) for s in db.get_message_by_name(name).signals}
            fid, data = encode(db, name, vals)
            t += 0.0002
            frames.append((t, fid, data))
            p = physical(db, fid, data)
            n = "%02d" % (k + 1)
            if p["CAN_DET_VALID_LEVEL_" + n] != 0:
                want["det"][k] = {"range_m": p["CAN_DET_RANGE_" + n],
                                  "azimuth_deg": -math.degrees(p["CAN_DET_AZIMUTH_" + n]),
                                  "range_rate_mps": p["CAN_DET_RANGE_RATE_" + n], "rcs_dbsm": p["CAN_DET_AMPLITUDE_" + n]}
        expected.append(want)
        t += 0.05
    log = tmp + "/mrr.log"
    write_log(log, frames)
    cycles, summary = run_dump(log, "mrr")
    compare("mrr", cycles, expected, ["range_m", "azimuth_deg", "range_rate_mps", "rcs_dbsm"])
    check(sum(summary.get("rejected", {}).values()) == 0, "mrr: rejected %s" % summary.get("rejected"))


def case_left_target(tmp, rng):
    """A target 10 deg (ESR) / 0.2 rad (MRR) to the LEFT of boresight is
    sent as a negative DBC angle (openpilot's Volvo ESR and Ford MRR
    interfaces negate it for left-positive yRel); our azimuth is positive."""
    esr = cantools.database.load_file("tests/data/dbc/ESR.dbc")
    mrr = cantools.database.load_file("tests/data/dbc/FORD_CADS.dbc")
    for db, layout, hdr, det, fields, want in (
            (esr, "esr", "ESR_Status", "Target1",
             {"CAN_TX_TRACK_RANGE": 20.0, "CAN_TX_TRACK_ANGLE": -10.0, "CAN_TX_TRACK_STATUS": 3}, 10.0),
            (mrr, "mrr", "MRR_Header_InformationDetections", "MRR_Detection_001",
             {"CAN_DET_RANGE_01": 20.0, "CAN_DET_AZIMUTH_01": -0.2, "CAN_DET_VALID_LEVEL_01": 1},
             math.degrees(0.2))):
        hv = {s.name: 0 for s in db.get_message_by_name(hdr).signals}
        dv = {s.name: (s.offset if s.offset > 0 else 0) for s in db.get_message_by_name(det).signals}
        dv.update(fields)
        frames = [(5000.0,) + encode(db, hdr, hv), (5000.001,) + encode(db, det, dv),
                  (5000.1,) + encode(db, hdr, hv)]
        log = "%s/left_%s.log" % (tmp, layout)
        write_log(log, frames)
        cycles, _ = run_dump(log, layout)
        az = [d["azimuth_deg"] for c in cycles for d in c["detections"] if abs(d["range_m"] - 20) < 0.1]
        check(len(az) >= 1 and abs(az[0] - want) < 0.05,
              "%s: a target on the left has azimuth %s deg, want +%.2f" % (layout, az, want))


rng = random.Random(2019)
with tempfile.TemporaryDirectory() as tmp:
    for case in (case_srr208, case_ars408, case_esr, case_mrr, case_left_target):
        try:
            case(tmp, rng)
        except Exception as e:  # a broken case is a failure, not a crash of the suite
            check(False, "%s raised %r" % (case.__name__, e))
sys.exit(TALLY.done())
