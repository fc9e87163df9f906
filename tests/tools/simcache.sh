#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# `radalign simulate` through a cache (tests/cli/lib.sh's SIM): the tests'
# input sessions are simulated once per simulator and scenario, not once per
# test and build directory (test_radalignd.sh's in three builds, test_check's
# tilted session is test_inputs' full one; ~8 s of CPU and 250 MB each).
# The simulator is deterministic (its seed and start time are the scenario's),
# so a copy is the bytes it would write. The key: the simulator binary's
# SHA-256 and the scenario file's bytes with the other arguments; a scenario
# that names a file (a layout JSON ...) is simulated every time, as is any
# other command line. Entries are renamed into place whole, so runs beside
# each other share them; a new simulator's first entry removes the old ones.
# usage: RA_SIM_BIN=RADALIGN simcache.sh simulate --quiet --scenario FILE [--seed N] --out DIR
set -u
bin=${RA_SIM_BIN:?the radalign that simulates}
args=("$@")
scen= out= quiet=0 cacheable=1 rest=()
[ "${1:-}" = simulate ] && shift || cacheable=0
while [ "$cacheable" = 1 ] && [ $# -gt 0 ]; do
	case $1 in
	--quiet) quiet=1 ;;
	--scenario) scen=${2:-} && shift ;;
	--out) out=${2:-} && shift ;;
	--seed) rest+=("$1" "${2:-}") && shift ;;
	*) cacheable=0 ;;
	esac
	shift
done
[ "$quiet" = 1 ] && [ -f "$scen" ] && [ -n "$out" ] || cacheable=0
[ "$cacheable" = 1 ] && grep -qE '\.(json|xml|csv|log|pcap)"' "$scen" && cacheable=0
[ "$cacheable" = 1 ] || exec "$bin" "${args[@]}"

root=$(dirname "$bin")/simcache
bkey=$(sha256sum <"$bin" | cut -c1-16)
key=$({ printf '%s\n' "${rest[@]}" --; cat "$scen"; } | sha256sum | cut -c1-32)
dir=$root/$bkey/$key
if [ ! -f "$dir/.complete" ]; then
	mkdir -p "$root/$bkey" && tmp=$(mktemp -d "$root/$bkey/.new.XXXXXX") || exec "$bin" "${args[@]}"
	"$bin" simulate --quiet --scenario "$scen" "${rest[@]}" --out "$tmp/s" || {
		rc=$?
		rm -rf "$tmp"
		exit "$rc"
	}
	touch "$tmp/s/.complete"
	# another run's entry may have come first: the same bytes, this one is dropped
	mv -T "$tmp/s" "$dir" 2>/dev/null
	rm -rf "$tmp"
	for d in "$root"/*/; do [ "$d" = "$root/$bkey/" ] || rm -rf "$d"; done
fi
mkdir -p "$out" && cp "$dir"/* "$out"/
