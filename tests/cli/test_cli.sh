#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Command-line tests of `radalign solve` and `radalign fim`: bad input gets one
# clear message naming file, line and field, exit status 2 and no stdout; good
# input gives JSON that a third-party parser (python3's json) reads.
# usage: test_cli.sh BUILD_DIR
set -u
B=${1:?build dir}
R=$B/radalign
GEN=$B/tests/tools/gen_corr
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

# expect_error NAME EXPECTED_STATUS 'MESSAGE FRAGMENT' CMD...
expect_error() {
	local name=$1 want=$2 frag=$3
	shift 3
	"$@" >"$T/out" 2>"$T/err"
	local rc=$?
	[ "$rc" = "$want" ] && ok || bad "$name: exit status $rc, want $want"
	grep -qF -- "$frag" "$T/err" && ok || bad "$name: stderr lacks '$frag': $(cat "$T/err")"
	# with --json the error is the one JSON object on stdout (#15: it was nothing)
	case " $* " in
	*" --json "*)
		python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); assert sys.argv[2] in d["error"] and d["exit_status"] == int(sys.argv[3]), d' \
			"$T/out" "$frag" "$want" && ok || bad "$name: stdout is not the error as JSON: $(head -c 300 "$T/out")" ;;
	*) [ ! -s "$T/out" ] && ok || bad "$name: something was written on stdout" ;;
	esac
	[ "$(wc -l <"$T/err")" -le 2 ] && ok || bad "$name: more than one message"
}

H=range_m,azimuth_deg,rcs_dbsm,x_m,y_m,z_m
$GEN --n 40 --seed 3 --range-sigma 0.02 --azimuth-sigma 0.3 --rcs-sigma 0.5 >"$T/good.csv"

printf 'range_m,azimuth_deg,x_m,y_m,z_m\n5,1,5,0,0\n' >"$T/nocol.csv"
expect_error "missing column" 2 "$T/nocol.csv:1: missing column 'rcs_dbsm'" $R solve --in "$T/nocol.csv" --json

{ echo "$H"; echo "5,1,18,5,0,0"; echo "4,2,17,abc,0,0"; } >"$T/nan1.csv"
expect_error "non-number" 2 "$T/nan1.csv:3: field 'x_m': not a number: 'abc'" $R solve --in "$T/nan1.csv" --json

{ echo "# a comment"; echo "$H"; echo "5,1,18,5,nan,0"; } >"$T/nan2.csv"
expect_error "NaN" 2 "$T/nan2.csv:3: field 'y_m': NaN is not allowed" $R solve --in "$T/nan2.csv"

{ echo "$H"; echo "5,1,18,5,0"; } >"$T/short.csv"
expect_error "short row" 2 "$T/short.csv:2: expected 6 fields as in the header, found 5" $R solve --in "$T/short.csv"

{ echo "$H"; echo "-5,1,18,5,0,0"; } >"$T/neg.csv"
expect_error "negative range" 2 "$T/neg.csv:2: field 'range_m': must be positive" $R solve --in "$T/neg.csv"

: >"$T/empty.csv"
expect_error "empty file" 2 "$T/empty.csv: empty file: no header line" $R solve --in "$T/empty.csv" --json

head -n 9 "$T/good.csv" >"$T/five.csv" # 4 comment/header lines + 5 rows
expect_error "too few points" 2 "$T/five.csv: 5 correspondences, fewer than the 6 parameters of step 1" \
	$R solve --in "$T/five.csv" --json
head -n 10 "$T/good.csv" >"$T/six.csv"
expect_error "too few with range offset" 2 "fewer than the 7 parameters of step 1 with the range offset" \
	$R solve --in "$T/six.csv" --range-offset
expect_error "missing file" 2 "$T/nope.csv: cannot open: No such file or directory" $R solve --in "$T/nope.csv"
expect_error "bad option" 2 "unknown or incomplete option '--frobnicate'" $R solve --in "$T/good.csv" --frobnicate
expect_error "bad init" 2 "--init: expected px,py,pz,tz,ty,tx (6 numbers)" $R solve --in "$T/good.csv" --init 1,2
expect_error "weighted without variances" 2 "--weighted needs the radar's variances" \
	$R solve --in "$T/good.csv" --weighted
expect_error "fim without sigma" 2 "--sigma is required" $R fim --in "$T/good.csv"
expect_error "fim bad translation" 2 "--translation: expected 'radar' or 'sensor'" \
	$R fim --in "$T/good.csv" --sigma 0.025 --translation up
expect_error "unknown command" 2 "unknown command 'solv'" $R solv

# a good solve: JSON with both steps, near the truth
$R solve --in "$T/good.csv" --json --bootstrap 50 --seed 4 >"$T/solve.json" 2>"$T/err"
[ $? = 0 ] && ok || bad "solve: exit status $? ($(cat "$T/err"))"
python3 - "$T/solve.json" <<'PY' && ok || bad "solve JSON content"
import json, sys
d = json.load(open(sys.argv[1]))
s1, s2 = d["step1"], d["step2"]
assert s1["status"] == "converged" and s2["status"] == "converged", (s1["status"], s2["status"])
assert set(s1["parameters"]) == {"p_x", "p_y", "p_z", "theta_z", "theta_y", "theta_x"}
assert set(s2["parameters"]) == {"p_z", "theta_y", "theta_x", "c0", "c2"}
assert s1["parameters"]["theta_z"]["unit"] == "deg" and s1["parameters"]["p_x"]["unit"] == "m"
assert abs(d["calibration"]["theta_z"] - (-2.21)) < 0.3, d["calibration"]
assert abs(d["calibration"]["p_x"] - (-0.05)) < 0.03, d["calibration"]
assert abs(d["calibration"]["theta_y"] - 4.81) < 1.0, d["calibration"]
assert s1["fim"]["rank"] == 6 and s1["fim"]["verdict"] == "identifiable"
assert d["bootstrap"]["runs"] == 50 and d["bootstrap"]["used"] + d["bootstrap"]["failed"] == 50
assert d["bootstrap"]["step2"]["theta_y"]["variance"] < d["bootstrap"]["step1"]["theta_y"]["variance"]
assert d["baselines"]["2d"]["status"] == "converged"
assert "rcs_threshold_dbsm" in d["baselines"]["man"]
PY

# same seed, same bootstrap; the text output names both steps
$R solve --in "$T/good.csv" --json --bootstrap 50 --seed 4 | cmp -s - "$T/solve.json" && ok || bad "solve not repeatable"
$R solve --in "$T/good.csv" >"$T/text" && grep -q "^step 2 (RCS): converged" "$T/text" && ok || bad "text output"

# weighted with variance columns, and with the range offset
$GEN --n 60 --seed 5 --range-sigma 0.02 --azimuth-sigma 0.3 --rcs-sigma 0.5 --variances --truth -0.05,-0.13,0.2,-2.2,4.8,-0.8,0.1 >"$T/w.csv"
$R solve --in "$T/w.csv" --weighted --range-offset --json >"$T/w.json" && ok || bad "weighted solve"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["step1"]["weighted"] and abs(d["calibration"]["range_offset"]-0.1) < 0.03, d["calibration"]' "$T/w.json" && ok || bad "weighted range offset"

# the position covariance columns: all six or none, positive semi-definite; given,
# they widen the weighted fit's bound (step 2 sees them through the RCS slope)
C6=cov_xx_m2,cov_xy_m2,cov_xz_m2,cov_yy_m2,cov_yz_m2,cov_zz_m2
awk -F, -v OFS=, '/^#/ {print; next} /^range_m/ {print $0, "cov_xx_m2,cov_xy_m2,cov_xz_m2,cov_yy_m2,cov_yz_m2,cov_zz_m2"; next}
	{print $0, "1e-4,0,0,1e-4,0,4e-4"}' "$T/w.csv" >"$T/wc.csv"
$R solve --in "$T/w.csv" --weighted --json >"$T/w0.json" && $R solve --in "$T/wc.csv" --weighted --json >"$T/wc.json" &&
	python3 - "$T/w0.json" "$T/wc.json" <<'PY' && ok || bad "position covariance columns"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
for step, ks in (("step1", ("p_x", "p_y", "theta_z")), ("step2", ("p_z", "theta_y", "theta_x"))):
    for k in ks:
        sa, sb = a[step]["parameters"][k]["crlb_sigma"], b[step]["parameters"][k]["crlb_sigma"]
        assert sb > 1.02 * sa, (step, k, sa, sb)
PY
{ echo "$H,cov_xx_m2,cov_yy_m2,cov_zz_m2"; echo "5,1,18,5,0,0,1e-4,1e-4,1e-4"; } >"$T/cov3.csv"
expect_error "partial covariance" 2 "$T/cov3.csv:1: missing column 'cov_xy_m2': the position covariance takes all six" \
	$R solve --in "$T/cov3.csv"
{ echo "$H,$C6"; echo "5,1,18,5,0,0,1e-4,2e-4,0,1e-4,0,1e-4"; } >"$T/covnp.csv"
expect_error "indefinite covariance" 2 "$T/covnp.csv:2: the position covariance (cov_*_m2) is not positive semi-definite" \
	$R solve --in "$T/covnp.csv"

# fim: the paper's D_4CP (coplanar, zero elevation) is not identifiable; D_4nCP is
{ echo "$H"; for a in -45 -15 15 45; do python3 -c "import math;a=math.radians($a);print(f'5,$a,18,{5*math.cos(a)},{5*math.sin(a)},0')"; done; } >"$T/d4cp.csv"
$R fim --in "$T/d4cp.csv" --sigma 0.025 >"$T/fim.txt"
[ $? = 1 ] && ok || bad "fim D_4CP exit status"
grep -q "not identifiable" "$T/fim.txt" && grep -q "raise or lower the target" "$T/fim.txt" && ok || bad "fim D_4CP message: $(cat "$T/fim.txt")"
{ echo "$H"; for p in "-45 -5" "-45 5" "45 -5" "45 5"; do set -- $p; python3 -c "import math;a,e=math.radians($1),math.radians($2);print(f'5,$1,18,{5*math.cos(e)*math.cos(a)},{5*math.cos(e)*math.sin(a)},{5*math.sin(e)}')"; done; } >"$T/d4ncp.csv"
$R fim --in "$T/d4ncp.csv" --sigma 0.025 --json >"$T/fim.json" && ok || bad "fim D_4nCP exit status"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["rank"]==6 and d["verdict"]!="not identifiable", d' "$T/fim.json" && ok || bad "fim D_4nCP JSON"
$R fim --in "$T/good.csv" --sigma 0.025 --translation sensor --at 0,0,0,0,45,0 --json >"$T/fs.json" && ok || bad "fim sensor translation"
# fim reads only x_m, y_m, z_m (its --help): the same positions with the radar's
# columns constant or scrambled give the same FIM, with the range offset too (#15:
# the azimuth column set the offset's derivative, p_x sigma 0.243 m instead of 0.0026 m)
python3 - "$T/good.csv" "$T/zero.csv" "$T/junk.csv" <<'PY'
import csv, random, sys
rows = list(csv.reader(l for l in open(sys.argv[1]) if not l.startswith("#")))
h, body = rows[0], rows[1:]
ix = [h.index(k) for k in ("range_m", "azimuth_deg", "rcs_dbsm")]
rnd = random.Random(5)
for out, f in ((sys.argv[2], lambda v: "1"), (sys.argv[3], lambda v: "%.3f" % rnd.uniform(1, 40))):
    with open(out, "w") as o:
        o.write(",".join(h) + "\n")
        for r in body:
            r = list(r)
            for i in ix:
                r[i] = f(r[i])
            o.write(",".join(r) + "\n")
PY
for args in "--range-offset" "--range-offset --translation sensor --at 0.1,0.2,0,-90,2,1" "--step 2 --sigma 1"; do
	for f in good zero junk; do $R fim --in "$T/$f.csv" --sigma 0.025 $args --json | grep -v '"file":' >"$T/fim-$f.json"; done
	cmp -s "$T/fim-good.json" "$T/fim-zero.json" && cmp -s "$T/fim-good.json" "$T/fim-junk.json" && ok ||
		bad "fim $args reads a column it says it ignores: $(diff "$T/fim-good.json" "$T/fim-zero.json" | head -c 300)"
done
# #15: a coordinate of 1e300 is named with its row (it was "the step-1 FIM could
# not be computed"), and --json gives the error as JSON
awk -F, -v OFS=, '!/^#/ && !/^range_m/ {n++; if (n == 2) $4 = "1e300"} {print}' "$T/good.csv" >"$T/huge.csv"
expect_error "coordinate 1e300" 2 "is out of range" $R solve --in "$T/huge.csv"
expect_error "coordinate 1e300, JSON" 2 "x_m 1e+300 is out of range" $R solve --in "$T/huge.csv" --json
# #15: unweighted σ are the sandwich's, said so; weighted ones the CRLB
python3 - "$T/solve.json" "$T/w.json" <<'PY' && ok || bad "covariance named"
import json, sys
u, w = (json.load(open(f)) for f in sys.argv[1:])
assert u["step1"]["covariance"] == "sandwich" and w["step1"]["covariance"] == "crlb", (u["step1"]["covariance"], w["step1"]["covariance"])
assert u["step1"]["noise"]["range_estimated"] and u["step1"]["fit"]["verdict"] == "not_tested"
p = w["step1"]["parameters"]["theta_z"]
assert p["sigma"] == p["crlb_sigma"] and w["step1"]["fit"]["verdict"] == "ok", w["step1"]["fit"]
PY
# #15: a fit whose chi2 rejects the stated noise (10x too small) is a poor fit: exit 3, the reason
$R solve --in "$T/good.csv" --weighted --range-sigma 0.002 --azimuth-sigma 0.03 --json >"$T/poor.json" 2>"$T/err"
[ $? = 3 ] && grep -q "step 1 is a poor fit: chi2" "$T/err" && ok || bad "poor fit: exit status, $(cat "$T/err")"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); f=d["step1"]["fit"]; assert f["verdict"]=="poor_fit" and f["p_value"]<1e-3, f' "$T/poor.json" && ok || bad "poor fit JSON"
# #15: the reproducer, truth theta_z -90 from +90: the four starts find it and say which won
$GEN --n 170 --seed 5 --range-sigma 0.02 --azimuth-sigma 0.3 --rcs-sigma 0.5 --variances --truth -0.05,-0.13,0.2,-90,4.8,-0.8,0.1 >"$T/yaw.csv"
$R solve --in "$T/yaw.csv" --weighted --range-offset --init 0,0,0,90,0,0 --json >"$T/yaw.json" 2>"$T/err" && ok || bad "yaw -90: exit status ($(cat "$T/err"))"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["start"]["tried"]==4 and d["start"]["won"]!=0 and abs(d["calibration"]["theta_z"]+90)<0.5 and abs(d["calibration"]["range_offset"]-0.1)<0.03, (d["start"], d["calibration"])' "$T/yaw.json" && ok || bad "yaw -90 start"
# #15: one 3 m outlier: --reject-outliers names its row; without outliers nothing changes
awk -F, -v OFS=, '!/^#/ && !/^range_m/ {n++; if (n == 17) $1 += 3} {print}' "$T/good.csv" >"$T/out1.csv"
$R solve --in "$T/out1.csv" --reject-outliers --json >"$T/o1.json" && ok || bad "reject-outliers exit status"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d["rejected_rows"]==[17], d["rejected_rows"]' "$T/o1.json" && ok || bad "rejected row 17"
$R solve --in "$T/good.csv" --reject-outliers >"$T/r.txt" && $R solve --in "$T/good.csv" >"$T/p.txt" &&
	grep -q "outlier test: 0 rows left out" "$T/r.txt" && diff <(grep -v "outlier test" "$T/r.txt") "$T/p.txt" >/dev/null && ok || bad "clean data with --reject-outliers differs"

# the help names the units of its values (the move to util/units.h once
# rewrote "DEG" there as "RA_DEG")
$R solve --help >"$T/help" && grep -q -- "--azimuth-sigma DEG " "$T/help" && grep -q -- "--vfov DEG " "$T/help" &&
	! grep -q RA_ "$T/help" && ok || bad "solve --help: $(grep -- -sigma "$T/help")"

# the shipped radar layouts: the names dump --help lists are the table's
# (src/sensor/radar_layouts.c), the refusal of an unknown layout lists the same,
# and dump takes each of them
TABLE=$(dirname "$0")/../../src/sensor/radar_layouts.c
table=$(sed -n 's/^[[:space:]]*\.name = "\([^"]*\)",$/\1/p' "$TABLE" | sort | paste -sd' ')
help=$($R dump --help | sed -n 's/^  --radar LAYOUT  \(.*\), or a layout JSON file$/\1/p')
[ -n "$table" ] && [ "$(echo "$help" | tr -d ',' | tr ' ' '\n' | sort | paste -sd' ')" = "$table" ] && ok ||
	bad "dump --help lists '$help', the table has '$table'"
expect_error "unknown layout" 2 "not a shipped layout ($help) nor a readable file" \
	$R dump --can "$T/none.log" --radar srr209
printf '(1765000000.000000) can0 70B#00\n' >"$T/one.log"
for name in $(echo "$help" | tr -d ','); do
	$R dump --can "$T/one.log" --radar "$name" --json >/dev/null 2>"$T/err" && ok || bad "dump --radar $name: $(cat "$T/err")"
done

# radalign simulate takes a layout JSON file as radar.layout, as check does: the
# SRR208 written as JSON (tests/data/layouts/srr208.json) gives the shipped one's radar.log,
# and dump decodes it alike through either
for k in name json; do
	lay=srr208
	[ $k = json ] && lay=$(dirname "$0")/../data/layouts/srr208.json
	printf '{"seed": 3, "session": {"heights": 2, "positions_per_height": 2, "rest_s": 1, "move_s": 0.5},
	 "drive": {"duration_s": 1}, "radar": {"layout": "%s"}}\n' "$lay" >"$T/sc-$k.json"
	$R simulate --quiet --scenario "$T/sc-$k.json" --out "$T/sim-$k" 2>"$T/err" && ok ||
		bad "simulate with layout $lay: $(cat "$T/err")"
	$R dump --can "$T/sim-$k/radar.log" --radar "$lay" --json >"$T/dump-$k.json" 2>"$T/err" && ok ||
		bad "dump --radar $lay: $(cat "$T/err")"
done
[ "$(wc -l <"$T/sim-name/radar.log")" -gt 100 ] && cmp -s "$T/sim-name/radar.log" "$T/sim-json/radar.log" && ok ||
	bad "simulate: the JSON SRR208 wrote another radar.log than the shipped one"
# (the last line, the summary, names the layout: "srr208" against "srr208-json")
[ "$(wc -l <"$T/dump-name.json")" -gt 50 ] && cmp -s <(head -n -1 "$T/dump-name.json") <(head -n -1 "$T/dump-json.json") && ok ||
	bad "dump: the JSON SRR208 decodes the session otherwise than the shipped one"
printf '{"radar": {"layout": "%s"}}\n' "$T/nope.json" >"$T/sc-nope.json"
expect_error "simulate unknown layout" 2 "radar.layout: expected a shipped layout ($help) or a readable layout JSON file" \
	$R simulate --quiet --scenario "$T/sc-nope.json" --out "$T/sim-nope"

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
