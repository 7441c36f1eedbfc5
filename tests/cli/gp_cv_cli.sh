#!/usr/bin/env bash
# Command-line behaviour of gp-cv: the ranking table, --json, --out, exit codes, the
# report folder (--report-dir, --no-html) and the progress on a terminal.
# Usage: gp_cv_cli.sh GP_CV DATASET_DIR WORK_DIR
# Leaves WORK_DIR/rep/report.html for the headless-browser test (report_chromium.sh).
set -u
gp_cv=$(realpath "$1")
datasets=$(realpath "$2")
work=$3
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect, json_check

data="$datasets/pendulum.csv"
expect 0 'time series' -- "$gp_cv" --help
expect 0 'scheme TEXT:\{blocked,random\}=blocked' -- "$gp_cv" --help
expect 11 "unknown kernel 'bogus'" -- "$gp_cv" --data "$data" --kernel "se_ard;bogus" --folds 3 --restarts 0
expect 2 'folds must be between 2' -- "$gp_cv" --data "$data" --kernel "se_ard" --folds 1
expect 2 'folds must be between 2' -- "$gp_cv" --data "$data" --kernel "se_ard" --folds 100000
expect 2 'scheme' -- "$gp_cv" --data "$data" --scheme shuffled
# Built without MPI and started as one of K > 1 MPI processes (the launcher's environment), gp-cv
# refuses to run K copies (an MPI build spreads its fits: gp_cv_mpi.sh).
if ! ldd "$gp_cv" | grep -q libmpi; then
  expect 2 'this gp-cv was built without MPI .* would cross-validate 2 times over under mpirun' -- \
    env OMPI_COMM_WORLD_SIZE=2 "$gp_cv" --data "$data" --kernel se_ard
fi
expect 2 'empty kernel' -- "$gp_cv" --data "$data" --kernel "se_ard;;linear"
expect 2 'SOURCE_DATE_EPOCH must be whole seconds' -- env SOURCE_DATE_EPOCH=soon "$gp_cv" --data "$data" --kernel se_ard
expect 6 "no column 'nope'" -- "$gp_cv" --data "$data" --inputs q_1,nope
expect 3 'cannot open' -- "$gp_cv" --data "$work/missing.csv"
# With the time column (t, by default): the rows thinned as gp-fit thins them, the folds guarded by
# the residual's autocorrelation time; both in the summary and in --json.
expect 2 "--thin must be auto, none or a spacing" -- "$gp_cv" --data "$data" --kernel se_ard --thin -1
expect 2 "--thin SECONDS needs the rows' times" -- "$gp_cv" --data "$data" --kernel se_ard --time none --thin 0.1
expect 0 'rows kept 100 of 500 \(thinning: 0.05 s, as given\); folds guarded by' -- \
  "$gp_cv" --data "$data" --kernel se_ard --folds 3 --restarts 0 --thin 0.05 --basis linear
json=$("$gp_cv" --data "$data" --kernel se_ard --folds 3 --restarts 0 --thin 0.05 --json) || fail "gp-cv --thin --json exited $?"
python3 - "$json" <<'PY' || fail "gp-cv --json: no thinning"
import json, sys
r = json.loads(sys.argv[1])
assert r["time"]["thinning"]["rows_kept"] == 100 and r["rows"] == 100, r["time"]
PY
json=$("$gp_cv" --data "$data" --kernel se_ard --folds 3 --restarts 0 --time none --json) || fail "gp-cv --time none exited $?"
grep -q '"time": null' <<<"$json" || fail "gp-cv --time none --json: a time record"

# The table: both kernels, one marked best.
out=$("$gp_cv" --data "$data" --kernel "se_ard;linear" --folds 3 --restarts 0 --quiet 2>&1)
status=$?
[ "$status" -eq 0 ] || fail "table run exited $status"
grep -Eq '^\* ' <<<"$out" || fail "no best '*' row"
grep -q 'se_ard' <<<"$out" || fail "table lacks se_ard"
grep -Eq '^[* ] +linear ' <<<"$out" || fail "table lacks linear"
grep -q 'CV MSLL' <<<"$out" && grep -q 'CV SMSE' <<<"$out" && grep -q 'LML' <<<"$out" || fail "table header"
echo "$out"

# --json, with --loo and the export of the winner.
"$gp_cv" --data "$data" --kernel "se_ard;linear" --folds 3 --scheme random --seed 2 --restarts 0 --loo --json \
  --quiet --out "$work/best.json" > "$work/cv.json" || fail "--json run failed"
for field in '"tool": "gp-cv"' '"kernels"' '"msll"' '"smse"' '"sd"' '"log_marginal_likelihood"' '"best": true' \
             '"loo"' '"folds"' '"scheme": "random"' '"rmse"' '"nlpd"'; do
  grep -q "$field" "$work/cv.json" || fail "--json lacks $field"
done
[ -s "$work/best.json" ] || fail "--out wrote nothing"
if ! head -c 300 "$work/best.json" | grep -Eq '^\{"checksum"|gpcomp-model'; then fail "exported model header"; fi
ls "$work" | grep -q tmp && fail "temporary file left behind"

# A failed run must not write (or clobber) the export.
cp "$work/best.json" "$work/before.json"
expect 11 'unknown kernel' -- "$gp_cv" --data "$data" --kernel nope --folds 3 --out "$work/best.json"
cmp -s "$work/best.json" "$work/before.json" || fail "failed run changed the exported model"

# The report folder. A small slice of planar2 (two outputs, 200 rows) keeps it fast.
awk 'NR <= 2 || (NR - 3) % 10 == 0' "$datasets/planar2.csv" > "$work/planar2_200.csv"
slice_data=(--data "$work/planar2_200.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2 --folds 3
            --restarts 0 --quiet)
slice=("${slice_data[@]}" --kernel "se_ard;linear;se_ard + linear")
expect 0 'report-dir' -- "$gp_cv" --help
expect 2 'no-html requires --report-dir' -- "$gp_cv" --data "$data" --no-html
expect 3 "gnuplot .* not found.*--no-html" -- "$gp_cv" "${slice[@]}" --gnuplot /nonexistent/gnuplot --report-dir "$work/none"
[ -e "$work/none" ] && fail "a run without gnuplot created its report folder"
expect 11 "unknown kernel" -- "$gp_cv" --data "$data" --kernel "se_ard;bogus" --report-dir "$work/none"
[ -e "$work/none" ] && fail "a run with a bad kernel created its report folder"
expect 15 "gnuplot .*failed" -- "$gp_cv" "${slice[@]}" --gnuplot /bin/false --report-dir "$work/none/deeper"
[ -e "$work/none" ] && fail "a run whose gnuplot failed created its report folder"
ls -A "$work" | grep -q 'tmp' && fail "a temporary folder was left behind: $(ls -A "$work")"

"$gp_cv" "${slice[@]}" --report-dir "$work/rep" --json > "$work/rep.out" || fail "--report-dir run exited $?"
[ "$(ls -A "$work/rep" 2>/dev/null | tr '\n' ' ')" = "report.html report.json " ] ||
  fail "report folder: expected report.html and report.json, found '$(ls -A "$work/rep" 2>&1)'"
cmp -s "$work/rep.out" "$work/rep/report.json" || fail "report.json differs from the --json output"
json_check "$work/rep/report.json" \
  'd["tool"] == "gp-cv" and d["rows"] == 200 and d["outputs"] == ["residual_1", "residual_2"]' \
  'sorted(k["kernel"] for k in d["kernels"]) == ["linear", "se_ard", "se_ard + linear"]' \
  '[k["rank"] for k in d["kernels"]] == [1, 2, 3] and sum(k["best"] for k in d["kernels"]) == 1' \
  'd["kernels"][0]["best"] and d["best"] == d["kernels"][0]["kernel"]' \
  'all(len(k["folds"]) == 3 and all(len(f) == 2 for f in k["folds"]) for k in d["kernels"])' \
  'all([o["name"] for o in k["outputs"]] == ["residual_1", "residual_2"] for k in d["kernels"])' \
  'all(math.isfinite(k["msll"]["mean"]) and math.isfinite(k["smse"]["sd"]) for k in d["kernels"])' \
  'd["report"]["dir"].endswith("rep") and [f.split("/")[-1] for f in d["report"]["files"]] == ["report.json", "report.html"]' \
  'len(d["data_sha256"]) == 64 and d["fold_sizes"] == [66, 67, 67]'
html="$work/rep/report.html"
# Per output: CV MSLL and CV SMSE per kernel (mean +- sd), MSLL and SMSE per fold.
[ "$(grep -o '<svg' "$html" | wc -l)" -eq 8 ] ||
  fail "report.html: expected 8 inline <svg> plots, found $(grep -o '<svg' "$html" | wc -l)"
grep -q 'data-expected-plots="8"' "$html" || fail "report.html: data-expected-plots"
for title in 'residual_1: CV MSLL per kernel (mean ± sd over 3 folds)' 'residual_1: CV SMSE per kernel (mean ± sd over 3 folds)' \
  'residual_1: MSLL per fold' 'residual_1: SMSE per fold' 'residual_2: CV MSLL per kernel' 'residual_2: SMSE per fold'; do
  [ "$(grep -cF "<title>$title" "$html")" -eq 1 ] || fail "report.html: no plot titled '$title'"
done
for kernel in '<code>se_ard</code>' '<code>linear</code>' '<code>se_ard + linear</code>'; do
  grep -qF "$kernel" "$html" || fail "report.html: the ranking table lacks $kernel"
done
# The kernels side by side: every kernel in the key of each per-fold plot and on the axis of each bar chart.
python3 - "$html" <<'EOF' || fail "report.html: a plot does not show every kernel"
import re, sys
svgs = re.findall(r"<svg.*?</svg>", open(sys.argv[1]).read(), re.S)
def shows(s, k):
    return re.search(r">(\* )?%s<" % re.escape(k), s) is not None
folds = [s for s in svgs if re.search(r"<title>[^<]* per fold</title>", s)]
bars = [s for s in svgs if re.search(r"<title>[^<]* per kernel \(", s)]
kernels = ["se_ard", "linear", "se_ard + linear"]
ok = len(folds) == 4 and len(bars) == 4 and all(shows(s, k) for s in folds + bars for k in kernels)
print("plots: %d per fold, %d per kernel" % (len(folds), len(bars)))
sys.exit(0 if ok else 1)
EOF
check_self_contained_html "$html"
out=$("$gp_cv" "${slice_data[@]}" --kernel "se_ard;linear" --report-dir "$work/rep_table")
grep -qF "report: $work/rep_table/report.html" <<<"$out" || fail "the table does not name the report"

# --no-html: report.json only, no gnuplot needed.
expect 0 'best:' -- "$gp_cv" "${slice_data[@]}" --kernel linear --no-html --gnuplot /nonexistent/gnuplot \
  --report-dir "$work/nohtml"
[ "$(ls -A "$work/nohtml" 2>/dev/null)" = "report.json" ] || fail "--no-html: expected report.json only"

# A failed run leaves an existing report as it was.
cp "$work/rep/report.json" "$work/rep_before.json"
cp "$html" "$work/rep_before.html"
expect 15 "gnuplot .*failed" -- "$gp_cv" "${slice[@]}" --gnuplot /bin/false --report-dir "$work/rep"
cmp -s "$work/rep/report.json" "$work/rep_before.json" && cmp -s "$html" "$work/rep_before.html" ||
  fail "a failed run changed the existing report"

# Progress: on a terminal, refreshed per optimiser evaluation; none with --quiet or into a file.
head -152 "$data" > "$work/pendulum_150.csv"
quick=(--data "$work/pendulum_150.csv" --kernel "se_ard;linear" --folds 3 --restarts 0 --threads 2)
if script -qefc true /dev/null >/dev/null 2>&1; then
  script -qefc "$(printf '%q ' "$gp_cv" "${quick[@]}")" /dev/null > "$work/tty.out" 2>&1 || fail "run on a terminal exited $?"
  grep -q '8/8 fits done' "$work/tty.out" || fail "no progress on a terminal: $(head -c 300 "$work/tty.out")"
  grep -Eq 'fold [1-3]: residual_1 start 1/1, [0-9]+ evals, LML' "$work/tty.out" ||
    fail "the terminal progress shows no evaluations: $(head -c 300 "$work/tty.out")"
  script -qefc "$(printf '%q ' "$gp_cv" "${quick[@]}" --quiet)" /dev/null > "$work/tty_quiet.out" 2>&1 ||
    fail "--quiet run on a terminal exited $?"
  grep -q 'fits done' "$work/tty_quiet.out" && fail "--quiet printed progress on a terminal"
else
  echo "note: no 'script' to fake a terminal; terminal progress not tested"
fi
"$gp_cv" "${quick[@]}" > /dev/null 2> "$work/notty.err" || fail "run with stderr to a file exited $?"
[ -s "$work/notty.err" ] && fail "progress written to a file: $(head -c 300 "$work/notty.err")"

# Sparse methods through every fold; closed-form LOO is refused for them.
expect 0 'ranked by CV MSLL' -- "$gp_cv" "${slice_data[@]}" --kernel "se_ard" --method vfe --inducing 20
expect 2 'loo needs an exact GP' -- "$gp_cv" "${slice_data[@]}" --kernel "se_ard" --method vfe --loo

# gp-fit's fit flags (tools/common/fit_flags.hpp), errors in terms of the flags.
"$gp_cv" "${slice_data[@]}" --kernel se_ard --objective loo --bounds noise_variance=1e-6:1 \
  --prior signal_variance=lognormal:0:2 --init noise_variance=0.01 --json > "$work/flags.json" || fail "fit flags run exited $?"
json_check "$work/flags.json" 'd["objective"] == "loo"' 'len(d["kernels"]) == 1'
expect 0 'bounds TEXT' -- "$gp_cv" --help
expect 0 'subset TEXT' -- "$gp_cv" --help
expect 12 "unknown hyperparameter 'foo' in --bounds" -- "$gp_cv" --data "$data" --kernel se_ard --folds 3 --restarts 0 --bounds foo=1:2
expect 12 'noise_variance: need 0 < lo < hi' -- "$gp_cv" --data "$data" --kernel se_ard --folds 3 --bounds noise_variance=1:0.1
expect 12 "bad prior 'gamma:1'" -- "$gp_cv" --data "$data" --kernel se_ard --folds 3 --prior noise_variance=gamma:1
expect 12 "unknown hyperparameter 'nope' in --init" -- "$gp_cv" --data "$data" --kernel se_ard --folds 3 --init nope=1
expect 2 'block-rows must be at least 1' -- "$gp_cv" "${slice_data[@]}" --kernel se_ard --method vfe --block-rows 0
expect 2 'objective loo needs an exact GP' -- "$gp_cv" "${slice_data[@]}" --kernel se_ard --method vfe --objective loo

# --groups: folds of whole runs (a run label every 50 rows gives 4 runs).
awk -F, 'NR == 1 { print; next } NR == 2 { print $0 ",trajectory"; next } { print $0 "," int((NR - 3) / 50) }' \
  "$work/planar2_200.csv" > "$work/runs.csv"
runs=(--data "$work/runs.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1 --restarts 0 --quiet --kernel se_ard)
expect 0 '"folds": 4' -- "$gp_cv" "${runs[@]}" --groups trajectory --folds 4 --json
expect 2 'number of runs \(4\)' -- "$gp_cv" "${runs[@]}" --groups trajectory --folds 5
expect 6 "no column 'run'" -- "$gp_cv" "${runs[@]}" --groups run --folds 2
expect 2 'no --scheme random' -- "$gp_cv" "${runs[@]}" --groups trajectory --folds 2 --scheme random

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
