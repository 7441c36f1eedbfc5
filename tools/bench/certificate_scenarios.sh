#!/usr/bin/env bash
# Tracking certificates and scheduled gains (docs/benchmarks.md, "Error bounds and certificates"): the benchmarks page's
# models with an error bound each, calibrated at 99 % on held-out rows (a later part of the
# excitation, t in [40, 80) s for planar2, [5, 10) s for the pendulum, other noise) and the uniform
# bound of Lederer et al. at 99 %; gp-sim track --certificate on every bundled scenario, one row per
# bound and controller; then --policy schedule on planar2 x1.5 against fixed gains.
# Usage: tools/bench/certificate_scenarios.sh [BUILD_DIR] [WORK_DIR]     (about 1 minute on 2 cores)
set -euo pipefail
build=${1:-build}
work=${2:-$(mktemp -d)}
root=$(cd "$(dirname "$0")/../.." && pwd)
fit=$build/tools/gp-fit/gp-fit
eval=$build/tools/gp-eval/gp-eval
sim=$build/tools/gp-sim/gp-sim
mkdir -p "$work"
source "$root/tools/bench/readme_models.sh"
readme_planar2_rows "$root" "$work"
"$fit" "${readme_planar2[@]}" --out "$work/planar2.json" > /dev/null
"$fit" --data "$root/datasets/pendulum.csv" --quiet --out "$work/pendulum.json" > /dev/null
"$sim" generate planar2 --duration 80 --noise 0.01 --seed 2 --record-every 4 --out "$work/planar2_80.csv"
awk -F, 'NR<=2 || $1>=40' "$work/planar2_80.csv" > "$work/planar2_heldout.csv"
"$sim" generate pendulum --duration 10 --noise 0.02 --seed 2 --out "$work/pendulum_10.csv"
awk -F, 'NR<=2 || $1>=5' "$work/pendulum_10.csv" > "$work/pendulum_heldout.csv"
for m in planar2 pendulum; do
  for b in calibrated uniform; do
    "$eval" --model "$work/$m.json" --data "$work/${m}_heldout.csv" --no-report --json --error-bound "$b:0.99" \
      --out "$work/${m}_$b.json" > "$work/${m}_$b.eval.json"
  done
done

echo "| scenario | bound | controller | beta | delta max [N m] | entry [s] | bound [rad] | part max | part RMS | max abs(e) | tightness | pointwise tightness | holds | guarantee | before moving: bound |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
run() {  # label plant model args...
  local label=$1 plant=$2 model=$3
  shift 3
  "$sim" track "$plant" --model "$work/$model.json" --certificate "$@" --json > "$work/run.json"
  python3 - "$label" "$work/run.json" "$work/$model.eval.json" <<'PY'
import json, sys
label, path, evaluation = sys.argv[1:4]
r = json.load(open(path))
bound = json.load(open(evaluation))["error_bounds"][-1]
beta = " / ".join("%.3g" % b for b in bound["beta"])
def g(v):
    return "inf" if v is None else "%.3g" % v
for name, c in r["controllers"].items():
    k = c.get("certificate")
    if not k or not k["applies"]:
        continue
    a = k["a_priori"]
    holds = "yes" if k["holds"] else "**no** (first at %s s)" % g(k["first_violation"])
    if not k["pointwise_holds"]:
        holds += ", pointwise: **no** (%d steps)" % k["pointwise_violations"]
    loose = " (loose)" if k["loose"] else ""
    guarantee = "yes" if k["guarantee"] else "no: " + "; ".join(k["caveats"])
    print(f"| {label} | {bound['method']} | {name} | {beta} | {g(k['delta_max'])} | {g(k['entry_time'])} | "
          f"{g(k['error_bound_after_entry'])} | {g(k['model_part_max'])} | {g(k['model_part_rms'])} | {g(k['error_max'])} | "
          f"{g(k['tightness'])}{loose} | {g(k['pointwise_tightness'])} | {holds} | {guarantee} | {g(a['error_bound_after_entry'])} |")
PY
}
for b in calibrated uniform; do
  run "pendulum" pendulum "pendulum_$b"
  run "planar2 x1" planar2 "planar2_$b"
  run "planar2 x1.5" planar2 "planar2_$b" --amplitude 1.5
  run "planar2 +1 kg at 5 s" planar2 "planar2_$b" --duration 20 --payload-change 5:1 --online window:500
done

echo
"$sim" track planar2 --model "$work/planar2_calibrated.json" --amplitude 1.5 --policy schedule --json > "$work/schedule.json"
python3 - "$work/schedule.json" <<'PY'
import json, math, sys
r = json.load(open(sys.argv[1]))
c = r["controllers"]
g = c["nominal+gp+schedule"]["gain_schedule"]
cmp = r["schedule_comparison"]
print(f"gain schedule: kp in [{g['kp_floor']:g}, {g['kp_ceiling']:g}], rise <= {g['rate']:g}/s: peak kp {g['kp_peak']:.4g}, "
      f"mean {g['kp_mean']:.4g}; stability condition holds: {g['stability_condition_holds']} (eps {g['epsilon']:.3g}, "
      f"min eig {g['min_eigenvalue']:.3g})")
print()
print("| controller | kp | RMS feedback torque [N m] | RMS error abs(e) [rad] | joint 1 / 2 RMS [rad] | peak abs(tau) joint 1 / 2 [N m] | peak feedback torque [N m] |")
print("|---|---|---|---|---|---|---|")
rows = [("nominal+gp", f"{r['kp']:g} (fixed, the floor)"), ("nominal+gp+schedule", "scheduled"),
        (cmp["same_peak_gain"]["controller"], f"{cmp['same_peak_gain']['kp']:.4g} (fixed, the schedule's peak)"),
        (cmp["same_feedback_effort"]["controller"], f"{cmp['same_feedback_effort']['kp']:.4g} (fixed, same RMS feedback torque"
         + ("" if cmp["same_feedback_effort"]["matched"] else ", NOT matched") + ")")]
for name, kp in rows:
    k = c[name]
    total = math.sqrt(sum(j["rms"] ** 2 for j in k["joints"]))
    joints = " / ".join("%.3g" % j["rms"] for j in k["joints"])
    torque = " / ".join("%.4g" % p for p in k["torque_peak"])
    feedback = " / ".join("%.4g" % p for p in k["feedback_peak"])
    print(f"| {name} | {kp} | {k['feedback_rms']:.4g} | {total:.4g} | {joints} | {torque} | {feedback} |")
s = math.sqrt(sum(j["rms"] ** 2 for j in c["nominal+gp+schedule"]["joints"]))
e = math.sqrt(sum(j["rms"] ** 2 for j in c[cmp["same_feedback_effort"]["controller"]]["joints"]))
print(f"\nscheduled vs fixed at the same feedback effort: RMS error {100 * (1 - s / e):.1f} % lower")
PY
