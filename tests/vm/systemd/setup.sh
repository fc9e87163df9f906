#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalign-vm-setup.service (the VM tier's systemd boot): the vehicle as
# radalign finds it at boot, made before the self-test runs. Its findings go
# to BUILD_DIR/vm-sd/setup.log, which check.sh counts (a line "FAIL: ...").
# usage: setup.sh BUILD_DIR
set -u
B=$1
HERE=$(cd "$(dirname "$0")" && pwd)
bad() { echo "FAIL: setup: $*"; }
echo "setup: start $(cut -d' ' -f1 /proc/uptime) s after boot"

ip link add dev vcan0 type vcan && ip link set vcan0 up || bad "vcan0"
# the LiDAR's factory address and a stranger's, both on this host: the unit
# lets in localhost and 192.168.1.201 only
ip addr add 192.168.1.201/32 dev lo && ip addr add 10.0.0.9/32 dev lo || bad "addresses on lo"

# the status line's chip: gpio-sim through configfs; systemd-udevd gets its
# add event and applies the rules (60-radalign-gpio.rules: group radalign)
GD=/sys/kernel/config/gpio-sim/radalign
if mkdir "$GD" "$GD/bank0" "$GD/bank0/line3" && echo 8 >"$GD/bank0/num_lines" &&
	echo radalign-sim >"$GD/bank0/label" && echo RADAR_ALIGN_OK >"$GD/bank0/line3/name" && echo 1 >"$GD/live"; then
	chip=$(cat "$GD/bank0/chip_name")
	mkdir -p /run/radalign-vm
	echo "$chip" >/run/radalign-vm/chip
	ln -sf "/sys/devices/platform/$(cat "$GD/dev_name")/$chip/sim_gpio3/value" /run/radalign-vm/gpio-value
	udevadm settle --timeout=90 || bad "udevadm settle"
	echo "setup: $chip is $(stat -c '%U:%G %a' "/dev/$chip")"
else
	bad "gpio-sim: no chip through configfs ($(ls /sys/kernel/config 2>&1))"
fi

# the stored result: a workshop calibration that passed, as radalignd
# stores it; dtc.json none (the self-test writes it)
id radalign >/dev/null 2>&1 || bad "systemd-sysusers made no user radalign"
install -d -m 0700 -o radalign -g radalign /var/lib/radalign &&
	install -m 0600 -o radalign -g radalign "$HERE/result-pass.json" /var/lib/radalign/result.json || bad "the stored result"
# a directory the service's user may write by its permissions, outside the
# state directory: ProtectSystem=strict must keep the daemon out of it
install -d -m 0700 -o radalign -g radalign /var/lib/radalign-elsewhere || bad "/var/lib/radalign-elsewhere"
echo "setup: done $(cut -d' ' -f1 /proc/uptime) s after boot"
