#!/usr/bin/env bash
# Issue 6's accuracy/time comparison on planar2 at N = 20,000: VFE with M = 64 .. 1024 inducing
# inputs (k-means++, fixed, one start) against an exact GP on a random 4,000-row subset (sod),
# both se_ard, scored by gp-eval on the 5,000 rows that follow the training rows in time.
#
#   bash tools/bench/sparse_planar2_curve.sh [BUILD_DIR] [WORK_DIR]
#
# Prints one line per fit: method, M, fit seconds (gp-fit's own clock, both outputs), SMSE and
# MSLL per output on the test rows. Takes about 20 minutes on the 2-core reference machine.
# ONLY_CURVE=1: sod and the VFE curve only; SKIP_CURVE=1: only the two extra fits at the end.
set -euo pipefail
[ "${SKIP_CURVE:-0}" = 1 ] && skip=1 || skip=0
build=${1:-build}
work=${2:-/tmp/gpcomp_sparse_planar2}
mkdir -p "$work"
sim="$build/tools/gp-sim/gp-sim" fit="$build/tools/gp-fit/gp-fit" eval="$build/tools/gp-eval/gp-eval"
"$sim" generate planar2 --duration 500 --noise 0.01 --seed 3 --out "$work/all.csv"
# Line 1 is the reproducing command, line 2 the header; 25,000 rows follow.
head -n 20002 "$work/all.csv" > "$work/train.csv"
{ sed -n 2p "$work/all.csv"; tail -n 5000 "$work/all.csv"; } > "$work/test.csv"
inputs=q_1,q_2,dq_1,dq_2,ddq_1,ddq_2
run() {  # NAME, then gp-fit options
  local name=$1; shift
  "$fit" --data "$work/train.csv" --inputs $inputs --outputs residual_1,residual_2 --restarts 0 --threads 2 \
    --json --quiet --out "$work/$name.cbor" "$@" > "$work/$name.fit.json"
  "$eval" --model "$work/$name.cbor" --data "$work/test.csv" --json --no-html --report-dir "$work/$name.report" > "$work/$name.eval.json"
  python3 - "$work/$name.fit.json" "$work/$name.eval.json" "$name" <<'PY'
import json, sys
fit, ev, name = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
m = {o["name"]: o for o in ev["metrics"]}
print(f"{name:10s} {fit['method']:5s} M={fit['inducing']:5d} fit {fit['seconds']:7.1f} s  " +
      "  ".join(f"{k}: SMSE {v['smse']:.4f} MSLL {v['msll']:.3f}" for k, v in m.items()), flush=True)
PY
}
if [ "$skip" = 0 ]; then
run sod4000 --method sod --inducing 4000
for m in 64 128 256 512 1024; do run "vfe$m" --method vfe --inducing "$m"; done
fi
[ "${ONLY_CURVE:-0}" = 1 ] && exit 0
# M = 256 with the inducing inputs optimised too (256 x 6 more parameters), and FITC.
run vfe256opt --method vfe --inducing 256 --optimize-inducing --max-iters 400
run fitc256 --method fitc --inducing 256
