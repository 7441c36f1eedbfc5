#!/usr/bin/env bash
# Command-line behaviour of gp-cv: the ranking table, --json, --export-best, exit codes.
# Usage: gp_cv_cli.sh GP_CV DATASET_DIR WORK_DIR
set -u
gp_cv=$1
datasets=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
failures=0

# expect CODE PATTERN -- command...: exit status CODE and PATTERN (grep -E) in stdout+stderr.
expect() {
  local code=$1 pattern=$2
  shift 3
  local output status
  output=$("$@" 2>&1)
  status=$?
  if [ "$status" -ne "$code" ]; then
    echo "FAIL: '$*' exited $status, expected $code"; echo "$output" | head -5; failures=$((failures + 1))
  elif ! grep -Eq -- "$pattern" <<<"$output"; then
    echo "FAIL: '$*' output lacks /$pattern/"; echo "$output" | head -5; failures=$((failures + 1))
  else
    echo "ok: $* -> $code"
  fi
}
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

data="$datasets/pendulum.csv"
expect 0 'time series' -- "$gp_cv" --help
expect 0 'scheme TEXT:\{blocked,random\}=blocked' -- "$gp_cv" --help
expect 11 "unknown kernel 'bogus'" -- "$gp_cv" --data "$data" --kernels "se_ard;bogus" --folds 3 --restarts 0
expect 2 'folds must be between 2' -- "$gp_cv" --data "$data" --kernels "se_ard" --folds 1
expect 2 'folds must be between 2' -- "$gp_cv" --data "$data" --kernels "se_ard" --folds 100000
expect 2 'scheme' -- "$gp_cv" --data "$data" --scheme shuffled
expect 2 'empty kernel' -- "$gp_cv" --data "$data" --kernels "se_ard;;linear"
expect 6 "no column 'nope'" -- "$gp_cv" --data "$data" --inputs q,nope
expect 3 'cannot open' -- "$gp_cv" --data "$work/missing.csv"

# The table: both kernels, one marked best.
out=$("$gp_cv" --data "$data" --kernels "se_ard;linear" --folds 3 --restarts 0 --quiet 2>&1)
status=$?
[ "$status" -eq 0 ] || fail "table run exited $status"
grep -Eq '^\* ' <<<"$out" || fail "no best '*' row"
grep -q 'se_ard' <<<"$out" || fail "table lacks se_ard"
grep -Eq '^[* ] +linear ' <<<"$out" || fail "table lacks linear"
grep -q 'CV MSLL' <<<"$out" && grep -q 'CV SMSE' <<<"$out" && grep -q 'LML' <<<"$out" || fail "table header"
echo "$out"

# --json, with --loo and the export of the winner.
"$gp_cv" --data "$data" --kernels "se_ard;linear" --folds 3 --scheme random --seed 2 --restarts 0 --loo --json \
  --quiet --export-best "$work/best.json" > "$work/cv.json" || fail "--json run failed"
for field in '"tool": "gp-cv"' '"kernels"' '"msll"' '"smse"' '"sd"' '"log_marginal_likelihood"' '"best": true' \
             '"loo"' '"folds"' '"scheme": "random"' '"rmse"' '"nlpd"'; do
  grep -q "$field" "$work/cv.json" || fail "--json lacks $field"
done
[ -s "$work/best.json" ] || fail "--export-best wrote nothing"
if ! head -c 300 "$work/best.json" | grep -Eq '^\{"checksum"|gpcomp-model'; then fail "exported model header"; fi
ls "$work" | grep -q tmp && fail "temporary file left behind"

# A failed run must not write (or clobber) the export.
cp "$work/best.json" "$work/before.json"
expect 11 'unknown kernel' -- "$gp_cv" --data "$data" --kernels nope --folds 3 --export-best "$work/best.json"
cmp -s "$work/best.json" "$work/before.json" || fail "failed run changed the exported model"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
