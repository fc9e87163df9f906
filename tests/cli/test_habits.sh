#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The habits users expect of a command-line tool:
#   - -h and --help on radalign, radalignd and every subcommand: the usage on
#     stdout (its first line names the command), nothing on stderr, status 0;
#   - --version on each of them: "PROGRAM VERSION" on stdout, status 0, the
#     same version everywhere;
#   - progress: with stderr redirected to a file, no carriage return; the
#     simulator's progress is one whole line per tenth (0%, 10%, ... 100%);
#     with --quiet no progress at all; on a terminal (script(1)'s pty) the
#     line is rewritten in place with carriage returns;
#   - the licence: LICENSE, an SPDX line in every source file, the fixtures'
#     own licences beside them.
# usage: test_habits.sh BUILD_DIR
set -u
. "$(dirname "$0")/lib.sh"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)

# --- help and version
ver=$("$R" --version 2>"$T/err")
[[ $ver =~ ^radalign\ [0-9]+\.[0-9]+\.[0-9]+$ ]] && [ ! -s "$T/err" ] && ok || bad "radalign --version: '$ver'"
want_ver=${ver#radalign }
# the commands from radalign --help's list
cmds=$("$R" --help | awk '/^commands:/ {c = 1; next} c && /^  [a-z]/ {print $1}')
[ "$(wc -w <<<"$cmds")" -ge 6 ] && ok || bad "radalign --help lists fewer than 6 commands: $cmds"
for c in "" $cmds; do
	name="radalign${c:+ $c}"
	for h in -h --help; do
		# shellcheck disable=SC2086
		"$R" $c "$h" >"$T/out" 2>"$T/err"
		rc=$?
		[ "$rc" = 0 ] && ok || bad "$name $h: exit status $rc"
		head -n 1 "$T/out" | grep -q "^usage: $name " && ok || bad "$name $h: stdout does not begin 'usage: $name': $(head -n 1 "$T/out")"
		[ ! -s "$T/err" ] && ok || bad "$name $h: stderr: $(head -n 2 "$T/err")"
	done
	# shellcheck disable=SC2086
	out=$("$R" $c --version 2>"$T/err")
	rc=$?
	[ "$rc" = 0 ] && [ "$out" = "radalign $want_ver" ] && [ ! -s "$T/err" ] && ok ||
		bad "$name --version: exit status $rc, stdout '$out', stderr '$(head -c 200 "$T/err")'"
done
# --help and --version win over a missing required option, as getopt reads
# them; an option that takes a value still takes "-h" as its value
"$R" check --out "$T/x" -h >"$T/out" 2>&1 && grep -q '^usage: radalign check' "$T/out" && ok ||
	bad "radalign check --out DIR -h: not the usage: $(head -n 2 "$T/out")"
"$R" solve --in "$T/none.csv" --version >"$T/out" 2>&1 && [ "$(cat "$T/out")" = "radalign $want_ver" ] && ok ||
	bad "radalign solve --in FILE --version: $(head -n 2 "$T/out")"
for h in -h --help; do
	"$D" "$h" >"$T/out" 2>"$T/err"
	rc=$?
	[ "$rc" = 0 ] && head -n 1 "$T/out" | grep -q '^usage: radalignd ' && [ ! -s "$T/err" ] && ok ||
		bad "radalignd $h: exit status $rc, $(head -n 1 "$T/out") $(head -n 1 "$T/err")"
done
out=$("$D" --version 2>&1)
[ "$out" = "radalignd $want_ver" ] && ok || bad "radalignd --version: '$out', want 'radalignd $want_ver'"
# an unknown short option is still a usage error (status 2), not taken for -h
"$R" check -x >/dev/null 2>"$T/err"
[ $? = 2 ] && grep -q "unknown or incomplete option '-x'" "$T/err" && ok || bad "radalign check -x: $(cat "$T/err")"

# --- progress, redirected (a small session: a few seconds to simulate)
SC=$T/small.json
printf '{"session": {"heights": 3, "positions_per_height": 1, "rest_s": 2, "move_s": 0.5}, "drive": {"duration_s": 5}}' >"$SC"
"$R" simulate --scenario "$SC" --out "$T/s" 2>"$T/sim.err"
[ $? = 0 ] && ok || bad "simulate failed: $(tail -n 3 "$T/sim.err")"
grep -q $'\r' "$T/sim.err" && bad "simulate, stderr to a file: a carriage return in it: $(od -c "$T/sim.err" | head -n 3)" || ok
# whole lines at tenths, rising, each once, ending at 100%
got=$(grep -E '^radalign simulate: [0-9]+%$' "$T/sim.err" | sed 's/.*: //; s/%//' | tr '\n' ' ')
awk -v g="$got" 'BEGIN {n = split(g, v, " "); if (n < 3 || n > 11 || v[n] != 100) exit 1
	for (i = 1; i <= n; i++) if (v[i] % 10 || (i > 1 && v[i] <= v[i - 1])) exit 1}' && ok ||
	bad "simulate, redirected: progress lines '$got', want rising tenths ending at 100"
# the lines are whole: every line of the log is a progress line or the summary
others=$(grep -vE '^radalign simulate: ([0-9]+%|[0-9]+ s session .* written to .*)$' "$T/sim.err")
[ -z "$others" ] && ok || bad "simulate, redirected: unexpected lines: $others"
"$R" simulate --quiet --scenario "$SC" --out "$T/q" 2>"$T/q.err"
[ $? = 0 ] && [ ! -s "$T/q.err" ] && ok || bad "simulate --quiet wrote on stderr: $(head -c 300 "$T/q.err")"
cmp -s "$T/s/radar.log" "$T/q/radar.log" && ok || bad "simulate --quiet wrote another radar.log"

"$R" check --config "$ROOT/systemd/radalign.json" --can "$T/s/radar.log" --lidar "$T/s/lidar.pcap" --out "$T/r" \
	--bootstrap 0 >"$T/chk.out" 2>"$T/chk.err"
rc=$?
# a verdict or no result (a small session has too few poses): both print the summary
case $rc in 0 | 1 | 3 | 4) ok ;; *) bad "check: exit status $rc: $(tail -n 3 "$T/chk.err")" ;; esac
grep -q $'\r' "$T/chk.err" "$T/chk.out" && bad "check, redirected: a carriage return in its output" || ok
grep -qE '^radalign check: [0-9]+ target poses registered from [0-9]+ revolutions and [0-9]+ radar cycles$' "$T/chk.err" && ok ||
	bad "check, redirected: no summary line: $(head -n 3 "$T/chk.err")"
[ "$(grep -c 'target poses registered' "$T/chk.err")" = 1 ] && ok || bad "check, redirected: the pose count more than once"
"$R" check --quiet --config "$ROOT/systemd/radalign.json" --can "$T/s/radar.log" --lidar "$T/s/lidar.pcap" --out "$T/rq" \
	--bootstrap 0 >/dev/null 2>"$T/chkq.err"
grep -q 'target poses registered' "$T/chkq.err" && bad "check --quiet printed progress" || ok

# --- progress on a terminal: script(1) gives the command a pty
if command -v script >/dev/null; then
	script -qec "$R simulate --scenario $SC --out $T/tty" /dev/null >"$T/tty.log" 2>&1 </dev/null
	grep -q $'\rradalign simulate: ' "$T/tty.log" && ok || bad "simulate on a terminal: no carriage-return progress: $(od -c "$T/tty.log" | head -n 3)"
	grep -qE '^radalign simulate: [0-9]+%'$'\r''?$' "$T/tty.log" && bad "simulate on a terminal: whole progress lines, not rewritten" || ok
else
	echo "note: script(1) is missing (bsdutils): the terminal case is not checked"
fi

# --- the licence: LICENSE is the Apache License 2.0, every source file
# (C, C++, shell, Python, the Makefile) says so in its first lines, and each
# test fixture directory that holds third-party data keeps its own licence
grep -q '^ *Apache License$' "$ROOT/LICENSE" 2>/dev/null && grep -q 'Version 2.0, January 2004' "$ROOT/LICENSE" && ok ||
	bad "LICENSE is missing or not the Apache License 2.0"
missing=$(cd "$ROOT" && git ls-files src include drivers tests Makefile 2>/dev/null |
	grep -E '\.(c|h|cpp|hpp|sh|py)$|^Makefile$' | grep -v '^tests/data/' |
	while read -r f; do head -n 3 "$f" | grep -q 'SPDX-License-Identifier: Apache-2.0' || echo "$f"; done)
n=$(cd "$ROOT" && git ls-files src include drivers tests Makefile 2>/dev/null | grep -cE '\.(c|h|cpp|hpp|sh|py)$|^Makefile$')
[ "$n" -gt 100 ] && [ -z "$missing" ] && ok || bad "no SPDX-License-Identifier line in $(wc -w <<<"$missing") of $n files: $(head -c 300 <<<"$missing")"
for d in can dbc velodyne; do
	ls "$ROOT/tests/data/$d"/LICENSE-* >/dev/null 2>&1 && ok || bad "tests/data/$d: no LICENSE-* beside the third-party data"
done

# --- schema_version in every JSON output (solve, fim, dump's every line), as report.json's
has_schema() { # FILE: each non-empty line (or the whole file) a JSON object with schema_version 1
	"${RA_PYTHON:-python3}" - "$1" <<'PY'
import json, sys
text = open(sys.argv[1]).read()
try:
    objs = [json.loads(text)]
except ValueError:
    objs = [json.loads(l) for l in text.splitlines() if l.strip()]
sys.exit(0 if objs and all(isinstance(o, dict) and o.get("schema_version") == 1 for o in objs) else 1)
PY
}
CSV=$ROOT/tests/data/demo-session.csv
"$R" solve --in "$CSV" --json >"$T/solve.json" 2>/dev/null
has_schema "$T/solve.json" && ok || bad "solve --json: no schema_version 1: $(head -c 200 "$T/solve.json")"
"$R" solve --in "$T/none.csv" --json >"$T/solve-err.json" 2>/dev/null
has_schema "$T/solve-err.json" && ok || bad "solve --json, an error: no schema_version 1: $(head -c 200 "$T/solve-err.json")"
"$R" fim --in "$CSV" --sigma 0.05 --json >"$T/fim.json" 2>/dev/null
has_schema "$T/fim.json" && ok || bad "fim --json: no schema_version 1: $(head -c 200 "$T/fim.json")"
"$R" dump --can "$ROOT/tests/data/can/ars408_candump-2026-06-24_154259.log" --radar ars408-clusters --json \
	>"$T/dcan.json" 2>/dev/null
has_schema "$T/dcan.json" && ok || bad "dump --can --json: a line without schema_version 1: $(head -c 200 "$T/dcan.json")"
"$R" dump --lidar "$T/s/lidar.pcap" --json >"$T/dlidar.json" 2>/dev/null
has_schema "$T/dlidar.json" && ok || bad "dump --lidar --json: a line without schema_version 1: $(head -c 200 "$T/dlidar.json")"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
