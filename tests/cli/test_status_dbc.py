# SPDX-License-Identifier: Apache-2.0
"""The status frame's DBC (systemd/radalign-status.dbc) as a CAN tool sees it.

cantools loads it strictly; every signal's "not available" or "none" code and
its start value lie inside the signal's declared range and have a VAL_ entry
naming them; the angles' not-available code is the UDS one too
(src/diag/uds.h); the message carries GenMsgCycleTime and its BA_DEF_
attributes. Then every state the daemon's encoder produces
(tests/tools/gen_status_frames, the C encoder itself) is decoded by cantools
from the DBC alone and must read back as meant -- a NaN or a missing angle as
"not available", never as a number -- and encodes back, with strict range
checks, to the same bytes. The same for the yaw frame (RadalignYaw, the
status frame's id + 1) from every kind of stored result
(gen_status_frames --yaw): the yaw and its sigma only when measured, the
yaw verdict only for a current result, the status as the README gives it.

usage: test_status_dbc.py BUILD_DIR
"""
import math
import os
import re
import subprocess
import sys

import cantools

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL: " + what)
    return cond


def angle_raw(x, have):
    """The raw value the frame should carry: 0.01 deg rounded half away from
    zero, saturated to +-32767; -32768 when there is none or it is NaN."""
    if not have or math.isnan(x):
        return -32768
    r = math.copysign(math.floor(abs(x * 100.0) + 0.5), x)
    return int(max(-32767, min(32767, r)))


def sigma_raw(x):
    """YawSigma's raw value: 0.01 deg rounded, saturated to 65534; 65535 not available."""
    if math.isnan(x) or x < 0:
        return 65535
    return int(min(65534, math.floor(x * 100.0 + 0.5)))


def yaw_meant(have, validity, has_yaw, yaw_status, yaw, sigma, counter):
    """The yaw frame's raw signals for a stored result as the README's rules give them."""
    measured = have and has_yaw and not math.isnan(yaw)
    status = 3 if not have else 2 if not has_yaw else 0 if measured else 1
    rs = validity if have else 2
    verdict = yaw_status if have and has_yaw and rs == 0 else 3
    return {"Yaw": angle_raw(yaw, measured), "YawSigma": sigma_raw(sigma) if measured else 65535,
            "YawStatus": status, "YawVerdict": verdict, "YawAliveCounter": counter, "YawResultState": rs}


def yaw_frames(tool, y):
    """Every kind of stored result through the C yaw frame, decoded by cantools."""
    out = subprocess.run([tool, "--yaw"], check=True, capture_output=True, text=True).stdout.split("\n")
    lines = [l.split() for l in out if l.strip()]
    check(len(lines) > 300, "gen_status_frames --yaw: only %d frames" % len(lines))
    bad, kinds = [], set()
    for f in lines:
        data = bytes.fromhex(f[0])
        have, validity, has_yaw, ys = (int(x) for x in f[1:5])
        want = yaw_meant(have, validity, has_yaw, ys, float(f[5]), float(f[6]), int(f[7]))
        raw = y.decode(data, decode_choices=False, scaling=False)
        if raw != want:
            bad.append("%s: cantools %s, meant %s" % (f[0], raw, want))
            continue
        named = y.decode(data)
        kinds.add(str(named["YawStatus"]))
        if want["Yaw"] == -32768 and (named["Yaw"] != "not available" or named["YawSigma"] != "not available"):
            bad.append("%s: an unmeasured yaw decodes as %r +- %r" % (f[0], named["Yaw"], named["YawSigma"]))
        try:
            again = y.encode(named, strict=True)
        except Exception as e:
            bad.append("%s: strict encode of %s: %s" % (f[0], named, e))
            continue
        if again != data:
            bad.append("%s: encodes back as %s" % (f[0], again.hex()))
    check(not bad, "%d of %d yaw frames do not round-trip, e.g.:\n  %s" % (len(bad), len(lines), "\n  ".join(bad[:5])))
    check(len(kinds) == 4, "yaw statuses seen: %s" % sorted(kinds))
    print("yaw frames: %d encoded by radalignd's encoder, decoded and re-encoded by cantools (statuses %s)" %
          (len(lines), ", ".join(sorted(kinds))))


def message_attributes(db, m, na_names):
    """The DBC's attributes of message m: its period and send type, the
    attributes' definitions; every code inside the declared range, the
    not-available and none codes named, start values in range."""
    # the period, as tools read it, and the attributes' definitions
    check(m.cycle_time == 100, "GenMsgCycleTime: %r, want 100 (ms)" % m.cycle_time)
    check(m.send_type == "Cyclic", "GenMsgSendType: %r, want Cyclic" % m.send_type)
    defs = db.dbc.attribute_definitions if db.dbc else {}
    for a in ("GenMsgCycleTime", "GenMsgSendType", "GenSigStartValue", "BusType"):
        check(a in defs, "no BA_DEF_ for %s" % a)

    # every code is inside the declared range; the not-available and none
    # codes have a VAL_ name; start values are inside the range too
    for s in m.signals:
        lo, hi = s.minimum, s.maximum
        check(lo is not None and hi is not None, "%s: no declared range" % s.name)
        raws = range(-(1 << (s.length - 1)), 1 << (s.length - 1)) if s.is_signed else range(1 << s.length)
        for raw, name in (s.choices or {}).items():
            phys = s.scale * int(raw) + s.offset
            check(lo - 1e-9 <= phys <= hi + 1e-9, "%s: VAL_ %s %r (%g) outside [%g, %g]" % (s.name, raw, str(name), phys, lo, hi))
            check(int(raw) in raws, "%s: VAL_ %s is no raw value of the signal" % (s.name, raw))
        if s.name in na_names:
            names = {str(v): int(k) for k, v in (s.choices or {}).items()}
            check(na_names[s.name] in names, "%s: no VAL_ entry named %r" % (s.name, na_names[s.name]))
        if s.raw_initial is not None:
            phys = s.scale * s.raw_initial + s.offset
            check(lo - 1e-9 <= phys <= hi + 1e-9, "%s: start value %g outside [%g, %g]" % (s.name, phys, lo, hi))


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    path = os.path.join(ROOT, "systemd", "radalign-status.dbc")
    try:
        db = cantools.database.load_file(path, strict=True)
    except Exception as e:  # any load error is the finding
        check(False, "strict load: %s" % e)
        print("%d passed, %d failed" % (passed, failed))
        return 1
    check(True, "strict load")
    m = db.get_message_by_name("RadalignStatus")

    y = db.get_message_by_name("RadalignYaw")
    check(y.frame_id == m.frame_id + 1 and y.length == 8, "RadalignYaw: id 0x%X, %d bytes; want the status id + 1, 8" %
          (y.frame_id, y.length))
    na_names = {"Pitch": "not available", "Roll": "not available", "Verdict": "none", "ResultState": "none",
                "Detail": "none", "Yaw": "not available", "YawSigma": "not available", "YawStatus": "no result",
                "YawVerdict": "none", "YawResultState": "none"}
    for msg in (m, y):
        message_attributes(db, msg, na_names)

    # the angles start as not available: a receiver that has seen no frame
    # yet has no angle, not 0.0 deg
    for n in ("Pitch", "Roll"):
        check(m.get_signal_by_name(n).raw_initial == -32768, "%s: start value is not the not-available code" % n)
    check(y.get_signal_by_name("Yaw").raw_initial == -32768 and y.get_signal_by_name("YawSigma").raw_initial == 65535,
          "Yaw, YawSigma: start values are not the not-available codes")

    # one not-available code for the angles, in the frame and in UDS
    uds_h = open(os.path.join(ROOT, "src", "diag", "uds.h")).read()
    mm = re.search(r"#define RA_UDS_NA_I16 (0x[0-9A-Fa-f]+)", uds_h)
    if check(mm is not None, "no RA_UDS_NA_I16 in src/diag/uds.h"):
        v = int(mm.group(1), 16)
        v = v - 0x10000 if v >= 0x8000 else v
        na = {str(c): int(k) for k, c in m.get_signal_by_name("Pitch").choices.items()}.get("not available")
        check(v == na, "UDS not-available int16 %d, the DBC's %r: not the same code" % (v, na))
        na = {str(c): int(k) for k, c in y.get_signal_by_name("Yaw").choices.items()}.get("not available")
        check(v == na, "UDS not-available int16 %d, the yaw's %r: not the same code" % (v, na))
    mm = re.search(r"#define RA_UDS_NA_U16 (0x[0-9A-Fa-f]+)", uds_h)
    if check(mm is not None, "no RA_UDS_NA_U16 in src/diag/uds.h"):
        na = {str(c): int(k) for k, c in y.get_signal_by_name("YawSigma").choices.items()}.get("not available")
        check(int(mm.group(1), 16) == na, "UDS not-available uint16 %s, YawSigma's %r" % (mm.group(1), na))

    # every state: C encodes, cantools decodes from the DBC
    tool = os.path.join(build, "tests", "tools", "gen_status_frames")
    out = subprocess.run([tool], check=True, capture_output=True, text=True).stdout.split("\n")
    lines = [l.split() for l in out if l.strip()]
    check(len(lines) > 1000, "gen_status_frames: only %d frames" % len(lines))
    bad = []
    seen_na = 0
    for f in lines:
        data = bytes.fromhex(f[0])
        st, verdict, rok, lok, prog, have = (int(x) for x in f[1:7])
        pitch, roll = float(f[7]), float(f[8])
        detail, counter, rs = int(f[9]), int(f[10]), int(f[11])
        raw = m.decode(data, decode_choices=False, scaling=False)
        want = {"State": st, "Verdict": verdict, "RadarOk": rok, "LidarOk": lok, "Progress": prog,
                "Pitch": angle_raw(pitch, have), "Roll": angle_raw(roll, have), "Detail": detail,
                "AliveCounter": counter, "ResultState": rs}
        if raw != want:
            bad.append("%s: cantools %s, meant %s" % (f[0], raw, want))
            continue
        named = m.decode(data)
        for n in ("Pitch", "Roll"):
            if want[n] == -32768:
                seen_na += 1
                if named[n] != "not available":
                    bad.append("%s: %s decodes as %r, not 'not available'" % (f[0], n, named[n]))
            elif isinstance(named[n], str) or abs(named[n] - want[n] / 100.0) > 1e-9:
                bad.append("%s: %s decodes as %r, want %g" % (f[0], n, named[n], want[n] / 100.0))
        try:
            again = m.encode(named, strict=True)
        except Exception as e:
            bad.append("%s: strict encode of %s: %s" % (f[0], named, e))
            continue
        if again != data:
            bad.append("%s: encodes back as %s" % (f[0], again.hex()))
    check(not bad, "%d of %d frames do not round-trip, e.g.:\n  %s" % (len(bad), len(lines), "\n  ".join(bad[:5])))
    check(seen_na > 100, "only %d not-available angles among the frames" % seen_na)
    print("status frames: %d encoded by radalignd's encoder, decoded and re-encoded by cantools %s" %
          (len(lines), cantools.__version__))
    yaw_frames(tool, y)
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
