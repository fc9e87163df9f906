#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The programs as built carry the hardening the Makefile gives by default
# (dpkg-buildflags' hardening=+all): checked with readelf on each program,
# as devscripts' hardening-check does: PIE, full RELRO (GNU_RELRO and
# BIND_NOW), the stack protector (__stack_chk_fail), FORTIFY (glibc's
# __*_chk functions), a non-executable stack and, where the compiler emits
# it, CET (IBT and SHSTK in each object's GNU property note). Only for a build made with HARDEN=1 (the
# default); a sanitizer build has no FORTIFY.
# usage: tests/static/test_hardening.sh BUILD_DIR      (prints "N passed, N failed")
set -u
B=${1:?build dir}
pass=0 fail=0
ok() { pass=$((pass + 1)); echo "ok: $*"; }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
command -v readelf >/dev/null || { echo "FAIL: no readelf (binutils)"; echo "0 passed, 1 failed"; exit 1; }
cet=0
"${CC:-gcc}" -fcf-protection -Werror -E -x c /dev/null >/dev/null 2>&1 && cet=1

for p in "$B/radalign" "$B/radalignd"; do
	n=${p##*/}
	[ -x "$p" ] || { bad "$n: not built ($p)"; continue; }
	h=$(readelf -hW "$p") l=$(readelf -lW "$p") d=$(readelf -dW "$p") s=$(readelf --dyn-syms -W "$p")
	grep -qE 'Type: +DYN' <<<"$h" && grep -qE 'FLAGS_1.*PIE' <<<"$d" && ok "$n: PIE" || bad "$n: not PIE"
	grep -qw GNU_RELRO <<<"$l" && ok "$n: RELRO" || bad "$n: no GNU_RELRO segment"
	grep -qE '\(FLAGS\).*BIND_NOW|\(FLAGS_1\).*NOW' <<<"$d" && ok "$n: BIND_NOW" || bad "$n: no BIND_NOW (lazy binding: partial RELRO)"
	grep -qw __stack_chk_fail <<<"$s" && ok "$n: stack protector" || bad "$n: no __stack_chk_fail: no stack protector"
	chk=$(grep -oE '__[a-z0-9_]+_chk\b' <<<"$s" | grep -v __stack_chk | sort -u)
	[ -n "$chk" ] && ok "$n: FORTIFY ($(wc -l <<<"$chk") fortified functions: $(head -n 4 <<<"$chk" | tr '\n' ' '))" ||
		bad "$n: no fortified function (__*_chk): no _FORTIFY_SOURCE"
	# the stack is not executable
	grep -E 'GNU_STACK' <<<"$l" | grep -qE ' RW +0x' && ok "$n: non-executable stack" || bad "$n: executable stack"
done
# CET: every object of ours marked IBT and SHSTK (-fcf-protection). The
# programs themselves are marked only when every object linked in is, and
# Debian 12's Scrt1.o is not: so the objects, not the programs, are checked.
if [ "$cet" = 1 ]; then
	objs=$(find "$B/src" "$B/drivers" -name '*.o' 2>/dev/null)
	unmarked=$(for o in $objs; do readelf -nW "$o" | grep -qE 'x86 feature:.*IBT.*SHSTK' || echo "${o#"$B"/}"; done)
	[ -n "$objs" ] && [ -z "$unmarked" ] && ok "CET: $(wc -w <<<"$objs") objects marked IBT, SHSTK" ||
		bad "CET: objects without IBT and SHSTK (-fcf-protection): $(head -n 5 <<<"${unmarked:-no objects}" | tr '\n' ' ')"
fi
echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
