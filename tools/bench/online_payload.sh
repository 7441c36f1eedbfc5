#!/usr/bin/env bash
# The online GP after a payload change (docs/benchmarks.md, "Payload scenario"): gp-sim track with
# --payload-change on planar2 (20 s on the test reference, 1 kg more at t = 5 s) and on the
# pendulum (10 s, 0.5 kg more at t = 3 s), from the benchmarks page's models, one row per controller
# variant: the share of the settled gap closed over [T + 2 s, end] per joint, the RMS error in the
# 2 s after the change, the points added and the per-step time of predict + add.
# Usage: tools/bench/online_payload.sh [BUILD_DIR] [WORK_DIR]     (about 3 minutes on 2 cores)
set -euo pipefail
build=${1:-build}
work=${2:-$(mktemp -d)}
root=$(cd "$(dirname "$0")/../.." && pwd)
fit=$build/tools/gp-fit/gp-fit
sim=$build/tools/gp-sim/gp-sim
mkdir -p "$work"
source "$root/tools/bench/readme_models.sh"
readme_planar2_rows "$root" "$work"
common=("${readme_planar2[@]}")
"$fit" "${common[@]}" --out "$work/planar2.json" > /dev/null
"$fit" "${common[@]}" --basis rbd --urdf "$root/tests/data/planar2_nominal.urdf" --out "$work/planar2_rbd.json" > /dev/null
"$fit" "${common[@]}" --method vfe --inducing 256 --out "$work/planar2_vfe.json" > /dev/null
"$fit" --data "$root/datasets/pendulum.csv" --inputs q_1,dq_1,ddq_1 --outputs residual_1 --kernel se_ard --quiet \
  --out "$work/pendulum.json" > /dev/null

run() {  # label plant model args...
  local label=$1 plant=$2 model=$3
  shift 3
  local change duration
  if [ "$plant" = planar2 ]; then change=5:1.0; duration=20; else change=3:0.5; duration=10; fi
  "$sim" track "$plant" --model "$work/$model" --duration "$duration" --payload-change "$change" "$@" --json \
    > "$work/run.json"
  python3 - "$label" "$work/run.json" <<'PY'
import json, sys
label, path = sys.argv[1], sys.argv[2]
r = json.load(open(path))
c = r["controllers"]
def row(name, text):
    k = c[name]
    closed = " / ".join(f"{100 * g:.1f} %" for g in k["gap_closed_after_change"])
    after = " / ".join(f"{j['after_change_rms']:.2e}" for j in k["joints"])
    online = k.get("online", {})
    added = str(online.get("added", "")) if online else ""
    step = k.get("step_seconds", {})
    timing = f"{1e6 * step['median']:.0f} / {1e6 * step['p99']:.0f}" if step else ""
    extra = k.get("retraining", {})
    refits = f", {extra['refits']} refits" if extra else ""
    print(f"| {r['plant']} | {text}{refits} | {closed} | {after} | {added} | {timing} |")
if label == "frozen":
    row("nominal+gp", "frozen GP (" + r["model"].split("/")[-1] + ")")
elif "nominal+online_gp+retrain" in c:
    row("nominal+online_gp+retrain", label + ", retrained every " + str(c["nominal+online_gp+retrain"]["retraining"]["every"]) + " s")
else:
    row("nominal+online_gp", label)
PY
}

echo "| plant | controller | gap closed over [T+2, end] (joint 1 / 2) | RMS in [T, T+2) [rad] | points added | predict + add, median / p99 [us] |"
echo "|---|---|---|---|---|---|"
run frozen planar2 planar2.json
run "online, window 500, every step" planar2 planar2.json --online window:500
run "online, window 250, every step" planar2 planar2.json --online window:250
run "online, window 1000, every step" planar2 planar2.json --online window:1000
run "online, window 500, error:2" planar2 planar2.json --online window:500 --online-trigger error:2
run "online, window 500, every step" planar2 planar2.json --online window:500 --retrain-every 5
run frozen planar2 planar2_rbd.json
run "rbd, window 500, every step" planar2 planar2_rbd.json --online window:500
run "rbd, window 500, every step, forgetting 0.999" planar2 planar2_rbd.json --online window:500 --online-forgetting 0.999
run "rbd, window 500, error:2, forgetting 0.999" planar2 planar2_rbd.json --online window:500 --online-trigger error:2 --online-forgetting 0.999
run frozen planar2 planar2_vfe.json
run "sparse (VFE, M = 256), every step" planar2 planar2_vfe.json --online sparse
run "sparse (VFE, M = 256), every step, forgetting 0.999" planar2 planar2_vfe.json --online sparse --online-forgetting 0.999
run frozen pendulum pendulum.json
run "online, window 500, every step" pendulum pendulum.json --online window:500
run "online, window 500, error:2" pendulum pendulum.json --online window:500 --online-trigger error:2
