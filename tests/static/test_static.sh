#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The static analysers over src/ and drivers/: cppcheck (warnings and
# portability, the errors always) and gcc -fanalyzer on each C file with the
# build's flags. A finding fails the test unless it is in the reviewed lists
# tests/static/cppcheck.supp and tests/static/analyzer.supp (each entry with its
# reason). One result per tool and, for the analyzer, per file; the time each
# tool took is printed (make check's cost of it).
# usage: tests/static/test_static.sh [BUILD_DIR]       (prints "N passed, N failed")
#   RADALIGN_STATIC_JOBS: files analysed at once (default 2, the machines' cores)
set -u
cd "$(dirname "$0")/../.."
JOBS=${RADALIGN_STATIC_JOBS:-2}
CC=${CC:-gcc}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

# --- cppcheck: every finding it prints is one the list does not suppress
if command -v cppcheck >/dev/null; then
	t0=$(date +%s%N)
	cppcheck -q -j "$JOBS" --std=c11 --enable=warning,portability -Iinclude -Isrc -D_GNU_SOURCE \
		--suppressions-list=tests/static/cppcheck.supp --template='{file}:{line}: {severity}: {id}: {message}' \
		src drivers >"$T/cppcheck.out" 2>&1
	rc=$?
	secs=$(awk -v a="$t0" -v b="$(date +%s%N)" 'BEGIN {print (b - a) / 1e9}')
	n=$(grep -cE '^[^ ]+:[0-9]+: ' "$T/cppcheck.out")
	[ "$rc" = 0 ] && [ "$n" = 0 ] && ok || { bad "cppcheck: $n findings (exit status $rc):"; cat "$T/cppcheck.out" >&2; }
	printf 'static: cppcheck %s: %d findings beyond tests/static/cppcheck.supp, %.1f s\n' \
		"$(cppcheck --version | sed 's/^Cppcheck //')" "$n" "$secs"
else
	bad "cppcheck is not installed (Debian package cppcheck; make deps installs it)"
fi

# --- gcc -fanalyzer: each C file compiled with the build's flags, analysed
PKGF=$(pkg-config --cflags libcjson libpcap libsocketcan libgpiod 2>/dev/null)
pkg-config --atleast-version=2 libgpiod 2>/dev/null && PKGF="$PKGF -DRA_GPIOD_V2"
export CC PKGF T
analyse() { # FILE: the analyzer's warnings as "FILE FUNCTION OPTION: line: text", in T/NAME.an
	local f=$1 out
	out=$T/$(tr / _ <<<"$f").an
	LC_ALL=C "$CC" -fanalyzer -std=c11 -Wall -Wextra -O2 -Iinclude -Isrc -D_GNU_SOURCE $PKGF -c "$f" -o /dev/null 2>"$out.raw"
	echo $? >"$out.rc"
	awk -v f="$f" '
		# "FILE: In function F:", or for code inlined into another
		# function "In function F," on a line of its own: F is the key
		/(^|: )In function / { fn = $0; sub(/.*In function ./, "", fn); sub(/.[:,]$/, "", fn) }
		/: warning: / && match($0, /\[-W[a-z0-9-]+\]$/) {
			opt = substr($0, RSTART + 1, RLENGTH - 2); print f " " fn " " opt ": " $0 }' "$out.raw" | sort -u >"$out"
}
export -f analyse
t0=$(date +%s%N)
files=$(ls src/*/*.c drivers/*.c)
printf '%s\n' $files | xargs -P "$JOBS" -I{} bash -c 'analyse "$1"' _ {}
secs=$(awk -v a="$t0" -v b="$(date +%s%N)" 'BEGIN {print (b - a) / 1e9}')
supp=$(grep -vE '^\s*(#|$)' tests/static/analyzer.supp | awk '{print $1 " " $2 " " $3}')
found=0 suppressed=0
for f in $files; do
	out=$T/$(tr / _ <<<"$f").an
	if [ "$(cat "$out.rc" 2>/dev/null)" != 0 ]; then
		bad "$f: does not compile under -fanalyzer: $(head -n 3 "$out.raw")"
		continue
	fi
	new=0
	while IFS= read -r w; do
		[ -n "$w" ] || continue
		key=${w%%: *}
		if grep -qxF "$key" <<<"$supp"; then suppressed=$((suppressed + 1)); else new=$((new + 1)); echo "  $w" >&2; fi
	done <"$out"
	found=$((found + new))
	[ "$new" = 0 ] && ok || bad "$f: $new -fanalyzer findings not in tests/static/analyzer.supp"
done
printf 'static: gcc -fanalyzer on %d C files: %d findings beyond tests/static/analyzer.supp (%d reviewed ones), %.1f s\n' \
	"$(wc -w <<<"$files")" "$found" "$suppressed" "$secs"
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
