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
