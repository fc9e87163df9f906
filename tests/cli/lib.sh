# SPDX-License-Identifier: Apache-2.0
# The test scripts' common start, sourced after `set -u` with the build
# directory as $1: the programs, a temporary directory removed at exit, and
# the pass/fail counters every script ends on ("N passed, N failed").
B=${1:?build dir}
R=$B/radalign
D=$B/radalignd
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
# The simulator that makes a test's input sessions: under a sanitizer build
# (BUILD/san, BUILD/tsan) the plain build's beside it, when there is one. The
# sessions are the tests' input, not what they test (the simulator's own paths
# run under the sanitizers in test_sim, test_sim_physics and test_cli), and
# under ThreadSanitizer one session took 67 s to simulate against 3 s.
# It runs through tests/tools/simcache.sh: a session is simulated once per
# simulator and scenario, beside that radalign (BUILD/simcache), not once per
# test and build.
RA_SIM_BIN=$R
case "$B" in */san | */tsan) [ -x "${B%/*}/radalign" ] && RA_SIM_BIN=${B%/*}/radalign ;; esac
export RA_SIM_BIN
SIM=$(dirname "${BASH_SOURCE[0]}")/../tools/simcache.sh
