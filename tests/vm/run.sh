#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The VM tier: boots Debian's own kernel under qemu (TCG) with vcan, CAN_RAW,
# ISO-TP, 9p and overlayfs, shares this machine's root read-only (overlaid
# with a tmpfs) and the build directory read-write, and runs tests/vm/guest.sh
# inside with the host's binaries: real SocketCAN for our drivers and real
# can-utils as the peers. Facts: ../shared/rig/NOTES.md. gpio-sim, which
# Debian's kernel lacks, is built for the guest by tests/vm/gpiosim.sh.
# A second boot, with the same kernel and modules, has systemd as PID 1 and
# the units as make install puts them (tests/vm/systemd/boot.sh); both
# boots' results are counted together.
# usage: tests/vm/run.sh BUILD_DIR        (prints "N passed, N failed")
#   RADALIGN_VM_ONLY=NAME: the first boot runs only tests/vm/guest_NAME.sh and
#   the systemd boot is left out; RADALIGN_VM_ONLY=systemd: the systemd boot only
set -euo pipefail
B=$(realpath "${1:?build dir}")
ROOT=$(realpath "$(dirname "$0")/../..")
CACHE=${RADALIGN_VM_CACHE:-$B/vm}
# the guest's init names both paths in mount options (overlayfs takes ',' and
# ':' as separators) and in an unquoted shell line: any other path works (one
# under /tmp too: the guest's /tmp tmpfs is mounted first, the checkout and the
# build on top of it), these characters are refused with a message, not a hang
for p in "$ROOT" "$B"; do
	case "$p" in *[[:space:],:\\\'\"\$\`]*)
		echo "vm: the path '$p' has a character the guest's mount options cannot carry (space , : quote \\ \$ \`)"
		echo "0 passed, 1 failed"
		exit 1 ;;
	esac
done
mkdir -p "$CACHE"

KPKG=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
[ -n "$KPKG" ] || { echo "vm: no Debian kernel package found (apt-cache depends linux-image-amd64)"; echo "0 passed, 1 failed"; exit 1; }
KVER=${KPKG#linux-image-}
K=$CACHE/$KVER
if [ ! -f "$K/vmlinux" ]; then
	rm -rf "$K" && mkdir -p "$K"
	(cd "$K" && apt-get download "$KPKG" >/dev/null 2>&1) || { echo "vm: cannot download $KPKG"; echo "0 passed, 1 failed"; exit 1; }
	dpkg -x "$K"/*.deb "$K/root"
	depmod -b "$K/root" "$KVER"
	# the uncompressed kernel boots by PVH and skips the xz stage under TCG
	z=$K/root/boot/vmlinuz-$KVER
	off=$(LC_ALL=C grep -obUaP '\xFD7zXZ\x00' "$z" | head -n 1 | cut -d: -f1 || true)
	[ -n "$off" ] || { echo "vm: no xz stream in $z"; echo "0 passed, 1 failed"; exit 1; }
	tail -c +$((off + 1)) "$z" | xz -dc >"$K/vmlinux.tmp" 2>/dev/null || true
	[ -s "$K/vmlinux.tmp" ] && mv "$K/vmlinux.tmp" "$K/vmlinux"
	rm -f "$K"/*.deb
fi

# initramfs: busybox and the modules, in dependency order
I=$CACHE/initramfs
rm -rf "$I" && mkdir -p "$I"/{bin,dev,proc,sys,mnt/host,mnt/rw,newroot,modules}
cp "$(command -v busybox)" "$I/bin/busybox"
modprobe -d "$K/root" -S "$KVER" --show-depends -a vcan can-raw can-isotp 9p 9pnet_virtio virtio_pci configfs overlay |
	awk '$1 == "insmod" && !seen[$2]++ {print $2}' >"$CACHE/modules.list"
# gpio-sim is not in Debian's kernel: built out of tree, loaded after configfs;
# when that fails the guest's GPIO part reports it as a failure
rm -f "$B/vm-gpiosim.failed"
if kos=$("$ROOT/tests/vm/gpiosim.sh" "$B" "$KVER" "$CACHE"); then
	printf '%s\n' $kos >>"$CACHE/modules.list"
else
	echo "$(tail -n 1 "$B/vm-gpiosim.log" 2>/dev/null || echo "tests/vm/gpiosim.sh failed")" >"$B/vm-gpiosim.failed"
	echo "vm: no gpio-sim modules: $(cat "$B/vm-gpiosim.failed")"
fi
n=0
while read -r m; do
	n=$((n + 1))
	cp "$m" "$I/modules/$(printf %02d $n)-$(basename "$m")"
done <"$CACHE/modules.list"
# the first boot: busybox's init, tests/vm/guest.sh in a chroot; it sets
# mp and mf to its passed and failed
main_boot() {
cat >"$I/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in /modules/*.ko; do insmod \$m || echo "vm: insmod \$m failed"; done
mount -t 9p -o trans=virtio,version=9p2000.L,ro host /mnt/host
mount -t tmpfs tmpfs /mnt/rw
mkdir -p /mnt/rw/upper /mnt/rw/work
mount -t overlay overlay -o lowerdir=/mnt/host,upperdir=/mnt/rw/upper,workdir=/mnt/rw/work /newroot
# the guest's own /tmp first, then a checkout and a build directory that
# live under the host's /tmp on top of it (a clone in /tmp must work too)
mount -t tmpfs tmpfs /newroot/tmp
case "$ROOT/" in /tmp/*)
	mkdir -p /mnt/rw/src-upper /mnt/rw/src-work /newroot$ROOT
	mount -t overlay overlay -o lowerdir=/mnt/host$ROOT,upperdir=/mnt/rw/src-upper,workdir=/mnt/rw/src-work /newroot$ROOT ;;
esac
mkdir -p /newroot$B
mount -t 9p -o trans=virtio,version=9p2000.L build /newroot$B
mount --move /dev /newroot/dev
mount --move /proc /newroot/proc
mount --move /sys /newroot/sys
mount -t configfs none /newroot/sys/kernel/config 2>/dev/null
# the guest's bound: guest_tester.sh plays the session a second time (~180 s
# under TCG), so 1300 s (1000 before it; qemu's own bound 1500, under run.sh's 1800)
chroot /newroot /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root TERM=dumb \
	/bin/bash -c "cd $ROOT && timeout 1300 tests/vm/guest.sh $B >$B/vm-guest.log 2>&1; echo \\\$? >$B/vm-guest.status"
sync
poweroff -f
INIT
chmod +x "$I/init"
(cd "$I" && find . | cpio -o -H newc --quiet | gzip -1) >"$CACHE/initramfs.cpio.gz"

# the guest runs this machine's test Python (RA_PYTHON: make deps's virtual
# environment, with udsoncan, can-isotp and cantools; its bin/ goes first on
# the guest's PATH, tests/vm/guest.sh)
"${RA_PYTHON:-python3}" -c 'import sys; print(sys.executable)' >"$B/vm-python"
printf '%s' "${RADALIGN_VM_ONLY:-}" >"$B/vm-only"

# the sessions: the one guest_daemon.sh and guest_tester.sh play live to
# radalignd, and the longer one guest_faults.sh takes its sensors from;
# simulated here, in seconds
rm -rf "$B/vm-dsess" "$B/vm-rsess" "$B/vm-rec" "$B/vm-status"
"$B/radalign" simulate --quiet --scenario "$ROOT/tests/vm/routine_session.json" --out "$B/vm-rsess"
"$B/radalign" simulate --quiet --scenario "$ROOT/tests/vm/daemon_session.json" --out "$B/vm-dsess"

# the radar log the guest replays onto vcan0 with canplayer
"$B/tests/tools/gen_radar_log" srr208 40 7 20 >"$B/vm-srr208.log"

ACCEL="-accel tcg,thread=multi -cpu max"
# KVM only where the CPU really offers it (NOTES: a kvm_pvm host hangs a stock kernel)
if [ -w /dev/kvm ] && grep -qE 'vmx|svm' /proc/cpuinfo; then ACCEL="-accel kvm -cpu host"; fi
# the guest's timing bounds follow (guest.sh): ISO 14229-2's P2 under KVM, TCG's own otherwise
case $ACCEL in *kvm*) echo kvm ;; *) echo tcg ;; esac >"$B/vm-accel"
rm -f "$B/vm-guest.log" "$B/vm-guest.status"
start=$(date +%s)
timeout 1500 qemu-system-x86_64 $ACCEL -smp 2 -m 1024 -nographic -no-reboot -nodefaults -serial stdio \
	-kernel "$K/vmlinux" -initrd "$CACHE/initramfs.cpio.gz" \
	-append "console=ttyS0 rdinit=/init panic=-1 quiet loglevel=3" \
	-virtfs local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap \
	-virtfs local,path="$B",mount_tag=build,security_model=none,multidevs=remap \
	>"$CACHE/console.log" 2>&1 || true
echo "vm: guest ran $(($(date +%s) - start)) s (kernel $KVER)"
if [ ! -f "$B/vm-guest.status" ]; then
	echo "vm: the guest did not finish; console:"
	tail -n 30 "$CACHE/console.log"
	mp=0 mf=1
	return
fi
st=$(cat "$B/vm-guest.status")
last=$(tail -n 1 "$B/vm-guest.log")
head -n -1 "$B/vm-guest.log"
if ! [[ $last =~ ^([0-9]+)\ passed,\ ([0-9]+)\ failed$ ]]; then
	# a guest that ended early
	echo "$last"
	mp=0 mf=1
	return
fi
gp=${BASH_REMATCH[1]} gf=${BASH_REMATCH[2]}
# guest_daemon.sh's results, checked here on the host (natively) when it ran
case "${RADALIGN_VM_ONLY:-daemon}" in daemon) host_checks ;; esac
mp=$gp mf=$gf
[ "$st" = 0 ] || [ "$gf" != 0 ] || mf=1
}

# guest_daemon.sh's live routine, checked on the host; adds to gp and gf
host_checks() {
# The status frames candump recorded, decoded by cantools (the test Python's)
if [ -f "$B/vm-status/status.log" ]; then
	if (cd "$ROOT" && "${RA_PYTHON:-python3}" tests/vm/status_frames.py "$B/vm-status/status.log" "$B/vm-status/result.json" \
		"$(cat "$B/vm-status/gap_bound")"); then
		gp=$((gp + 1))
	else
		gf=$((gf + 1))
		echo "FAIL: status frames"
	fi
else
	gf=$((gf + 1))
	echo "FAIL: guest_daemon.sh handed over no status frames"
fi
# The live routine's recording (guest_daemon.sh): radalign check on it, here
# on the host, with the daemon's configuration and bootstrap, gives the live
# result to 1e-9 (#13: live stamps are arrival times, so only the recording
# of what the daemon fed its core can be compared)
V=$B/vm-rec
if [ ! -f "$V/config.json" ]; then
	gf=$((gf + 1))
	echo "FAIL: guest_daemon.sh handed over no recording"
	return
fi
boot=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["daemon"].get("bootstrap", 200))' "$V/config.json")
cat "$V/daemon.log" 2>/dev/null | sed 's/^/vm: daemon: /'
echo "vm: recording: radar.log $(grep -c . "$V/radar.log") lines, lidar.pcap $(stat -c %s "$V/lidar.pcap") bytes"
rm -rf "$V/check"
if "$B/radalign" check --quiet --config "$V/config.json" --bootstrap "$boot" --can "$V/radar.log" --lidar "$V/lidar.pcap" \
	--out "$V/check" >"$V/check.out" 2>"$V/check.err" || [ -f "$V/check/report.json" ]; then
	python3 "$ROOT/tests/cli/same_answer.py" "$V/check/report.json" "$V/live-result.json" "vm: live routine vs radalign check on its recording" &&
		gp=$((gp + 1)) || { gf=$((gf + 1)); echo "FAIL: the live routine and radalign check on its recording differ"; }
	cmp -s "$V/result.json" "$V/live-result.json" && gp=$((gp + 1)) ||
		{ gf=$((gf + 1)); echo "FAIL: the recording's result.json is not the stored one"; }
else
	gf=$((gf + 1))
	echo "FAIL: radalign check on the live recording: $(tail -n 3 "$V/check.err")"
fi
}

mp=0 mf=0 sp=0 sf=0
ONLY=${RADALIGN_VM_ONLY:-}
if [ "$ONLY" != systemd ]; then main_boot; fi
# the second boot: systemd as PID 1 (its own initramfs, the same kernel and modules)
if [ -z "$ONLY" ] || [ "$ONLY" = systemd ]; then
	out=$("$ROOT/tests/vm/systemd/boot.sh" "$B" "$K/vmlinux" "$CACHE/modules.list" "$CACHE" 2>&1) || true
	last=$(tail -n 1 <<<"$out")
	if [[ $last =~ ^([0-9]+)\ passed,\ ([0-9]+)\ failed$ ]]; then
		sp=${BASH_REMATCH[1]} sf=${BASH_REMATCH[2]}
		head -n -1 <<<"$out"
	else
		sp=0 sf=1
		echo "$out"
	fi
	echo "vm: systemd boot: $sp passed, $sf failed"
fi
echo "$((mp + sp)) passed, $((mf + sf)) failed"
[ $((mf + sf)) = 0 ]
