#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The workshop routine driven the way a diagnostic tester does it, against
the real radalignd over the kernel's ISO-TP, with python udsoncan as the
tester: extended session, start the routine (mode workshop), then the
simulated session plays live on vcan0 and UDP, the tester polls the routine
until it completes and reads the result, the calibration, the state and the
DTCs, then clears the DTCs (answered 0x78 first). The GPIO line is sampled
from gpio-sim's sysfs while it runs. With --key the daemon guards the
routine and the clear with SecurityAccess: refused (0x33) until unlocked,
a wrong key 0x35, no answer to 0x27 on the functional id, then unlocked
with HMAC-SHA-256(key file, seed). After the routine the tester reads the
identification DIDs and fetches report.json and report.html by
RequestFileTransfer (readFile), TransferData and RequestTransferExit, with
udsoncan's own client, and compares them byte for byte with the files in
the state directory. Prints "N passed, N failed".

usage: uds_daemon.py --iface vcan0 --state-dir DIR --sim CMD... [--gpio-value PATH] [--key FILE]
                     [--func 0x7DF] [--vin VIN --part P --serial S]
"""
import argparse, glob, hashlib, hmac, json, math, os, struct, subprocess, sys, threading, time

import isotp
import udsoncan
from udsoncan.client import Client
from udsoncan.connections import IsoTPSocketConnection
from udsoncan.exceptions import NegativeResponseException
from udsoncan import services

passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL:", what)


class Raw(udsoncan.DidCodec):
    def __init__(self, n):
        self.n = n

    def encode(self, v):
        return v

    def decode(self, b):
        return bytes(b)

    def __len__(self):
        return self.n


RID = 0xF0A1
STATES = {0: "idle", 1: "collecting", 2: "solving", 3: "driving", 4: "done", 5: "fault"}
# The bound on the time to the first answer (the final one or a 0x78) under
# TCG on a loaded 2-core host; natively the daemon answers within P2 (50 ms).
# Before the core worker (#13): 114 ms median, 329-772 ms worst while collecting.
UDS_BOUND_S = float(__import__("os").environ.get("RA_VM_UDS_BOUND_S", "0.25"))
lat = {}


def probe(c, req=bytes([0x22, 0xA1, 0x02])):
    """One raw request: the time to its first answer (final or 0x78) and the
    final answer (after any 0x78s)."""
    c.conn.empty_rxqueue()
    t = time.monotonic()
    c.conn.send(req)
    r = c.conn.wait_frame(timeout=10)
    dt = time.monotonic() - t
    while r and len(r) >= 3 and r[0] == 0x7F and r[2] == 0x78:
        r = c.conn.wait_frame(timeout=10)
    return dt, r


def sample(c, where=None):
    dt, r = probe(c)
    if where is None:
        where = STATES.get(r[3], "?") if r and r[0] == 0x62 and len(r) > 3 else "?"
    lat.setdefault(where, []).append(dt)
    return r


def latency_report():
    worst = 0
    for k, v in sorted(lat.items()):
        v = sorted(v)
        print("vm: UDS latency %-12s %3d requests, median %4.0f ms, worst %4.0f ms" % (k, len(v), v[len(v) // 2] * 1e3, v[-1] * 1e3))
        worst = max(worst, v[-1])
    check(worst <= UDS_BOUND_S, "every request answered (or 0x78) within %.0f ms: worst %.0f ms" % (UDS_BOUND_S * 1e3, worst * 1e3))


def security_refused(c, a, key):
    """Locked: the routine's start 0x33; a wrong key 0x35; 0x27 on the
    functional id unanswered; then unlocked with the right key."""
    try:
        c.start_routine(RID, data=bytes([1]))
        check(False, "the routine started without SecurityAccess")
    except NegativeResponseException as e:
        check(e.response.code == 0x33, "locked start: NRC 0x%02X, want 0x33 (securityAccessDenied)" % e.response.code)
    seed = c.request_seed(1).service_data.seed
    check(len(seed) == 16 and any(seed), "a 16-byte seed: %s" % seed.hex())
    try:
        c.send_key(2, bytes(32))
        check(False, "a wrong key was accepted")
    except NegativeResponseException as e:
        check(e.response.code == 0x35, "wrong key: NRC 0x%02X, want 0x35 (invalidKey)" % e.response.code)
    fa = isotp.Address(isotp.AddressingMode.Normal_11bits, txid=a.func, rxid=a.resp)
    fs = isotp.socket()
    fs.bind(a.iface, fa)
    c.conn.empty_rxqueue()
    fs.send(bytes([0x27, 0x01]))
    r = c.conn.wait_frame(timeout=1.0)
    check(r is None, "functional 27 01 unanswered: %s" % (r.hex() if r else None))
    fs.close()
    r = c.unlock_security_access(1)
    check(r.positive, "unlocked with HMAC-SHA-256(key file, seed)")
    seed = c.request_seed(1).service_data.seed
    check(seed == bytes(16), "unlocked: a seed of zeros: %s" % seed.hex())


def fetch(c, name):
    """name by 0x38 readFile, 0x36 blocks (counter from 1, wrapping), 0x37."""
    r = c.request_file_transfer(services.RequestFileTransfer.ModeOfOperation.ReadFile, name)
    size, block = r.service_data.filesize.uncompressed, r.service_data.max_length
    check(block == 0x0FFF and r.service_data.filesize.compressed == size, "0x38 %s: %d bytes, blocks of %d" % (name, size, block))
    data, seq = b"", 1
    while len(data) < size:
        got = c.transfer_data(seq).service_data.parameter_records
        if not got:
            break
        data += got
        seq = (seq + 1) & 0xFF
    c.request_transfer_exit()
    return data


def report_checks(c, a):
    """The identification DIDs, and the newest routine's report fetched whole."""
    d = c.read_data_by_identifier([0xF190, 0xF18C, 0xF187, 0xF189, 0xF195]).service_data.values
    check(d[0xF190] == a.vin and d[0xF18C] == a.serial and d[0xF187] == a.part, "identification DIDs %s" % d)
    check(d[0xF195] == "radalign " + d[0xF189], "F195 %r is 'radalign ' + F189 %r" % (d[0xF195], d[0xF189]))
    dirs = sorted(glob.glob(a.state_dir + "/reports/routine-*"))
    check(len(dirs) == 1, "one routine, one report directory: %s" % dirs)
    for name in ("report.json", "report.html"):
        t0 = time.time()
        got = fetch(c, name)
        want = open(os.path.join(dirs[-1], name), "rb").read() if dirs else b""
        check(got == want, "%s fetched by 0x38: %d bytes, byte for byte the file's %d" % (name, len(got), len(want)))
        print("tester: %s fetched, %d bytes in %.1f s" % (name, len(got), time.time() - t0))
    for bad in ("../result.json", "result.json", "/report.json"):
        try:
            c.request_file_transfer(services.RequestFileTransfer.ModeOfOperation.ReadFile, bad)
            check(False, "0x38 %r was served" % bad)
        except NegativeResponseException as e:
            check(e.response.code == 0x31, "0x38 %r: NRC 0x%02X, want 0x31" % (bad, e.response.code))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--iface", default="vcan0")
    ap.add_argument("--req", type=lambda s: int(s, 0), default=0x7B0)
    ap.add_argument("--resp", type=lambda s: int(s, 0), default=0x7B8)
    ap.add_argument("--state-dir", required=True)
    ap.add_argument("--gpio-value")
    ap.add_argument("--timeout", type=float, default=240)
    ap.add_argument("--key")
    ap.add_argument("--func", type=lambda s: int(s, 0), default=0x7DF)
    ap.add_argument("--vin", default="")
    ap.add_argument("--part", default="")
    ap.add_argument("--serial", default="")
    ap.add_argument("--sim", nargs=argparse.REMAINDER, required=True)
    a = ap.parse_args()

    addr = isotp.Address(isotp.AddressingMode.Normal_11bits, txid=a.req, rxid=a.resp)
    conn = IsoTPSocketConnection(a.iface, addr)
    conn.tpsock.set_opts(txpad=0xCC)
    cfg = dict(udsoncan.configs.default_client_config)
    cfg["data_identifiers"] = {0xA100: Raw(18), 0xA101: Raw(24), 0xA102: Raw(6), 0xF195: udsoncan.AsciiCodec(14),
                               0xF189: udsoncan.AsciiCodec(5), 0xF190: udsoncan.AsciiCodec(17),
                               0xF18C: udsoncan.AsciiCodec(len(a.serial)), 0xF187: udsoncan.AsciiCodec(len(a.part))}
    key = open(a.key, "rb").read() if a.key else None
    cfg["security_algo"] = lambda level, seed, params: hmac.new(key, seed, hashlib.sha256).digest()
    cfg["request_timeout"] = 30
    cfg["p2_timeout"] = 10         # TCG on a loaded machine is slow: not the 50 ms P2 the daemon announces
    cfg["use_server_timing"] = False
    cfg["exception_on_negative_response"] = True
    with Client(conn, config=cfg) as c:
        # before the routine: default session refuses it
        try:
            c.start_routine(RID, data=bytes([1]))
            check(False, "routine start in the default session was accepted")
        except NegativeResponseException as e:
            check(e.response.code == 0x7F, "default session: NRC 0x%02X, want 0x7F" % e.response.code)
        r = c.change_session(3)
        check(r.positive, "extended session")
        st = c.read_data_by_identifier(0xA102).service_data.values[0xA102]
        check(st[0] in (0, 4, 5), "state before the session: %s (idle, done or fault)" % st.hex())
        # the session starts to play; the routine starts once both sensors stream
        sim = subprocess.Popen(a.sim)
        t0 = time.time()
        while time.time() - t0 < 60:
            st = c.read_data_by_identifier(0xA102).service_data.values[0xA102]
            if st[5] & 3 == 3:
                break
            time.sleep(0.1)
        check(st[5] & 3 == 3, "both sensors seen streaming: %s" % st.hex())
        if st[5] & 3 != 3:
            sim.kill()
            print("%d passed, %d failed" % (passed, failed))
            return 1
        if key:
            security_refused(c, a, key)
        r = c.start_routine(RID, data=bytes([1]))
        check(r.positive, "workshop routine started")
        try:
            c.start_routine(RID, data=bytes([1]))
            check(False, "a second start was accepted")
        except NegativeResponseException as e:
            check(e.response.code == 0x24, "second start: NRC 0x%02X, want 0x24 (requestSequenceError)" % e.response.code)
        st = c.read_data_by_identifier(0xA102).service_data.values[0xA102]
        check(st[0] == 1 and st[1] == 1 and st[2] == 1, "collecting, running, workshop: %s" % st.hex())

        # the session plays while the tester polls (which keeps its session) and samples the GPIO
        seen = set()
        t0 = time.time()
        last = None
        states = set()
        while time.time() - t0 < a.timeout:
            r = c.get_routine_result(RID)
            rec = r.service_data.routine_status_record
            last = rec
            states.add(c.read_data_by_identifier(0xA102).service_data.values[0xA102][0])
            for _ in range(3):
                sample(c)
            if a.gpio_value:
                for _ in range(4):
                    seen.add(open(a.gpio_value).read().strip())
                    time.sleep(0.12)
            else:
                time.sleep(0.5)
            if rec[0] in (2, 3, 4):
                break
        print("vm: the routine ended %.0f s after its start" % (time.time() - t0))
        check(last is not None and last[0] == 2, "routine completed: record %s (state, progress, detail, verdict...)" % (last.hex() if last else None))
        check(last is not None and last[1] == 100, "progress 100%")
        check({1, 3} <= states, "saw collecting and driving: %s" % sorted(states))
        if a.gpio_value:
            check(seen == {"0", "1"}, "the status line blinked while the routine ran: %s" % sorted(seen))
            time.sleep(0.5)
            v = open(a.gpio_value).read().strip()
            check(v == "0", "status line off after a FAIL: %s" % v)

        if last is None or last[0] != 2:
            sim.kill()
            print("%d passed, %d failed" % (passed, failed + 1))
            return 1
        # the checks below run while the session's last seconds (the drive
        # beyond the daemon's window) still play, so the sensors stream
        # through the DTC clear; the clear needs the session and the unlock
        # (again, had S3 taken them)
        check(c.change_session(3).positive, "extended session again")
        if key:
            check(c.unlock_security_access(1).positive, "unlocked again")
        res = json.load(open(a.state_dir + "/result.json"))
        d = c.read_data_by_identifier([0xA100, 0xA101, 0xF195]).service_data.values
        verdict, pitch, roll, sp, sr, npos, nground, t, validity = struct.unpack(">BhhHHHHIB", d[0xA100])
        check(validity == 0 and res.get("validity", "current") == "current", "DID A100 validity %d (current)" % validity)
        check(verdict == 1 and verdict == res["verdict"], "DID A100 verdict %d (FAIL), stored %d" % (verdict, res["verdict"]))
        check(abs(pitch / 100 - res["pitch_deg"]) <= 0.006 and abs(roll / 100 - res["roll_deg"]) <= 0.006,
              "DID pitch/roll %.2f/%.2f vs stored %.3f/%.3f" % (pitch / 100, roll / 100, res["pitch_deg"], res["roll_deg"]))
        check(abs(pitch / 100 - 4.8) < 3 * sp / 100 + 0.3, "pitch %.2f near the truth 4.8 (sigma %.2f)" % (pitch / 100, sp / 100))
        check(npos == res["n_poses"] and nground == res["n_ground"] and t == res["time"], "DID counts and time")
        cal = struct.unpack(">6i", d[0xA101])
        want = [res["calibration"][k] * 1e4 for k in range(3)] + [math.degrees(res["calibration"][k]) * 1e3 for k in range(3, 6)]
        check(all(abs(x - w) <= 0.5 for x, w in zip(cal, want)), "DID A101 calibration %s vs %s" % (cal, want))
        check(d[0xF195].startswith("radalign 0."), "DID F195 version %r" % d[0xF195])
        print("tester: FAIL pitch %+.2f roll %+.2f (sigma %.2f/%.2f), %d poses, %d drive revolutions" % (pitch / 100, roll / 100, sp / 100, sr / 100, npos, nground))

        r = c.get_dtc_by_status_mask(0x09)
        codes = {dt.id: dt.status.get_byte_as_int() for dt in r.service_data.dtcs}
        check(len(codes) >= 1, "confirmed DTCs after a FAIL: %s" % {hex(k): v for k, v in codes.items()})
        stored = json.load(open(a.state_dir + "/dtc.json"))["status"]
        check(stored[0] & 0x09 == 0x09, "dtc.json: misaligned failed and confirmed %s" % stored)
        dt, r = probe(c, bytes([0x14, 0xFF, 0xFF, 0xFF]))
        lat.setdefault("clear", []).append(dt)
        check(r == bytes([0x54]), "ClearDiagnosticInformation (after 0x78): %s" % (r.hex() if r else None))
        for _ in range(10):
            sample(c)
        latency_report()
        r = c.get_dtc_by_status_mask(0x09)
        after = {dt.id: dt.status.get_byte_as_int() for dt in r.service_data.dtcs}
        # a condition that still holds is set again at once (#13): the stored result
        # is a current FAIL, so "misaligned" (the first DTC) is failed and confirmed
        # again; nothing else is
        check(list(after) == [0x5A1078] and after[0x5A1078] & 0x09 == 0x09,
              "after clearing, only the misaligned DTC is confirmed again: %s" % {hex(k): v for k, v in after.items()})
        stored = json.load(open(a.state_dir + "/dtc.json"))["status"]
        # the others cleared: no testFailed, confirmed or failed-since-clear bit (a
        # sensor test that has run again since may have cleared the not-completed bits)
        check(stored[0] == 0x2F and all(s & 0x29 == 0 for s in stored[1:]), "dtc.json after the clear: %s" % stored)
        report_checks(c, a)
        c.conn.empty_rxqueue()
        c.conn.send(bytes([0x22, 0x12, 0x34]))
        resp = c.conn.wait_frame(timeout=5)
        check(resp == bytes([0x7F, 0x22, 0x31]), "unknown DID: %s, want 7f2231" % (resp.hex() if resp else None))
        r = c.change_session(1)
        check(r.positive, "back to the default session")
        sim.wait(timeout=120)
        check(sim.returncode == 0, "simulate --live exit status %s" % sim.returncode)
        print("vm: the session ended %.0f s after the routine's start" % (time.time() - t0))
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
