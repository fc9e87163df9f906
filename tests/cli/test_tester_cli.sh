#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# radalign tester's command line on the host (no vcan here: the protocol is
# tests/unit/test_tester.c's, the bus the VM tier's tests/vm/guest_tester.sh):
# every usage error is status 2 with a sentence on stderr, the help lists
# the commands and the exit statuses, a missing interface or a kernel
# without ISO-TP is status 2 with the reason.
# usage: test_tester_cli.sh BUILD_DIR
set -u
R=${1:?build dir}/radalign
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

usage() { # WANT-ON-STDERR ARGS...
	local want=$1
	shift
	"$R" tester "$@" >"$T/out" 2>"$T/err"
	local rc=$?
	[ "$rc" = 2 ] && grep -q -- "$want" "$T/err" && [ ! -s "$T/out" ] && ok ||
		bad "radalign tester $*: exit $rc, stderr '$(cat "$T/err")', want status 2 and '$want'"
}
usage "a command is needed" --can vcan0
usage "--can IFACE is needed" status
usage "unknown command 'go'" --can vcan0 go
usage "one command only" --can vcan0 run status
usage "report needs --out DIR" --can vcan0 report
usage "--mode: workshop, drive or self-test, not 'fast'" --can vcan0 run --mode fast
usage "bad CAN id '0x7G0'" --can vcan0 --request-id 0x7G0 status
usage "bad CAN id '0x20000000'" --can vcan0 --response-id 0x20000000 status
usage "bad value '0'" --can vcan0 --timeout 0 status
usage "unknown or incomplete option '--bogus'" --can vcan0 --bogus status
# no such interface, or no ISO-TP in this kernel: either way status 2 and why
usage "ISO-TP on nosuch0: " --can nosuch0 status
"$R" tester --help >"$T/out" 2>&1
for w in "run \[--mode workshop|drive|self-test\]" "status" "result" "dtc" "clear" "report --out DIR" "--key FILE" "--json" \
	"adjust \[--no-recheck\]" "--no-recheck" \
	"0 PASS, 1 FAIL, 3 INCONCLUSIVE, 4 no result"; do
	grep -qE -- "$w" "$T/out" && ok || bad "tester --help lacks '$w'"
done
"$R" --help | grep -q "^  tester " && ok || bad "radalign --help does not list tester"
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
