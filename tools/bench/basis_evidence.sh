#!/usr/bin/env bash
# Issue 13's evidence table: no basis / linear / rbd alone / rbd beside the GP, on planar2 (the
# closed loop, gap closed inside the training region and at 1.5 times the test reference) and on
# the 7-link chain (SMSE and 2-sigma coverage on rows of the training run the fit did not use, and
# on a held-out run). "rbd alone" is --kernel none: Bayesian linear regression on the basis.
# Usage: tools/bench/basis_evidence.sh BUILD_DIR WORK_DIR   (about 25 minutes on 2 cores)
set -euo pipefail
build=${1:-build}
work=${2:-/tmp/basis_evidence}
src=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$work"
fit=$build/tools/gp-fit/gp-fit
sim=$build/tools/gp-sim/gp-sim
evaluate=$build/tools/gp-eval/gp-eval

echo "== planar2, 500 rows, matern52_ard, restarts 1: gap closed (joint 1 / joint 2) at amplitude 1 and 1.5"
awk 'NR<=2 || (NR-3)%4==0' "$src/datasets/planar2.csv" > "$work/planar2_500.csv"
p2=(--data "$work/planar2_500.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2
    --restarts 1 --quiet)
rbd=(--basis rbd --urdf "$src/tests/data/planar2_nominal.urdf")
declare -A variants=(
  [none]=""
  [linear]="--basis linear"
  [rbd_alone]="${rbd[*]} --kernel none"
  [rbd_none_share]="${rbd[*]} --basis-share none"
  [rbd]="${rbd[*]}")
kernel() { case "$1" in *"--kernel none"*) ;; *) echo "--kernel $2" ;; esac; }
for name in none linear rbd_alone rbd_none_share rbd; do
  # shellcheck disable=SC2086
  "$fit" "${p2[@]}" $(kernel "${variants[$name]}" matern52_ard) ${variants[$name]} --out "$work/planar2_$name.json"
  for a in 1 1.5; do
    printf '%-16s amplitude %-4s ' "$name" "$a"
    "$sim" track planar2 --model "$work/planar2_$name.json" --amplitude "$a" | grep 'gap closed'
  done
done

echo "== chain, 7 links, residual_1, sod 2000 rows, se_ard, restarts 0: SMSE and 2-sigma coverage"
# shellcheck source=chain_scoring.sh
source "$src/tools/bench/chain_scoring.sh"
inputs=$chain_inputs
ch=(--data "$work/chain.csv" --inputs "$inputs" --outputs residual_1 --method sod --inducing 2000 --restarts 0
    --threads 2 --quiet)  # kernel: se_ard, gp-fit's default
crbd=(--basis rbd --urdf "$work/chain.urdf" --gravity 0,-9.81,0 --coulomb-velocity 0.02)
declare -A chain_variants=(
  [none]=""
  [linear]="--basis linear"
  [rbd_alone]="${crbd[*]} --kernel none"
  [rbd]="${crbd[*]}"
  [rbd_vc_0.01]="--basis rbd --urdf $work/chain.urdf --gravity 0,-9.81,0")
for name in none linear rbd_alone rbd_vc_0.01 rbd; do
  # shellcheck disable=SC2086
  "$fit" "${ch[@]}" ${chain_variants[$name]} --out "$work/chain_$name.json"
  score "sod $name" "$work/chain_$name.json"
done

echo "== chain, VFE M = 512 on all 44,484 rows (about 5 and 7 minutes on 2 cores)"
for name in none rbd; do
  extra=()
  [ "$name" = rbd ] && extra=("${crbd[@]}")
  "$fit" --data "$work/chain.csv" --inputs "$inputs" --outputs residual_1 --method vfe --inducing 512 --restarts 0 \
    --threads 2 --quiet "${extra[@]}" --out "$work/chain_vfe_$name.json"
  score "vfe $name" "$work/chain_vfe_$name.json"
done
