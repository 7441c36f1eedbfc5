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

# shellcheck source=chain_scoring.sh
source "$(dirname "$0")/chain_scoring.sh"
inputs=$chain_inputs
rbd=(--basis rbd --urdf "$work/chain.urdf" --gravity 0,-9.81,0)
v_c() {
  python3 -c 'import json,sys; print("  v_c per joint:", json.load(open(sys.argv[1]))["rigid_body"]["coulomb_velocity"])' "$1"
}
sod=(--data "$work/chain.csv" --inputs "$inputs" --outputs residual_1 --method sod --inducing 2000 --restarts 0 --thin none --select none
     --threads 2 --quiet "${rbd[@]}")
for v in learn 0.01 0.02; do
  start=$(date +%s)
  "$fit" "${sod[@]}" --coulomb-velocity "$v" --out "$work/sod_$v.json"
  echo "sod 2000, --coulomb-velocity $v: $(( $(date +%s) - start )) s"
  score "sod 2000, --coulomb-velocity $v" "$work/sod_$v.json"
  v_c "$work/sod_$v.json"
done
for v in learn 0.01 0.02; do
  flags=()
  [ "$v" = learn ] || flags=(--coulomb-velocity "$v")
  start=$(date +%s)
  "$fit" --data "$work/chain.csv" --inputs "$inputs" --outputs residual_1 --threads 2 --quiet "${rbd[@]}" "${flags[@]}" \
    --out "$work/default_$v.json"
  echo "default flags, --coulomb-velocity $v: $(( $(date +%s) - start )) s"
  score "default flags, v_c $v" "$work/default_$v.json"
  v_c "$work/default_$v.json"
done
