#!/usr/bin/env bash
# Command-line behaviour of gp-sim: generate reproduces a bundled file, track reports the three
# controllers, bad input gets its exit code.
# Usage: gp_sim_cli.sh GP_SIM GP_FIT DATASET_DIR WORK_DIR
set -u
gp_sim=$1
gp_fit=$2
datasets=$3
work=$4
rm -rf "$work" && mkdir -p "$work"
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

"$gp_sim" generate pendulum --out "$work/pendulum.csv" || fail "generate pendulum"
cmp -s "$work/pendulum.csv" "$datasets/pendulum.csv" || fail "generate pendulum differs from the bundled file"

out=$("$gp_sim" track pendulum 2>&1) || fail "track without a model exited $?"
for word in nominal true_model "rms t>=1 s"; do grep -q -- "$word" <<<"$out" || fail "track table lacks '$word'"; done

"$gp_fit" --data "$datasets/pendulum.csv" --restarts 0 --quiet --out "$work/model.json" > /dev/null 2>&1 || fail "gp-fit"
json=$("$gp_sim" track pendulum --model "$work/model.json" --json --trace "$work/trace.csv") || fail "track --json exited $?"
for field in steady_gap_closed predictor_seconds '"nominal+gp"' '"query": "commanded"'; do
  grep -q -- "$field" <<<"$json" || fail "track --json lacks $field"
done
head -1 "$work/trace.csv" | grep -q '^t,nominal.q_des,nominal.q,nominal.tau,.*,nominal+gp.d_hat,.*true_model.weight$' || fail "trace header"

"$gp_sim" track planar2 --model "$work/model.json" > /dev/null 2>&1
[ $? -eq 14 ] || fail "a pendulum model on planar2 should exit 14 (bad model)"
"$gp_sim" track pendulum --model "$work/missing.json" > /dev/null 2>&1
[ $? -eq 3 ] || fail "a missing model should exit 3"
"$gp_sim" generate robot > /dev/null 2>&1
[ $? -eq 2 ] || fail "an unknown plant should exit 2"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
