# SPDX-License-Identifier: Apache-2.0
# Sourced by guest.sh inside the VM (ok/bad, $B, $R, $T): faults injected on
# purpose while radalignd runs a live workshop routine on vcan0 over a stored
# PASS (tests/vm/faults.py drives them and checks the routine's outcome, the
# DTCs, the status frame and result.json after each): the state directory
# full (a 1 MiB tmpfs), the LiDAR stopped, vcan0 down and up, vcan0 deleted
# and created again, garbage flooding the radar's ids, the radar stopped, the
# state directory read-only; then kill -9 at 20 random points, each followed
# by a restart. One daemon for the first seven; short sessions.
PY=${RA_PYTHON:-python3}
D=$B/radalignd
DS=$B/vm-dsess
faults_t0=$SECONDS
ip link show vcan0 >/dev/null 2>&1 || { ip link add dev vcan0 type vcan && ip link set vcan0 up; }
ip link set lo up
[ -f "$DS/lidar.pcap" ] || "$R" simulate --quiet --scenario tests/vm/daemon_session.json --out "$DS"
FS=$T/faults-state
mkdir -p "$FS" "$T/faults-drive"
mount -t tmpfs -o size=1m tmpfs "$FS" && ok || bad "faults: no tmpfs for the state directory"
# the configurations (the group's, the kill loop's) and the stored PASS both
# start over: a workshop calibration of the session's radar (its values from
# a routine on this session), its verdict set to PASS
python3 - "$T" "$FS" "$DS" <<'PY'
import json, struct, sys
t, fs, ds = sys.argv[1:4]
c = json.load(open("systemd/radalign.json"))
c["daemon"] = {"can_interface": "vcan0", "state_dir": fs, "sensor_timeout_ms": 3000, "reports_keep": 1,
               "drive_s": 2, "min_drive_s": 1, "bootstrap": 50}
json.dump(c, open(t + "/faults-cfg.json", "w"))
c["daemon"]["state_dir"] = t + "/kill-state"
json.dump(c, open(t + "/faults-kcfg.json", "w"))
res = {"schema_version": 1, "mode": 1, "verdict": 0, "detail": 0, "pitch_deg": 0.31, "roll_deg": -0.22,
       "pitch_sigma_deg": 0.33, "roll_sigma_deg": 0.11, "tolerance_deg": 1, "n_poses": 11, "n_ground": 50,
       "time": 1765000042, "correction": "none: within the tolerance",
       "calibration": [-0.0626, -0.1327, 0.1987, -1.5739, 0.0151, 0.0901],
       "covariance": [4e-5 if i % 7 == 0 else 0 for i in range(36)]}
json.dump(res, open(t + "/faults-pass.json", "w"))
json.dump(res, open(fs + "/result.json", "w"))
# the drive: the session's last seconds (radar.log, lidar.pcap from 36.5 s on)
t0, CUT = None, 36.5
with open(ds + "/radar.log") as f, open(t + "/faults-drive/radar.log", "w") as o:
    for l in f:
        s = float(l.split()[0].strip("()"))
        t0 = s if t0 is None else t0
        if s - t0 >= CUT:
            o.write(l)
# (the headers looked at in 8 MiB reads: the guest reads 9p slowly in small ones)
# (by bisection: its records are of one size, and the guest reads 9p slowly)
with open(ds + "/lidar.pcap", "rb") as f, open(t + "/faults-drive/lidar.pcap", "wb") as o:
    o.write(f.read(24))
    size = 16 + struct.unpack("<IIII", f.read(16))[2]
    n = (f.seek(0, 2) - 24) // size
    def at(k):
        f.seek(24 + k * size)
        s, us, cap, _ = struct.unpack("<IIII", f.read(16))
        assert cap + 16 == size, "lidar.pcap: records of more than one size"
        return s + us * 1e-6 - t0
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (mid + 1, hi) if at(mid) < CUT else (lo, mid)
    f.seek(24 + lo * size)
    o.write(f.read())
PY
echo "faults: set up in $((SECONDS - faults_t0)) s"
timeout 600 $PY tests/vm/faults.py --daemon "$D" --cfg "$T/faults-cfg.json" --kcfg "$T/faults-kcfg.json" \
	--state "$FS" --state-seed "$T/faults-pass.json" --sess "$DS" --drive "$T/faults-drive" --tmp "$T" \
	${RA_VM_FAULTS_ONLY:+--only "$RA_VM_FAULTS_ONLY"} 2>&1 | tee "$T/faults.log"
line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$T/faults.log" | tail -n 1)
p=${line%% passed*} f=${line#*, }
f=${f%% failed}
[ -n "$line" ] || { p=0 f=1; echo "faults.py: no result line"; }
pass=$((pass + p)) fail=$((fail + f))
[ "$f" = 0 ] || { echo "radalignd said (the faults' daemon):"; tail -n 60 "$T/faults-d.log" 2>/dev/null; }
while mountpoint -q "$FS"; do umount "$FS" || break; done
echo "faults: $((SECONDS - faults_t0)) s in the guest"
