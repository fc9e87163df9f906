#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Run every test in each build directory given (plain, sanitized, ...), then the
# fuzzers briefly, and print the grand total "N passed, N failed".
# usage: tests/run.sh BUILD_DIR [BUILD_DIR...]
# The tests run RADALIGN_TEST_JOBS at a time (default 2, the machines' cores),
# the VM tier beside them (its guest keeps ~0.7 of a core busy: counted as a
# slot, it left the rest idle for its ~10 minutes), the longest first (the
# durations of the last run, BUILD_DIR/test-times, else a few known ones), so
# that no long test starts last; their results are then counted and printed in
# a fixed order, each with its duration and processor time.
set -u
cd "$(dirname "$0")/.."
total_pass=0 total_fail=0 total_cpu=0 t_start=$SECONDS
FUZZ_SECONDS=${FUZZ_SECONDS:-10}
JOBS=${RADALIGN_TEST_JOBS:-2}
# The one Python the tests run for the test-side tools (cantools, python-can,
# udsoncan, can-isotp, dpkt): make deps's virtual environment, build/venv
# (make check passes it); the system's python3 only when there is none
if [ -z "${RA_PYTHON:-}" ]; then
	RA_PYTHON=python3
	[ -x build/venv/bin/python3 ] && RA_PYTHON=$PWD/build/venv/bin/python3
fi
export RA_PYTHON
echo "tests/run.sh: Python $RA_PYTHON"

LOG=$(mktemp -d)
trap 'rm -rf "$LOG"' EXIT
ORDER=() # job ids in the order their results are printed
NAMES=()
declare -A CMD=() NAME_OF=()

# A job: its output to LOG/ID.log, its exit status to LOG/ID.status, its wall
# time to LOG/ID.time and its processor time to LOG/ID.cpu. add queues it;
# run_queue starts them, at most JOBS at once beside the VM tier.
add() { # ID NAME COMMAND...
	local id=$1 name=$2
	shift 2
	ORDER+=("$id")
	NAMES+=("$name")
	NAME_OF[$id]=$name
	CMD[$id]=$(printf '%q ' "$@")
}
VM_PID=
running() { # the jobs running, the VM tier not counted
	local n=0 p
	for p in $(jobs -rp); do [ "$p" = "$VM_PID" ] || n=$((n + 1)); done
	echo "$n"
}
start() { # ID
	local id=$1
	(
		t0=$SECONDS
		eval "${CMD[$id]}" >"$LOG/$id.log" 2>&1
		echo $? >"$LOG/$id.status"
		echo $((SECONDS - t0)) >"$LOG/$id.time"
		# its processor time (user + system, its processes' waited-for
		# children included): the machine's 2 cores are the bound, not the
		# two slots, so this is what a test costs make check
		# (times in this shell, not in a pipe's child, which has no children yet)
		times >"$LOG/$id.times"
		awk 'NR == 2 {n = 0; for (i = 1; i <= 2; i++) {split($i, a, /[ms]/); n += a[1] * 60 + a[2]}; printf "%.0f\n", n}' \
			"$LOG/$id.times" >"$LOG/$id.cpu"
	) &
}
# the expected seconds of a job: the last run's (BUILD_DIR/test-times, one
# "SECONDS<TAB>NAME" a line), else the idle machine's for the long ones
declare -A EST=()
HIST=$1/test-times
if [ -f "$HIST" ]; then
	while IFS=$'\t' read -r secs name; do
		[[ $secs =~ ^[0-9]+$ ]] && EST[$name]=$secs
	done <"$HIST"
fi
guess() { # NAME
	[ -n "${EST[$1]:-}" ] && { echo "${EST[$1]}"; return; }
	case "$1" in
	*test_radalignd.sh*tsan*) echo 148 ;;
	*test_daemon_check.sh*) echo 105 ;;
	*test_stats.py*) echo 90 ;;
	tests/static/test_static.sh*) echo 89 ;;
	*test_starts.sh*san* | *test_report_set.sh*san* | *test_check.sh*san* | *test_inputs.sh*san*) echo 80 ;;
	*) echo 0 ;;
	esac
}
run_queue() { # the queued jobs but the VM tier's, longest first (ties: as queued)
	local k id
	for k in "${!ORDER[@]}"; do
		id=${ORDER[$k]}
		[ "$id" = vm ] && continue
		printf '%s\t%s\t%s\n' "$(guess "${NAME_OF[$id]}")" "$k" "$id"
	done | sort -t $'\t' -k1,1nr -k2,2n | cut -f3 >"$LOG/queue"
	while read -r id; do
		while [ "$(running)" -ge "$JOBS" ]; do wait -n; done
		start "$id"
	done <"$LOG/queue"
}

record() { # NAME LOGFILE STATUS SECONDS CPU_SECONDS
	local name=$1 log=$2 status=$3 secs=$4 cpu=$5 line p f
	case $cpu in "" | *[!0-9]*) ;; *) total_cpu=$((total_cpu + cpu)) ;; esac
	line=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$log" | tail -n 1)
	if [ -z "$line" ]; then
		p=0 f=1
		echo "== $name: no result line (exit status $status)"
		tail -n 20 "$log"
	else
		p=${line%% passed*}
		f=${line#*, }
		f=${f%% failed}
		# a crash after the summary still counts as a failure
		[ "$status" != 0 ] && [ "$f" = 0 ] && f=1
		echo "== $name: $p passed, $f failed ($secs s, $cpu s CPU)"
		[ "$f" != 0 ] && grep -E 'FAIL|ERROR|runtime error' "$log" | head -n 20
	fi
	total_pass=$((total_pass + p))
	total_fail=$((total_fail + f))
}

# a ThreadSanitizer build (make's tsan-tests) holds the daemon's tests only:
# those, and test_radalignd.sh, run there; one report fails the test
tsan_only() { # BUILD_DIR TEST
	case "$1" in *tsan*) ;; *) return 1 ;; esac
	case "$(basename "$2")" in
	test_routine | test_daemon_parts | test_feed | test_check_job | test_ring | test_worker | test_radalignd.sh) return 1 ;;
	esac
	return 0
}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

# the VM tier: real SocketCAN (vcan) and can-utils under qemu, with the plain
# build; its bounds are TCG's, far above what it measures beside other tests
if [ "${RADALIGN_SKIP_VM:-0}" != 1 ]; then
	add vm "tests/vm/run.sh ($1)" timeout 1800 tests/vm/run.sh "$1"
	start vm
	VM_PID=$!
fi

# the build's own checks, once, on the first (plain) build: its hardening
# (readelf) and the static analysers (cppcheck, gcc -fanalyzer)
i=0
for t in tests/static/test_*.sh; do
	[ -f "$t" ] || continue
	add "b$((i++))" "$t ($1)" timeout 900 "$t" "$1"
done
for B in "$@"; do
	for t in "$B"/tests/unit/test_*; do
		[ -x "$t" ] || continue
		tsan_only "$B" "$t" && continue
		add "u$((i++))" "$t" timeout 600 "$t"
	done
	for t in tests/cli/test_*.sh tests/cli/test_*.py; do
		[ -f "$t" ] || continue
		tsan_only "$B" "$t" && continue
		n=$(basename "$t")
		# the statistics and the browser run many whole sessions; their C paths run
		# under the sanitizers in test_check and test_radalignd, at a fraction of the time
		# (the camera's: in test_camera_register; its frames cost ~0.1 s each to detect)
		case "$B:$n" in
		*san*:test_stats.py | *san*:test_report_html.py | *san*:test_camera.sh | *san*:test_yaw.py) continue ;;
		esac
		# the whole-session CLI tests whose paths are the plain build's too run once,
		# under the sanitizers (each is 50-110 s; the plain programs run whole
		# sessions in test_stats, test_daemon_check, test_radalignd and the VM tier)
		case "$B:$n" in
		*san*:*) ;;
		*:test_check.sh | *:test_inputs.sh | *:test_report_set.sh | *:test_starts.sh)
			[ "$#" -gt 1 ] && continue ;;
		esac
		case "$t" in
		*.py) add "c$((i++))" "$t ($B)" timeout 600 "$RA_PYTHON" "$t" "$B" ;;
		*) add "c$((i++))" "$t ($B)" timeout 600 "$t" "$B" ;;
		esac
	done
done

# fuzzers: a fresh copy of the seed corpus, so the tree is not written to
fuzz_one() { # FUZZER
	local fz=$1 n corpus work st
	n=$(basename "$fz")
	corpus=tests/fuzz/corpus/${n#fuzz_}
	work=$LOG/corpus-$n
	mkdir -p "$work" "$LOG/art-$n"
	[ -d "$corpus" ] && cp "$corpus"/* "$work"/ 2>/dev/null
	timeout $((FUZZ_SECONDS + 60)) "$fz" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
		-artifact_prefix="$LOG/art-$n/" "$work" 2>&1
	st=$?
	if [ "$st" = 0 ]; then
		echo "1 passed, 0 failed"
	else
		echo "0 passed, 1 failed"
		# keep the input that failed where the developer can find it
		mkdir -p "$B/fuzz-failures" && cp "$LOG/art-$n"/* "$B/fuzz-failures/" 2>/dev/null
	fi
}
B=$1
for fz in "$B"/fuzz/fuzz_*; do
	[ -x "$fz" ] || continue
	add "fz-$(basename "$fz")" "$fz" fuzz_one "$fz"
done
run_queue
wait

for k in "${!ORDER[@]}"; do
	id=${ORDER[$k]} name=${NAMES[$k]}
	record "$name" "$LOG/$id.log" "$(cat "$LOG/$id.status" 2>/dev/null || echo 99)" "$(cat "$LOG/$id.time" 2>/dev/null || echo '?')" \
		"$(cat "$LOG/$id.cpu" 2>/dev/null || echo '?')"
	case "$id" in
	vm) grep -E '^vm: ' "$LOG/$id.log" | sed 's/^/   /' ;;
	c*) grep -h '^systemd-analyze security' "$LOG/$id.log" | sed 's/^/   /' ;; # the units' exposure
	b*) grep -h '^static: ' "$LOG/$id.log" | sed 's/^/   /' ;;              # the analysers' findings and time
	fz-*)
		runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$LOG/$id.log" | grep -oE '[0-9]+$')
		echo "   (${id#fz-}: ${runs:-?} inputs in ${FUZZ_SECONDS} s)"
		grep -E 'ERROR|SUMMARY|Test unit written' "$LOG/$id.log" | head
		;;
	esac
done

# this run's durations, the next run's order (a whole file renamed into place:
# another run beside this one reads the old file or the new one)
for id in "${ORDER[@]}"; do
	[ -f "$LOG/$id.time" ] && printf '%s\t%s\n' "$(cat "$LOG/$id.time")" "${NAME_OF[$id]}"
done >"$LOG/test-times" && mv -f "$LOG/test-times" "$HIST.$$" 2>/dev/null && mv -f "$HIST.$$" "$HIST"
echo "tests/run.sh: $((SECONDS - t_start)) s, $total_cpu s of CPU (load average now $(cut -d' ' -f1-3 /proc/loadavg))"
echo "$total_pass passed, $total_fail failed"
[ "$total_fail" = 0 ]
