#!/usr/bin/env bash
# Command-line behaviour of gp-residual: a raw log from gp-sim to residuals close to the
# simulator's own, runs, and every kind of bad input with its exit code, line number and no
# output file.
# Usage: gp_residual_cli.sh GP_RESIDUAL GP_SIM TEST_DATA_DIR WORK_DIR
set -u
gp_residual=$1
gp_sim=$2
data=$3
work=$4
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect, expect_error, json_check
urdf=$data/pendulum_nominal.urdf


# ---- a good run: positions and torques only, the pendulum's nominal model from its URDF
"$gp_sim" generate pendulum --raw-log --out "$work/log.csv" || fail "gp-sim generate --raw-log"
head -2 "$work/log.csv" | tail -1 | grep -qx 't,q_1,tau_1' || fail "raw log header"
"$gp_sim" generate pendulum --out "$work/truth.csv" || fail "gp-sim generate"
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --out "$work/res.csv" 2> "$work/err.txt" ||
  fail "good run exited $?: $(cat "$work/err.txt")"
grep -q "500 rows, 1 run, 1 joint (world -> bob); dq and ddq by central" "$work/err.txt" || fail "summary: $(cat "$work/err.txt")"
head -1 "$work/res.csv" | grep -q '^# gp-residual --log ' || fail "first line is not the command"
sed -n 2p "$work/res.csv" | grep -qx 't,q_hinge,dq_hinge,ddq_hinge,residual_hinge' || fail "header: $(sed -n 2p "$work/res.csv")"
[ "$(wc -l < "$work/res.csv")" -eq 502 ] || fail "expected 500 rows"
# Against the simulator's true residual, rows 2..498 (the ends are one-sided): with one
# semi-implicit Euler step per sample the second difference of q is exactly the simulated ddq, and
# the nominal pendulum has no dq term, so the residual agrees to rounding.
worst=$(paste -d, <(tail -n +3 "$work/res.csv") <(tail -n +3 "$work/truth.csv") |
  awk -F, 'NR > 2 && NR < 499 { d = $5 - $10; if (d < 0) d = -d; if (d > m) m = d } END { print m + 0 }')
awk -v w="$worst" 'BEGIN { exit !(w < 1e-9) }' || fail "residual differs from the simulator's by $worst N m"

# dt instead of time, Savitzky-Golay, low-pass, a subset of features; stdout when no --out.
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --dt 0.01 --differentiate savgol:9:3 \
  --lowpass 10 --features q,ddq --quiet > "$work/res2.csv" || fail "savgol run"
sed -n 2p "$work/res2.csv" | grep -qx 't,q_hinge,ddq_hinge,residual_hinge' || fail "features header"
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --trim 10 --quiet --out "$work/trim.csv" ||
  fail "--trim"
[ "$(wc -l < "$work/trim.csv")" -eq 482 ] || fail "--trim 10 should leave 480 rows"
sed -n 3p "$work/trim.csv" | grep -q '^0\.1,' || fail "--trim 10 should start at t = 0.1"

# ---- the old column names: a log written before the convention (t,q,tau), and the old flags on a new log
sed '2s/_1//g' "$work/log.csv" > "$work/old_log.csv"
"$gp_residual" --log "$work/old_log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --out "$work/old_res.csv" 2> "$work/old.err" ||
  fail "old log exited $?: $(cat "$work/old.err")"
[ "$(grep -c '^note: .*old_log.csv: column q_1 read as q, tau_1 as tau .*deprecated' "$work/old.err")" -eq 1 ] ||
  fail "old log: no one-line note: $(cat "$work/old.err")"
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q --tau tau --time t --quiet --out "$work/old_flags.csv" ||
  fail "old flags exited $?"
cmp -s <(tail -n +2 "$work/old_res.csv") <(tail -n +2 "$work/res.csv") || fail "old log: other residuals"
cmp -s <(tail -n +2 "$work/old_flags.csv") <(tail -n +2 "$work/res.csv") || fail "old flags: other residuals"

# ---- runs: a time restart, or a run column, adds the trajectory column
{ cat "$work/log.csv"; tail -n +3 "$work/log.csv" | head -100; } > "$work/two_runs.csv"
"$gp_residual" --log "$work/two_runs.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --quiet --out "$work/runs.csv" ||
  fail "two runs"
sed -n 2p "$work/runs.csv" | grep -q ',residual_hinge,trajectory$' || fail "no trajectory column"
[ "$(tail -n +3 "$work/runs.csv" | cut -d, -f6 | sort -u | tr '\n' ' ')" = "0 1 " ] || fail "trajectory values"
awk -F, 'NR == 1 { print; next } NR == 2 { print $0 ",run"; next } { print $0 "," (NR <= 252 ? 4 : 9) }' \
  "$work/log.csv" > "$work/run_column.csv"
"$gp_residual" --log "$work/run_column.csv" --urdf "$urdf" --q q_1 --tau tau_1 --dt 0.01 --run run --quiet --out "$work/runs2.csv" ||
  fail "run column"
[ "$(tail -n +3 "$work/runs2.csv" | cut -d, -f6 | uniq -c | awk '{ print $1 }' | tr '\n' ' ')" = "250 250 " ] ||
  fail "run column splits 250 + 250"

# ---- errors: exit code, the line at fault, nothing written
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --json > "$work/json.out" 2> "$work/json.err"
[ $? -eq 2 ] && grep -q -- 'give --out' "$work/json.err" && [ ! -s "$work/json.out" ] ||
  fail "--json without --out: expected exit 2, 'give --out' and nothing on stdout ($(cat "$work/json.err"))"
expect_error 2 "\-\-q names 2 columns (q_1, tau_1), but the chain has 1 joint (hinge)" \
  "$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1,tau_1 --tau tau_1 --time t
awk 'NR == 10 { $0 = "0.05" substr($0, index($0, ",")) } { print }' "$work/log.csv" > "$work/backwards.csv"
expect_error 16 "backwards.csv:10: time goes backwards" \
  "$gp_residual" --log "$work/backwards.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t
awk -F, -v OFS=, 'NR == 10 { $1 = prev } NR > 2 { prev = $1 } { print }' "$work/log.csv" > "$work/repeat.csv"
expect_error 16 "repeat.csv:10: time .* repeats the time of line 9" \
  "$gp_residual" --log "$work/repeat.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t
awk 'NR < 20 || NR > 30' "$work/log.csv" > "$work/gap.csv"
expect_error 16 "gap.csv:20: gap in the log" "$gp_residual" --log "$work/gap.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t
awk -F, -v OFS=, 'NR == 12 { $2 = "nan" } { print }' "$work/log.csv" > "$work/nan.csv"
expect_error 9 "nan.csv:12: column 'q_1' (field 2): value is not finite" \
  "$gp_residual" --log "$work/nan.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t
expect_error 6 "no column 'torque'" "$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau torque --time t
expect_error 3 "cannot open the URDF" "$gp_residual" --log "$work/log.csv" --urdf "$work/none.urdf" --q q_1 --tau tau_1 --time t
expect_error 14 "no tip link 'hand'" "$gp_residual" --log "$work/log.csv" --urdf "$urdf" --tip hand --q q_1 --tau tau_1 --time t
expect_error 2 "the window W must be odd" \
  "$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --differentiate savgol:8:2
expect_error 2 "time column (--time) or the sample period (--dt)" "$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1
expect_error 10 "run 1 has 5 rows, differentiation savgol:21:3 needs at least 21" \
  bash -c 'f=$1; shift; { cat "$f"; tail -n +3 "$f" | head -5; } > "${f%.csv}_short.csv"; exec "$@" --log "${f%.csv}_short.csv"' _ \
  "$work/log.csv" "$gp_residual" --urdf "$urdf" --q q_1 --tau tau_1 --time t --differentiate savgol:21:3
# An existing output file survives a failed run untouched.
cp "$work/res.csv" "$work/keep.csv"
"$gp_residual" --log "$work/nan.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --out "$work/keep.csv" 2> /dev/null
cmp -s "$work/res.csv" "$work/keep.csv" || fail "a failed run changed an existing output file"

# ---- the convention check: one quiet line on a log that matches the URDF; a swapped pair of
# torque columns and a flipped sign, made so on purpose, are named, with what to try
p2urdf=$data/planar2_nominal.urdf
"$gp_sim" generate planar2 --raw-log --out "$work/p2.csv" 2> /dev/null || fail "gp-sim generate planar2 --raw-log"
p2=(--log "$work/p2.csv" --urdf "$p2urdf" --q q_1,q_2 --time t)
"$gp_residual" "${p2[@]}" --tau tau_1,tau_2 --out "$work/p2res.csv" 2> "$work/err.txt" || fail "planar2 run"
grep -q "^gp-residual: check: the nominal model explains every joint's torque (R^2 0\.9[0-9]* to 0\.9[0-9]*, gain 1\.[0-9]* to 1\.[0-9]*)$" "$work/err.txt" ||
  fail "planar2 check: $(cat "$work/err.txt")"
[ "$(grep -c check: "$work/err.txt")" -eq 1 ] || fail "planar2 check says more than one line: $(cat "$work/err.txt")"
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_1 --tau tau_1 --time t --out "$work/pres.csv" 2> "$work/err.txt"
grep -q "check: the nominal model explains every joint's torque (R^2 0\.9" "$work/err.txt" || fail "pendulum check: $(cat "$work/err.txt")"
"$gp_residual" "${p2[@]}" --tau tau_2,tau_1 --check --json > "$work/swap.json" || fail "--check --json exited $?"
json_check "$work/swap.json" 'not d["explained"]' 'd["joints"][0]["best_column"] == "tau_1"' 'd["joints"][1]["best_column"] == "tau_2"' \
  'd["joints"][0]["best_sign"] == 1' 'd["joints"][0]["best_r2"] > 0.9' 'not d["joints"][0]["explained"]' \
  'd["suggested_tau"] == ["tau_1", "tau_2"]' 'd["advice"] == ["try --tau tau_1,tau_2"]' \
  'sorted(d["joints"][0]) == sorted(["name", "torque_column", "r2", "gain", "offset", "fit_r2", "best_column", "best_sign", "best_gain", "best_r2", "shift_s", "shift_r2", "run_offsets", "explained", "findings"])'
# tau_2 negated as text, so that every other digit stays
awk -F, 'BEGIN { OFS = "," } NR > 2 { $5 = ($5 ~ /^-/) ? substr($5, 2) : "-" $5 } { print }' "$work/p2.csv" > "$work/p2flip.csv"
"$gp_residual" --log "$work/p2flip.csv" --urdf "$p2urdf" --q q_1,q_2 --time t --tau tau_1,tau_2 --check > "$work/flip.txt" ||
  fail "--check exited $?"
grep -q "^check: joint2: .*tau_2 follows the nominal torque with the sign flipped" "$work/flip.txt" || fail "flip: $(cat "$work/flip.txt")"
grep -q "^check: try --tau-scale 1,-1$" "$work/flip.txt" || fail "flip advice: $(cat "$work/flip.txt")"
# The report: check.json as --check --json prints it, and report.html with a plot before and after
# the suggested mapping per joint (cli.gp_residual_chromium opens it in a browser).
"$gp_residual" --log "$work/p2flip.csv" --urdf "$p2urdf" --q q_1,q_2 --time t --tau tau_1,tau_2 --check --json --report-dir "$work/rep" \
  > "$work/flip.json" || fail "--report-dir exited $?"
cmp -s "$work/flip.json" "$work/rep/check.json" || fail "check.json differs from --check --json"
[ "$(grep -c '<svg' "$work/rep/report.html")" -eq 4 ] || fail "report.html lacks its 4 plots"
check_self_contained_html "$work/rep/report.html"
"$gp_residual" --log "$work/p2flip.csv" --urdf "$p2urdf" --q q_1,q_2 --time t --tau tau_1,tau_2 --tau-scale 1,-1 --out "$work/fixed.csv" \
  2> "$work/err.txt" || fail "--tau-scale run"
cmp -s <(tail -n +2 "$work/p2res.csv") <(tail -n +2 "$work/fixed.csv") || fail "--tau-scale 1,-1 does not undo the flip"
expect_error 18 "not explained (see its lines above; --strict): no data set written" "$gp_residual" "${p2[@]}" --tau tau_2,tau_1 --strict
expect_error 2 "--tau-scale has 1 values, but the chain has 2 joints" "$gp_residual" "${p2[@]}" --tau tau_1,tau_2 --tau-scale -1
expect_error 2 "--min-r2: Value 1.5 not in range" "$gp_residual" "${p2[@]}" --tau tau_1,tau_2 --min-r2 1.5
expect_error 2 "--tau-scale must be finite and not 0" "$gp_residual" "${p2[@]}" --tau tau_1,tau_2 --tau-scale 1,0

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
