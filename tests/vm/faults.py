#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Faults injected on purpose while radalignd runs a live workshop routine
(tests/vm/guest_faults.sh runs this inside the VM, as root, on vcan0):

  full      the state directory (a small tmpfs) fills up
  lidar     the LiDAR stream stops, then resumes
  downup    vcan0 goes down and up
  delete    vcan0 is deleted and created again
  flood     garbage frames flood the radar's CAN ids
  radar     the radar stops, then resumes
  readonly  the state directory is made read-only, then writable again
  kill      kill -9 at random points, 20 times, each followed by a restart

After each: the routine's outcome (31 03), the DTCs (19 0A), the status
frame and result.json are checked against the README, no status frame says
PASS once the stored PASS is superseded, and result.json is always the old
or the new result, never torn. The sensors are played here: the radar's
first seconds of the session looped at the recorded pace, and a trickle
of the LiDAR's data packets (alive, and cheap for the target finder under
TCG). Prints "N passed, N failed".
"""
import argparse, errno, json, os, random, re, shutil, signal, socket, struct, subprocess, sys, threading, time

passed = failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL:", what, flush=True)
    return cond


def say(*a):
    print("faults:", *a, flush=True)


LOST = (errno.ENODEV, errno.ENXIO, errno.EADDRNOTAVAIL, errno.EBADF)


def can_sock(iface):
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind((iface,))
    return s


class Radar(threading.Thread):
    """The session's first seconds of radar frames, looped at their pace.
    A send that fails (interface down, deleted) is dropped; a socket whose
    interface went away is opened again once the interface is back."""

    def __init__(self, log, iface, seconds=3.0):
        super().__init__(daemon=True)
        self.iface, self.on, self.quit, self.sent = iface, True, False, 0
        self.fr = []
        for l in open(log):
            p = l.split()
            if len(p) < 3:
                continue
            cid, data = p[2].split("#")
            t = float(p[0].strip("()"))
            self.fr.append((t, int(cid, 16), bytes.fromhex(data)))
            if t - self.fr[0][0] > seconds:
                break

    def run(self):
        s = None
        while not self.quit:
            base = time.monotonic()
            for t, cid, d in self.fr:
                while time.monotonic() - base < t - self.fr[0][0]:
                    time.sleep(0.003)
                if not self.on or self.quit:
                    continue
                try:
                    if s is None:
                        s = can_sock(self.iface)
                    s.send(struct.pack("=IB3x8s", cid, len(d), d.ljust(8, b"\0")))
                    self.sent += 1
                except OSError as e:
                    if e.errno in LOST or s is None:
                        if s:
                            s.close()
                        s = None


class Lidar(threading.Thread):
    """A trickle of the session's LiDAR data packets (rate per second) to
    the daemon's UDP port: alive for the daemon, one revolution every
    couple of seconds for the target finder."""

    def __init__(self, pcap, port, n=400, rate=100.0):
        super().__init__(daemon=True)
        self.on, self.quit, self.rate, self.port, self.sent = True, False, rate, port, 0
        self.pk = []
        with open(pcap, "rb") as f:
            f.read(24)
            while len(self.pk) < n:
                h = f.read(16)
                if len(h) < 16:
                    break
                cap = struct.unpack("<IIII", h)[2]
                fr = f.read(cap)
                if len(fr) >= 42 + 1206 and fr[12:14] == b"\x08\x00":
                    ihl = (fr[14] & 15) * 4
                    pay = fr[14 + ihl + 8:]
                    if len(pay) == 1206:
                        self.pk.append(pay)

    def run(self):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        i, t = 0, time.monotonic()
        while not self.quit:
            t += 1.0 / self.rate
            time.sleep(max(0, t - time.monotonic()))
            if self.on:
                try:
                    s.sendto(self.pk[i % len(self.pk)], ("127.0.0.1", self.port))
                    self.sent += 1
                except OSError:
                    pass
                i += 1


class Frame:
    def __init__(self, t, d):
        self.t = t
        self.state, self.verdict = d[0] & 15, (d[0] >> 4) & 3
        self.radar_ok, self.lidar_ok = (d[0] >> 6) & 1, (d[0] >> 7) & 1
        self.progress, self.detail = d[1], d[6]
        self.pitch = struct.unpack("<h", d[2:4])[0]
        self.alive, self.rs = d[7] & 15, (d[7] >> 4) & 3

    def __repr__(self):
        return "state %d verdict %d radar %d lidar %d detail %d result-state %d" % (
            self.state, self.verdict, self.radar_ok, self.lidar_ok, self.detail, self.rs)


class Status(threading.Thread):
    """Every status frame (0x5A0) on any CAN interface: bound to none, the
    socket outlives vcan0's removal."""

    def __init__(self):
        super().__init__(daemon=True)
        self.frames, self.lock = [], threading.Lock()
        self.s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        self.s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x5A0, 0x7FF))
        self.s.bind(("",))

    def run(self):
        while True:
            b = self.s.recv(16)
            cid, n = struct.unpack("=IB3x", b[:8])
            if n == 8:
                with self.lock:
                    self.frames.append(Frame(time.monotonic(), b[8:16]))

    def after(self, t):
        with self.lock:
            return [f for f in self.frames if f.t > t]

    def wait(self, pred, timeout, after=None):
        """The first frame after `after` (default: now) for which pred holds."""
        t0 = time.monotonic() if after is None else after
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for f in self.after(t0):
                if pred(f):
                    return f
                t0 = f.t
            time.sleep(0.05)
        return None

    def last(self):
        f = self.wait(lambda f: True, 3)
        return f


class Uds:
    """Raw UDS over the kernel's ISO-TP: the final answer after any 0x78,
    and the time to the first answer."""

    def __init__(self, iface):
        self.iface, self.s = iface, None

    def open(self):
        if self.s:
            self.s.close()
        self.s = socket.socket(socket.AF_CAN, socket.SOCK_DGRAM, socket.CAN_ISOTP)
        self.s.bind((self.iface, 0x7B8, 0x7B0))

    def req(self, b, timeout=8.0):
        for attempt in range(2):
            try:
                if self.s is None:
                    self.open()
                self.s.settimeout(timeout)
                t = time.monotonic()
                self.s.send(bytes(b))
                r = self.s.recv(4096)
                self.dt = time.monotonic() - t
                while len(r) >= 3 and r[0] == 0x7F and r[2] == 0x78:
                    r = self.s.recv(4096)
                return r
            except socket.timeout:
                return None
            except OSError:
                self.s = None  # the interface went away: a new socket
                time.sleep(0.3)
        return None

    def start(self, mode=1):
        self.req([0x10, 0x03])
        return self.req([0x31, 0x01, 0xF0, 0xA1, mode])

    def record(self):
        r = self.req([0x31, 0x03, 0xF0, 0xA1]) or b""
        if r[:1] == b"\x7F":   # the session fell back (S3): once more in the extended one
            self.req([0x10, 0x03])
            r = self.req([0x31, 0x03, 0xF0, 0xA1]) or b""
        return r[4:] if r[:4] == bytes([0x71, 0x03, 0xF0, 0xA1]) else None

    def dtcs(self):
        r = self.req([0x19, 0x0A]) or b""
        if r[:3] != bytes([0x59, 0x0A, 0x7F]):
            return {}
        return {int.from_bytes(r[i:i + 3], "big"): r[i + 3] for i in range(3, len(r) - 3, 4)}


DTC_ORDER = [0x5A1078, 0x5A1054, 0x5A1097, 0xDA1287, 0xDA1187]  # dtc.json's order (src/diag/dtc.c)
LIDAR_MISSING, RADAR_MISSING = 0xDA1287, 0xDA1187


def sh(cmd):
    return subprocess.run(cmd, shell=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout


def read(path):
    try:
        return open(path, "rb").read()
    except OSError:
        return None


def start_daemon(a, cfg, state, log, extra=()):
    f = open(log, "w")
    p = subprocess.Popen([a.daemon, "--config", cfg, "--state-dir", state] + list(extra), stdout=f, stderr=f)
    f.close()
    return p


def wait_ready(p, log, timeout=60):
    end = time.monotonic() + timeout
    while time.monotonic() < end and p.poll() is None:
        if re.search(r"radalignd [0-9.]+: radar on", open(log).read()):
            return True
        time.sleep(0.05)
    return False


def count(log, what):
    return open(log).read().count(what)


class Run:
    def __init__(self, a):
        self.a = a
        self.st = Status()
        self.st.start()
        self.radar = Radar(a.sess + "/radar.log", a.iface)
        self.lidar = Lidar(a.sess + "/lidar.pcap", 2368)
        self.radar.start()
        self.lidar.start()
        self.uds = Uds(a.iface)
        self.sd = a.state
        self.a_cur = read(self.sd + "/result.json")
        self.a_prev = None
        self.superseded = None   # the time the stored PASS became previous: no PASS after it

    def result(self):
        return read(self.sd + "/result.json")

    def dtc_file(self):
        try:
            return json.load(open(self.sd + "/dtc.json"))["status"]
        except (OSError, ValueError, KeyError):
            return None

    def dtc_stored(self, timeout=6):
        """dtc.json catches up with what the daemon reports (19 0A)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            d = self.uds.dtcs()
            if d and self.dtc_file() == [d.get(c) for c in DTC_ORDER]:
                return True
            time.sleep(0.3)
        return False

    def streaming(self, timeout=20):
        return self.st.wait(lambda f: f.radar_ok and f.lidar_ok and f.state in (0, 4), timeout)

    def start_routine(self, what):
        r = self.uds.start(1)
        if r and r[0] == 0x7F and r[2] == 0x22:   # a sensor not seen yet: once more
            time.sleep(1)
            r = self.uds.start(1)
        ok = check(r == bytes([0x71, 0x01, 0xF0, 0xA1]), "%s: workshop routine start: %s" % (what, r.hex() if r else r))
        if self.superseded is None and ok:
            # frames sent before the answer may be read a little after it
            self.superseded = time.monotonic() + 0.3
            self.a_prev = self.result()
            ap, ac = json.loads(self.a_prev or b"{}"), json.loads(self.a_cur)
            check(ap.pop("validity", None) == "previous" and ap == ac,
                  "%s: result.json: the stored PASS marked previous, nothing else changed" % what)
        f = self.st.wait(lambda f: f.state == 1, 5)
        check(f and f.rs == 1 and f.verdict == 3, "%s: collecting, the stored PASS previous, no verdict: %s" % (what, f))
        return ok

    def running(self, what):
        rec = self.uds.record()
        check(rec and rec[0] == 1, "%s: the routine still runs: record %s" % (what, rec.hex() if rec else rec))
        f = self.st.wait(lambda f: True, 3)
        check(f and f.state == 1 and f.radar_ok and f.lidar_ok and f.verdict == 3 and f.rs == 1,
              "%s: status frame: collecting, both sensors, no verdict, previous result: %s" % (what, f))

    def sensor_fault(self, what, which, detail, dtc):
        """which.on = False during a routine: it fails with detail, the
        state is fault, dtc set; back on: done, dtc passes (confirmed stays)."""
        t0 = time.monotonic()
        which.on = False
        f = self.st.wait(lambda f: f.state == 5, 15)
        say("%s: fault after %.1f s: %s" % (what, time.monotonic() - t0, f))
        check(f and f.detail == detail and f.verdict == 3 and f.rs == 1 and
              (f.radar_ok if which is self.lidar else f.lidar_ok) and not (f.lidar_ok if which is self.lidar else f.radar_ok),
              "%s: status frame: fault, detail %d, the other sensor OK, no verdict: %s" % (what, detail, f))
        rec = self.uds.record()
        check(rec and rec[0] == 4 and rec[2] == detail and rec[3] == 0xFF and rec[4:6] == b"\x80\x00",
              "%s: 31 03: failed, detail %d, no verdict, no angles: %s" % (what, detail, rec.hex() if rec else rec))
        d = self.uds.dtcs()
        check(d.get(dtc, 0) & 0x09 == 0x09, "%s: DTC %06X failed and confirmed: %s" % (what, dtc, d))
        check(self.result() == self.a_prev, "%s: result.json the old result, previous, unchanged" % what)
        which.on = True
        f = self.st.wait(lambda f: f.state == 4 and f.radar_ok and f.lidar_ok, 15)
        check(f and f.verdict == 3 and f.rs == 1, "%s: back: done, both sensors, the previous result: %s" % (what, f))
        d = self.uds.dtcs()
        check(d.get(dtc, 0) & 0x09 == 0x08, "%s: back: DTC %06X passes, stays confirmed: %02X" % (what, dtc, d.get(dtc, 0)))

    def iface_fault(self, what, down, up, pause):
        rec = self.uds.record()
        if not (rec and rec[0] == 1):
            self.start_routine(what)
        t0 = time.monotonic()
        sh(down)
        time.sleep(pause)
        sh(up)
        t_up = time.monotonic()
        f = self.st.wait(lambda f: True, 5, after=t_up)
        say("%s: the first status frame %.2f s after the interface came up" % (what, f.t - t_up if f else -1))
        check(f is not None and f.t - t_up < 2.0, "%s: the status frame is back within 2 s" % what)
        self.uds.open()
        f = self.st.wait(lambda f: f.radar_ok and f.lidar_ok, 10, after=t_up)
        check(f is not None, "%s: the radar's frames reach the daemon again" % what)
        fr = self.st.after(t0)
        gap = max(b.t - a.t for a, b in zip(fr, fr[1:]))
        # the radar was away as long as the status frame was (the same bus):
        # within the sensor timeout the routine goes on, beyond it it fails
        # as for a silent radar (README: fault, radar data missing)
        say("%s: status frames: the largest gap %.2f s (the interface away %.1f s; sensor timeout %.1f s)" %
            (what, gap, pause, self.a.sensor_timeout))
        if gap < self.a.sensor_timeout - 0.4:
            self.running(what)
        elif gap > self.a.sensor_timeout + 0.4:
            rec = self.uds.record()
            check(rec and rec[0] == 4 and rec[2] == 8, "%s: away beyond the sensor timeout: failed, radar missing: %s" %
                  (what, rec.hex() if rec else rec))
        else:
            say("%s: the gap is too close to the sensor timeout to say which outcome is due" % what)

    def flood(self):
        what = "flood"
        rec = self.uds.record()
        if not (rec and rec[0] == 1):
            self.start_routine(what)
        self.running(what + " (before)")
        t0 = time.monotonic()
        fl = [subprocess.Popen(["cangen", self.a.iface, "-I", i, "-L", "8", "-D", "r", "-g", g, "-i"])
              for i, g in (("70C", "0.25"), ("70B", "1"))]
        lat = []
        while time.monotonic() - t0 < 3:
            r = self.uds.req([0x22, 0xA1, 0x02], timeout=3)
            lat.append(self.uds.dt if r else 99)
            time.sleep(0.1)
        for p in fl:
            p.terminate()
            p.wait()
        t1 = time.monotonic()
        fr = self.st.after(t0)
        fr = [f for f in fr if f.t <= t1]
        gaps = [b.t - a.t for a, b in zip(fr, fr[1:])]
        say("flood: %.1f s of garbage: %d UDS requests, worst %.0f ms; %d status frames, the largest gap %.0f ms" %
            (t1 - t0, len(lat), max(lat) * 1e3, len(fr), max(gaps) * 1e3 if gaps else -1))
        check(lat and max(lat) <= self.a.uds_bound, "flood: UDS answered within %.0f ms" % (self.a.uds_bound * 1e3))
        check(gaps and max(gaps) <= self.a.gap_bound, "flood: the status frame kept its period")
        check(self.d.poll() is None, "flood: radalignd still runs")
        time.sleep(1)
        self.running(what + " (after)")

    def no_pass(self):
        bad = [f for f in self.st.after(self.superseded or 1e300) if f.verdict == 0 or f.rs == 0]
        check(self.superseded and not bad,
              "no status frame showed the superseded PASS as current: %d did, e.g. %s" % (len(bad), bad[:1]))

    # -- the faults ---------------------------------------------------------

    def full(self):
        fill = self.sd + "/filler"
        n0 = count(self.log, "cannot store the DTCs")
        sh("dd if=/dev/zero of=%s bs=4k 2>/dev/null; sync" % fill)
        say("full: %s" % sh("df -k %s | tail -1" % self.sd).strip())
        r = self.uds.start(1)
        check(r == bytes([0x7F, 0x31, 0x22]), "full: the start is refused (0x22): %s" % (r.hex() if r else r))
        f = self.st.wait(lambda f: True, 3)
        check(f and f.state == 4 and f.verdict == 0 and f.rs == 0,
              "full: not started, so the stored PASS is still current: %s" % f)
        check(self.result() == self.a_cur, "full: result.json unchanged")
        self.lidar.on = False
        f = self.st.wait(lambda f: f.state == 5, 15)
        check(f and not f.lidar_ok, "full: the LiDAR stops: fault: %s" % f)
        time.sleep(2)   # 20 status periods with the DTCs unstored
        d0 = self.uds.dtcs()
        r = self.uds.req([0x14, 0xFF, 0xFF, 0xFF])
        check(r == bytes([0x7F, 0x14, 0x22]), "full: clearing the DTCs is refused (0x22): %s" % (r.hex() if r else r))
        d1 = self.uds.dtcs()
        check(d0 and d0 == d1, "full: refused, so nothing was cleared: %s, then %s" % (d0, d1))
        n = count(self.log, "cannot store the DTCs") - n0
        check(1 <= n <= 2, "full: the failing DTC store is logged once, not every tick: %d lines" % n)
        self.lidar.on = True
        self.st.wait(lambda f: f.state == 4 and f.lidar_ok, 15)
        os.unlink(fill)
        check(self.dtc_stored(), "full: space again: dtc.json catches up with the DTCs")
        end = time.monotonic() + 3
        while time.monotonic() < end and "DTCs are stored again" not in open(self.log).read():
            time.sleep(0.1)   # the worker's message reaches the log at the loop's next tick
        check("DTCs are stored again" in open(self.log).read(), "full: the recovery is logged")

    def readonly(self):
        self.start_routine("readonly")
        bound = subprocess.run("mount --bind %s %s" % (self.sd, self.sd), shell=True).returncode == 0
        sh("mount -o remount,bind,ro %s" % self.sd)
        check(bound and sh("touch %s/x 2>&1" % self.sd).strip() != "", "readonly: the state directory is read-only")
        n0 = count(self.log, "cannot store the DTCs")
        self.sensor_fault("readonly", self.lidar, 9, LIDAR_MISSING)
        r = self.uds.req([0x14, 0xFF, 0xFF, 0xFF])
        check(r == bytes([0x7F, 0x14, 0x22]), "readonly: clearing the DTCs is refused (0x22): %s" % (r.hex() if r else r))
        n = count(self.log, "cannot store the DTCs") - n0
        check(1 <= n <= 2, "readonly: the failing DTC store is logged once: %d lines" % n)
        if bound:
            sh("umount %s" % self.sd)
        check(self.dtc_stored(), "readonly: writable again: dtc.json catches up with the DTCs")
        check(self.result() == self.a_prev, "readonly: result.json the old result, previous")

    def group(self):
        a = self.a
        self.log = a.tmp + "/faults-d.log"
        self.d = start_daemon(a, a.cfg, self.sd, self.log)
        check(wait_ready(self.d, self.log), "radalignd started: %s" % open(self.log).read()[-300:])
        f = self.streaming()
        check(f and f.state == 4 and f.verdict == 0 and f.rs == 0, "before: done, the stored PASS current: %s" % f)
        steps = [("full", self.full)]
        steps.append(("lidar", lambda: (self.start_routine("lidar"),
                                        self.sensor_fault("lidar", self.lidar, 9, LIDAR_MISSING))))
        steps.append(("downup", lambda: self.iface_fault("downup", "ip link set %s down" % a.iface,
                                                        "ip link set %s up" % a.iface, 0.5)))
        steps.append(("delete", lambda: self.iface_fault("delete", "ip link del %s" % a.iface,
                                                        "ip link add dev %s type vcan && ip link set %s up" % (a.iface, a.iface), 0.3)))
        steps.append(("flood", self.flood))
        steps.append(("radar", lambda: self.sensor_fault("radar", self.radar, 8, RADAR_MISSING)))
        steps.append(("readonly", self.readonly))
        for name, fn in steps:
            t = time.monotonic()
            if self.d.poll() is not None:
                check(False, "%s: radalignd is gone (exit %s)" % (name, self.d.returncode))
                break
            fn()
            say("%s: %.1f s" % (name, time.monotonic() - t))
        self.no_pass()
        self.d.send_signal(signal.SIGTERM)
        rc = self.d.wait(30)
        check(rc == 0, "SIGTERM: exit status %s" % rc)
        for l in open(self.log):
            if re.search(r"store|reopen|refused|fail|fault|stream|Network|dropped|behind", l):
                print("   " + l.rstrip())


def classify(b, old, new):
    """old-current, old-previous, new-current, new-previous, or why not."""
    if b is None:
        return "missing"
    try:
        r = json.loads(b)
    except ValueError:
        return "torn"
    v = r.pop("validity", "current")
    for name, ref in (("old", old), ("new", new)):
        if r == ref:
            return "%s-%s" % (name, v)
    return "foreign"


def kill_loop(run, a):
    """kill -9 at random points, 20 times, each followed by a restart:
    four turns in five a live radalignd (start-up, the workshop start's
    supersede, DTC clears), the fifth a replayed drive-only routine over the
    old result (the new result's write). result.json is always the old or the new result."""
    sk, rnd = a.tmp + "/kill-state", random.Random(a.seed)
    os.makedirs(sk, exist_ok=True)
    shutil.copy(a.state_seed, sk + "/result.json")
    old = json.loads(open(a.state_seed).read())
    old.pop("validity", None)
    # the new result: the drive-only replay once to its end, timed
    sx = a.tmp + "/kill-scratch"
    os.makedirs(sx, exist_ok=True)
    shutil.copy(a.state_seed, sx + "/result.json")
    replay = ["--replay-can", a.drive + "/radar.log", "--replay-lidar", a.drive + "/lidar.pcap", "--start", "drive",
              "--exit-when-done"]
    t = time.monotonic()
    p = start_daemon(a, a.kcfg, sx, a.tmp + "/kill-scratch.log", replay)
    rc = p.wait(120)
    full = time.monotonic() - t
    new = json.loads(read(sx + "/result.json") or b"{}")
    new.pop("validity", None)
    check(rc == 1 and new.get("verdict") == 1 and new != old,
          "kill: the drive-only replay completes: exit %s, %s in %.1f s" % (rc, open(a.tmp + "/kill-scratch.log").read()[-200:], full))
    seen, notes = {}, []
    # the replay turns' kills: one at random in each quarter of its run, the
    # last reaching past its end (so the new result's write is met)
    # (None: the replay left to end, so the new result's write is met even when
    # the machine's load stretches the replay beyond the time measured above)
    spans = [(0.3, 0.5), (0.5, 0.7), (0.7, 0.9), None]
    rnd.shuffle(spans)
    say("kill: the drive-only replay takes %.1f s" % full)
    for i in range(20):
        log = a.tmp + "/kill-%d.log" % i
        if i % 5:
            p = start_daemon(a, a.kcfg, sk, log)
            end = time.monotonic() + rnd.uniform(0.3, 2.5)
            ready = started = False
            while time.monotonic() < end and p.poll() is None:
                if not ready and wait_ready(p, log, 0.05):
                    ready = True
                    # the stored result as the status frame shows it after the restart
                    cls = classify(read(sk + "/result.json"), old, new)
                    f = run.st.wait(lambda f: True, 2)
                    cur = cls.endswith("current")
                    want_v = (0 if cls.startswith("old") else 1) if cur else 3
                    check(f and f.rs == (0 if cur else 1) and f.verdict == want_v,
                          "kill %d: restarted over %s: status frame %s" % (i, cls, f))
                elif ready and not started:
                    # the workshop start marks the result previous: a write to be killed in
                    started = run.uds.start(1) == bytes([0x71, 0x01, 0xF0, 0xA1])
                elif ready:
                    run.uds.req([0x14, 0xFF, 0xFF, 0xFF], timeout=0.5)   # each an fsync'd dtc.json
                else:
                    time.sleep(0.02)
        else:
            # from the old result again (its DTCs and any temporaries kept):
            # killed before the new one is written it must stay, after it the new
            shutil.copy(a.state_seed, sk + "/result.json")
            p = start_daemon(a, a.kcfg, sk, log, replay)
            if spans[i // 5] is None:
                try:
                    p.wait(timeout=20 * full + 30)
                except subprocess.TimeoutExpired:
                    pass
            else:
                time.sleep(rnd.uniform(*spans[i // 5]) * full)
        alive = p.poll() is None
        if alive:
            os.kill(p.pid, signal.SIGKILL)
        p.wait()
        cls = classify(read(sk + "/result.json"), old, new)
        seen[cls] = seen.get(cls, 0) + 1
        try:
            dj = json.load(open(sk + "/dtc.json"))
            dok = dj["schema_version"] == 1 and len(dj["status"]) == 5
        except (OSError, ValueError, KeyError):
            dok = False
        tmps = [n for n in os.listdir(sk) if n.endswith(".tmp")]
        notes.append("%s%s%s" % ("live" if i % 5 else "replay", "" if alive else " (ended first)", " +tmp" if tmps else ""))
        check(cls in ("old-current", "old-previous", "new-current", "new-previous"),
              "kill %d (%s): result.json is %s" % (i, notes[-1], cls))
        check(dok, "kill %d: dtc.json parses" % i)
    say("kill -9: 20 kills (%s): result.json %s" % (", ".join("%s %d" % (k, notes.count(k)) for k in sorted(set(notes))),
                                                   ", ".join("%s %d" % kv for kv in sorted(seen.items()))))
    check(seen.get("old-previous", 0) and seen.get("new-current", 0) + seen.get("new-previous", 0),
          "kill: both the old and the new result were met: %s" % seen)
    # the last restart: temporaries swept, the self-test's word on the result
    p = subprocess.run([a.daemon, "--config", a.kcfg, "--state-dir", sk, "--self-test"], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=60)
    cls = classify(read(sk + "/result.json"), old, new)
    want = {"new-current": 1, "old-current": 0}.get(cls, 4)   # FAIL, PASS; previous: no current result
    check(p.returncode == want, "kill: the self-test over %s: exit %d, want %d: %s" % (cls, p.returncode, want, p.stdout[-300:]))
    check(not [n for n in os.listdir(sk) if n.endswith(".tmp")], "kill: no temporaries left after a restart")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--daemon", required=True)
    ap.add_argument("--iface", default="vcan0")
    ap.add_argument("--cfg", required=True)
    ap.add_argument("--kcfg", required=True)
    ap.add_argument("--state", required=True)
    ap.add_argument("--state-seed", required=True)
    ap.add_argument("--sess", required=True)
    ap.add_argument("--drive", required=True)
    ap.add_argument("--tmp", required=True)
    ap.add_argument("--seed", type=int, default=int(time.time()))
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    a.uds_bound = float(os.environ.get("RA_VM_UDS_BOUND_S", "0.25"))
    a.gap_bound = float(os.environ.get("RA_VM_GAP_BOUND_S", "0.35"))
    a.sensor_timeout = json.load(open(a.cfg))["daemon"]["sensor_timeout_ms"] / 1e3
    say("random seed %d" % a.seed)
    run = Run(a)
    t = time.monotonic()
    if a.only in ("", "group"):
        run.group()
    say("the faults of one run: %.0f s" % (time.monotonic() - t))
    t = time.monotonic()
    if a.only in ("", "kill"):
        kill_loop(run, a)
    say("kill -9: %.0f s" % (time.monotonic() - t))
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
