#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# gpio-sim for the VM tier's guest. Debian's kernel is built without GPIO_SIM
# and IRQ_SIM, so both are compiled out of tree against linux-headers-KVER
# from Debian's own linux-source at the image's version, with the edits that
# let irq_sim link as a module. Those are GPL kernel sources: they are
# fetched and patched in CACHE at test time and never enter the project tree.
# Facts: ../shared/rig/NOTES.md.
# usage: tests/vm/gpiosim.sh BUILD_DIR KVER CACHE
#   stdout: the modules to insmod, in load order (after configfs);
#   failure: exit 1, the reason as the last line on stderr and in the log;
#   the log of the last run: BUILD_DIR/vm-gpiosim.log
set -euo pipefail
KVER=${2:?kernel version, e.g. 6.1.0-58-amd64}
mkdir -p "${3:?cache dir}"
# kbuild wants M= absolute
B=$(realpath "${1:?build dir}")
CACHE=$(realpath "$3")
LOG=$B/vm-gpiosim.log
# the reason also ends the log, for run.sh to pass on to the guest
die() { echo "gpiosim: $*" | tee -a "$LOG" >&2; exit 1; }
: >"$LOG"

O=$CACHE/gpiosim-$KVER
# kept per kernel ABI, as run.sh keeps the kernel; rebuilt when this script
# changes (asking apt for the version would cost most of a cached run)
STAMP=$(sha1sum <"$0" | cut -c1-40)
if [ -f "$O/irq_sim.ko" ] && [ -f "$O/gpio-sim.ko" ] && [ "$(cat "$O/stamp" 2>/dev/null)" = "$STAMP" ]; then
	echo "$O/irq_sim.ko"
	echo "$O/gpio-sim.ko"
	exit 0
fi

# the same version of the image run.sh downloads (the candidate): the
# sources must be those the kernel was built from
SVER=$(apt-cache policy "linux-image-$KVER" 2>/dev/null | awk '/Candidate:/ {print $2; exit}')
[ -n "$SVER" ] && [ "$SVER" != "(none)" ] || die "no version of linux-image-$KVER known to apt (apt-cache policy)"
SPKG=linux-source-$(echo "$KVER" | cut -d. -f1,2)

# the three files, from the ~140 MB source package, kept unmodified
FILES="drivers/gpio/gpio-sim.c drivers/gpio/gpiolib.h kernel/irq/irq_sim.c"
SRC=$CACHE/$SPKG-$SVER
if [ ! -f "$SRC/kernel/irq/irq_sim.c" ]; then
	echo "gpiosim: downloading $SPKG=$SVER (about 140 MB)" >&2
	tmp=$(mktemp -d "$CACHE/gpiosim-dl.XXXXXX")
	trap 'rm -rf "$tmp"' EXIT
	(cd "$tmp" && apt-get download "$SPKG=$SVER") >>"$LOG" 2>&1 ||
		die "cannot download $SPKG=$SVER (apt-get download; see $LOG)"
	want=""
	for f in $FILES; do want="$want $SPKG/$f"; done
	# the package holds one tarball; only the three members are written out
	# shellcheck disable=SC2086
	dpkg-deb --fsys-tarfile "$tmp"/*.deb | tar -xO "./usr/src/$SPKG.tar.xz" | xz -dc |
		tar -x -C "$tmp" $want 2>>"$LOG" || die "cannot extract$want from $SPKG=$SVER (see $LOG)"
	rm -f "$tmp"/*.deb
	rm -rf "$SRC"
	mv "$tmp/$SPKG" "$SRC"
fi

KDIR=/usr/src/linux-headers-$KVER
if [ ! -f "$KDIR/Makefile" ]; then
	if [ "$(id -u)" != 0 ]; then
		die "linux-headers-$KVER is not installed; as root, run: apt-get install -y linux-headers-$KVER"
	fi
	echo "gpiosim: installing linux-headers-$KVER" >&2
	# as make deps does: a stale package list gets one apt-get update
	{ DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "linux-headers-$KVER" ||
		{ apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "linux-headers-$KVER"; }
	} >>"$LOG" 2>&1 || die "apt-get install linux-headers-$KVER failed (see $LOG)"
fi

rm -rf "$O" && mkdir -p "$O"
cp "$SRC/drivers/gpio/gpio-sim.c" "$SRC/drivers/gpio/gpiolib.h" "$SRC/kernel/irq/irq_sim.c" "$O/"
# irq_sim.c is built-in code: irq_to_desc() is not exported to modules, so
# the simulated interrupt goes through the exported generic_handle_irq_safe()
# (callable from any context; irq_work runs it in hard interrupt context),
# and a module needs module.h and a licence to use the GPL-only irq symbols
sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq_safe(irqnum);/' "$O/irq_sim.c"
grep -q 'generic_handle_irq_safe(irqnum);' "$O/irq_sim.c" ||
	die "irq_sim.c of $SVER has no 'handle_simple_irq(irq_to_desc(irqnum))' to replace: the edit needs updating"
sed -i '0,/^#include/s//#include <linux\/module.h>\n#include/' "$O/irq_sim.c"
printf '\nMODULE_LICENSE("GPL");\nMODULE_DESCRIPTION("interrupt simulator, out of tree for the radalign VM tier");\n' >>"$O/irq_sim.c"
echo 'obj-m := irq_sim.o gpio-sim.o' >"$O/Kbuild"

echo "gpiosim: building irq_sim.ko and gpio-sim.ko against $KVER" >&2
make -C "$KDIR" M="$O" -j2 modules >>"$LOG" 2>&1 ||
	die "module build failed: $(grep -m1 -E '(error|ERROR)[: ]' "$LOG" || tail -n 1 "$LOG") (see $LOG)"
[ -f "$O/irq_sim.ko" ] && [ -f "$O/gpio-sim.ko" ] || die "the build made no modules (see $LOG)"
echo "$STAMP" >"$O/stamp"
echo "$O/irq_sim.ko"
echo "$O/gpio-sim.ko"
