#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The VM tier's second boot: Debian's systemd (the host's own) as PID 1, the
# units as `make install` puts them (PREFIX=/usr/local, DESTDIR a layer of the
# guest's root), enabled as the install's last line says, a real
# systemd-udevd, and tests/vm/systemd/check.sh as a service that asserts
# what the units promise and powers the guest off. The kernel, its modules
# and gpio-sim are run.sh's.
# usage: tests/vm/systemd/boot.sh BUILD_DIR VMLINUX MODULES_LIST CACHE
#   prints its findings and "N passed, N failed"; its guest's log is
#   BUILD_DIR/vm-sd/check.log, the console CACHE/console-sd.log
set -euo pipefail
B=$(realpath "${1:?build dir}")
VMLINUX=${2:?vmlinux}
MODS=${3:?modules list}
CACHE=$(realpath "${4:?cache dir}")
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../../.." && pwd)
S=$B/vm-sd
L=$S/root # the layer over the host's root: the install, the test's units
rm -rf "$S" && mkdir -p "$S"
fail() { echo "vm-systemd: $*"; echo "0 passed, 1 failed"; exit 1; }

# make install as a packager runs it: DESTDIR, nothing built (-o all), no
# setting of a calling make (make check) or of the environment
env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL -u BINDIR -u SBINDIR -u DOCDIR -u SYSCONFDIR -u MANDIR -u DATADIR \
	-u SYSTEMDUNITDIR -u SYSUSERSDIR -u UDEVRULESDIR -u PREFIX \
	make -C "$ROOT" --no-print-directory -o all O="$B" DESTDIR="$L" install >"$S/install.log" 2>&1 ||
	fail "make install DESTDIR=$L failed: $(tail -n 3 "$S/install.log")"
# enabled as `systemctl enable` does it (WantedBy=multi-user.target)
systemctl --root="$L" enable radalign-selftest.service radalignd.service >>"$S/install.log" 2>&1 ||
	fail "systemctl --root enable: $(tail -n 3 "$S/install.log")"

# systemd-udevd: the host's when it has one; else Debian's udev of the
# host's systemd version (the same build), unpacked into a cached layer,
# never installed on the host
UDEV=
if [ ! -x /lib/systemd/systemd-udevd ]; then
	ver=$(dpkg-query -W -f='${Version}' systemd 2>/dev/null) || fail "dpkg-query: no systemd package on this machine"
	UDEV=$CACHE/udev-$ver
	if [ ! -x "$UDEV/root/lib/systemd/systemd-udevd" ]; then
		rm -rf "$UDEV" && mkdir -p "$UDEV"
		(cd "$UDEV" && apt-get download "udev=$ver") >"$UDEV/download.log" 2>&1 ||
			fail "cannot download udev=$ver (apt-get download): $(tail -n 1 "$UDEV/download.log")"
		dpkg -x "$UDEV"/udev_*.deb "$UDEV/root" && rm -f "$UDEV"/udev_*.deb
	fi
	# into the layer where this root has each top directory: /lib as a
	# directory of the layer would hide a merged-/usr root's /lib link
	for d in "$UDEV"/root/*; do
		t=/${d##*/}
		[ -L "$t" ] && t=/$(readlink "$t")
		mkdir -p "$L$t" && cp -a "$d/." "$L$t/"
	done
fi

# the test's side: its units, drop-ins and masks in /etc/systemd/system,
# its configuration in place of the installed default (a deployment's own)
E=$L/etc/systemd/system
mkdir -p "$E" "$S/log"
for f in "$HERE"/units/*; do
	n=${f##*/}
	sed -e "s|@ROOT@|$ROOT|g" -e "s|@B@|$B|g" "$f" >"$E/${n%.in}"
done
mkdir -p "$E/radalignd.service.d" && mv "$E/radalignd-vm.conf" "$E/radalignd.service.d/vm.conf"
mkdir -p "$E/multi-user.target.wants"
for u in radalign-vm-setup.service radalign-vm-check.service; do ln -s "../$u" "$E/multi-user.target.wants/$u"; done
# what the test does not need, masked: each costs seconds under TCG
while read -r u; do
	[ -n "$u" ] && ln -sf /dev/null "$E/$u"
done < <(grep -vE "^(#|$)" "$HERE/masked")
# and every generator (fstab, getty, gpt-auto, sysv, ...): a root that is a
# container's has nothing for them, and each is a program's start under TCG
mkdir -p "$L/etc/systemd/system-generators"
for g in /lib/systemd/system-generators/*; do ln -sf /dev/null "$L/etc/systemd/system-generators/${g##*/}"; done
python3 "$HERE/vmhelp.py" config "$ROOT/systemd/radalign.json" >"$L/etc/radalign/radalign.json"
python3 "$HERE/vmhelp.py" extract "$ROOT/tests/data/velodyne/monterey-first-100-packets.pcap" 1206 20 >"$S/lidar.bin"
# ten cycles a second, as a radar sends: a denser log costs the guest its CPU
"$B/tests/tools/gen_radar_log" srr208 10 7 100 >"$S/radar.log"

# the initramfs: run.sh's modules, an init that ends in systemd
I=$CACHE/initramfs-sd
rm -rf "$I" && mkdir -p "$I"/{bin,dev,proc,sys,mnt/host,mnt/rw,newroot,modules}
cp "$(command -v busybox)" "$I/bin/busybox"
n=0
while read -r m; do
	n=$((n + 1))
	cp "$m" "$I/modules/$(printf %02d $n)-$(basename "$m")"
done <"$MODS"
cat >"$I/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in /modules/*.ko; do insmod \$m || echo "vm: insmod \$m failed"; done
# the host's root read-only and cached (systemd reads hundreds of unit files
# from it at boot, each a round trip to qemu without a cache); the build
# share below uncached, as run.sh mounts it: what the guest writes there is
# what the host reads
mount -t 9p -o trans=virtio,version=9p2000.L,ro,cache=loose,msize=262144 host /mnt/host
mount -t tmpfs tmpfs /mnt/rw
mkdir -p /mnt/rw/upper /mnt/rw/work /mnt/build
# the layer from the build share, a mount of its own: overlayfs refuses a
# lower layer inside another one (/mnt/host$L would be inside /mnt/host)
mount -t 9p -o trans=virtio,version=9p2000.L build /mnt/build
mount -t overlay overlay -o lowerdir=/mnt/build/vm-sd/root:/mnt/host,upperdir=/mnt/rw/upper,workdir=/mnt/rw/work /newroot
mount -t tmpfs tmpfs /newroot/tmp
case "$ROOT/" in /tmp/*)
	mkdir -p /mnt/rw/src-upper /mnt/rw/src-work /newroot$ROOT
	mount -t overlay overlay -o lowerdir=/mnt/host$ROOT,upperdir=/mnt/rw/src-upper,workdir=/mnt/rw/src-work /newroot$ROOT ;;
esac
mkdir -p /newroot$B
mount --move /mnt/build /newroot$B
# the host is a container: its marker would make systemd think the guest one
rm -f /newroot/.dockerenv
mount --move /dev /newroot/dev
mount --move /proc /newroot/proc
mount --move /sys /newroot/sys
exec switch_root /newroot /lib/systemd/systemd
INIT
chmod +x "$I/init"
(cd "$I" && find . | cpio -o -H newc --quiet | gzip -1) >"$CACHE/initramfs-sd.cpio.gz"

ACCEL="-accel tcg,thread=multi -cpu max"
if [ -w /dev/kvm ] && grep -qE 'vmx|svm' /proc/cpuinfo; then ACCEL="-accel kvm -cpu host"; fi
start=$(date +%s.%N)
timeout 600 qemu-system-x86_64 $ACCEL -smp 2 -m 1024 -nographic -no-reboot -nodefaults -serial stdio \
	-kernel "$VMLINUX" -initrd "$CACHE/initramfs-sd.cpio.gz" \
	-append "console=ttyS0 rdinit=/init panic=-1 quiet loglevel=3 systemd.show_status=0 systemd.unit=multi-user.target" \
	-virtfs local,path=/,mount_tag=host,security_model=none,readonly=on,multidevs=remap \
	-virtfs local,path="$B",mount_tag=build,security_model=none,multidevs=remap \
	>"$CACHE/console-sd.log" 2>&1 || true
secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.0f", b - a}')
echo "vm: systemd boot: guest ran $secs s"
last=$(tail -n 1 "$S/check.log" 2>/dev/null || true)
if ! [[ $last =~ ^[0-9]+\ passed,\ [0-9]+\ failed$ ]]; then
	echo "vm-systemd: the guest did not finish (no result line in $S/check.log); console:"
	tail -n 40 "$CACHE/console-sd.log"
	[ -f "$S/check.log" ] && tail -n 20 "$S/check.log"
	echo "0 passed, 1 failed"
	exit 1
fi
cat "$S/check.log"
