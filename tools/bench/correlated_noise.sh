#!/usr/bin/env bash
# More rows, worse model? Fits on a densely logged residual whose noise is correlated in time (the
# case of every robot logged at 0.5-1 kHz), in simulation: gp-sim chain, a planar two-link arm
# logged at 1 kHz for 40 s, with a torque ripple 0.1 sin(3 q_i) N m that the rigid-body basis
# cannot hold (--ripple) and noise of 0.05 N m, white or correlated as exp(-|dt| / TAU) with
# TAU = 20 ms (--noise-correlation). Training rows from t < 24 s taken every 40, 20 and 10 ms (600,
# 1200, 2400 rows); test rows from t >= 26 s (a guard of 2 s), every 40 ms. For each: the basis
# alone (--kernel none --basis rbd, the nominal URDF written by gp-sim chain --urdf-out), the
# defaults with that basis (--basis rbd: --thin auto --select blocked:5), the same without
# thinning or selection (--thin none --select none: gp-fit before them), that with noise
# correlated in time (--noise ou --thin none --select none: every row), and SE-ARD alone (the
# defaults without a basis: nothing to thin by, one candidate), one restart each; per joint the
# test SMSE and 2-sigma coverage (gp-eval), the rows the fit kept, each joint's choice, and the
# residual autocorrelation time gp-fit reports for joint 1.
# Usage: tools/bench/correlated_noise.sh [BUILD_DIR] [WORK_DIR]     (about 17 minutes on 2 cores)
set -euo pipefail
build=${1:-build}
work=${2:-$(mktemp -d)}
fit=$build/tools/gp-fit/gp-fit
eval=$build/tools/gp-eval/gp-eval
sim=$build/tools/gp-sim/gp-sim
mkdir -p "$work"
inputs=q_1,q_2,dq_1,dq_2,ddq_1,ddq_2
outputs=residual_1,residual_2

# rows FILE OUT FROM TO EVERY: the rows with FROM <= t < TO whose 1 ms index is a multiple of EVERY.
rows() {
  awk -F, -v from="$3" -v to="$4" -v every="$5" \
    'NR == 2 { print; next } NR > 2 && $1 >= from && $1 < to && (NR - 3) % every == 0' "$1" > "$2"
}

echo "| noise | rows (spacing) | model | rows kept | SMSE j1 | SMSE j2 | 2-sigma j1 | 2-sigma j2 | chosen j1 / j2 | autocorrelation time j1 |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for tau in 0 0.02; do
  "$sim" chain --links 2 --rows 40000 --rate 1000 --noise 0.05 --noise-correlation "$tau" --ripple 0.1 --seed 3 \
    --urdf-out "$work/nominal.urdf" --out "$work/chain.csv" --quiet
  rows "$work/chain.csv" "$work/test.csv" 26 1e9 40
  for every in 40 20 10; do
    rows "$work/chain.csv" "$work/train.csv" 0 24 "$every"
    n=$(($(wc -l < "$work/train.csv") - 1))
    for model in "basis alone" "defaults, rbd" "rbd, no thinning or selection" "rbd, noise ou, every row" "SE-ARD alone"; do
      case $model in
        "rbd, noise ou, every row") args=(--basis rbd --noise ou --thin none --select none) ;;
        "basis alone") args=(--kernel none --basis rbd --thin none --select none) ;;
        "defaults, rbd") args=(--basis rbd) ;;
        "rbd, no thinning or selection") args=(--basis rbd --thin none --select none) ;;
        "SE-ARD alone") args=() ;;
      esac
      [ "$model" = "SE-ARD alone" ] || args+=(--urdf "$work/nominal.urdf" --gravity 0,-9.81,0)
      "$fit" --data "$work/train.csv" --inputs "$inputs" --outputs "$outputs" "${args[@]}" --restarts 1 --quiet \
        --json --out "$work/model.json" > "$work/fit.json"
      "$eval" --model "$work/model.json" --data "$work/test.csv" --no-report --json > "$work/eval.json"
      python3 - "$work/eval.json" "$work/fit.json" "$tau" "$n" "$every" "$model" <<'PY'
import json, sys
path, fit_path, tau, n, every, model = sys.argv[1:]
m = json.load(open(path))["metrics"]
smse = " | ".join(f"{o['smse']:.3g}" for o in m)
cover = " | ".join(f"{100 * o['coverage_2sigma']:.0f} %" for o in m)
fit = json.load(open(fit_path))
a = fit["outputs"][0]["residual_autocorrelation"]
lag = f"{1000 * a['seconds']:.0f} ms" if a else "-"
chosen = " / ".join(o["chosen"] for o in fit["selection"]["outputs"]) or "-"
noise = "white" if float(tau) == 0 else f"TAU = {1000 * float(tau):g} ms"
print(f"| {noise} | {n} ({every} ms) | {model} | {fit['thinning']['rows_kept']} | {smse} | {cover} | {chosen} | {lag} |")
PY
    done
  done
done
