#!/usr/bin/env bash
# Command-line behaviour of gp-eval: exit codes, messages, the JSON summary, the report folder.
# Usage: gp_eval_cli.sh GP_EVAL GP_FIT DATASET_DIR WORK_DIR
# Leaves WORK_DIR/rep/report.html for the headless-browser test (report_chromium.sh).
set -u
gp_eval=$(realpath "$1")
gp_fit=$(realpath "$2")
datasets=$(realpath "$3")
work=$4
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect, json_check

data="$datasets/pendulum.csv"
"$gp_fit" --data "$data" --restarts 0 --quiet --out "$work/pend.json" >/dev/null 2>>"$work/gp-fit.log" || fail "gp-fit (model)"
"$gp_fit" --data "$data" --restarts 0 --quiet --no-variance --out "$work/mean_only.json" >/dev/null 2>>"$work/gp-fit.log" ||
  fail "gp-fit (mean-only model)"

expect 0 'report-dir' -- "$gp_eval" --help
expect 2 'model is required' -- "$gp_eval" --data "$data"
expect 3 'cannot open model file' -- "$gp_eval" --model "$work/missing.json" --data "$data" --no-report
expect 3 'cannot open file' -- "$gp_eval" --model "$work/pend.json" --data "$work/missing.csv" --no-report
echo '{"format": "something else"}' > "$work/bad.json"
expect 14 'bad.json' -- "$gp_eval" --model "$work/bad.json" --data "$data" --no-report
# The model's columns are matched by name: pendulum_notes.csv has ddq_des_1, not ddq_1.
expect 6 "no column 'ddq_1'.*the columns are: t, q_1, dq_1, ddq_des_1, residual_1" -- \
  "$gp_eval" --model "$work/pend.json" --data "$datasets/pendulum_notes.csv" --report-dir "$work/none"
[ -e "$work/none" ] && fail "a failed run created its report folder"
expect 3 "gnuplot .* not found" -- "$gp_eval" --model "$work/pend.json" --data "$data" --gnuplot /nonexistent/gnuplot \
  --report-dir "$work/none"
[ -e "$work/none" ] && fail "a run without gnuplot created its report folder"
expect 0 'training region: 0 of 500 test rows outside it' -- "$gp_eval" --model "$work/pend.json" --data "$data" --no-report
expect 0 'coverage 2 sigma' -- "$gp_eval" --model "$work/pend.json" --data "$data" --gnuplot /nonexistent/gnuplot \
  --no-html --report-dir "$work/nohtml"
[ -f "$work/nohtml/report.json" ] && [ -f "$work/nohtml/predictions.csv" ] && [ ! -e "$work/nohtml/report.html" ] ||
  fail "--no-html: expected report.json and predictions.csv only"

# A full evaluation on the training file, as JSON.
"$gp_eval" --model "$work/pend.json" --data "$data" --report-dir "$work/rep" --json > "$work/eval.json" ||
  fail "gp-eval --json exited $?"
json_check "$work/eval.json" \
  'd["tool"] == "gp-eval" and d["rows"] == 500 and d["has_variance"]' \
  'd["inputs"] == ["q_1", "dq_1", "ddq_1"] and d["outputs"] == ["residual_1"]' \
  'len(d["metrics"]) == 1 and d["metrics"][0]["name"] == "residual_1"' \
  'all(isinstance(d["metrics"][0][k], float) for k in ["rmse", "mae", "max_abs_error", "smse", "r_squared", "explained_vs_zero", "nlpd", "msll", "coverage_1sigma", "coverage_2sigma", "mean_std"])' \
  'len(d["metrics"][0]["calibration"]) == 11 and d["metrics"][0]["calibration"][-1]["nominal"] == 0.99' \
  'd["metrics"][0]["smse"] < 0.05 and d["metrics"][0]["r_squared"] > 0.95 and d["metrics"][0]["msll"] < 0' \
  'abs(d["metrics"][0]["coverage_2sigma_nominal"] - 0.9545) < 1e-4' \
  'd["report"]["dir"].endswith("rep") and len(d["report"]["files"]) == 3' \
  'd["training_region"]["rows_outside"] == 0 and d["training_region"]["max_distance"] > 0' \
  'd["metrics"][0]["inside_training_region"]["count"] == 500 and d["metrics"][0]["outside_training_region"]["count"] == 0'
for f in report.json predictions.csv report.html; do [ -s "$work/rep/$f" ] || fail "report file $f missing"; done
cmp -s "$work/eval.json" "$work/rep/report.json" || fail "report.json differs from the --json output"
[ "$(ls -A "$work/rep" | wc -l)" -eq 3 ] || fail "extra files in the report folder: $(ls -A "$work/rep")"
head -1 "$work/rep/predictions.csv" | grep -qx 'row,line,q_1,dq_1,ddq_1,residual_1,residual_1_mean,residual_1_std' ||
  fail "predictions.csv header: $(head -1 "$work/rep/predictions.csv")"
[ "$(wc -l < "$work/rep/predictions.csv")" -eq 501 ] || fail "predictions.csv: expected 501 lines"
sed -n 2p "$work/rep/predictions.csv" | grep -q '^0,3,' || fail "predictions.csv: first row is not row 0, file line 3"

html="$work/rep/report.html"
[ "$(grep -o '<svg' "$html" | wc -l)" -eq 4 ] || fail "report.html: expected 4 inline <svg> plots"
grep -q 'data-expected-plots="4"' "$html" || fail "report.html: data-expected-plots"
for title in 'residual_1: prediction and 2-sigma band vs measured' 'residual_1: parity, predicted vs measured' \
  'residual_1: error histogram' 'residual_1: calibration, empirical vs nominal coverage'; do
  grep -qF "$title" "$html" || fail "report.html lacks the plot title '$title'"
done
check_self_contained_html "$html"

# The table; a test file in another column order, with extra and text columns, like a robot log.
expect 0 'coverage 2 sigma \(95.45 %\)' -- "$gp_eval" --model "$work/pend.json" --data "$data" --no-report
awk -F, 'BEGIN { OFS = "," } /^#/ { next } NR == 2 { print "residual_1,note,ddq_1,t,q_1,dq_1,extra"; next }
         { print $5, "log", $4, $1, $2, $3, 7 }' "$data" > "$work/log.csv"
"$gp_eval" --model "$work/pend.json" --data "$work/log.csv" --no-report --json > "$work/log.json" ||
  fail "gp-eval on a reordered log exited $?"
json_check "$work/log.json" 'd["rows"] == 500' 'd["report"] is None'
python3 -c 'import json, sys; a, b = (json.load(open(f))["metrics"] for f in sys.argv[1:]); sys.exit(a != b)' \
  "$work/eval.json" "$work/log.json" || fail "reordered columns changed the metrics"

# A file in the old spelling (the pendulum's bare q, dq, ...) still reads, with one note that it is deprecated.
sed '2s/_1//g' "$data" > "$work/old_names.csv"
"$gp_eval" --model "$work/pend.json" --data "$work/old_names.csv" --no-report --json > "$work/old.json" 2> "$work/old.err" ||
  fail "gp-eval on a file with the old column names exited $?"
[ "$(grep -c 'column q_1 read as q, .* are deprecated' "$work/old.err")" -eq 1 ] || fail "no one-line note: $(cat "$work/old.err")"
python3 -c 'import json, sys; a, b = (json.load(open(f))["metrics"] for f in sys.argv[1:]); sys.exit(a != b)' \
  "$work/eval.json" "$work/old.json" || fail "the old column names changed the metrics"

# A model without variances: point metrics only, three plots, and a note saying so.
"$gp_eval" --model "$work/mean_only.json" --data "$data" --report-dir "$work/mean_only" --json > "$work/mean_only.out" ||
  fail "gp-eval on a mean-only model exited $?"
json_check "$work/mean_only.out" 'not d["has_variance"] and d["variance"] is None' \
  'd["metrics"][0]["nlpd"] is None and d["metrics"][0]["msll"] is None and d["metrics"][0]["calibration"] == []' \
  'isinstance(d["metrics"][0]["rmse"], float) and any("no variances" in n for n in d["notes"])'
[ "$(grep -o '<svg' "$work/mean_only/report.html" | wc -l)" -eq 3 ] || fail "mean-only report: expected 3 plots"
head -1 "$work/mean_only/predictions.csv" | grep -qx 'row,line,q_1,dq_1,ddq_1,residual_1,residual_1_mean' ||
  fail "mean-only predictions.csv header"

# The default report folder is reports/<model stem>, relative to the working directory.
(cd "$work" && "$gp_eval" --model pend.json --data "$data" > default.out) || fail "gp-eval with the default report folder"
[ -s "$work/reports/pend/report.html" ] || fail "no reports/pend/report.html"
grep -q 'report: reports/pend/report.html' "$work/default.out" || fail "table does not name the report"

# A failed run leaves an existing report untouched.
cp "$work/rep/report.json" "$work/before.json"
expect 6 "no column" -- "$gp_eval" --model "$work/pend.json" --data "$datasets/pendulum_notes.csv" --report-dir "$work/rep"
cmp -s "$work/rep/report.json" "$work/before.json" || fail "a failed run changed report.json"

# A sparse model: gp-eval names its method and size.
"$gp_fit" --data "$data" --method vfe --inducing 30 --restarts 0 --quiet --out "$work/vfe.json" >/dev/null 2>>"$work/gp-fit.log" ||
  fail "gp-fit --method vfe"
expect 0 'vfe, 30 inducing inputs' -- "$gp_eval" --model "$work/vfe.json" --data "$data" --no-report
expect 0 '"inducing_inputs": 30' -- "$gp_eval" --model "$work/vfe.json" --data "$data" --no-report --json

# Error bounds: a calibrated bound written into a copy of the model, then scored as the stored one.
"$gp_eval" --model "$work/pend.json" --data "$datasets/pendulum_clean.csv" --no-report --json --error-bound calibrated:0.9 \
  --out "$work/bounded.json" > "$work/bound.out" || fail "gp-eval --error-bound calibrated:0.9 exited $?"
json_check "$work/bound.out" 'd["error_bounds"][-1]["label"] == "requested" and d["error_bounds"][-1]["method"] == "calibrated"' \
  'd["error_bounds"][-1]["coverage"][0] >= 0.9 and d["error_bounds"][-1]["beta"][0] > 0' \
  'any(b["label"] == "uniform" and b["variance"] == "latent" for b in d["error_bounds"])'
"$gp_eval" --model "$work/bounded.json" --data "$data" --no-report --json > "$work/stored.out" || fail "gp-eval of the bounded model"
json_check "$work/stored.out" 'd["error_bounds"][0]["label"] == "stored" and d["error_bounds"][0]["confidence"] == 0.9' \
  'd["error_bounds"][0]["source"].endswith("pendulum_clean.csv")'
expect 0 'stored +calibrated 90.00 % \(sigma observation\)' -- "$gp_eval" --model "$work/bounded.json" --data "$data" --no-report
# Out of sample: calibrated on one noisy run, scored on another (other noise): near its level.
"$gp_eval" --model "$work/pend.json" --data "$data" --no-report --error-bound calibrated:0.9 --out "$work/bounded_noisy.json" \
  > /dev/null || fail "gp-eval --error-bound on $data"
python3 - "$datasets/pendulum_clean.csv" "$work/other_noise.csv" <<'EOF'
import random, sys
random.seed(5)
with open(sys.argv[1]) as f, open(sys.argv[2], "w") as out:
    for i, line in enumerate(f):
        if i < 2:
            out.write(line)
            continue
        cells = line.rstrip("\n").split(",")
        cells[-1] = repr(float(cells[-1]) + random.gauss(0.0, 0.02))  # the noise of pendulum.csv, other draws
        out.write(",".join(cells) + "\n")
EOF
"$gp_eval" --model "$work/bounded_noisy.json" --data "$work/other_noise.csv" --no-report --json > "$work/other.out" ||
  fail "gp-eval of the bounded model on other noise"
json_check "$work/other.out" '0.8 <= d["error_bounds"][0]["coverage"][0] <= 0.97'
expect 2 'expected calibrated:P or uniform:P' -- "$gp_eval" --model "$work/pend.json" --data "$data" --no-report --error-bound guess:0.9
expect 2 'expected calibrated:P or uniform:P' -- "$gp_eval" --model "$work/pend.json" --data "$data" --no-report --error-bound calibrated:1.5
expect 2 'give --error-bound' -- "$gp_eval" --model "$work/pend.json" --data "$data" --no-report --out "$work/never.json"
expect 2 'is for exact GPs' -- "$gp_eval" --model "$work/vfe.json" --data "$data" --no-report --error-bound uniform:0.99 \
  --out "$work/never.json"
expect 2 'needs a model with variances' -- "$gp_eval" --model "$work/mean_only.json" --data "$data" --no-report \
  --error-bound calibrated:0.9 --out "$work/never.json"
[ -e "$work/never.json" ] && fail "a refused --error-bound wrote its model"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
