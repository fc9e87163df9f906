#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalign-vm-check.service (the VM tier's systemd boot, tests/vm/systemd/
# boot.sh): with systemd as PID 1, the units installed by make install and
# enabled, a real systemd-udevd, after the boot's self-test and radalignd's
# start, asserts what the units promise (radalignd(8), SYSTEMD UNITS):
#   1. both units are the installed ones, enabled, the self-test ran first;
#   2. the self-test drove the status line from the stored result (PASS at
#      boot) and, on a stored FAIL with the daemon stopped, failed the unit
#      and set the misaligned DTC;
#   3. the udev rule gave the GPIO chip to group radalign and the
#      unprivileged daemon holds the line;
#   4. the sandbox: no capabilities, seccomp, no new privileges, no writable
#      mount shared with others, no file its user writes seen outside the
#      state directory;
#   5. IPAddressAllow=: a foreign LiDAR source never reaches the daemon;
#   6. systemctl reload with a broken configuration is refused, and says so;
#   7. a hung daemon (SIGSTOP) is killed by the watchdog and restarted.
# systemctl and journalctl take seconds each to start under a loaded TCG:
# one systemctl show per look at the units, the journal read once at the end.
# usage: check.sh BUILD_DIR    (last line "N passed, N failed")
set -u
B=$1
HERE=$(cd "$(dirname "$0")" && pwd)
S=$B/vm-sd
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
D=radalignd.service ST=radalign-selftest.service
# snap UNIT...: their properties in one call, as P[UNIT:Name]
declare -A P
PROPS=Id,FragmentPath,UnitFileState,ActiveState,SubState,Result,ExecMainStatus,MainPID,NRestarts,WatchdogUSec,StatusText
PROPS=$PROPS,ExecMainStartTimestampMonotonic,ExecMainExitTimestampMonotonic,ActiveEnterTimestampMonotonic
snap() {
	local l k u blk=()
	while IFS= read -r l; do
		if [ -n "$l" ]; then blk+=("$l"); continue; fi
		# a blank line ends a unit's block: its Id names it
		u=
		for k in "${blk[@]}"; do [[ $k == Id=* ]] && u=${k#Id=}; done
		for k in "${blk[@]}"; do P[$u:${k%%=*}]=${k#*=}; done
		blk=()
	done < <(systemctl show --all -p "$PROPS" "$@"; echo)
}
wait_for() { # SECONDS COMMAND...: until COMMAND succeeds
	local end=$((SECONDS + $1))
	shift
	until "$@"; do
		[ $SECONDS -ge $end ] && return 1
		sleep 0.2
	done
}
now_us() { local up _; read -r up _ </proc/uptime; echo $((${up%.*}${up#*.}0000)); } # BOOTTIME ~ MONOTONIC here
s1() { awk -v u="$1" 'BEGIN {printf "%.1f", u / 1e6}'; }
# the seconds each part takes, for the tier's budget: "mark NAME" (no fork)
marks=
mark() { local up _; read -r up _ </proc/uptime; marks="$marks $1 $up"; }
mark checks
# the setup's own findings count here
while read -r l; do bad "$l"; done < <(grep '^FAIL' "$S/setup.log")
chip=$(cat /run/radalign-vm/chip 2>/dev/null)
V=/run/radalign-vm/gpio-value

# --- 1. the installed, enabled units; the self-test before the daemon
snap $D $ST sysinit.target radalign-vm-setup.service
[ "${P[$D:FragmentPath]}" = /usr/local/lib/systemd/system/radalignd.service ] &&
	[ "${P[$ST:FragmentPath]}" = /usr/local/lib/systemd/system/radalign-selftest.service ] && ok ||
	bad "the units are not make install's: ${P[$D:FragmentPath]} ${P[$ST:FragmentPath]}"
[ "${P[$D:UnitFileState]}/${P[$ST:UnitFileState]}" = enabled/enabled ] && ok ||
	bad "not enabled: ${P[$D:UnitFileState]}/${P[$ST:UnitFileState]}"
st_start=${P[$ST:ExecMainStartTimestampMonotonic]} st_exit=${P[$ST:ExecMainExitTimestampMonotonic]}
d_start=${P[$D:ExecMainStartTimestampMonotonic]}
echo "vm: systemd: boot, s after the kernel's start: sysinit.target $(s1 "${P[sysinit.target:ActiveEnterTimestampMonotonic]}"), the setup $(s1 "${P[radalign-vm-setup.service:ExecMainStartTimestampMonotonic]}")-$(s1 "${P[radalign-vm-setup.service:ExecMainExitTimestampMonotonic]}"), the self-test $(s1 "$st_start")-$(s1 "$st_exit"), radalignd $(s1 "$d_start"), the checks $(s1 "$(now_us)")"
[ "$st_exit" -gt 0 ] && [ "$d_start" -ge "$st_exit" ] && ok ||
	bad "the self-test (start $st_start, exit $st_exit us) did not end before radalignd started ($d_start us)"
[ "${P[$D:ActiveState]}/${P[$D:SubState]}" = active/running ] && ok || bad "radalignd is ${P[$D:ActiveState]}/${P[$D:SubState]}"

mark selftest
# --- 2. the boot's self-test: the stored PASS, its status and the line
[ "${P[$ST:Result]}" = success ] && [ "${P[$ST:ExecMainStatus]}" = 0 ] && ok ||
	bad "the self-test: result ${P[$ST:Result]}, status ${P[$ST:ExecMainStatus]}, want success and 0 (PASS)"
# the line's value while the self-test held it (the LiDAR came a second
# late, so it waited with the line driven): 1 for a PASS, the pull (0) before
led_between() { # FROM_US TO_US: the values sampled within
	awk -v a="$1" -v b="$2" '$1 >= a && $1 <= b {print $2}' "$S/gpio.log" | sort -u | tr '\n' ' '
}
during=$(led_between "$st_start" "$st_exit")
before=$(awk -v a="$st_start" '$1 < a {v = $2} END {print v}' "$S/gpio.log")
[ "$before" = 0 ] && [[ $during == *1* ]] && ok ||
	bad "the status line: '$before' before the self-test, '$during' while it ran, want 0 before, 1 while it ran (gpio.log: $(tr '\n' ' ' <"$S/gpio.log"))"

mark udev
# --- 3. udev: the chip is group radalign's; the daemon without privileges holds it
[ -n "$chip" ] && [ "$(stat -c '%U %G %a' "/dev/$chip")" = "root radalign 660" ] && ok ||
	bad "/dev/$chip is $(stat -c '%U %G %a' "/dev/$chip" 2>&1), want root radalign 660 (60-radalign-gpio.rules under systemd-udevd)"
info=$(timeout 20 gpioinfo "$chip" 2>&1)
[[ $info =~ line\ +3:\ +\"RADAR_ALIGN_OK\"\ +\"radalignd\"\ +output ]] && [ "$(cat $V)" = 1 ] && ok ||
	bad "radalignd does not hold the line at 1 (stored PASS): '$(grep 'line   3' <<<"$info")', value $(cat $V)"

mark sandbox
# --- 4. the sandbox of the running daemon
pid=${P[$D:MainPID]}
ps=$(<"/proc/$pid/status")
for k in CapInh CapPrm CapEff CapBnd CapAmb; do
	[[ $ps =~ $k:[[:space:]]+0000000000000000 ]] && ok || bad "radalignd $k is not 0: $ps"
done
[[ $ps =~ Seccomp:[[:space:]]+2 ]] && [[ $ps =~ NoNewPrivs:[[:space:]]+1 ]] && ok || bad "radalignd: want Seccomp 2, NoNewPrivs 1: $ps"
uid=$(id -u radalign) gid=$(id -g radalign)
[[ $ps =~ Uid:[[:space:]]+$uid[[:space:]] ]] && ok || bad "radalignd does not run as radalign ($uid): $ps"
# the mounts it can write: the state directory, its private /tmp and
# /var/tmp, and the API file systems the unit leaves (/dev for the GPIO chip
# under DevicePolicy=closed, /proc under ProtectProc=invisible, the private
# IPC namespace's /dev/mqueue); nothing shared with the rest of the system
# The tier's own shares (the checkout and the build directory, 9p) are not
# the product's: a checkout under /tmp lists them beneath the daemon's
# private /tmp, which hides them (the write probe below tries them too).
ROOT=$(cd "$HERE/../../.." && pwd) BA=$(cd "$B" && pwd)
rw=$(awk '$6 ~ /^rw(,|$)/ {print $5}' "/proc/$pid/mountinfo" | grep -vxE '/var/lib/radalign|/tmp|/var/tmp|/dev|/dev/pts|/dev/mqueue|/proc' |
	grep -vxF -e "$ROOT" -e "$BA" | tr '\n' ' ')
[ -z "$rw" ] && ok || bad "sandbox: radalignd can write these mounts: $rw"
# as the daemon's user in the daemon's namespaces: a file in each place its
# permissions let it write (and a few they do not); seen from outside, only
# the state directory's may exist
probe=.radalign-probe-$$
places="/ /etc /etc/radalign /usr/local/sbin /var/lib /var/lib/radalign /var/lib/radalign-elsewhere /var/log /var/cache
	/root /home /run /run/lock /run/user /dev /dev/shm /dev/mqueue /tmp /var/tmp /srv /opt $B $ROOT"
inside=$(nsenter -t "$pid" -U -m -S "$uid" -G "$gid" -- /bin/sh -c \
	'p=$1; shift; for d; do [ -d "$d" ] && true >"$d/$p" && echo "$d"; done; true' sh "$probe" $places 2>"$S/nsenter.err")
seen=
for d in $inside; do [ -e "$d/$probe" ] && seen="$seen $d"; done
echo "vm: systemd: the daemon's user wrote in:" $inside "; seen outside:$seen"
[ "$seen" = " /var/lib/radalign" ] && ok ||
	bad "sandbox: the daemon's user wrote where others see it:$seen (inside: $inside; $(grep -v 'cannot create' "$S/nsenter.err"))"
for d in $inside; do rm -f "$d/$probe"; done

mark ipfilter
# --- 5. IPAddressAllow=: a stranger's datagrams never reach the socket; a
# localhost one not the LiDAR's does, and the daemon refuses and counts it
# (sent by the LiDAR's process, radalign-vm-sensors.service: a Python less to start)
echo "10.0.0.9,192.168.1.201,30 127.0.0.2,127.0.0.1,10" >"$S/gpio.log.req" && mv "$S/gpio.log.req" "$S/gpio.log.send-request"
sent() { [ -e "$S/gpio.log.send-done" ]; }
wait_for 30 sent || bad "the datagrams were not sent (radalign-vm-sensors.service is $(systemctl is-active radalign-vm-sensors.service))"
counted() { snap $D; [[ ${P[$D:StatusText]} =~ refused:\ [0-9]+\ from\ other ]]; }
wait_for 20 counted
txt=${P[$D:StatusText]}
[[ $txt == *"refused: 10 from other sources (most from 127.0.0.2)"* ]] && [[ $txt != *10.0.0.9* ]] && ok ||
	bad "IPAddressAllow=: want 10 refused by the daemon (from 127.0.0.2), none of 10.0.0.9's 30: status '$txt'"

mark reload
# --- 6. reload: a broken configuration is refused and said so (systemctl's
# status and the journal, read at the end), the daemon untouched; a good
# one is reloaded
C=/etc/radalign/radalign.json
cp "$C" /run/radalign-vm/good.json
sed -i 's/"sensor_timeout_ms": 5000/"sensor_timeout_ms": 10/' "$C"
grep -q '"sensor_timeout_ms": 10,' "$C" || bad "the broken configuration was not written"
out=$(systemctl reload $D 2>&1) && bad "systemctl reload with a broken configuration exited 0: '$out'" || ok
cp /run/radalign-vm/good.json "$C"
out=$(systemctl reload $D 2>&1) && ok || bad "systemctl reload with the good configuration: '$out'"
reloaded() { snap $D; [[ ${P[$D:StatusText]} == *"configuration reloaded"* ]]; }
wait_for 20 reloaded && [ "${P[$D:MainPID]}" = "$pid" ] && [ "${P[$D:NRestarts]}" = 0 ] && ok ||
	bad "the good configuration was not reloaded by the same radalignd: status '${P[$D:StatusText]}', pid ${P[$D:MainPID]} (was $pid)"

mark watchdog
# --- 7. the watchdog: alive over two of its intervals, then hung (SIGSTOP):
# killed at WatchdogSec and started again
[ "${P[$D:WatchdogUSec]}" = 3s ] && ok || bad "WatchdogSec is '${P[$D:WatchdogUSec]}', want the test's 3s (radalignd.service.d/vm.conf)"
age=$(($(now_us) - ${P[$D:ExecMainStartTimestampMonotonic]}))
[ $age -lt 6500000 ] && sleep "$(awk -v a=$age 'BEGIN {print (6500000 - a) / 1e6}')"
snap $D
[ "${P[$D:NRestarts]}" = 0 ] && [ "${P[$D:MainPID]}" = "$pid" ] && ok ||
	bad "radalignd restarted before it was stopped (its WATCHDOG=1 not seen?): ${P[$D:NRestarts]} restarts"
kill -STOP "$pid"
stopped=$SECONDS
back() { snap $D; [ "${P[$D:NRestarts]}" = 1 ] && [ "${P[$D:ActiveState]}/${P[$D:SubState]}" = active/running ] && [ "${P[$D:MainPID]}" != "$pid" ]; }
if wait_for 60 back; then
	ok
	echo "vm: systemd: the hung radalignd was killed and running again $((SECONDS - stopped)) s after SIGSTOP (WatchdogSec=3s, RestartSec=1s)"
else
	bad "the stopped radalignd was not restarted: ${P[$D:ActiveState]}/${P[$D:SubState]}, ${P[$D:NRestarts]} restarts"
	kill -CONT "$pid" 2>/dev/null
fi

mark selftest-fail
# --- 2, the end: the self-test alone (the daemon stopped: it holds the
# state directory's lock) on a stored FAIL: the unit failed, the misaligned
# DTC set, the line never driven to 1
systemctl stop $D
sed -e 's/"verdict": 0/"verdict": 1/' -e 's/"pitch_deg": 0.12/"pitch_deg": 2.5/' "$HERE/result-pass.json" >/var/lib/radalign/result.json
systemctl start $ST 2>/dev/null
snap $ST
[ "${P[$ST:ExecMainStatus]}" = 1 ] && [ "${P[$ST:Result]}/${P[$ST:ActiveState]}" = exit-code/failed ] && ok ||
	bad "the self-test on a stored FAIL: status ${P[$ST:ExecMainStatus]}, ${P[$ST:Result]}/${P[$ST:ActiveState]}, want 1, exit-code/failed"
s0=${P[$ST:ExecMainStartTimestampMonotonic]} s1=${P[$ST:ExecMainExitTimestampMonotonic]}
[ "$s1" -gt "$s0" ] && [ -z "$(led_between "$s0" "$s1" | tr -d '0 ')" ] && ok ||
	bad "the status line was '$(led_between "$s0" "$s1")' while the self-test on a FAIL ran ($s0-$s1 us)"
dtc=$(sed -n 's/.*"status": \[\([0-9, ]*\)\].*/\1/p' /var/lib/radalign/dtc.json) # misaligned, not calibrated, ...
[ $((${dtc%%,*} & 1)) = 1 ] && [ $(($(cut -d, -f2 <<<"$dtc") & 1)) = 0 ] && ok ||
	bad "a stored FAIL: dtc.json $(cat /var/lib/radalign/dtc.json), want misaligned testFailed, not-calibrated not"

mark journal
# --- what the units said, read once: the boot's self-test, the refused
# reload (check-config's reason), the watchdog, the self-test on a FAIL,
# and nothing of the stranger (the BPF filter dropped it before the socket)
J=$(journalctl -b -q -o cat --no-pager -u $D -u $ST)
[[ $J == *"self-test: both sensors stream; stored result PASS"* ]] && ok || bad "the boot's self-test did not log its stored PASS"
[[ $J == *"daemon.sensor_timeout_ms: 10 is out of range"* ]] && ok || bad "the journal does not say why the reload was refused"
[[ $J == *"radalignd.service: Watchdog timeout"* ]] && ok || bad "no 'Watchdog timeout' in the journal"
[[ $J == *"stored result FAIL (misaligned)"* ]] && ok || bad "the self-test on a FAIL did not say misaligned"
[[ $J == *"configuration reloaded from"* ]] && ok || bad "the good reload is not in the journal"
[[ $J != *10.0.0.9* ]] && [[ $J == *"a datagram from 127.0.0.2 refused"* ]] && ok ||
	bad "the journal on the LiDAR's strangers: $(grep -E 'datagram|10\.0\.0\.9' <<<"$J")"
mark end
# the marks as the seconds of each part: "checks 12.3 selftest 1.2 ..."
echo "vm: systemd: seconds after the kernel's start, then each part's:" $(awk -v m="$marks" 'BEGIN {
	n = split(m, a, " "); printf "%s %.0f;", a[1], a[2]
	for (i = 3; i < n; i += 2) printf " %s %.1f", a[i - 2], a[i + 1] - a[i - 1]; printf "; end %.0f\n", a[n] }')
# the whole boot's journal beside the log, for a failure's reader
[ "$fail" = 0 ] || journalctl -b -o short-monotonic --no-pager >"$S/journal.txt" 2>&1
echo "$pass passed, $fail failed"
