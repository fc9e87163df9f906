# SPDX-License-Identifier: Apache-2.0
# UDS over real ISO-TP (sourced by guest.sh: ok/bad, $B, $T): the ISO-TP
# driver against itself and a CAN_RAW observer, then the UDS engine over the
# driver (tests/vm/uds_serve, a scripted daemon) against a udsoncan tester
# and can-utils (tests/vm/uds_tester.py). The daemon's own UDS run is a
# profile of the same tester ("daemon").

# add a program's "N passed, N failed" to ours; no line or a bad exit is a failure
uds_add() { # NAME LOG STATUS
	local line p f
	line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$2" | tail -n 1)
	if [ -z "$line" ]; then
		p=0 f=1
		echo "FAIL: $1: no result line (exit status $3)"
		tail -n 15 "$2"
	else
		p=${line%% passed*}
		f=${line#*, }
		f=${f%% failed}
		[ "$3" != 0 ] && [ "$f" = 0 ] && f=1
	fi
	pass=$((pass + p))
	fail=$((fail + f))
}

# a python3 that has udsoncan and can-isotp: the guest's PATH is minimal and
# the host may have installed them for another interpreter (pyenv)
uds_python() {
	local c
	for c in python3 /usr/local/bin/python3 /root/.pyenv/shims/python3 /root/.pyenv/versions/*/bin/python3; do
		command -v "$c" >/dev/null 2>&1 || [ -x "$c" ] || continue
		"$c" -c 'import udsoncan, isotp' 2>/dev/null && { echo "$c"; return 0; }
	done
	return 1
}

U=$B/tests/vm/uds_serve
if [ ! -x "$U" ]; then
	bad "uds_serve not built"
else
	t0=$(date +%s)
	timeout 120 "$U" --driver-test vcan0 >"$T/uds_driver.log" 2>&1
	st=$?
	t1=$(date +%s)
	cat "$T/uds_driver.log"
	uds_add "uds_serve --driver-test" "$T/uds_driver.log" $st

	"$U" vcan0 --req 0x7B0 --resp 0x7B8 --func 0x7DF 2>"$T/uds_serve.err" &
	up=$!
	for _ in $(seq 100); do grep -q "listening on vcan0" "$T/uds_serve.err" 2>/dev/null && break; sleep 0.2; done
	grep -q "listening on vcan0" "$T/uds_serve.err" && ok || bad "uds_serve never listened: $(cat "$T/uds_serve.err")"
	# the test Python (guest.sh puts it first on the PATH) has them: make
	# test-deps; probing costs a Python start (seconds under TCG)
	if [ -s "$B/vm-python" ]; then PY=python3; else PY=$(uds_python); fi
	if [ -z "$PY" ]; then
		bad "no python3 with udsoncan and can-isotp (make deps)"
	else
		timeout 300 "$PY" "$(dirname "$0")/uds_tester.py" --iface vcan0 --req 0x7B0 --resp 0x7B8 --func 0x7DF \
			--profile engine >"$T/uds_tester.log" 2>&1
		st=$?
		cat "$T/uds_tester.log"
		echo "uds: driver test $((t1 - t0)) s, engine + tester $(($(date +%s) - t1)) s"
		uds_add "uds_tester.py --profile engine" "$T/uds_tester.log" $st
	fi
	kill -TERM $up 2>/dev/null
	wait $up
	st=$?
	cat "$T/uds_serve.err"
	# it ends cleanly on SIGTERM, and nothing failed on its side
	[ "$st" = 0 ] && grep -q " 0 errors" "$T/uds_serve.err" && ok || bad "uds_serve: exit $st"
fi
