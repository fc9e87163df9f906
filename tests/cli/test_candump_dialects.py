#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""candump-log dialects written by the tools people use, read by `radalign dump`.

The logs are written by python-can (CanutilsLogWriter and can.Logger, which
append the direction " R"/" T"), converted with can-utils' log2asc and back
with asc2log, and padded the way candump pads interface names. Each must give
the same decoded SRR208 cycles as the plain candump -l log; frames of other
kinds (CAN FD, 29-bit, remote, error) are counted by kind, and the lines that
are still refused are named with their line numbers and reasons.

usage: test_candump_dialects.py BUILD_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

import can
from tally import Tally

BUILD = sys.argv[1]
TALLY = Tally()
check = TALLY.check


def srr208_messages(t0=1700000000.0):
    """Three SRR208 cycles (0x70B status, 0x70C clusters), received."""
    out = []
    for cyc in range(3):
        t = t0 + 0.07 * cyc
        n = 2
        out.append(can.Message(timestamp=t, arbitration_id=0x70B, is_extended_id=False,
                               data=bytes([n, cyc & 3, 0, 0, 0, 0, 0, 0]), channel="can0"))
        for k in range(n):
            rng = 20 + 10 * k + cyc  # raw 0.2 m
            az = 40 + 5 * k          # raw 2 deg - 90
            data = bytes([k, 100 + k, rng, az, 0x04, 0x00, 0, 0])
            out.append(can.Message(timestamp=t + 0.001 * (k + 1), arbitration_id=0x70C,
                                   is_extended_id=False, data=data, channel="can0"))
    return out


def other_kinds(t=1700000001.0):
    """Frames the SRR208 layout must count but not decode."""
    return [
        can.Message(timestamp=t, arbitration_id=0x70C, is_fd=True, bitrate_switch=True,
                    data=bytes(range(12)), is_extended_id=False, channel="can0"),
        can.Message(timestamp=t + 0.01, arbitration_id=0x18FF070C, is_extended_id=True,
                    data=b"\x01\x02", channel="can0"),
        can.Message(timestamp=t + 0.02, arbitration_id=0x70C, is_remote_frame=True, dlc=8,
                    is_extended_id=False, channel="can0"),
        can.Message(timestamp=t + 0.03, is_error_frame=True, arbitration_id=0x4, data=bytes(8),
                    channel="can0"),
        can.Message(timestamp=t + 0.04, arbitration_id=0x70C, data=bytes(8), is_extended_id=False,
                    channel="can0", is_rx=False),
    ]


def write_pycan(path, msgs, logger=False):
    w = can.Logger(path) if logger else can.CanutilsLogWriter(path)
    for m in msgs:
        w.on_message_received(m)
    w.stop()


def dump(path):
    p = subprocess.run([f"{BUILD}/radalign", "dump", "--can", path, "--radar", "srr208", "--json"],
                       capture_output=True, text=True)
    lines = [json.loads(x) for x in p.stdout.splitlines() if x.strip()]
    cycles = [x for x in lines if "detections" in x]
    summary = [x["summary"] for x in lines if "summary" in x]
    return p.returncode, cycles, summary[0] if summary else {}


def det_key(cycles):
    return [[(d["key"], round(d["range_m"], 3), round(d["azimuth_deg"], 3), round(d["rcs_dbsm"], 2))
             for d in c["detections"]] for c in cycles]


def main():
    tmp = tempfile.mkdtemp(prefix="ra-dialects-")
    msgs = srr208_messages()
    plain = os.path.join(tmp, "plain.log")
    # the reference: the same frames as candump -l writes them (no direction)
    with open(plain, "w") as f:
        for m in msgs:
            f.write("(%.6f) can0 %03X#%s\n" % (m.timestamp, m.arbitration_id, m.data.hex().upper()))
    rc, ref, s = dump(plain)
    check(rc == 0 and len(ref) == 3 and s.get("bad_lines") == 0, f"plain log: {len(ref)} cycles, {s}")
    want = det_key(ref)
    check(all(len(c) == 2 for c in want), f"plain log: 2 detections per cycle: {want}")

    cases = {}
    pw = os.path.join(tmp, "pycan_writer.log")
    write_pycan(pw, msgs)
    cases["python-can CanutilsLogWriter"] = pw
    pl = os.path.join(tmp, "pycan_logger.log")
    write_pycan(pl, msgs, logger=True)
    cases["python-can can.Logger"] = pl
    # log2asc then asc2log: can-utils' own round trip
    asc = os.path.join(tmp, "conv.asc")
    back = os.path.join(tmp, "asc2log.log")
    r1 = subprocess.run(["log2asc", "-I", pw, "-O", asc, "can0"], capture_output=True, text=True)
    r2 = subprocess.run(["asc2log", "-I", asc, "-O", back], capture_output=True, text=True)
    check(r1.returncode == 0 and r2.returncode == 0 and os.path.getsize(back) > 0,
          f"log2asc/asc2log ran: {r1.stderr} {r2.stderr}")
    cases["log2asc + asc2log"] = back
    # candump pads interface names to the longest one ("%*s", right-aligned)
    padded = os.path.join(tmp, "padded.log")
    with open(pw) as f, open(padded, "w") as g:
        for line in f:
            ts, iface, rest = line.split(" ", 2)
            g.write("%s %6s %s" % (ts, iface, rest))
    cases["padded interface names"] = padded
    for name, path in cases.items():
        rc, got, s = dump(path)
        check(rc == 0 and s.get("bad_lines") == 0, f"{name}: no bad lines ({s.get('bad_lines')}, "
              f"{s.get('bad_lines_first')})")
        # asc2log writes the time of the conversion: compare the detections only
        check(det_key(got) == want, f"{name}: same detections as candump -l: {det_key(got)}")
        check(s.get("frames") == len(msgs), f"{name}: {s.get('frames')} frames, want {len(msgs)}")

    # frames of other kinds: read, counted by kind, never decoded
    kinds = os.path.join(tmp, "kinds.log")
    write_pycan(kinds, msgs + other_kinds())
    rc, got, s = dump(kinds)
    rej = s.get("rejected", {})
    check(s.get("bad_lines") == 0, f"other kinds: every line read ({s.get('bad_lines_first')})")
    check(rej.get("can_fd") == 1 and rej.get("error_frame") == 1 and rej.get("frame_type") == 2,
          f"other kinds: FD 1, error 1, RTR+29-bit 2: {rej}")
    check(det_key(got)[:3] == want, "other kinds: the cycles still decode")

    # lines still refused are named: line number and reason
    bad = os.path.join(tmp, "bad.log")
    with open(pw) as f:
        good = f.readlines()
    with open(bad, "w") as g:
        g.write(good[0])
        g.write("(1700000000.5) can0 70C#00\n")            # line 2: 1 fraction digit
        g.write(good[1])
        g.write("(1700000000.500000) can0 70C#0011 X\n")  # line 4: unknown direction
        g.write("(1700000000.500000) can0 123#11:22:33334444#00\n")  # line 5: CAN XL
        g.writelines(good[2:])
        g.write("DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)\n")
    rc, got, s = dump(bad)
    first = [(x["line"], x["reason"]) for x in s.get("bad_lines_first", [])]
    check(s.get("bad_lines") == 3 and first == [(2, "no_timestamp"), (4, "bad_direction"), (5, "can_xl")],
          f"refused lines named: {s.get('bad_lines')} {first}")
    check(s.get("kernel_drops") == 3, f"a DROPCOUNT note counts kernel drops: {s.get('kernel_drops')}")
    p = subprocess.run([f"{BUILD}/radalign", "dump", "--can", bad, "--radar", "srr208"],
                       capture_output=True, text=True)
    check("3 bad log lines (1 no_timestamp, 1 bad_direction, 1 can_xl; first at line 2 (no_timestamp), "
          "4 (bad_direction), 5 (can_xl))" in p.stdout, f"text summary names the lines: {p.stdout[-300:]}")

    return TALLY.done()


sys.exit(main())
