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

# The analysers' output is cached in BUILD_DIR/static-cache under the SHA-256
# of everything it depends on: cppcheck's version, options, list and every file
# under src/, drivers/ and include/; for -fanalyzer, per C file, the compiler's
# version, the flags and the file preprocessed with its comments (-E -C: every
# byte the analyzer reads, the headers' included). What has not changed is not
# analysed again (-fanalyzer ~1 s a file, 103 files; cppcheck ~10 s); a changed
# file, header, flag or tool is. Entries are renamed into place, so runs beside
# each other share them.
CACHE=${1:+$1/static-cache}
[ -n "$CACHE" ] && ! mkdir -p "$CACHE" 2>/dev/null && CACHE=

# --- cppcheck: every finding it prints is one the list does not suppress
if command -v cppcheck >/dev/null; then
	t0=$(date +%s%N)
	CPPOPTS=(--std=c11 --enable=warning,portability -Iinclude -Isrc -D_GNU_SOURCE
		--suppressions-list=tests/static/cppcheck.supp --template='{file}:{line}: {severity}: {id}: {message}')
	ckey= hit=
	if [ -n "$CACHE" ]; then
		ckey=cppcheck-$({ cppcheck --version; printf '%s\n' "${CPPOPTS[@]}"; find src drivers include tests/static/cppcheck.supp -type f |
			LC_ALL=C sort | while read -r f; do echo "== $f"; cat "$f"; done; } | sha256sum | cut -c1-64)
	fi
	if [ -n "$ckey" ] && [ -f "$CACHE/$ckey.rc" ]; then
		cp "$CACHE/$ckey.out" "$T/cppcheck.out" && rc=$(cat "$CACHE/$ckey.rc") && hit=" (unchanged since a run before: from $CACHE)"
	else
		cppcheck -q -j "$JOBS" "${CPPOPTS[@]}" src drivers >"$T/cppcheck.out" 2>&1
		rc=$?
		if [ -n "$ckey" ]; then
			cp "$T/cppcheck.out" "$CACHE/$ckey.out.$$" && mv -f "$CACHE/$ckey.out.$$" "$CACHE/$ckey.out" &&
				echo "$rc" >"$CACHE/$ckey.rc.$$" && mv -f "$CACHE/$ckey.rc.$$" "$CACHE/$ckey.rc"
		fi
	fi
	secs=$(awk -v a="$t0" -v b="$(date +%s%N)" 'BEGIN {print (b - a) / 1e9}')
	n=$(grep -cE '^[^ ]+:[0-9]+: ' "$T/cppcheck.out")
	[ "$rc" = 0 ] && [ "$n" = 0 ] && ok || { bad "cppcheck: $n findings (exit status $rc):"; cat "$T/cppcheck.out" >&2; }
	printf 'static: cppcheck %s%s: %d findings beyond tests/static/cppcheck.supp, %.1f s\n' \
		"$(cppcheck --version | sed 's/^Cppcheck //')" "$hit" "$n" "$secs"
else
	bad "cppcheck is not installed (Debian package cppcheck; make deps installs it)"
fi

# --- gcc -fanalyzer: each C file compiled with the build's flags, analysed
PKGF=$(pkg-config --cflags libcjson libpcap libsocketcan libgpiod 2>/dev/null)
pkg-config --atleast-version=2 libgpiod 2>/dev/null && PKGF="$PKGF -DRA_GPIOD_V2"
AFLAGS="-std=c11 -Wall -Wextra -O2 -Iinclude -Isrc -D_GNU_SOURCE $PKGF"
CCV=$(LC_ALL=C "$CC" -v 2>&1 | tail -n 1)
export CC PKGF T CACHE AFLAGS CCV
analyse() { # FILE: the analyzer's warnings as "FILE FUNCTION OPTION: line: text", in T/NAME.an
	local f=$1 out key=
	out=$T/$(tr / _ <<<"$f").an
	if [ -n "$CACHE" ]; then
		key=$({ echo "$CCV"; echo "-fanalyzer $AFLAGS $f"; LC_ALL=C "$CC" -E -C $AFLAGS "$f"; } 2>&1 | sha256sum | cut -c1-64)
	fi
	if [ -n "$key" ] && [ -f "$CACHE/$key.rc" ]; then
		cp "$CACHE/$key.raw" "$out.raw" && cp "$CACHE/$key.rc" "$out.rc" && touch "$out.cached"
	else
		LC_ALL=C "$CC" -fanalyzer $AFLAGS -c "$f" -o /dev/null 2>"$out.raw"
		echo $? >"$out.rc"
		# the output first, then the status that marks the entry complete
		if [ -n "$key" ] && [ "$(cat "$out.rc")" = 0 ]; then
			cp "$out.raw" "$CACHE/$key.raw.$$" && mv -f "$CACHE/$key.raw.$$" "$CACHE/$key.raw" &&
				cp "$out.rc" "$CACHE/$key.rc.$$" && mv -f "$CACHE/$key.rc.$$" "$CACHE/$key.rc"
		fi
	fi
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
printf 'static: gcc -fanalyzer on %d C files (%d unchanged since a run before: from %s): %d findings beyond tests/static/analyzer.supp (%d reviewed ones), %.1f s\n' \
	"$(wc -w <<<"$files")" "$(ls "$T"/*.cached 2>/dev/null | wc -l)" "${CACHE:-no cache}" "$found" "$suppressed" "$secs"
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
