#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""radalignd soaked (make bench): one process running the workshop routine
again and again in real time (routine, done, routine ...) for SECONDS: a
short simulated session replayed at the recorded pace with --replay-repeat,
the data's clock going on from pass to pass. Each minute: the process's CPU
(its own user+system time from /proc, so other load does not count), RSS and
open file descriptors; then the RSS growth per minute after the first
routine, by a least-squares line (target <= 1 kB/min), and the routines'
verdicts (each must be the first's).

usage: bench_soak.py BUILD_DIR [SECONDS]"""
import glob, json, os, subprocess, sys, tempfile, time

B = sys.argv[1] if len(sys.argv) > 1 else "build"
SECONDS = float(sys.argv[2]) if len(sys.argv) > 2 else 1800
HZ = os.sysconf("SC_CLK_TCK")


def proc(pid):
    f = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    cpu = (int(f[11]) + int(f[12])) / HZ
    rss = 0
    for l in open("/proc/%d/status" % pid):
        if l.startswith("VmRSS:"):
            rss = int(l.split()[1])
    return cpu, rss, len(os.listdir("/proc/%d/fd" % pid))


def slope(xs, ys):
    n = len(xs)
    if n < 2:
        return float("nan")
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else float("nan")


with tempfile.TemporaryDirectory(prefix="radalign-bench-soak.") as T:
    s = json.load(open("tests/data/scenarios/workshop.json"))
    s["session"].update({"heights": 5, "positions_per_height": 2, "height_min_m": 0.3, "height_max_m": 1.4,
                         "rest_s": 1.5, "move_s": 0.7})
    s["drive"]["duration_s"] = 12
    json.dump(s, open(T + "/s.json", "w"))
    subprocess.run([B + "/radalign", "simulate", "--quiet", "--scenario", T + "/s.json", "--out", T + "/sess"], check=True)
    dur = json.load(open(T + "/sess/truth.json"))["duration_s"]
    c = json.load(open("systemd/radalign.json"))
    c["daemon"] = {"drive_s": 8, "collect_idle_s": 3, "bootstrap": 200, "reports_keep": 3}
    json.dump(c, open(T + "/cfg.json", "w"))
    passes = max(2, int(SECONDS / (dur + 1)) + 1)
    os.makedirs(T + "/state")
    args = [B + "/radalignd", "--config", T + "/cfg.json", "--state-dir", T + "/state", "--replay-can",
            T + "/sess/radar.log", "--replay-lidar", T + "/sess/lidar.pcap", "--realtime", "--start", "workshop",
            "--exit-when-done", "--replay-repeat", str(passes)]
    t0 = time.time()
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=open(T + "/err", "w"))
    rows, last = [], (0.0, t0)
    while p.poll() is None and time.time() - t0 < SECONDS:
        time.sleep(min(60.0, max(1.0, SECONDS / 30)))
        try:
            cpu, rss, fds = proc(p.pid)
        except (FileNotFoundError, ProcessLookupError):
            break
        if not rss:
            break  # exiting: its last figures are not the soak's
        now = time.time()
        rows.append((now - t0, cpu, rss, fds, (cpu - last[0]) / (now - last[1])))
        last = (cpu, now)
    p.terminate()
    p.wait()
    err = open(T + "/err").read()
    verdicts = [l for l in err.splitlines() if l.startswith("radalignd: FAIL:") or l.startswith("radalignd: PASS:")
                or l.startswith("radalignd: INCONCLUSIVE:")]
    print("radalign bench: soak: a %.0f s session replayed at the recorded pace, the workshop routine again each pass, "
          "%.0f s in one radalignd process; %d routines ended with a verdict, %d different verdict lines" %
          (dur, rows[-1][0] if rows else 0, len(verdicts), len(set(verdicts))))
    for t_, cpu, rss, fds, w in rows:
        print("   %6.0f s: CPU %5.2f%% of one core (this interval), RSS %6d kB, %3d fds" % (t_, 100 * w, rss, fds))
    after = [r for r in rows if r[0] >= dur + 5] or rows
    g = slope([r[0] / 60 for r in after], [r[2] for r in after])
    fd_change = after[-1][3] - after[0][3] if after else 0
    print("radalign bench: soak: RSS growth after the first routine %+.2f kB/min (target <= 1 kB/min), RSS %d -> %d kB; "
          "fds %+d; CPU %.2f%% of one core overall" %
          (g, after[0][2] if after else 0, after[-1][2] if after else 0, fd_change,
           100 * rows[-1][1] / rows[-1][0] if rows else 0))
