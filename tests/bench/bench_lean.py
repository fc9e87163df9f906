#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""radalignd's footprint (make bench; issue 13, "Lean enough for an ECU"):
the shared objects it needs (ldd), its RSS when idle (a paced replay waiting
for its next frame: no routine, nothing to decode), the wall time of
`radalignd --check-config` (median of 20), and what one workshop routine
costs: the demo session (tests/data/scenarios/demo.json, make demo's)
replayed as fast as it goes with --start workshop --exit-when-done, the
process's CPU (user+system, all threads, from /proc) split by the state the
daemon reports over sd_notify (STATUS=collecting..., solving, driving...),
the CPU of the threads other than the loop's (the solver), and its peak RSS
(getrusage). Figures only: nothing is asserted.

usage: bench_lean.py BUILD_DIR"""
import json, os, shutil, socket, statistics, subprocess, sys, tempfile, time

B = sys.argv[1] if len(sys.argv) > 1 else "build"
D = os.path.join(B, "radalignd")
HZ = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    f = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / HZ


def shared_objects():
    out = subprocess.run(["ldd", D], capture_output=True, text=True).stdout.splitlines()
    return len(out), [l.split()[0] for l in out]


def idle_rss(T):
    open(T + "/r.log", "w").write("(1000.000000) can0 123#00\n(1060.000000) can0 123#00\n")
    os.makedirs(T + "/idle", exist_ok=True)
    p = subprocess.Popen([D, "--config", "systemd/radalign.json", "--state-dir", T + "/idle", "--replay-can",
                          T + "/r.log", "--replay-lidar", "tests/data/velodyne/monterey-first-100-packets.pcap",
                          "--realtime"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.5)
    st = {l.split(":")[0]: l.split()[1] for l in open("/proc/%d/status" % p.pid) if l.startswith(("VmRSS", "VmHWM"))}
    maps = {l.split()[5] for l in open("/proc/%d/maps" % p.pid) if len(l.split()) > 5 and ".so" in l.split()[5]}
    p.terminate()
    p.wait()
    return int(st["VmRSS"]), len(maps)


def check_config_ms():
    """Wall (fork+exec included) and CPU (user+system, from wait4) of --check-config, ms: medians and worst."""
    ts, cs = [], []
    for _ in range(20):
        t0 = time.perf_counter()
        p = subprocess.Popen([D, "--config", "systemd/radalign.json", "--check-config"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        _, _, ru = os.wait4(p.pid, 0)
        ts.append((time.perf_counter() - t0) * 1e3)
        cs.append((ru.ru_utime + ru.ru_stime) * 1e3)
    return statistics.median(ts), max(ts), statistics.median(cs), max(cs)


def thread_cpu(pid, seen):
    """Each thread's CPU so far into seen (tid -> s; a thread that ended keeps its last sample)."""
    try:
        for tid in os.listdir("/proc/%d/task" % pid):
            f = open("/proc/%d/task/%s/stat" % (pid, tid)).read().rsplit(")", 1)[1].split()
            seen[int(tid)] = max(seen.get(int(tid), 0.0), (int(f[11]) + int(f[12])) / HZ)
    except (FileNotFoundError, ProcessLookupError, IndexError):
        pass


def state_of(status):
    for k in ("collecting", "solving", "driving"):
        if status.startswith(k):
            return k
    return "other"


def routine(T, bootstrap):
    """CPU per reported state and peak RSS of a fast workshop replay of the demo session."""
    sess = T + "/demo"
    if not os.path.exists(sess):
        subprocess.run([os.path.join(B, "radalign"), "simulate", "--quiet", "--scenario",
                        "tests/data/scenarios/demo.json", "--out", sess], check=True)
    cfg = json.load(open("systemd/radalign.json"))
    cfg.setdefault("daemon", {})["bootstrap"] = bootstrap
    json.dump(cfg, open(T + "/cfg.json", "w"))
    ns = T + "/notify%d" % bootstrap
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(ns)
    s.settimeout(0.05)
    shutil.rmtree(T + "/state", ignore_errors=True)
    os.makedirs(T + "/state")
    env = dict(os.environ, NOTIFY_SOCKET=ns)
    t0 = time.monotonic()
    p = subprocess.Popen([D, "--config", T + "/cfg.json", "--state-dir", T + "/state", "--replay-can",
                          sess + "/radar.log", "--replay-lidar", sess + "/lidar.pcap", "--start", "workshop",
                          "--exit-when-done"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    per, state, last, ru, threads = {}, "other", 0.0, None, {}
    while ru is None:
        thread_cpu(p.pid, threads)
        try:
            msg = s.recv(4096).decode()
        except socket.timeout:
            pid, _, r = os.wait4(p.pid, os.WNOHANG)  # reaped here, for its rusage
            if pid:
                ru = r
            continue
        for line in msg.splitlines():
            if line.startswith("STATUS="):
                try:
                    c = cpu_s(p.pid)
                except (FileNotFoundError, ProcessLookupError, IndexError):
                    continue
                per[state] = per.get(state, 0.0) + c - last
                last, state = c, state_of(line[7:])
    wall = time.monotonic() - t0
    total = ru.ru_utime + ru.ru_stime
    per[state] = per.get(state, 0.0) + total - last  # from the last report to the exit
    solver = sum(c for tid, c in threads.items() if tid != p.pid)
    return per, wall, ru.ru_maxrss, total, solver


def main():
    n, libs = shared_objects()
    print("bench_lean: radalignd: %d lines of ldd (%s)" % (n, " ".join(libs)))
    with tempfile.TemporaryDirectory(prefix="radalign-bench-lean.") as T:
        rss, maps = idle_rss(T)
        print("bench_lean: idle RSS %.1f MB, %d shared objects mapped" % (rss / 1024, maps))
        med, worst, cmed, cworst = check_config_ms()
        print("bench_lean: --check-config %.1f ms median, %.1f ms worst of 20 wall (fork+exec included); CPU %.1f ms "
              "median, %.1f ms worst (load average %.1f)" % (med, worst, cmed, cworst, os.getloadavg()[0]))
        runs = {}
        for boot in (200, 0, 5000):
            per, wall, maxrss, total, solver = runs[boot] = routine(T, boot)
            print("bench_lean: one workshop routine on the demo session, daemon.bootstrap %d (fast replay, "
                  "%.1f s wall):" % (boot, wall))
            for k in ("collecting", "driving", "other"):
                if k in per:
                    print("  %-10s %6.2f s CPU%s" % (k, per[k], " (the solve and its bootstrap included: a replay "
                                                     "solves inline, at the seal)" if k == "collecting" else ""))
            print("  total      %6.2f s CPU (user+system, all threads); peak RSS %.1f MB" % (total, maxrss / 1024))
            if solver:
                print("  of which   %6.2f s in threads other than the event loop's (the solver)" % solver)
        boot = runs[5000][0]["collecting"] - runs[0][0]["collecting"]
        print("bench_lean: the bootstrap: %.2f s CPU for 5000 runs (collecting with 5000 minus with 0), %.2f ms a run, "
              "%.2f s for the shipped 200; the rest of collecting (decoding, the target search, the two-step solve): "
              "%.2f s" % (boot, boot / 5 , boot / 25, runs[0][0]["collecting"]))


if __name__ == "__main__":
    main()
