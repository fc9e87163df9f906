#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The systemd side of radalignd, checked offline with systemd's own tools:
#   - the unit templates, with @SBINDIR@ at BUILD_DIR, pass `systemd-analyze
#     verify` with no message about our units (it needs ExecStart's binary to
#     exist and the man pages of Documentation= on MANPATH; it does not look
#     User= up), and every unit they name exists;
#   - `systemd-analyze security --offline=yes` rates radalignd.service (and the
#     self-test) at an exposure of at most 2.5;
#   - the sysusers.d snippet creates user and group radalign (systemd-sysusers
#     --root on an empty tree), the group the units run as and the udev rule
#     gives the GPIO chips to;
#   - the man pages format without a groff warning and document every option
#     of `radalignd --help`, every command and option of `radalign`, and every
#     configuration key the parser (src/core/config.c, src/perceive/target.c) accepts;
#   - `make install DESTDIR=...` installs exactly the expected files, with
#     the paths substituted, without building anything and without replacing
#     an existing configuration.
# usage: test_systemd.sh BUILD_DIR
set -u
# the Python with the test tools (cantools, dpkt: make deps puts them in a
# virtual environment, tests/run.sh passes it as RA_PYTHON), else the system's
PY=${RA_PYTHON:-python3}
B=${1:?build dir}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
# the status DBC loads in cantools; the existing signals keep their bits,
# ResultState sits in byte 7's free bits 4-5
"$PY" - "$ROOT/systemd/radalign-status.dbc" <<'PY' && ok || bad "the status DBC does not load in cantools with the expected signals"
import sys, cantools
m = cantools.database.load_file(sys.argv[1]).get_message_by_name("RadalignStatus")
want = {"State": (0, 4), "Verdict": (4, 2), "RadarOk": (6, 1), "LidarOk": (7, 1), "Progress": (8, 8), "Pitch": (16, 16),
        "Roll": (32, 16), "Detail": (48, 8), "AliveCounter": (56, 4), "ResultState": (60, 2)}
got = {s.name: (s.start, s.length) for s in m.signals}
assert got == want, got
d = m.decode(bytes([0x34, 0, 0x10, 0x00, 0, 0, 0, 0x15]))
assert d["State"] == "done" and d["Verdict"] == "none" and d["AliveCounter"] == 5, d
assert d["ResultState"] == "previous result, re-check running or interrupted", d
PY

finish() {
	echo "$pass passed, $fail failed"
	[ "$fail" = 0 ]
	exit
}
S=$ROOT/systemd
UNITS="radalignd.service radalign-selftest.service"
MANS="man/radalign.1 man/radalign.json.5 man/radalignd.8"

for tool in systemd-analyze:systemd systemd-sysusers:systemd groff:groff-base man:man-db make:make; do
	command -v "${tool%%:*}" >/dev/null && ok || bad "${tool%%:*} is missing (Debian package ${tool#*:})"
done
[ -d "$B" ] || { bad "build directory $B does not exist"; finish; }
B=$(cd "$B" && pwd)
DAEMON=1
if [ -x "$B/radalignd" ]; then ok; else
	DAEMON=0
	bad "$B/radalignd does not exist: build the daemon first (make O=$B); the unit checks need it (ExecStart=)"
fi

# --- the man pages (templates: systemd/man/NAME.in, the paths substituted
# as make install does, here PREFIX=/usr/local): a MANPATH tree for verify's
# Documentation= check, groff warnings (-ww: all of them), ASCII source (no
# preconv needed)
subst() { # TEMPLATE PREFIX
	sed -e "s|@BINDIR@|$2/bin|g" -e "s|@SBINDIR@|$2/sbin|g" -e "s|@SYSCONFDIR@|/etc|g" \
		-e "s|@SYSTEMDUNITDIR@|$2/lib/systemd/system|g" -e "s|@SYSUSERSDIR@|$2/lib/sysusers.d|g" \
		-e "s|@UDEVRULESDIR@|$2/lib/udev/rules.d|g" -e "s|@DATADIR@|$2/share/radalign|g" \
		-e "s|@DOCDIR@|$2/share/doc/radalign|g" "$1"
}
mkdir -p "$T/man/man1" "$T/man/man5" "$T/man/man8"
for m in $MANS; do
	[ -f "$S/$m.in" ] || { bad "$m.in is missing"; continue; }
	f=$T/man/man${m##*.}/${m##*/}
	subst "$S/$m.in" /usr/local >"$f"
	grep -q '@[A-Z]*@' "$f" && bad "$m: a placeholder is left: $(grep -o '@[A-Z]*@' "$f" | head -n 1)" || ok
	w=$(groff -man -Tutf8 -ww -z "$f" 2>&1)
	[ -z "$w" ] && ok || bad "$m: groff warnings: $w"
	w=$(MANWIDTH=80 man --warnings -l "$f" 2>&1 >/dev/null)
	[ -z "$w" ] && ok || bad "$m: man --warnings: $w"
	LC_ALL=C grep -qP '[^\x00-\x7F]' "$f" && bad "$m: non-ASCII characters (write them as groff escapes)" || ok
	MANWIDTH=80 man -l "$f" 2>/dev/null | grep -q '^NAME' && ok || bad "$m: man -l renders no NAME section"
done
# the source with roff escapes undone, to look names up in
plain() { sed -e 's/\\-/-/g' -e 's/\\f[BIRP]//g' -e 's/\\&//g' -e 's/\\(dq/"/g' "$1"; }
# documents PAGE WHAT WORD...: every word appears in the page, as a whole
# word; with FROM and TO set (sed addresses), between those lines only
FROM= TO=
documents() {
	local page=$1 what=$2 missing="" w
	shift 2
	if [ -n "$FROM" ]; then plain "$S/$page.in" | sed -n "$FROM,${TO}p" >"$T/plain"; else plain "$S/$page.in" >"$T/plain"; fi
	for w in "$@"; do
		grep -qE -- "(^|[^A-Za-z0-9_-])$w([^A-Za-z0-9_-]|\$)" "$T/plain" || missing="$missing $w"
	done
	[ -z "$missing" ] && ok || bad "$page does not document these $what:$missing"
}
DOPTS="--config --state-dir --check-config --self-test --foreground --version --help"
if [ "$DAEMON" = 1 ]; then
	h=$("$B/radalignd" --help)
	[ -n "$h" ] && ok || bad "radalignd --help printed nothing"
	# the usage lines' options and those that begin a line of the list
	DOPTS="$DOPTS $(sed -n '/^usage:/,/^[^ u]/p' <<<"$h" | grep -oE -- '\[--[a-z][a-z-]*|^ +--[a-z][a-z-]*| --[a-z][a-z-]* [A-Z]' |
		grep -oE -- '--[a-z][a-z-]*' | sort -u | tr '\n' ' ')"
	DOPTS="$DOPTS $(grep -oE -- '^  --[a-z][a-z-]*' <<<"$h" | tr -d ' ' | tr '\n' ' ')"
fi
documents man/radalignd.8 "radalignd options" $(tr ' ' '\n' <<<"$DOPTS" | sort -u)
# and each has its own entry under OPTIONS (a .TP paragraph that names it)
entries=$(plain "$S/man/radalignd.8.in" | sed -n '/^\.SH OPTIONS/,/^\.SH /p' | grep -A1 '^\.TP' | grep -oE '^\.B[IR]? "?--[a-z-]+')
missing=""
for o in $(tr ' ' '\n' <<<"$DOPTS" | sort -u); do grep -qE -- "$o\$" <<<"$entries" || missing="$missing $o"; done
[ -z "$missing" ] && ok || bad "radalignd.8: no entry under OPTIONS for:$missing"
if [ -x "$B/radalign" ]; then
	cmds=$("$B/radalign" --help | awk '/^commands:/ {c = 1; next} c && /^  [a-z]/ {print $1}')
	[ "$(wc -w <<<"$cmds")" -ge 6 ] && ok || bad "radalign --help lists fewer than 6 commands: $cmds"
	for c in $cmds; do
		grep -qE "^\.SS \"?radalign $c\"?$" "$S/man/radalign.1.in" && ok || bad "radalign.1 has no section for 'radalign $c'"
		FROM="/^\.SS \"radalign $c\"/" TO='/^\.S[SH] /' documents man/radalign.1 "options in its section 'radalign $c'" \
			$("$B/radalign" "$c" --help 2>&1 | grep -oE -- '--[a-z][a-z-]*' | sort -u)
	done
else
	bad "$B/radalign does not exist: cannot check radalign.1 against its --help"
fi
# radalignd runs an event loop, a core worker and, while solving, a solver
# thread (src/daemon/worker.c, routine.c): the page must not say otherwise
grep -qi 'single.threaded' "$S/man/radalignd.8.in" && bad "radalignd.8 calls the daemon single-threaded" || ok
grep -q 'solver thread' "$S/man/radalignd.8.in" && grep -q 'core worker thread' "$S/man/radalignd.8.in" && ok ||
	bad "radalignd.8 does not name the core worker and the solver threads"
# the configuration keys: every name the parser compares against
keys=$(cat "$ROOT"/src/core/config.c <(sed -n '/ra_target_from_json/,/};/p' "$ROOT/src/perceive/target.c") |
	grep -oE '"[a-z][a-z0-9_]+"' | tr -d '"' | sort -u)
[ "$(wc -w <<<"$keys")" -ge 60 ] && ok || bad "found only $(wc -w <<<"$keys") key names in src/core/config.c and src/perceive/target.c"
documents man/radalign.json.5 "configuration keys" $keys

# --- the units, from the templates, with @SBINDIR@ at the build directory
mkdir -p "$T/units"
for u in $UNITS; do
	sed -e "s|@SBINDIR@|$B|g" -e "s|@SYSCONFDIR@|/etc|g" "$S/$u.in" >"$T/units/$u"
	grep -q '@[A-Z]*@' "$T/units/$u" && bad "$u: a placeholder is left: $(grep -o '@[A-Z]*@' "$T/units/$u" | head -n 1)" || ok
done
# verify: it exits 0 even for an unknown key (a warning), so every message that
# names one of our units is a failure; a broken copy shows the filter sees them
verify() { (cd "$T/units" && MANPATH=$T/man SYSTEMD_LOG_COLOR=0 systemd-analyze verify --man=yes --recursive-errors=no "$@" 2>&1); }
if [ "$DAEMON" = 1 ]; then
	out=$(verify $UNITS)
	rc=$?
	ours=$(grep -i radalign <<<"$out")
	[ "$rc" = 0 ] && [ -z "$ours" ] && ok || bad "systemd-analyze verify (exit status $rc): $out"
	others=$(grep -vi radalign <<<"$out" | grep -v '^$')
	[ -n "$others" ] && echo "note: systemd-analyze verify, about units not ours: $others"
	sed 's/^UMask=0077$/UMask=0077\nNoSuchSetting=1/' "$T/units/radalignd.service" >"$T/units/radalign-broken.service"
	verify radalign-broken.service | grep -q "radalign-broken.service.*NoSuchSetting" && ok ||
		bad "systemd-analyze verify did not report an unknown key in a broken copy (the check above sees nothing)"
	rm -f "$T/units/radalign-broken.service"
	out=$(cd "$T/units" && MANPATH=$T/man-empty systemd-analyze verify --man=yes radalignd.service 2>&1)
	grep -q "man radalignd" <<<"$out" && ok || bad "systemd-analyze verify did not miss the man pages without MANPATH: $out"
fi
# every unit named in a dependency exists, ours or the system's
paths=$(systemd-analyze unit-paths 2>/dev/null)
for u in $UNITS; do
	for dep in $(grep -E '^(After|Before|Wants|Requires|BindsTo|PartOf|WantedBy|RequiredBy)=' "$T/units/$u" | cut -d= -f2-); do
		found=0
		[ -f "$T/units/$dep" ] && found=1
		for p in $paths /lib/systemd/system /usr/lib/systemd/system; do [ -e "$p/$dep" ] && found=1; done
		[ "$found" = 1 ] && ok || bad "$u names $dep, which is no unit here"
	done
done
# what the units promise each other and the daemon
grep -qx 'Type=notify' "$T/units/radalignd.service" && grep -qx 'NotifyAccess=main' "$T/units/radalignd.service" &&
	grep -qE '^WatchdogSec=' "$T/units/radalignd.service" && ok || bad "radalignd.service: not Type=notify with NotifyAccess=main and a watchdog"
grep -qx 'Type=oneshot' "$T/units/radalign-selftest.service" && grep -q "^ExecStart=$B/radalignd --self-test" "$T/units/radalign-selftest.service" &&
	ok || bad "radalign-selftest.service: not a oneshot running radalignd --self-test"
grep -qE '^After=.*radalign-selftest\.service' "$T/units/radalignd.service" && grep -qx 'Before=radalignd.service' "$T/units/radalign-selftest.service" &&
	ok || bad "the self-test is not ordered before radalignd (they share the GPIO line)"
for u in $UNITS; do
	for k in User=radalign Group=radalign StateDirectory=radalign ProtectSystem=strict NoNewPrivileges=yes \
		CapabilityBoundingSet= DevicePolicy=closed 'DeviceAllow=char-gpiochip rw' IPAddressDeny=any; do
		grep -qxF "$k" "$T/units/$u" && ok || bad "$u: no '$k'"
	done
done

# the LiDAR's address in one place: each unit lets in exactly daemon.lidar_source
# of the shipped configuration (and localhost)
src=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["daemon"]["lidar_source"])' "$S/radalign.json")
for u in $UNITS; do
	allow=$(grep -E '^IPAddressAllow=' "$T/units/$u" | sed 's/^IPAddressAllow=//' | tr ' ' '\n' | grep -vx localhost | sort -u)
	[ -n "$src" ] && [ "$allow" = "$src" ] && ok || bad "$u: IPAddressAllow= '$allow' is not daemon.lidar_source '$src'"
done

# --- systemd-analyze security: the exposure figure, at most 2.5
for u in $UNITS; do
	out=$(cd "$T/units" && systemd-analyze security --offline=yes --threshold=25 "$u" 2>&1)
	rc=$?
	x=$(grep -oE "Overall exposure level for $u: [0-9]+\.[0-9]+ [A-Z]+" <<<"$out" | sed 's/.*: //')
	echo "systemd-analyze security $u: exposure ${x:-?}"
	if [ -n "$x" ] && awk -v x="${x%% *}" 'BEGIN {exit !(x <= 2.5)}' && [ "$rc" = 0 ]; then ok; else
		bad "$u: exposure ${x:-not found} (exit status $rc), want at most 2.5; what counts:"
		grep '✗' <<<"$out" >&2
	fi
done

# --- sysusers: the user and the group, on an empty root
mkdir -p "$T/sysroot/etc"
out=$(systemd-sysusers --root="$T/sysroot" "$S/radalign.sysusers" 2>&1)
[ $? = 0 ] && ok || bad "systemd-sysusers: $out"
grep -qE '^radalign:x:[0-9]+:[0-9]+:[^:]*:[^:]*:/usr/sbin/nologin$' "$T/sysroot/etc/passwd" 2>/dev/null && ok ||
	bad "sysusers made no radalign user without a login: $(cat "$T/sysroot/etc/passwd" 2>/dev/null)"
grep -qE '^radalign:x:[0-9]+:' "$T/sysroot/etc/group" 2>/dev/null && ok || bad "sysusers made no radalign group"
grep -qE '^SUBSYSTEM=="gpio", KERNEL=="gpiochip\[0-9\]\*", GROUP="radalign", MODE="0660"$' "$S/60-radalign-gpio.rules" && ok ||
	bad "60-radalign-gpio.rules does not give the GPIO chips to group radalign"

# --- make install: nothing built, the expected files, the paths this
# install used substituted into the units and the man pages, an existing
# configuration kept; radalignd in sbin (section 8, a system service)
mk() { # DESTDIR PREFIX MAKE-ARGS...
	# a make of our own: nothing from a calling make (make check) or the
	# environment moves the paths; -o all: install what $B holds, build nothing
	local d=$1 p=$2
	shift 2
	env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL -u BINDIR -u SBINDIR -u DOCDIR -u SYSCONFDIR -u MANDIR -u DATADIR \
		-u SYSTEMDUNITDIR -u SYSUSERSDIR -u UDEVRULESDIR \
		make -C "$ROOT" --no-print-directory -o all O="$B" DESTDIR="$d" PREFIX="$p" "$@"
}
installed() { # PREFIX (without its leading /): the files make install puts there
	LC_ALL=C sort <<EOF
etc/radalign/radalign.json
$1/bin/radalign
$1/sbin/radalignd
$1/lib/systemd/system/radalign-selftest.service
$1/lib/systemd/system/radalignd.service
$1/lib/sysusers.d/radalign.conf
$1/lib/udev/rules.d/60-radalign-gpio.rules
$1/share/doc/radalign/README.md
$1/share/doc/radalign/LICENSE
$1/share/man/man1/radalign.1
$1/share/man/man5/radalign.json.5
$1/share/man/man8/radalignd.8
$1/share/radalign/radalign-status.dbc
EOF
}
if [ "$DAEMON" = 1 ] && [ -x "$B/radalign" ]; then
	for P in /usr/local /usr; do
		D=$T/dest$(tr / - <<<"$P")
		built=$(mk "$D" "$P" -n install 2>&1 | grep -E '^(gcc|g\+\+|clang|cc|c\+\+|ar) ')
		[ -z "$built" ] && ok || bad "make install would build: $built"
		out=$(mk "$D" "$P" install 2>&1)
		[ $? = 0 ] && ok || bad "make install PREFIX=$P: $out"
		want=$(installed "${P#/}")
		got=$(cd "$D" && find . -type f | sed 's|^\./||' | LC_ALL=C sort)
		[ "$got" = "$want" ] && ok || bad "make install PREFIX=$P: files differ from the expected (< expected, > installed):
$(diff <(echo "$want") <(echo "$got") | grep '^[<>]')"
		echo "make install DESTDIR=... PREFIX=$P installed $(wc -l <<<"$got") files"
		for p in bin/radalign sbin/radalignd; do
			cmp -s "$B/${p#*/}" "$D$P/$p" && [ "$(stat -c %a "$D$P/$p")" = 755 ] && ok ||
				bad "$P/$p is not $B/${p#*/} with mode 0755"
		done
		for u in $UNITS; do
			f=$D$P/lib/systemd/system/$u
			subst "$S/$u.in" "$P" | cmp -s - "$f" && ok || bad "the installed $u is not its template with $P's paths"
			grep -qE "^ExecStart=$P/sbin/radalignd " "$f" && ok || bad "the installed $u: ExecStart is not $P/sbin/radalignd"
		done
		for m in $MANS; do
			f=$D$P/share/man/man${m##*.}/${m##*/}
			subst "$S/$m.in" "$P" | cmp -s - "$f" && ok || bad "the installed ${m##*/} is not its template with $P's paths"
		done
		left=$(grep -l '@[A-Z]*@' "$D$P"/share/man/man*/* "$D$P"/lib/systemd/system/* 2>/dev/null)
		[ -z "$left" ] && ok || bad "PREFIX=$P: placeholders left in $left"
		# radalignd(8) names the files where this install put them
		p8=$(sed -e 's/\\-/-/g' "$D$P/share/man/man8/radalignd.8")
		for f in "$P/sbin/radalignd" "$P/lib/systemd/system/radalignd.service" "$P/lib/sysusers.d/radalign.conf" \
			"$P/lib/udev/rules.d/60-radalign-gpio.rules" "$P/share/radalign/radalign-status.dbc" /etc/radalign/radalign.json; do
			grep -qxF ".I $f" <<<"$p8" && [ -e "$D$f" ] && ok ||
				bad "PREFIX=$P: radalignd.8 does not list $f under FILES, or it is not installed"
		done
		if [ "$P" = /usr ]; then
			local_=$(grep -l '/usr/local' "$D$P"/share/man/man*/* "$D$P"/lib/systemd/system/*)
			[ -z "$local_" ] && ok || bad "PREFIX=/usr: /usr/local is named in: $(grep -n '/usr/local' $local_ | head -n 3)"
		fi
		bad_mode=$(cd "$D" && find . -type f ! -path "./${P#/}/bin/*" ! -path "./${P#/}/sbin/*" ! -perm 0644 | head -n 3)
		[ -z "$bad_mode" ] && ok || bad "make install: not mode 0644: $bad_mode"
		cmp -s "$S/radalign.json" "$D/etc/radalign/radalign.json" && ok || bad "the installed configuration is not systemd/radalign.json"
	done
	D=$T/dest-usr-local
	echo '{"comment": "mine"}' >"$D/etc/radalign/radalign.json"
	out=$(mk "$D" /usr/local install 2>&1)
	[ $? = 0 ] && grep -q '"mine"' "$D/etc/radalign/radalign.json" && ok ||
		bad "a second make install replaced the existing configuration (or failed: $out)"
fi


finish
