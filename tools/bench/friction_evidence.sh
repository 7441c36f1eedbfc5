#!/usr/bin/env bash
# The rbd basis's Coulomb smoothing velocity v_c on the 7-link chain (true v_c 0.02 rad/s):
# learned by the evidence (the default), fixed at the old default 0.01, and fixed at the truth.
# SMSE and 2-sigma coverage of residual_1 on rows of the training run the fit did not use
# ("inside") and on a held-out run ("held out"); first with sod 2000 rows, then with gp-fit's
# default method, thinning and selection (no flag but the basis's).
# Usage: tools/bench/friction_evidence.sh BUILD_DIR WORK_DIR
set -euo pipefail
build=${1:-build}
work=${2:-/tmp/friction_evidence}
mkdir -p "$work"
fit=$build/tools/gp-fit/gp-fit
sim=$build/tools/gp-sim/gp-sim
evaluate=$build/tools/gp-eval/gp-eval

[ -f "$work/chain.csv" ] || "$sim" chain --seed 1 --out "$work/chain.csv" --urdf-out "$work/chain.urdf"
[ -f "$work/chain_test.csv" ] || "$sim" chain --seed 2 --rows 5000 --out "$work/chain_test.csv"
awk 'NR<=2 || (NR-4)%8==0' "$work/chain.csv" > "$work/chain_inside.csv"
inputs=q_1,q_2,q_3,q_4,q_5,q_6,q_7,dq_1,dq_2,dq_3,dq_4,dq_5,dq_6,dq_7,ddq_1,ddq_2,ddq_3,ddq_4,ddq_5,ddq_6,ddq_7
rbd=(--basis rbd --urdf "$work/chain.urdf" --gravity 0,-9.81,0)
score() {
  for test in inside test; do
    printf '%-34s %-7s ' "$1" "$test"
    "$evaluate" --model "$2" --data "$work/chain_$test.csv" --no-html |
      awk '/^SMSE/ {s=$2} /^coverage 2 sigma \(/ {c=$6} END {print "SMSE " s "  coverage 2 sigma " c " %"}'
  done
  python3 -c 'import json,sys; print("  v_c per joint:", json.load(open(sys.argv[1]))["rigid_body"]["coulomb_velocity"])' "$2"
}
sod=(--data "$work/chain.csv" --inputs "$inputs" --outputs residual_1 --method sod --inducing 2000 --restarts 0 --thin none --select none
     --threads 2 --quiet "${rbd[@]}")
for v in learn 0.01 0.02; do
  start=$(date +%s.%N)
  "$fit" "${sod[@]}" --coulomb-velocity "$v" --out "$work/sod_$v.json"
  echo "sod 2000, --coulomb-velocity $v: $(echo "$(date +%s.%N) - $start" | bc) s"
  score "sod 2000, --coulomb-velocity $v" "$work/sod_$v.json"
done
for v in learn 0.01 0.02; do
  flags=()
  [ "$v" = learn ] || flags=(--coulomb-velocity "$v")
  start=$(date +%s.%N)
  "$fit" --data "$work/chain.csv" --inputs "$inputs" --outputs residual_1 --threads 2 --quiet "${rbd[@]}" "${flags[@]}" \
    --out "$work/default_$v.json"
  echo "default flags, --coulomb-velocity $v: $(echo "$(date +%s.%N) - $start" | bc) s"
  score "default flags, v_c $v" "$work/default_$v.json"
done
