#!/usr/bin/env bash
# Command-line behaviour of gp-sim: generate reproduces a bundled file, track reports the three
# controllers, bad input gets its exit code.
# Usage: gp_sim_cli.sh GP_SIM GP_FIT DATASET_DIR WORK_DIR [TEST_DATA_DIR [GP_EVAL]]
set -u
gp_sim=$1
gp_fit=$2
datasets=$3
work=$4
test_data=${5:-}
gp_eval=${6:-}
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect

"$gp_sim" generate pendulum --seed 1 --out "$work/pendulum.csv" || fail "generate pendulum"
cmp -s "$work/pendulum.csv" "$datasets/pendulum_clean.csv" || fail "generate pendulum differs from the bundled pendulum_clean.csv"
"$gp_sim" generate pendulum --noise 0.02 --seed 1 --out "$work/pendulum_noisy.csv" || fail "generate pendulum --noise 0.02"
cmp -s "$work/pendulum_noisy.csv" "$datasets/pendulum.csv" || fail "generate pendulum --noise 0.02 differs from the bundled pendulum.csv"
# Each bundled data set is the output of the command its first line spells, byte for byte.
for name in pendulum pendulum_clean pendulum_notes planar2; do
  read -r hash tool words < "$datasets/$name.csv"
  [ "$hash $tool" = "# gp-sim" ] || fail "datasets/$name.csv: first line is not a gp-sim command"
  # shellcheck disable=SC2086  # the line's words are the arguments
  "$gp_sim" $words --out "$work/regenerated_$name.csv" || fail "datasets/$name.csv: its first line's command failed"
  cmp -s "$work/regenerated_$name.csv" "$datasets/$name.csv" || fail "datasets/$name.csv differs from its first line's output"
done
# A raw log spells its recipe out too.
"$gp_sim" generate pendulum --raw-log --position-noise 0.001 --duration 0.1 --out "$work/raw.csv" || fail "generate --raw-log"
[ "$(head -n 1 "$work/raw.csv")" = "# gp-sim generate pendulum --recipe consistent --duration 0.1 --dt 0.01 --noise 0 --seed 0 --raw-log --position-noise 0.001" ] ||
  fail "generate --raw-log: first line '$(head -n 1 "$work/raw.csv")'"

out=$("$gp_sim" track pendulum 2>&1) || fail "track without a model exited $?"
for word in nominal true_model "rms t>=1 s"; do grep -q -- "$word" <<<"$out" || fail "track table lacks '$word'"; done

"$gp_fit" --data "$datasets/pendulum.csv" --restarts 0 --quiet --out "$work/model.json" > /dev/null 2>&1 || fail "gp-fit"
json=$("$gp_sim" track pendulum --model "$work/model.json" --json --trace "$work/trace.csv") || fail "track --json exited $?"
for field in steady_gap_closed predictor_seconds '"nominal+gp"' '"query": "commanded"'; do
  grep -q -- "$field" <<<"$json" || fail "track --json lacks $field"
done
head -1 "$work/trace.csv" | grep -q '^t,nominal.q_des_1,nominal.q_1,nominal.tau_1,.*,nominal+gp.d_hat_1,.*true_model.weight_1$' || fail "trace header"

"$gp_sim" track planar2 --model "$work/model.json" > /dev/null 2>&1
[ $? -eq 14 ] || fail "a pendulum model on planar2 should exit 14 (bad model)"
"$gp_sim" track pendulum --model "$work/missing.json" > /dev/null 2>&1
[ $? -eq 3 ] || fail "a missing model should exit 3"
"$gp_sim" generate robot > /dev/null 2>&1
[ $? -eq 2 ] || fail "an unknown plant should exit 2"

# Raw logs and a URDF nominal model (the URDF of nominal_planar2 gives the analytic model's
# torques to 1e-9, so the data set barely moves).
"$gp_sim" generate planar2 --duration 2 --raw-log --noise 0.01 --position-noise 1e-5 --out "$work/raw.csv" || fail "generate --raw-log"
sed -n 1p "$work/raw.csv" | grep -q -- '--raw-log --position-noise 1e-05$' || fail "raw log comment: $(sed -n 1p "$work/raw.csv")"
sed -n 2p "$work/raw.csv" | grep -qx 't,q_1,q_2,tau_1,tau_2' || fail "raw log header"
"$gp_sim" generate planar2 --recipe notes --raw-log > /dev/null 2>&1
[ $? -eq 2 ] || fail "--raw-log with --recipe notes should exit 2"
"$gp_sim" generate planar2 --position-noise 0.1 > /dev/null 2>&1
[ $? -eq 2 ] || fail "--position-noise without --raw-log should exit 2"
if [ -n "$test_data" ]; then
  "$gp_sim" generate planar2 --duration 2 --out "$work/analytic.csv" || fail "generate planar2"
  "$gp_sim" generate planar2 --duration 2 --urdf "$test_data/planar2_nominal.urdf" --out "$work/urdf.csv" || fail "generate --urdf"
  sed -n 1p "$work/urdf.csv" | grep -q -- "--urdf $test_data/planar2_nominal.urdf\$" || fail "--urdf in the comment"
  worst=$(paste -d, <(tail -n +3 "$work/analytic.csv") <(tail -n +3 "$work/urdf.csv") |
    awk -F, '{ for (i = 1; i <= 9; ++i) { d = $i - $(i + 9); if (d < 0) d = -d; if (d > m) m = d } } END { print m + 0 }')
  awk -v w="$worst" 'BEGIN { exit !(w < 1e-8) }' || fail "--urdf data set differs from the analytic one by $worst"
  json=$("$gp_sim" track planar2 --duration 2 --urdf "$test_data/planar2_nominal.urdf" --json) || fail "track --urdf"
  grep -q '"nominal_model": ".*planar2_nominal.urdf"' <<<"$json" || fail "track --json lacks nominal_model"
  "$gp_sim" track pendulum --urdf "$test_data/planar2_nominal.urdf" > /dev/null 2>&1
  [ $? -eq 14 ] || fail "a 2-joint URDF for the pendulum should exit 14"
fi

# chain: the SARCOS-sized generator, small here; reproducible, and the seed matters.
"$gp_sim" chain --rows 300 --out "$work/chain.csv" || fail "chain"
sed -n 2p "$work/chain.csv" | grep -q '^t,q_1,q_2,q_3,q_4,q_5,q_6,q_7,dq_1,.*,ddq_7,residual_1,.*,residual_7$' || fail "chain header"
[ "$(wc -l < "$work/chain.csv")" -eq 302 ] || fail "chain should have a comment, a header and 300 rows"
"$gp_sim" chain --rows 300 | cmp -s - "$work/chain.csv" || fail "chain is not reproducible"
"$gp_sim" chain --rows 300 --seed 2 | cmp -s - "$work/chain.csv" && fail "chain ignores --seed"
expect 2 'links' -- "$gp_sim" chain --links 0
# --noise-correlation: the same seed with and without noise differ by the noise alone, whose
# correlation at lag k rows is exp(-k / (rate TAU)): 1 kHz, TAU = 5 ms, lags 1, 5, 10 and 20.
"$gp_sim" chain --links 1 --rows 40000 --rate 1000 --noise 0 --out "$work/clean.csv" || fail "chain --noise 0"
"$gp_sim" chain --links 1 --rows 40000 --rate 1000 --noise 1 --noise-correlation 0.005 --out "$work/coloured.csv" ||
  fail "chain --noise-correlation"
grep -q -- '--noise-correlation 0.005 --seed' "$work/coloured.csv" || fail "chain: the command line lacks --noise-correlation"
paste -d, "$work/clean.csv" "$work/coloured.csv" | awk -F, 'NR > 2 { e[n++] = $10 - $5 }
  END {
    for (i = 0; i < n; ++i) { m += e[i] } m /= n
    for (i = 0; i < n; ++i) { c0 += (e[i] - m)^2 } c0 /= n
    split("1 5 10 20", lags, " ")
    for (l in lags) {
      k = lags[l]; c = 0
      for (i = 0; i + k < n; ++i) { c += (e[i] - m) * (e[i + k] - m) }
      rho = c / (n - k) / c0; want = exp(-k / 5)
      if (rho - want > 0.03 || want - rho > 0.03) { print "lag " k ": " rho ", expected " want; bad = 1 }
    }
    if (c0 < 0.9 || c0 > 1.1) { print "variance " c0 ", expected 1"; bad = 1 }
    exit bad
  }' || fail "chain --noise-correlation: the noise is not exp(-|dt| / TAU) correlated"
expect 2 'noise-correlation' -- "$gp_sim" chain --noise-correlation -1
# --ripple A adds A sin(3 q_i) to the residual and nothing else (the same seed, noise 0).
"$gp_sim" chain --links 1 --rows 2000 --rate 1000 --noise 0 --ripple 0.3 --out "$work/ripple.csv" || fail "chain --ripple"
grep -q -- '--ripple 0.3 --seed' "$work/ripple.csv" || fail "chain: the command line lacks --ripple"
paste -d, <(head -n 2002 "$work/clean.csv") "$work/ripple.csv" |
  awk -F, 'NR > 2 { d = $10 - $5 - 0.3 * sin(3 * $2); if (d > 1e-9 || d < -1e-9) { print NR ": " d; bad = 1 } } END { exit bad }' ||
  fail "chain --ripple: the residual does not differ by 0.3 sin(3 q)"
expect 2 'ripple' -- "$gp_sim" chain --ripple -1
# chain --urdf: the UR5e's 6 joints; the "true" arm differs, so the residuals are not zero.
"$gp_sim" chain --urdf "$datasets/urdf/ur5e.urdf" --rows 200 --noise 0 --seed 1 --out "$work/ur5e.csv" || fail "chain --urdf"
sed -n 2p "$work/ur5e.csv" | grep -q '^t,q_1,.*,q_6,dq_1,.*,ddq_6,residual_1,.*,residual_6$' || fail "chain --urdf header"
awk -F, 'NR > 2 && ($21 > 0.1 || $21 < -0.1) { big = 1 } END { exit !big }' "$work/ur5e.csv" ||
  fail "chain --urdf: the shoulder-lift residual (joint 2) should exceed 0.1 N m somewhere (8 % mass, 2 deg tilt)"
expect 2 'excludes' -- "$gp_sim" chain --urdf "$datasets/urdf/ur5e.urdf" --links 3
expect 3 'cannot open' -- "$gp_sim" chain --urdf "$work/none.urdf"
# --urdf-out: the nominal URDF beside the data: a valid 3-joint chain that says its gravity, or
# the --urdf file itself; a place it cannot be written fails the run before the CSV is written.
"$gp_sim" chain --links 3 --rows 50 --urdf-out "$work/chain3.urdf" --out "$work/chain3.csv" || fail "chain --urdf-out"
grep -q 'pass --gravity 0,-9.81,0' "$work/chain3.urdf" || fail "chain --urdf-out: no gravity comment"
"$gp_sim" chain --urdf "$work/chain3.urdf" --rows 20 --out "$work/chain3_again.csv" || fail "the written URDF does not load"
sed -n 2p "$work/chain3_again.csv" | grep -q '^t,q_1,q_2,q_3,dq_1,dq_2,dq_3,ddq_1,ddq_2,ddq_3,residual_1,residual_2,residual_3$' ||
  fail "the written URDF is not a 3-joint chain"
"$gp_sim" chain --urdf "$datasets/urdf/ur5e.urdf" --rows 20 --urdf-out "$work/ur5e_copy.urdf" --out "$work/ur5e20.csv" &&
  cmp -s "$datasets/urdf/ur5e.urdf" "$work/ur5e_copy.urdf" || fail "chain --urdf --urdf-out is not a copy of the URDF"
expect 15 'cannot create a file beside' -- "$gp_sim" chain --links 2 --rows 10 --urdf-out "$work/no/such/dir/c.urdf" --out "$work/c2.csv"
[ -e "$work/c2.csv" ] && fail "a failed --urdf-out left the CSV"
# An exact fit far beyond the machine's memory (200,000 rows: about 1.3 TB) fails at once.
"$gp_sim" chain --links 1 --rows 200000 --seed 1 --out "$work/big.csv" || fail "chain --links 1"
expect 2 'needs about .* GiB.*use a sparse method \(--method vfe' -- "$gp_fit" --data "$work/big.csv" --inputs q_1,dq_1,ddq_1 \
  --outputs residual_1 --method exact --out "$work/big.json"
[ -e "$work/big.json" ] && fail "the refused exact fit wrote a model"
# track takes a sparse model like an exact one.
"$gp_fit" --data "$datasets/pendulum.csv" --method vfe --inducing 40 --restarts 0 --quiet --out "$work/vfe.json" >/dev/null 2>&1 ||
  fail "gp-fit --method vfe"
expect 0 '"nominal\+gp"' -- "$gp_sim" track pendulum --model "$work/vfe.json" --json

# A payload change and the online GP: every controller reports the gap closed after the change;
# the online one its counts; bad specs exit 2 and say what was expected.
json=$("$gp_sim" track pendulum --model "$work/model.json" --duration 4 --payload-change 1:0.5 --online window:200 --json) ||
  fail "track --online exited $?"
for field in '"nominal+online_gp"' gap_closed_after_change settled_rms after_change_rms '"added": 2000' '"payload_change"' p99; do
  grep -q -- "$field" <<<"$json" || fail "track --online --json lacks $field"
done
expect 0 'online GP: window 200, trigger error:2.* points added' -- "$gp_sim" track pendulum --model "$work/model.json" \
  --duration 2 --payload-change 1:0.5 --online window:200 --online-trigger error:2
expect 2 'expected T:KG' -- "$gp_sim" track pendulum --payload-change 5
expect 2 'KG must be a number >= 0' -- "$gp_sim" track pendulum --payload-change 5:-1
expect 2 'expected window:C' -- "$gp_sim" track pendulum --model "$work/model.json" --online window:0
expect 2 '--online sparse needs a vfe or fitc model' -- "$gp_sim" track pendulum --model "$work/model.json" --online sparse
expect 2 'expected always, error:KAPPA or variance:RATIO' -- "$gp_sim" track pendulum --model "$work/model.json" \
  --online window:10 --online-trigger error:x
"$gp_fit" --data "$datasets/pendulum_notes.csv" --inputs q_1,dq_1,ddq_des_1 --restarts 0 --quiet --out "$work/notes.json" \
  > /dev/null 2>&1 || fail "gp-fit notes"
expect 2 'queried at the desired acceleration' -- "$gp_sim" track pendulum --model "$work/notes.json" --online window:10
"$gp_fit" --data "$datasets/pendulum.csv" --basis linear --restarts 0 --quiet --out "$work/linear.json" \
  > /dev/null 2>&1 || fail "gp-fit --basis linear"
expect 2 'refits without a basis' -- "$gp_sim" track pendulum --model "$work/linear.json" --online window:10 \
  --retrain-every 1 --duration 0.5
expect 2 '--online needs --model' -- "$gp_sim" track pendulum --online window:10
expect 2 'window:C needs an exact or sod model; for a vfe model use --online sparse' -- "$gp_sim" track pendulum \
  --model "$work/vfe.json" --online window:10
expect 0 'online GP: sparse, trigger always' -- "$gp_sim" track pendulum --model "$work/vfe.json" --online sparse --duration 2
# The local experts beside the window on the same run, with a reference that revisits: each
# controller's gap closed per segment of the schedule, the experts' counts; bad specs exit 2.
"$gp_sim" track pendulum --model "$work/model.json" --duration 4 --payload-change 1:0.5 --amplitude-schedule 0:1,2:1.5 \
  --online window:200,local:50:400 --json > "$work/local.json" || fail "track --online local exited $?"
json_check "$work/local.json" 'len(d["controllers"]["nominal+local_gp"]["gap_closed_by_segment"]) == 2' \
  'len(d["controllers"]["nominal+online_gp"]["gap_closed_by_segment"][1]) == 1' \
  'd["controllers"]["nominal+local_gp"]["local"]["added"] >= 2000' \
  'd["controllers"]["nominal+local_gp"]["local"]["points"] == 400' \
  'd["controllers"]["nominal+local_gp"]["local"]["experts"] <= 8' \
  'd["controllers"]["nominal+local_gp"]["local"]["kept_bytes"] <= d["controllers"]["nominal+local_gp"]["local"]["pool_bytes"]' \
  'd["amplitude_schedule"]["scales"] == [1, 1.5]'
expect 0 'local GP: experts of 50 points, 1000 in all' -- "$gp_sim" track pendulum --model "$work/model.json" --duration 2 \
  --online local:50
expect 0 'gap closed by segment of the amplitude schedule' -- "$gp_sim" track pendulum --model "$work/model.json" --duration 2 \
  --amplitude-schedule 0:1,1:1.2
expect 2 'expected window:C .C >= 1., sparse, local:NBAR' -- "$gp_sim" track pendulum --model "$work/model.json" --online local:0
expect 2 '--amplitude-schedule 1:1: the first start time must be 0' -- "$gp_sim" track pendulum --amplitude-schedule 1:1
expect 2 '--retrain-every needs --online' -- "$gp_sim" track pendulum --model "$work/model.json" --retrain-every 1
json=$("$gp_sim" track pendulum --model "$work/model.json" --duration 3 --payload-change 1:0.5 --online window:200 \
  --retrain-every 1 --json) || fail "track --retrain-every exited $?"
for field in '"nominal+online_gp+retrain"' '"refits": 3' refit_seconds; do
  grep -q -- "$field" <<<"$json" || fail "track --retrain-every --json lacks $field"
done

# Certificates and scheduled gains (gp-eval writes the bound into the model).
"$gp_fit" --data "$datasets/pendulum.csv" --restarts 0 --quiet --no-variance --out "$work/mean_only.json" > /dev/null 2>&1 ||
  fail "gp-fit --no-variance"
expect 14 'needs a model with an error bound' -- "$gp_sim" track pendulum --model "$work/model.json" --certificate
expect 2 '--certificate needs --model' -- "$gp_sim" track pendulum --certificate
expect 2 'needs the residual queried at the commanded acceleration' -- "$gp_sim" track pendulum --model "$work/notes.json" --certificate
if [ -n "$gp_eval" ]; then
  "$gp_eval" --model "$work/model.json" --data "$datasets/pendulum_clean.csv" --no-report --error-bound calibrated:0.99 \
    --out "$work/bounded.json" > /dev/null || fail "gp-eval --error-bound"
  "$gp_sim" track pendulum --model "$work/bounded.json" --certificate --json > "$work/certificate.json" ||
    fail "track --certificate exited $?"
  json_check "$work/certificate.json" 'd["controllers"]["nominal+gp"]["certificate"]["holds"] is True' \
    'd["controllers"]["nominal+gp"]["certificate"]["checked_steps"] > 0' \
    'not d["controllers"]["nominal+gp"]["certificate"]["guarantee"]' \
    'd["controllers"]["nominal+gp"]["certificate"]["a_priori"]["delta_max"] > 0' \
    'not d["controllers"]["nominal"]["certificate"]["applies"]' 'not d["controllers"]["true_model"]["certificate"]["applies"]'
  expect 0 'empirical only: a calibrated bound is per point' -- "$gp_sim" track pendulum --model "$work/bounded.json" --certificate
  # The local experts' certificate: the model's beta on their mixture sigma, with its caveat.
  "$gp_sim" track pendulum --model "$work/bounded.json" --certificate --online local:50 --duration 2 --json \
    > "$work/local_certificate.json" || fail "track --certificate --online local exited $?"
  json_check "$work/local_certificate.json" 'd["controllers"]["nominal+local_gp"]["certificate"]["checked_steps"] > 0' \
    'any("mixture sigma" in c for c in d["controllers"]["nominal+local_gp"]["certificate"]["caveats"])'
fi
# (1 s of tracking: the comparison runs 26 loops, slow under the sanitizers.)
expect 0 'gain schedule: kp in \[80, 320\].*stability condition \(Q > 0 at every step\) holds' -- \
  "$gp_sim" track pendulum --model "$work/model.json" --policy schedule --amplitude 0.6 --duration 1
"$gp_sim" track pendulum --model "$work/model.json" --policy schedule --gain-ceiling 200 --duration 1 --json \
  > "$work/schedule.json" || fail "track --policy schedule exited $?"
json_check "$work/schedule.json" 'd["controllers"]["nominal+gp+schedule"]["gain_schedule"]["kp_ceiling"] == 200' \
  'd["schedule_comparison"]["same_feedback_effort"]["controller"] in d["controllers"]' \
  'len(d["schedule_comparison"]["effort_scan"]) == 12'
expect 2 'is below the scenario' -- "$gp_sim" track pendulum --model "$work/model.json" --policy schedule --gain-ceiling 10
expect 14 'schedule needs variances' -- "$gp_sim" track pendulum --model "$work/mean_only.json" --policy schedule

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
