#!/bin/bash
# Run every test in each build directory given (plain, sanitized, ...), then the
# fuzzers briefly, and print the grand total "N passed, N failed".
# usage: tests/run.sh BUILD_DIR [BUILD_DIR...]
set -u
cd "$(dirname "$0")/.."
total_pass=0 total_fail=0
FUZZ_SECONDS=${FUZZ_SECONDS:-20}

t_start=$SECONDS
record() { # NAME LOGFILE STATUS
	local name=$1 log=$2 status=$3 line p f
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
		echo "== $name: $p passed, $f failed ($((SECONDS - t_start)) s)"
		[ "$f" != 0 ] && grep -E 'FAIL|ERROR|runtime error' "$log" | head -n 20
	fi
	total_pass=$((total_pass + p))
	total_fail=$((total_fail + f))
	t_start=$SECONDS
}

LOG=$(mktemp -d)
trap 'rm -rf "$LOG"' EXIT
# a ThreadSanitizer build (make's tsan-tests) holds the daemon's tests only:
# those, and test_radalignd.sh, run there; one report fails the test
tsan_only() { # BUILD_DIR TEST
	case "$1" in *tsan*) ;; *) return 1 ;; esac
	case "$(basename "$2")" in
	test_routine | test_daemon_parts | test_feed | test_check_job | test_ring | test_radalignd.sh) return 1 ;;
	esac
	return 0
}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
for B in "$@"; do
	for t in "$B"/tests/unit/test_*; do
		[ -x "$t" ] || continue
		tsan_only "$B" "$t" && continue
		n=$(basename "$t")
		UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 timeout 600 "$t" >"$LOG/$n.log" 2>&1
		record "$t" "$LOG/$n.log" $?
	done
	for t in tests/cli/test_*.sh tests/cli/test_*.py; do
		[ -f "$t" ] || continue
		tsan_only "$B" "$t" && continue
		n=$(basename "$t")
		# the statistics and the browser run many whole sessions; their C paths run
		# under the sanitizers in test_check and test_radalignd, at a fraction of the time
		# (the camera's: in test_camera_register; its frames cost ~0.1 s each to detect)
		case "$B:$n" in
		*san*:test_stats.py | *san*:test_report_html.py | *san*:test_camera.sh) continue ;;
		esac
		case "$t" in
		*.py) timeout 600 python3 "$t" "$B" >"$LOG/$n.log" 2>&1 ;;
		*) timeout 600 "$t" "$B" >"$LOG/$n.log" 2>&1 ;;
		esac
		record "$t ($B)" "$LOG/$n.log" $?
		# figures a test prints for the record (the units' exposure)
		grep -h '^systemd-analyze security' "$LOG/$n.log" | sed 's/^/   /'
	done
done

# the VM tier: real SocketCAN (vcan) and can-utils under qemu, with the plain build
B=$1
if [ "${RADALIGN_SKIP_VM:-0}" != 1 ]; then
	timeout 900 tests/vm/run.sh "$B" >"$LOG/vm.log" 2>&1
	record "tests/vm/run.sh ($B)" "$LOG/vm.log" $?
	grep -E '^vm: ' "$LOG/vm.log" | sed 's/^/   /'
fi

# fuzzers: a fresh copy of the seed corpus, so the tree is not written to
for fz in "$B"/fuzz/fuzz_*; do
	[ -x "$fz" ] || continue
	n=$(basename "$fz")
	corpus=tests/fuzz/corpus/${n#fuzz_}
	work=$LOG/corpus-$n
	mkdir -p "$work"
	[ -d "$corpus" ] && cp "$corpus"/* "$work"/ 2>/dev/null
	timeout $((FUZZ_SECONDS + 60)) "$fz" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 -artifact_prefix="$LOG/" "$work" >"$LOG/$n.log" 2>&1
	st=$?
	runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$LOG/$n.log" | grep -oE '[0-9]+$')
	if [ "$st" = 0 ]; then
		echo "1 passed, 0 failed" >>"$LOG/$n.log"
		echo "   ($n: ${runs:-?} inputs in ${FUZZ_SECONDS} s)"
	else
		echo "0 passed, 1 failed" >>"$LOG/$n.log"
		grep -E 'ERROR|SUMMARY|Test unit written' "$LOG/$n.log" | head
		# keep the input that failed where the developer can find it
		mkdir -p "$B/fuzz-failures" && cp "$LOG"/crash-* "$LOG"/leak-* "$LOG"/timeout-* "$B/fuzz-failures/" 2>/dev/null
	fi
	record "$fz" "$LOG/$n.log" 0
done

echo "$total_pass passed, $total_fail failed"
[ "$total_fail" = 0 ]
