#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalign-vm-check.service (the VM tier's systemd boot, tests/vm/systemd/
# boot.sh): with systemd as PID 1, the units installed by make install and
# enabled, a real systemd-udevd, after the boot's self-test and radalignd's
# start, asserts what the units promise (radalignd(8), SYSTEMD UNITS):
#   1. both units are the installed ones, enabled, the self-test ran first;
#   2. the self-test drove the status line from the stored result and left
#      the unit's status and DTCs from it (PASS at boot; FAIL and none at
#      the end, with the daemon stopped);
#   3. the udev rule gave the GPIO chip to group radalign and the
#      unprivileged daemon holds the line;
#   4. the sandbox: no capabilities, seccomp, no new privileges, and no
#      file the daemon's user writes is seen outside the state directory;
#   5. IPAddressAllow=: a foreign LiDAR source never reaches the daemon;
#   6. systemctl reload with a broken configuration is refused, and says so;
#   7. a hung daemon (SIGSTOP) is killed by the watchdog and restarted.
# usage: check.sh BUILD_DIR    (last line "N passed, N failed")
set -u
B=$1
HERE=$(cd "$(dirname "$0")" && pwd)
S=$B/vm-sd
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
# a unit's properties, all in one call: snap ARRAY UNIT, then ${ARRAY[Name]}
snap() {
	local -n a=$1
	local k v
	a=()
	while IFS='=' read -r k v; do a[$k]=$v; done < <(systemctl show "$2")
}
p() { systemctl show -P "$2" "$1"; } # UNIT PROPERTY
declare -A d st
now_us() { awk '{printf "%.0f", $1 * 1e6}' /proc/uptime; } # CLOCK_BOOTTIME ~ MONOTONIC: no suspend here
since() { journalctl -b -q -o cat --no-pager -u "$1" --since "@$2"; } # UNIT EPOCH
wait_for() { # SECONDS COMMAND...: until COMMAND succeeds
	local end=$((SECONDS + $1))
	shift
	until "$@"; do
		[ $SECONDS -ge $end ] && return 1
		sleep 0.2
	done
}
D=radalignd.service ST=radalign-selftest.service
echo "vm: systemd: the checks begin $(cut -d' ' -f1 /proc/uptime) s after the kernel's start"
# the setup's own findings count here
while read -r l; do bad "$l"; done < <(grep '^FAIL' "$S/setup.log")
chip=$(cat /run/radalign-vm/chip 2>/dev/null)
V=/run/radalign-vm/gpio-value

# --- 1. the installed, enabled units; the self-test before the daemon
snap d $D
snap st $ST
[ "${d[FragmentPath]}" = /usr/local/lib/systemd/system/radalignd.service ] &&
	[ "${st[FragmentPath]}" = /usr/local/lib/systemd/system/radalign-selftest.service ] && ok ||
	bad "the units are not make install's: ${d[FragmentPath]} ${st[FragmentPath]}"
[ "${d[UnitFileState]}/${st[UnitFileState]}" = enabled/enabled ] && ok || bad "not enabled: ${d[UnitFileState]}/${st[UnitFileState]}"
st_start=${st[ExecMainStartTimestampMonotonic]} st_exit=${st[ExecMainExitTimestampMonotonic]}
d_start=${d[ExecMainStartTimestampMonotonic]}
echo "vm: systemd: the self-test ran $(((st_exit - st_start) / 1000)) ms, from $((st_start / 1000)) ms after boot; radalignd started $(((d_start - st_exit) / 1000)) ms after its end"
[ "$st_exit" -gt 0 ] && [ "$d_start" -ge "$st_exit" ] && ok ||
	bad "the self-test (start $st_start, exit $st_exit us) did not end before radalignd started ($d_start us)"
[ "${d[ActiveState]}/${d[SubState]}" = active/running ] && ok ||
	bad "radalignd is ${d[ActiveState]}/${d[SubState]}: $(journalctl -b -q -o cat -u $D | tail -n 5)"

# --- 2. the boot's self-test: the stored PASS, its status and the line
[ "${st[Result]}" = success ] && [ "${st[ExecMainStatus]}" = 0 ] && ok ||
	bad "the self-test: result ${st[Result]}, status ${st[ExecMainStatus]}, want success and 0 (PASS)"
journalctl -b -q -o cat -u $ST | grep -q 'self-test: both sensors stream; stored result PASS' && ok ||
	bad "the self-test's journal: $(journalctl -b -q -o cat -u $ST | tail -n 4)"
# the line's value while the self-test held it (the LiDAR came a second
# late, so it waited with the line driven): 1 for a PASS, the pull (0) before
led_between() { # FROM_US TO_US: the values sampled within
	awk -v a="$1" -v b="$2" '$1 >= a && $1 <= b {print $2}' "$S/gpio.log" | sort -u | tr '\n' ' '
}
during=$(led_between "$st_start" "$st_exit")
before=$(awk -v a="$st_start" '$1 < a {v = $2} END {print v}' "$S/gpio.log")
[ "$before" = 0 ] && [[ $during == *1* ]] && ok ||
	bad "the status line: '$before' before the self-test, '$during' while it ran, want 0 before, 1 while it ran (gpio.log: $(tr '\n' ' ' <"$S/gpio.log"))"

# --- 3. udev: the chip is group radalign's; the daemon without privileges holds it
[ -n "$chip" ] && [ "$(stat -c '%U %G %a' "/dev/$chip")" = "root radalign 660" ] && ok ||
	bad "/dev/$chip is $(stat -c '%U %G %a' "/dev/$chip" 2>&1), want root radalign 660 (60-radalign-gpio.rules under systemd-udevd)"
info=$(timeout 10 gpioinfo "$chip" 2>&1 | grep -E '^[[:space:]]+line +3:')
[[ $info =~ \"RADAR_ALIGN_OK\"\ +\"radalignd\"\ +output ]] && [ "$(cat $V)" = 1 ] && ok ||
	bad "radalignd does not hold the line at 1 (stored PASS): '$info', value $(cat $V)"

# --- 4. the sandbox of the running daemon
pid=${d[MainPID]}
ps=$(cat "/proc/$pid/status")
for k in CapInh CapPrm CapEff CapBnd CapAmb; do
	grep -qE "^$k:[[:space:]]+0{16}$" <<<"$ps" && ok || bad "radalignd $k: $(grep "^$k:" <<<"$ps")"
done
grep -qE '^Seccomp:[[:space:]]+2$' <<<"$ps" && grep -qE '^NoNewPrivs:[[:space:]]+1$' <<<"$ps" && ok ||
	bad "radalignd: $(grep -E '^(Seccomp|NoNewPrivs):' <<<"$ps" | tr '\n' ' ') (want Seccomp 2, NoNewPrivs 1)"
uid=$(id -u radalign) gid=$(id -g radalign)
grep -qE "^Uid:[[:space:]]+$uid[[:space:]]" <<<"$ps" && ok || bad "radalignd does not run as radalign ($uid): $(grep ^Uid: <<<"$ps")"
# the mounts it can write: the state directory, its private /tmp and
# /var/tmp, and the API file systems the unit leaves (/dev for the GPIO chip
# under DevicePolicy=closed, /proc under ProtectProc=invisible, the private
# IPC namespace's /dev/mqueue); nothing shared with the rest of the system
rw=$(awk '$6 ~ /^rw(,|$)/ {print $5}' "/proc/$pid/mountinfo" | grep -vxE '/var/lib/radalign|/tmp|/var/tmp|/dev|/dev/pts|/dev/mqueue|/proc' | tr '\n' ' ')
[ -z "$rw" ] && ok || bad "sandbox: radalignd can write these mounts: $rw"
# as the daemon's user in the daemon's namespaces: a file in each place its
# permissions let it write (and a few they do not); seen from outside, only
# the state directory's may exist
probe=.radalign-probe-$$
places="/ /etc /etc/radalign /usr/local/sbin /var/lib /var/lib/radalign /var/lib/radalign-elsewhere /var/log /var/cache
	/root /home /run /run/lock /run/user /dev /dev/shm /dev/mqueue /tmp /var/tmp /srv /opt $B"
inside=$(nsenter -t "$pid" -U -m -S "$uid" -G "$gid" -- /bin/sh -c \
	'p=$1; shift; for d; do [ -d "$d" ] && true >"$d/$p" && echo "$d"; done; true' sh "$probe" $places 2>"$S/nsenter.err")
seen=
for d in $inside; do [ -e "$d/$probe" ] && seen="$seen $d"; done
echo "vm: systemd: the daemon's user wrote in:" $inside "; seen outside:$seen"
[ "$seen" = " /var/lib/radalign" ] && ok || bad "sandbox: the daemon's user wrote where others see it:$seen (inside: $inside; $(grep -v 'cannot create' "$S/nsenter.err"))"
(cd / && for d in $inside; do rm -f "$d/$probe"; done)

# --- 5. IPAddressAllow=: a stranger's datagrams never reach the socket; a
# localhost one not the LiDAR's does, and the daemon refuses and counts it
t0=$(date +%s)
python3 -S "$HERE/vmhelp.py" send "$S/lidar.bin" 2368 10.0.0.9,192.168.1.201,30 127.0.0.2,127.0.0.1,10 ||
	bad "sending the datagrams"
counted() { p $D StatusText | grep -q 'refused: [0-9]* from other sources'; }
wait_for 10 counted
txt=$(p $D StatusText)
[[ $txt == *"refused: 10 from other sources (most from 127.0.0.2)"* ]] && [[ $txt != *10.0.0.9* ]] && ok ||
	bad "IPAddressAllow=: want 10 refused by the daemon (from 127.0.0.2), none of 10.0.0.9's 30: status '$txt'"
since $D "$t0" | grep -q '10\.0\.0\.9' && bad "radalignd logged 10.0.0.9: $(since $D "$t0" | grep 10.0.0.9)" || ok

# --- 6. reload: a broken configuration is refused and said so, both by
# systemctl reload and by the daemon itself (a SIGHUP past systemctl)
C=/etc/radalign/radalign.json
cp "$C" /run/radalign-vm/good.json
sed -i 's/"sensor_timeout_ms": 5000/"sensor_timeout_ms": 10/' "$C"
grep -q '"sensor_timeout_ms": 10,' "$C" || bad "the broken configuration was not written"
t0=$(date +%s)
out=$(systemctl reload $D 2>&1)
rc=$?
[ "$rc" != 0 ] && ok || bad "systemctl reload with a broken configuration exited 0: '$out'"
wait_for 5 bash -c "journalctl -b -q -o cat -u $D --since @$t0 | grep -q 'sensor_timeout_ms: 10 is out of range'" && ok ||
	bad "the journal does not say why the reload was refused: $(since $D "$t0" | tail -n 3)"
snap d $D
[ "${d[MainPID]}" = "$pid" ] && [ "${d[ActiveState]}" = active ] && ok ||
	bad "after the refused reload radalignd is ${d[ActiveState]}, pid ${d[MainPID]} (was $pid)"
systemctl kill -s HUP --kill-who=main $D
refused() { p $D StatusText | grep -q 'reload refused, the running configuration is kept: .*sensor_timeout_ms: 10 is out of range'; }
wait_for 10 refused && ok || bad "SIGHUP with a broken configuration: status '$(p $D StatusText)'"
cp /run/radalign-vm/good.json "$C"
t0=$(date +%s)
out=$(systemctl reload $D 2>&1) && ok || bad "systemctl reload with the good configuration: '$out'"
reloaded() { p $D StatusText | grep -q 'configuration reloaded'; }
wait_for 10 reloaded && since $D "$t0" | grep -q 'configuration reloaded from' && ok ||
	bad "the good configuration was not reloaded: status '$(p $D StatusText)', journal $(since $D "$t0" | tail -n 2)"

# --- 7. the watchdog: alive over two of its intervals, then hung (SIGSTOP):
# killed at WatchdogSec and started again
snap d $D
[ "${d[WatchdogUSec]}" = 3s ] && ok || bad "WatchdogSec is '${d[WatchdogUSec]}', want the test's 3s (radalignd.service.d/vm.conf)"
age=$(($(now_us) - ${d[ExecMainStartTimestampMonotonic]}))
[ $age -lt 6500000 ] && sleep "$(awk -v a=$age 'BEGIN {print (6500000 - a) / 1e6}')"
snap d $D
[ "${d[NRestarts]}" = 0 ] && [ "${d[MainPID]}" = "$pid" ] && ok ||
	bad "radalignd restarted before it was stopped (its WATCHDOG=1 not seen?): ${d[NRestarts]} restarts"
t0=$(date +%s)
kill -STOP "$pid"
stopped=$SECONDS
back() { snap d $D; [ "${d[NRestarts]}" = 1 ] && [ "${d[ActiveState]}/${d[SubState]}" = active/running ] && [ "${d[MainPID]}" != "$pid" ]; }
if wait_for 40 back; then
	ok
	echo "vm: systemd: the hung radalignd was killed and running again $((SECONDS - stopped)) s after SIGSTOP (WatchdogSec=3s, RestartSec=1s)"
else
	bad "the stopped radalignd was not restarted: ${d[ActiveState]}/${d[SubState]}, ${d[NRestarts]} restarts"
	kill -CONT "$pid" 2>/dev/null
fi
journalctl -b -q -o cat --no-pager --since "@$t0" | grep -q 'radalignd.service: Watchdog timeout' && ok ||
	bad "no 'Watchdog timeout' in the journal: $(journalctl -b -q -o cat --since "@$t0" | grep radalignd | head -n 5)"

# --- 2, the end: the self-test alone (the daemon stopped, it owns the
# state directory's lock) on a stored FAIL, then on no result
systemctl stop $D
selftest() { # WANT_STATUS: run it again, as at boot
	local s0 s1
	systemctl start $ST 2>/dev/null
	snap st $ST
	[ "${st[ExecMainStatus]}" = "$1" ] && ok || bad "the self-test exited ${st[ExecMainStatus]}, want $1: $(journalctl -b -q -o cat -u $ST | tail -n 3)"
	[ "${st[Result]}/${st[ActiveState]}" = exit-code/failed ] && ok ||
		bad "a self-test that did not pass left the unit ${st[Result]}/${st[ActiveState]}, not exit-code/failed"
	s0=${st[ExecMainStartTimestampMonotonic]} s1=${st[ExecMainExitTimestampMonotonic]}
	[ -z "$(led_between "$s0" "$s1" | tr -d '0 ')" ] && ok || bad "the status line was $(led_between "$s0" "$s1") while a self-test that did not pass ran"
}
dtc() { sed -n 's/.*"status": \[\([0-9, ]*\)\].*/\1/p' /var/lib/radalign/dtc.json | cut -d, -f"$1" | tr -d ' '; } # INDEX (1 misaligned, 2 not calibrated)
sed -e 's/"verdict": 0/"verdict": 1/' -e 's/"pitch_deg": 0.12/"pitch_deg": 2.5/' "$HERE/result-pass.json" >/var/lib/radalign/result.json
selftest 1
[ $(($(dtc 1) & 1)) = 1 ] && [ $(($(dtc 2) & 1)) = 0 ] && ok ||
	bad "a stored FAIL: dtc.json $(cat /var/lib/radalign/dtc.json), want misaligned testFailed, not-calibrated not"
journalctl -b -q -o cat -u $ST | tail -n 5 | grep -q 'stored result FAIL (misaligned)' && ok || bad "the self-test on a FAIL: $(journalctl -b -q -o cat -u $ST | tail -n 3)"
rm -f /var/lib/radalign/result.json
selftest 4
[ $(($(dtc 2) & 1)) = 1 ] && ok || bad "no stored result: dtc.json $(cat /var/lib/radalign/dtc.json), want not-calibrated testFailed"
journalctl -b -q -o cat -u $ST | tail -n 5 | grep -q 'both sensors stream; not calibrated' && ok || bad "the self-test without a result: $(journalctl -b -q -o cat -u $ST | tail -n 3)"

echo "vm: systemd: the checks end $(cut -d' ' -f1 /proc/uptime) s after the kernel's start"
# the whole boot's journal beside the log, for a failure's reader
[ "$fail" = 0 ] || journalctl -b -o short-monotonic --no-pager >"$S/journal.txt" 2>&1
echo "$pass passed, $fail failed"
