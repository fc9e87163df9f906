# SPDX-License-Identifier: Apache-2.0
# The status GPIO on a gpio-sim chip (sourced by guest.sh inside the VM: it
# shares ok/bad, $B and $T). The chip is made here through configfs; our
# driver is tests/vm/test_gpio, the peers are the gpiod tools and gpio-sim's
# sysfs. gpio-sim itself was built on the host by tests/vm/gpiosim.sh.
GS=/sys/kernel/config/gpio-sim
GD=$GS/radalign
g_label=radalign-sim g_name=RADAR_ALIGN_OK g_named=3 g_busy=7

# a tests/vm program's "N passed, N failed" added to ours
g_counts() {
	local line p f
	line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$1" | tail -n 1)
	p=${line%% passed*}; f=${line#*, }; f=${f%% failed}
	[ -n "$line" ] || { p=0; f=1; }
	[ "$2" != 0 ] && [ "$f" = 0 ] && f=1
	pass=$((pass + p)); fail=$((fail + f))
}

if [ -f "$B/vm-gpiosim.failed" ]; then
	bad "no gpio-sim modules, the GPIO tests did not run: $(cat "$B/vm-gpiosim.failed")"
elif [ ! -d "$GS" ]; then
	bad "gpio-sim: no $GS in the guest: $(lsmod | grep -cE '^(irq_sim|gpio_sim) ') of irq_sim, gpio_sim loaded; $(dmesg | grep -iE 'gpio|irq_sim' | tail -n 2 | tr '\n' ' ')"
elif ! { mkdir "$GD" "$GD/bank0" "$GD/bank0/line$g_named" &&
	echo 8 >"$GD/bank0/num_lines" && echo "$g_label" >"$GD/bank0/label" &&
	echo "$g_name" >"$GD/bank0/line$g_named/name" && echo 1 >"$GD/live"; }; then
	bad "gpio-sim: cannot create a chip through configfs"
else
	ok
	g_chip=$(cat "$GD/bank0/chip_name")
	g_sys=/sys/devices/platform/$(cat "$GD/dev_name")/$g_chip
	echo "gpio-sim: $g_chip ($g_sys)"
	[ "$(timeout 10 gpiofind "$g_name")" = "$g_chip $g_named" ] && ok || bad "gpiofind $g_name: $(gpiofind "$g_name" 2>&1)"
	timeout 10 gpiodetect | grep -q "^$g_chip \[$g_label\] (8 lines)" && ok || bad "gpiodetect: $(gpiodetect 2>&1)"

	# another consumer holds a line, for the busy case
	timeout 120 gpioset --mode=signal "$g_chip" "$g_busy=1" &
	g_set=$!
	for _ in $(seq 50); do [ "$(cat "$g_sys/sim_gpio$g_busy/value")" = 1 ] && break; sleep 0.1; done

	# the driver: by chip, path, label and name, active-low, the errors; and
	# the same test built against libgpiod 2 (-DRA_GPIOD_V2) when one is in
	# $B/tests/vm/gpiod2 (the Makefile does not build it: Debian 12 has 1.6)
	for g_t in "$B/tests/vm/test_gpio" "$B/tests/vm/gpiod2/test_gpio"; do
		[ -x "$g_t" ] || { [ "$g_t" = "$B/tests/vm/test_gpio" ] && bad "test_gpio not built"; continue; }
		echo "-- ${g_t#$B/}"
		timeout 60 "$g_t" "$g_chip" "$g_sys" "$g_label" "$g_name" "$g_named" "$g_busy" >"$T/gpio.log" 2>&1
		g_st=$?
		cat "$T/gpio.log"
		g_counts "$T/gpio.log" "$g_st"
	done
	kill $g_set 2>/dev/null
	wait $g_set 2>/dev/null

	# held by our driver, gpioinfo names the consumer and the sysfs value follows
	g_info() { timeout 10 gpioinfo "$g_chip" | grep -E "^[[:space:]]+line +$g_named:"; }
	for g_mode in active-high active-low; do
		g_arg=; [ $g_mode = active-low ] && g_arg=--active-low
		timeout 60 "$B/tests/vm/test_gpio" --hold "$g_chip" "$g_named" 1 $g_arg >"$T/hold.log" 2>&1 &
		g_h=$!
		for _ in $(seq 100); do grep -q holding "$T/hold.log" && break; sleep 0.1; done
		g_want=1; [ $g_mode = active-low ] && g_want=0
		g_i=$(g_info)
		echo "$g_i" | grep -qE "\"$g_name\" +\"radalignd\" +output +$g_mode +\[used\]" && ok ||
			bad "gpioinfo while held ($g_mode): '$g_i' ($(cat "$T/hold.log"))"
		[ "$(cat "$g_sys/sim_gpio$g_named/value")" = $g_want ] && ok ||
			bad "held $g_mode at 1: sim_gpio$g_named is $(cat "$g_sys/sim_gpio$g_named/value"), want $g_want"
		kill -TERM $g_h 2>/dev/null
		wait $g_h && ok || bad "test_gpio --hold ($g_mode) did not end cleanly: $(cat "$T/hold.log")"
	done
	g_i=$(g_info)
	echo "$g_i" | grep -qw unused && [ "$(cat "$g_sys/sim_gpio$g_named/value")" = 0 ] && ok ||
		bad "after release: '$g_i', sim_gpio$g_named $(cat "$g_sys/sim_gpio$g_named/value")"

	echo 0 >"$GD/live"
	rmdir "$GD/bank0/line$g_named" "$GD/bank0" "$GD"
fi
