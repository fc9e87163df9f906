#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""radalignd's CPU and memory at real rates (make bench): a simulated
10-minute session (HDL-32E at 1808 packets/s, SRR208 at 20 Hz) replayed at
the recorded pace by the daemon's own event loop, once idle (sensors
streaming, no routine) and once running the workshop routine (collecting
target poses, then the drive). CPU is the process's own user+system time
from /proc, so other load on the machine does not count; RSS is sampled
every few seconds. The reference in the same command: the same replay as
fast as possible, whose CPU time is the work the data needs.
Targets: CPU <= 5% of one core, RSS constant.

usage: bench_daemon.py BUILD_DIR [SECONDS]"""
import json, os, subprocess, sys, tempfile, time

B = sys.argv[1] if len(sys.argv) > 1 else "build"
SECONDS = float(sys.argv[2]) if len(sys.argv) > 2 else 600
HZ = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    f = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / HZ


def rss_kb(pid):
    for l in open("/proc/%d/status" % pid):
        if l.startswith("VmRSS:"):
            return int(l.split()[1])
    return 0


def run(args, sample=5.0, label=""):
    t0 = time.time()
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    samples = []
    last_cpu, last_t = 0.0, t0
    while p.poll() is None:
        time.sleep(sample)
        try:
            c, r = cpu_s(p.pid), rss_kb(p.pid)
        except (FileNotFoundError, ProcessLookupError, IndexError):
            break
        now = time.time()
        if not r:
            break  # exiting
        samples.append((now - t0, c, r, (c - last_cpu) / (now - last_t)))
        last_cpu, last_t = c, now
    err = p.stderr.read().decode()
    p.wait()
    wall = time.time() - t0
    return wall, samples, err


with tempfile.TemporaryDirectory(prefix="radalign-bench-daemon.") as T:
    s = json.load(open("tests/data/scenarios/workshop.json"))
    poses = s["session"]["heights"] * s["session"]["positions_per_height"] * (s["session"]["rest_s"] + s["session"]["move_s"])
    s["drive"]["duration_s"] = max(10, SECONDS - poses)
    json.dump(s, open(T + "/s.json", "w"))
    subprocess.run([B + "/radalign", "simulate", "--quiet", "--scenario", T + "/s.json", "--out", T + "/sess"], check=True)
    truth = json.load(open(T + "/sess/truth.json"))
    dur = truth["duration_s"]
    c = json.load(open("systemd/radalign.json"))
    c["daemon"] = {"drive_s": max(5, dur - poses - 30), "collect_idle_s": 20}
    json.dump(c, open(T + "/cfg.json", "w"))
    base = [B + "/radalignd", "--config", T + "/cfg.json", "--replay-can", T + "/sess/radar.log",
            "--replay-lidar", T + "/sess/lidar.pcap"]
    os.makedirs(T + "/a")
    os.makedirs(T + "/b")
    os.makedirs(T + "/c")

    # the reference: the routine on the same data as fast as possible
    t0 = time.time()
    r0 = os.times()
    subprocess.run(base + ["--state-dir", T + "/a", "--start", "workshop", "--exit-when-done"],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    r1 = os.times()
    fast_wall = time.time() - t0
    fast_cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    print("radalign bench: daemon: %.0f s session (%d LiDAR packets, %d radar cycles); the routine replayed as fast as "
          "possible: %.1f s wall, %.1f s CPU = %.2f%% of one core if spread over the session" %
          (dur, truth["counts"]["lidar_packets"], truth["counts"]["radar_cycles"], fast_wall, fast_cpu, 100 * fast_cpu / dur))

    for label, extra, d in (("idle (sensors streaming, no routine)", [], T + "/b"),
                            ("workshop routine (poses, then the drive)", ["--start", "workshop", "--exit-when-done"], T + "/c")):
        wall, smp, err = run(base + ["--state-dir", d, "--realtime"] + extra)
        if not smp:
            print("radalign bench: daemon %s: no samples (%s)" % (label, err.strip()[-200:]))
            continue
        total = smp[-1][1] / smp[-1][0]
        worst = max(x[3] for x in smp[1:]) if len(smp) > 1 else smp[0][3]
        rss = [x[2] for x in smp]
        # RSS after the first minute against the end: constant means no growth
        warm = [x[2] for x in smp if x[0] >= 60] or rss
        print("radalign bench: daemon %s at the recorded pace, %.0f s: CPU %.2f%% of one core overall, worst %.0f s window "
              "%.2f%% (target <= 5%%); RSS %d -> %d kB (max %d; after the first minute %d -> %d kB, %+d kB)" %
              (label, wall, 100 * total, smp[1][0] - smp[0][0] if len(smp) > 1 else 0, 100 * worst, rss[0], rss[-1],
               max(rss), warm[0], warm[-1], warm[-1] - warm[0]))
        if "workshop" in label:
            print("radalign bench: daemon routine paced / fast CPU: %.2f (the pacing's own cost)" % (smp[-1][1] / fast_cpu))
            for l in err.splitlines():
                if "FAIL:" in l or "PASS:" in l or "INCONCLUSIVE:" in l or "failed" in l:
                    print("   " + l)
        phases = {}
        for t_, c_, r_, w in smp:
            phases.setdefault(int(t_ // 60), []).append(w)
        print("   CPU by minute: " + " ".join("%.1f%%" % (100 * sum(v) / len(v)) for k, v in sorted(phases.items())))
