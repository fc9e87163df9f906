#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""A UDS tester for radalign's diagnostic server, written against python
udsoncan 1.26.1 over the kernel's ISO-TP socket (can-isotp 2.0.7), plus one
request through can-utils' isotpsend/isotprecv as a second, independent
client. Run inside the VM tier (tests/vm/guest_uds.sh).

It switches session, sends TesterPresent, starts the alignment routine, polls
its results until it completes, reads every DID, reads DTCs by status mask,
clears them, and sends malformed and out-of-order requests expecting exactly
the right negative responses; functional requests that must stay unanswered;
S3. Prints "N passed, N failed".

usage: uds_tester.py --iface vcan0 [--req 0x7B0] [--resp 0x7B8] [--func 0x7DF]
                     --profile engine|daemon [--expect KEY=VALUE[:TOL]]... [-v]

A profile says what the server behind the ids is expected to answer (see
class Profile); --expect overrides one expected value of the result, e.g.
--expect verdict=FAIL --expect pitch_deg=4.8:0.3. Keys: verdict, pitch_deg,
roll_deg, pitch_sigma_deg, roll_sigma_deg, n_poses, n_ground, result_time,
p_x_m, p_y_m, p_z_m, theta_z_deg, theta_y_deg, theta_x_deg, sw_version (a
regular expression).
"""
import argparse
import logging
import re
import shutil
import struct
import subprocess
import sys
import time

import isotp
import udsoncan
from udsoncan.client import Client
from udsoncan.connections import IsoTPSocketConnection
from udsoncan.exceptions import NegativeResponseException

# ---- the server's wire formats (doc-snippets/uds.md) ----
RID = 0xF0A1
DID_RESULT, DID_CALIB, DID_STATE, DID_SESSION, DID_VERSION = 0xA100, 0xA101, 0xA102, 0xF186, 0xF195
MODE_WORKSHOP, MODE_DRIVE_ONLY, MODE_SELFTEST = 1, 2, 3
R_NOT_STARTED, R_RUNNING, R_COMPLETED, R_ABORTED, R_FAILED = range(5)
VERDICTS = {"PASS": 0, "FAIL": 1, "INCONCLUSIVE": 2, "NONE": 0xFF}
DETAIL_STOPPED = 10
DTCS = {0x5A1078: "C1A10-78 misaligned", 0x5A1054: "C1A10-54 not calibrated", 0x5A1097: "C1A10-97 target not seen",
        0xDA1287: "U1A12-87 LiDAR missing", 0xDA1187: "U1A11-87 radar missing"}
# not available: int16 0x8000 (read signed: -32768, the status frame's too), uint16 0xFFFF, int32 0x7FFFFFFF
NA16, NAU16, NA32 = -0x8000, 0xFFFF, 0x7FFFFFFF


class Struct(udsoncan.DidCodec):
    """A fixed-size big-endian record, decoded to a tuple."""

    def __init__(self, fmt):
        self.fmt = fmt

    def encode(self, *values):
        return struct.pack(self.fmt, *values)

    def decode(self, payload):
        return struct.unpack(self.fmt, payload)

    def __len__(self):
        return struct.calcsize(self.fmt)


class Rest(udsoncan.DidCodec):
    """The rest of the response as ASCII (the software version)."""

    def encode(self, s):
        return s.encode("ascii")

    def decode(self, payload):
        return payload.decode("ascii")

    def __len__(self):
        raise udsoncan.DidCodec.ReadAllRemainingData


DID_CONFIG = {
    DID_RESULT: Struct(">BhhHHHHIB"),  # verdict, pitch, roll, σ pitch, σ roll (0.01°), poses, ground, unix s, validity
    DID_CALIB: Struct(">6i"),         # p_x p_y p_z (0.1 mm), θz θy θx (0.001°)
    DID_STATE: Struct(">6B"),         # daemon state, routine state, mode, progress %, detail, sensors ok bits
    DID_SESSION: Struct(">B"),
    DID_VERSION: Rest(),
    0x1234: Struct(">B"),             # not the server's: for the 0x31 test through udsoncan
}


def centi(v, na=NA16):
    return None if v == na else v / 100.0


def decode_record(rec):
    """requestRoutineResults' routineStatusRecord, 12 bytes."""
    st, prog, detail, verdict, pitch, roll, sp, sr = struct.unpack(">BBBBhhHH", rec)
    return dict(state=st, progress=prog, detail=detail, verdict=verdict, pitch_deg=centi(pitch), roll_deg=centi(roll),
                pitch_sigma_deg=centi(sp, NAU16), roll_sigma_deg=centi(sr, NAU16))


# ---- profiles: what the server is expected to answer ----
class Profile:
    """Expectations for one kind of server. None: not checked (only the
    format and internal consistency are)."""
    name = "base"
    routine_mode = MODE_WORKSHOP   # the mode the tester starts
    refused_modes = {}             # mode -> the NRC a start in it gets
    fresh = True                   # no routine has run: results/stop before start get 0x24
    polls_to_complete = None       # exact number of result polls until completed
    poll_interval_s = 0.2
    poll_timeout_s = 60.0
    result = {}                    # expected result values: key -> (value, tolerance)
    calibration = {}               # p_x_m ... theta_x_deg -> (value, tolerance)
    state_after = None             # expected DID 0xA102 after completion (6-tuple)
    sw_version = r".+"
    dtcs_after = None              # {code: status} once the routine completed
    first_clear_min_78 = None      # the first clear answers 0x78 at least this often
    s3_s = 5.0                     # check S3 with this timeout (None: skip)

    def check_extra(self, t, data):
        """Profile-specific checks after the main run; data has what was read."""


class EngineProfile(Profile):
    """tests/vm/uds_serve: the engine over ISO-TP with a scripted status."""
    name = "engine"
    refused_modes = {MODE_SELFTEST: 0x22}
    polls_to_complete = 4
    poll_interval_s = 0.05
    result = dict(verdict=(VERDICTS["FAIL"], 0), pitch_deg=(4.87, 0.001), roll_deg=(-0.84, 0.001),
                  pitch_sigma_deg=(0.27, 0.001), roll_sigma_deg=(0.09, 0.001), n_poses=(34, 0), n_ground=(120, 0),
                  result_time=(1700000000, 0))
    calibration = dict(p_x_m=(0.1234, 1e-4), p_y_m=(-0.4321, 1e-4), p_z_m=(0.25, 1e-4), theta_z_deg=(1.5, 1e-3),
                       theta_y_deg=(-0.25, 1e-3), theta_x_deg=(90.0, 1e-3))
    state_after = (4, R_COMPLETED, MODE_WORKSHOP, 100, 0, 3)   # done, completed, workshop, 100 %, none, both ok
    sw_version = r"radalign-uds_serve 1\.0"
    dtcs_after = {0x5A1078: 0x2F, 0x5A1054: 0x2E, 0x5A1097: 0x00, 0xDA1287: 0x00, 0xDA1187: 0x00}
    first_clear_min_78 = 2   # uds_serve completes it after 4.5 s: 0x78 at once and again at 4 s


class DaemonProfile(Profile):
    """radalignd. Its expectations are for the daemon's author to fill in
    once the daemon exists (the routine's real duration, mode, result)."""
    name = "daemon"
    fresh = False
    poll_interval_s = 1.0
    poll_timeout_s = 300.0


PROFILES = {p.name: p for p in (EngineProfile(), DaemonProfile())}


# ---- checks ----
class Tally:
    def __init__(self, verbose):
        self.passed = self.failed = 0
        self.verbose = verbose
        self.section = ""

    def check(self, cond, what):
        if cond:
            self.passed += 1
            if self.verbose:
                print("ok   %s: %s" % (self.section, what))
        else:
            self.failed += 1
            print("FAIL %s: %s" % (self.section, what))
        return cond

    def near(self, got, want, tol, what):
        ok = got is not None and abs(got - want) <= tol
        return self.check(ok, "%s = %s (want %s ± %s)" % (what, got, want, tol))


def hexs(b):
    return " ".join("%02X" % x for x in b) if b else "(nothing)"


class Tester:
    def __init__(self, a, profile, t):
        self.a, self.p, self.t = a, profile, t
        self.n78 = 0
        self.data = {}

    def address(self, txid, rxid):
        eff = txid > 0x7FF or rxid > 0x7FF
        mode = isotp.AddressingMode.Normal_29bits if eff else isotp.AddressingMode.Normal_11bits
        return isotp.Address(mode, txid=txid, rxid=rxid)

    def connection(self, txid):
        sock = isotp.socket(timeout=0.1)
        if self.a.padding is not None:
            sock.set_opts(txpad=self.a.padding)
        conn = IsoTPSocketConnection(self.a.iface, self.address(txid, self.a.resp), tpsock=sock)
        return conn

    def client(self, conn):
        cfg = dict(udsoncan.configs.default_client_config)
        cfg["data_identifiers"] = DID_CONFIG
        cfg["request_timeout"] = 15.0
        # the VM runs under TCG: the 50 ms P2 the server announces is checked
        # below but not used as the client's timeout
        cfg["use_server_timing"] = False
        cfg["p2_timeout"] = 2.0
        cfg["p2_star_timeout"] = 6.0
        cfg["standard_version"] = 2013
        cfg["nrc78_callback"] = self.on_78
        return Client(conn, config=cfg)

    def on_78(self):
        self.n78 += 1

    # raw exchanges, for exact bytes and for requests udsoncan will not make
    def raw(self, conn, req, want, what, wait=2.0):
        conn.empty_rxqueue()
        conn.send(bytes.fromhex(req))
        got = conn.wait_frame(timeout=wait if want else 0.8)
        wantb = bytes.fromhex(want) if want else None
        return self.t.check(got == wantb, "%s: %s -> %s (want %s)" % (what, req, hexs(got), hexs(wantb)))

    def nrc(self, fn, code, what):
        try:
            fn()
        except NegativeResponseException as e:
            return self.t.check(e.response.code == code, "%s: NRC 0x%02X (want 0x%02X)" % (what, e.response.code, code))
        except Exception as e:  # a timeout or an invalid response is a failure too
            return self.t.check(False, "%s: %s: %s (want NRC 0x%02X)" % (what, type(e).__name__, e, code))
        return self.t.check(False, "%s: positive response (want NRC 0x%02X)" % (what, code))

    def attempt(self, fn, what):
        try:
            return fn()
        except Exception as e:
            self.t.check(False, "%s: %s: %s" % (what, type(e).__name__, e))
            return None

    # ---- the steps ----
    def default_session(self, c, conn):
        t = self.t
        t.section = "default session"
        v = self.attempt(lambda: c.read_data_by_identifier_first(DID_SESSION), "read 0xF186")
        t.check(v == (1,), "active session 0x01 at start (%s)" % (v,))
        self.raw(conn, "31 01 F0 A1 01", "7F 31 7F", "routine in the default session")
        self.raw(conn, "31 03 F0 A1", "7F 31 7F", "results in the default session")
        # malformed
        self.raw(conn, "10", "7F 10 13", "session control without a session")
        self.raw(conn, "10 03 00", "7F 10 13", "session control too long")
        self.raw(conn, "10 02", "7F 10 12", "programming session")
        self.raw(conn, "3E 00 00", "7F 3E 13", "TesterPresent too long")
        self.raw(conn, "3E 05", "7F 3E 12", "TesterPresent unknown sub-function")
        self.raw(conn, "11 01", "7F 11 11", "ECUReset: service not supported")
        self.raw(conn, "85 02", "7F 85 11", "ControlDTCSetting: service not supported")
        self.raw(conn, "22 A1", "7F 22 13", "DID cut short")
        self.raw(conn, "19 03", "7F 19 12", "ReadDTCInformation 0x03")
        self.raw(conn, "19 02", "7F 19 13", "ReadDTCInformation 0x02 without a mask")
        self.raw(conn, "14 FF FF", "7F 14 13", "clear with a 2-byte group")
        self.nrc(lambda: c.read_data_by_identifier(0x1234), 0x31, "unknown DID through udsoncan")
        self.nrc(lambda: c.clear_dtc(0x123456), 0x31, "clear an unknown DTC")

    def extended_session(self, c, conn):
        t = self.t
        t.section = "session"
        r = self.attempt(lambda: c.change_session(3), "extended session")
        if r is not None:
            sd = r.service_data
            t.check(sd.session_echo == 3, "session echo 0x03")
            t.near(sd.p2_server_max, 0.050, 1e-9, "P2server_max (s)")
            t.near(sd.p2_star_server_max, 5.0, 1e-9, "P2*server_max (s)")
        v = self.attempt(lambda: c.read_data_by_identifier_first(DID_SESSION), "read 0xF186")
        t.check(v == (3,), "active session 0x03 (%s)" % (v,))
        t.section = "TesterPresent"
        r = self.attempt(lambda: c.tester_present(), "TesterPresent")
        t.check(r is not None and r.positive, "TesterPresent positive")
        self.raw(conn, "3E 00", "7E 00", "TesterPresent bytes")
        self.raw(conn, "3E 80", None, "TesterPresent with the suppress bit: no response")
        with c.suppress_positive_response:
            t.check(self.attempt(lambda: c.tester_present(), "suppressed TesterPresent") is None,
                    "udsoncan's suppressed TesterPresent")

    def routine(self, c, conn):
        t, p = self.t, self.p
        t.section = "routine"
        self.raw(conn, "31 04 F0 A1", "7F 31 12", "unknown routine control type")
        self.raw(conn, "31 01 12 34 01", "7F 31 31", "unknown routine")
        self.raw(conn, "31 01 F0 A1", "7F 31 13", "start without a mode")
        self.raw(conn, "31 01 F0 A1 07", "7F 31 31", "start with an unknown mode")
        self.raw(conn, "31 02 F0 A1", "7F 31 24", "stop before a start")
        if p.fresh:
            self.nrc(lambda: c.get_routine_result(RID), 0x24, "results before a start")
        for mode, code in p.refused_modes.items():
            self.nrc(lambda: c.start_routine(RID, bytes([mode])), code, "start in mode %d" % mode)
        r = self.attempt(lambda: c.start_routine(RID, bytes([p.routine_mode])), "start")
        t.check(r is not None and r.service_data.control_type_echo == 1 and r.service_data.routine_id_echo == RID,
                "start echoed")
        self.nrc(lambda: c.start_routine(RID, bytes([p.routine_mode])), 0x24, "start while running")
        polls, last_prog, rec = 0, -1, None
        t0 = time.monotonic()
        while time.monotonic() - t0 < p.poll_timeout_s:
            r = self.attempt(lambda: c.get_routine_result(RID), "results")
            if r is None:
                break
            polls += 1
            raw = r.service_data.routine_status_record
            if not t.check(len(raw) == 12, "record of 12 bytes (%d)" % len(raw)):
                break
            rec = decode_record(raw)
            t.check(rec["progress"] >= last_prog and rec["progress"] <= 100, "progress %d after %d" % (
                rec["progress"], last_prog))
            last_prog = rec["progress"]
            if rec["state"] != R_RUNNING:
                break
            if polls % 5 == 0:
                c.tester_present()
            time.sleep(p.poll_interval_s)
        t.check(rec is not None and rec["state"] == R_COMPLETED, "completed (%s after %d polls)" % (rec, polls))
        if p.polls_to_complete is not None:
            t.check(polls == p.polls_to_complete, "completed on poll %d (want %d)" % (polls, p.polls_to_complete))
        self.data["record"] = rec
        if rec:
            t.check(rec["progress"] == 100, "progress 100 %")
            t.check(rec["verdict"] in (0, 1, 2), "a verdict: %d" % rec["verdict"])
            for k in ("verdict", "pitch_deg", "roll_deg", "pitch_sigma_deg", "roll_sigma_deg"):
                if k in p.result:
                    t.near(rec[k], *p.result[k], "record " + k)
        self.raw(conn, "31 02 F0 A1", "7F 31 24", "stop after completion")

    def dids(self, c, conn):
        t, p = self.t, self.p
        t.section = "DIDs"
        res = self.attempt(lambda: c.read_data_by_identifier_first(DID_RESULT), "read 0xA100")
        cal = self.attempt(lambda: c.read_data_by_identifier_first(DID_CALIB), "read 0xA101")
        sta = self.attempt(lambda: c.read_data_by_identifier_first(DID_STATE), "read 0xA102")
        ver = self.attempt(lambda: c.read_data_by_identifier_first(DID_VERSION), "read 0xF195")
        ses = self.attempt(lambda: c.read_data_by_identifier_first(DID_SESSION), "read 0xF186")
        allv = self.attempt(lambda: c.read_data_by_identifier([DID_RESULT, DID_CALIB, DID_STATE, DID_SESSION, DID_VERSION]),
                            "all DIDs in one request")
        if allv is not None:
            v = allv.service_data.values
            t.check(v.get(DID_RESULT) == res and v.get(DID_CALIB) == cal and v.get(DID_STATE) == sta and
                    v.get(DID_VERSION) == ver and v.get(DID_SESSION) == ses, "one request reads what five do")
        self.data.update(result=res, calib=cal, state=sta, version=ver)
        if res:
            d = dict(verdict=res[0], pitch_deg=centi(res[1]), roll_deg=centi(res[2]), pitch_sigma_deg=centi(res[3], NAU16),
                     roll_sigma_deg=centi(res[4], NAU16), n_poses=res[5], n_ground=res[6], result_time=res[7])
            t.check(res[8] == 0, "DID A100 validity 0x%02X (current)" % res[8])
            rec = self.data.get("record")
            if rec:
                t.check(all(d[k] == rec[k] for k in ("verdict", "pitch_deg", "roll_deg", "pitch_sigma_deg",
                                                     "roll_sigma_deg")), "result DID agrees with the routine record")
            for k, (want, tol) in p.result.items():
                t.near(d[k], want, tol, "result " + k)
        if cal:
            names = ("p_x_m", "p_y_m", "p_z_m", "theta_z_deg", "theta_y_deg", "theta_x_deg")
            vals = [None if x == NA32 else x / 1e4 for x in cal[:3]] + [None if x == NA32 else x / 1e3 for x in cal[3:]]
            for k, v in zip(names, vals):
                if k in p.calibration:
                    t.near(v, *p.calibration[k], "calibration " + k)
        if sta:
            t.check(sta[1] == R_COMPLETED and sta[3] == 100 and sta[5] & ~3 == 0, "state DID: %s" % (sta,))
            if p.state_after is not None:
                t.check(tuple(sta) == p.state_after, "state DID %s (want %s)" % (sta, p.state_after))
        t.check(ses == (3,), "session DID 0x03")
        t.check(ver is not None and re.fullmatch(p.sw_version, ver) is not None, "software version %r" % ver)
        self.raw(conn, "22 12 34 F1 86", "62 F1 86 03", "an unknown DID among known ones is left out")

    def dtcs(self, c, conn):
        t, p = self.t, self.p
        t.section = "DTCs"
        sup = self.attempt(lambda: c.get_supported_dtc(), "supported DTCs")
        if sup is not None:
            sd = sup.service_data
            t.check(sd.status_availability.get_byte_as_int() == 0x7F, "availability mask 0x7F")
            got = {d.id: d.status.get_byte_as_int() for d in sd.dtcs}
            t.check(set(got) == set(DTCS), "the five DTCs: %s" % {"%06X" % k: "%02X" % v for k, v in got.items()})
            if p.dtcs_after is not None:
                t.check(got == p.dtcs_after, "statuses %s" % {"%06X" % k: "%02X" % v for k, v in got.items()})
            self.data["dtcs"] = got
            for mask in (0x01, 0x08, 0x2F, 0xFF):
                r = self.attempt(lambda: c.get_dtc_by_status_mask(mask), "by mask %02X" % mask)
                n = self.attempt(lambda: c.get_number_of_dtc_by_status_mask(mask), "number by mask %02X" % mask)
                want = {k: v for k, v in got.items() if v & mask}
                if r is not None:
                    t.check({d.id: d.status.get_byte_as_int() for d in r.service_data.dtcs} == want,
                            "by mask %02X: %d DTCs" % (mask, len(want)))
                if n is not None:
                    t.check(n.service_data.dtc_count == len(want) and n.service_data.dtc_format == 0x01,
                            "number by mask %02X: %d, format %d" % (mask, n.service_data.dtc_count,
                                                                   n.service_data.dtc_format))
        t.section = "clear"
        self.n78 = 0
        t0 = time.monotonic()
        r = self.attempt(lambda: c.clear_dtc(0xFFFFFF), "clear all")
        dt = time.monotonic() - t0
        t.check(r is not None and r.positive, "clear all: positive after %.1f s, %d x 0x78" % (dt, self.n78))
        if p.first_clear_min_78 is not None:
            t.check(self.n78 >= p.first_clear_min_78, "0x78 %d times (want >= %d)" % (self.n78, p.first_clear_min_78))
        sup = self.attempt(lambda: c.get_supported_dtc(), "supported DTCs after the clear")
        if sup is not None:
            st = {d.id: d.status.get_byte_as_int() for d in sup.service_data.dtcs}
            t.check(set(st) == set(DTCS) and all(v == 0x50 for v in st.values()), "all 0x50 after the clear: %s" % st)
        r = self.attempt(lambda: c.clear_dtc(0x5A1078), "clear one")
        t.check(r is not None and r.positive, "clear one DTC")
        self.raw(conn, "14 FF FF FF", "54", "clear all again, bytes")

    def stop(self, c, conn):
        t, p = self.t, self.p
        t.section = "stop"
        r = self.attempt(lambda: c.start_routine(RID, bytes([MODE_DRIVE_ONLY])), "start drive only")
        t.check(r is not None, "started again")
        r = self.attempt(lambda: c.stop_routine(RID), "stop")
        t.check(r is not None and r.service_data.control_type_echo == 2, "stop echoed")
        r = self.attempt(lambda: c.get_routine_result(RID), "results after stop")
        if r is not None:
            rec = decode_record(r.service_data.routine_status_record)
            t.check(rec["state"] == R_ABORTED and rec["detail"] == DETAIL_STOPPED, "aborted, stopped: %s" % rec)

    def functional(self):
        t = self.t
        t.section = "functional"
        conn = self.connection(self.a.func)
        with conn:
            conn.open()
            self.raw(conn, "3E 00", "7E 00", "functional TesterPresent answered")
            self.raw(conn, "3E 80", None, "functional TesterPresent, suppressed")
            self.raw(conn, "11 01", None, "functional unknown service: no response")
            self.raw(conn, "22 12 34", None, "functional unknown DID: no response")
            self.raw(conn, "19 03", None, "functional unknown sub-function: no response")
            self.raw(conn, "31 01 12 34 01", None, "functional unknown routine: no response")
            self.raw(conn, "10 03 00", "7F 10 13", "functional wrong length is answered")
            self.raw(conn, "22 F1 86", "62 F1 86 03", "functional read")

    def s3(self, c, conn):
        t, p = self.t, self.p
        t.section = "S3"
        if p.s3_s is None:
            return
        time.sleep(p.s3_s + 1.0)
        self.raw(conn, "22 F1 86", "62 F1 86 01", "default session after S3")
        self.raw(conn, "31 03 F0 A1", "7F 31 7F", "routine unavailable after S3")

    def can_utils(self):
        """One request from can-utils, the answer compared with udsoncan's read."""
        t = self.t
        t.section = "can-utils"
        if not (shutil.which("isotpsend") and shutil.which("isotprecv")):
            t.check(False, "isotpsend/isotprecv not found")
            return
        fmt = lambda i: "%08X" % i if i > 0x7FF else "%03X" % i
        ids = ["-s", fmt(self.a.req), "-d", fmt(self.a.resp)]
        rx = subprocess.Popen(["timeout", "15", "isotprecv"] + ids + [self.a.iface], stdout=subprocess.PIPE, text=True)
        time.sleep(1.5)   # let it bind (TCG is slow)
        subprocess.run(["isotpsend"] + ids + [self.a.iface], input="22 A1 01\n", text=True, timeout=10)
        try:
            out, _ = rx.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            rx.kill()
            out = ""
        cal = self.data.get("calib")
        want = "62 A1 01 " + hexs(struct.pack(">6i", *cal)) if cal else None
        t.check(out.strip().upper() == want, "isotpsend 22 A1 01 -> isotprecv %r (want %r)" % (out.strip(), want))

    def run(self):
        conn = self.connection(self.a.req)
        with conn:
            conn.open()
            c = self.client(conn)
            self.default_session(c, conn)
            self.extended_session(c, conn)
            self.routine(c, conn)
            self.dids(c, conn)
            self.dtcs(c, conn)
            self.stop(c, conn)
            # a second socket on the functional id; this one stays open (both
            # see the single-frame answers, each empties its queue first)
            self.functional()
            self.s3(c, conn)
            self.t.section = "end"
            r = self.attempt(lambda: c.change_session(1), "back to the default session")
            self.t.check(r is not None, "default session")
        self.can_utils()
        self.p.check_extra(self.t, self.data)


def parse_expect(items, profile):
    calib_keys = ("p_x_m", "p_y_m", "p_z_m", "theta_z_deg", "theta_y_deg", "theta_x_deg")
    for it in items:
        k, _, v = it.partition("=")
        if k == "sw_version":
            profile.sw_version = v
            continue
        val, _, tol = v.partition(":")
        val = VERDICTS[val.upper()] if k == "verdict" and val.upper() in VERDICTS else float(val)
        target = profile.calibration if k in calib_keys else profile.result
        target[k] = (val, float(tol) if tol else 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--iface", required=True)
    ap.add_argument("--req", type=lambda s: int(s, 0), default=0x7B0)
    ap.add_argument("--resp", type=lambda s: int(s, 0), default=0x7B8)
    ap.add_argument("--func", type=lambda s: int(s, 0), default=0x7DF)
    ap.add_argument("--padding", type=lambda s: int(s, 0), default=None, help="pad our frames with this byte")
    ap.add_argument("--profile", choices=sorted(PROFILES), required=True)
    ap.add_argument("--expect", action="append", default=[], metavar="KEY=VALUE[:TOL]")
    ap.add_argument("-v", "--verbose", action="store_true")
    a = ap.parse_args()
    logging.basicConfig(level=logging.DEBUG if a.verbose else logging.CRITICAL)
    profile = PROFILES[a.profile]
    profile.result, profile.calibration = dict(profile.result), dict(profile.calibration)
    parse_expect(a.expect, profile)
    t = Tally(a.verbose)
    try:
        Tester(a, profile, t).run()
    except Exception as e:   # whatever broke, it is counted, not a traceback without a result line
        t.check(False, "tester stopped: %s: %s" % (type(e).__name__, e))
    print("%d passed, %d failed" % (t.passed, t.failed))
    return 1 if t.failed else 0


if __name__ == "__main__":
    sys.exit(main())
