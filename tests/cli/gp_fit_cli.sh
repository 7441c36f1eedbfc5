#!/usr/bin/env bash
# Command-line behaviour of gp-fit: exit codes, messages, outputs, no clobbering on failure.
# Usage: gp_fit_cli.sh GP_FIT DATASET_DIR WORK_DIR
set -u
gp_fit=$1
datasets=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect


data="$datasets/pendulum.csv"
expect 0 'restarts INT:NONNEGATIVE=0' -- "$gp_fit" --help
expect 0 'optimizer TEXT=auto' -- "$gp_fit" --help
expect 6 "no column 'nope'" -- "$gp_fit" --data "$data" --inputs q_1,nope --out "$work/a.json"
expect 11 "unknown kernel 'bogus' at position 10" -- "$gp_fit" --data "$data" --kernel "se_ard + bogus" --out "$work/a.json"
expect 12 'noise_variance: need 0 < lo < hi' -- "$gp_fit" --data "$data" --bounds noise_variance=1:0.1 --out "$work/a.json"
expect 12 "unknown hyperparameter 'foo' in --bounds" -- "$gp_fit" --data "$data" --bounds foo=1:2 --out "$work/a.json"
expect 12 "bad prior 'gamma:1'" -- "$gp_fit" --data "$data" --prior noise_variance=gamma:1 --out "$work/a.json"
expect 2 "unknown optimizer 'nlopt:magic'" -- "$gp_fit" --data "$data" --optimizer nlopt:magic --out "$work/a.json"
expect 2 'restarts' -- "$gp_fit" --restarts -1
# The time column: t by default when the file has one, and the fit reports each output's residual
# autocorrelation time over it; --time none reads none, and the model is the same either way.
json=$("$gp_fit" --data "$data" --restarts 0 --json --out "$work/time.json") || fail "gp-fit with the time column exited $?"
grep -q '"residual_autocorrelation": {' <<<"$json" || fail "gp-fit --json: no residual autocorrelation with a t column"
json=$("$gp_fit" --data "$data" --restarts 0 --time none --json --out "$work/no_time.json") || fail "gp-fit --time none exited $?"
grep -q '"residual_autocorrelation": null' <<<"$json" || fail "gp-fit --time none --json: a residual autocorrelation"
cmp -s <(grep -v '"command_line"\|"value"\|"fitted_at"' "$work/time.json") \
  <(grep -v '"command_line"\|"value"\|"fitted_at"' "$work/no_time.json") ||
  fail "the time column changed the model"
expect 0 'residual autocorrelation time: ' -- "$gp_fit" --data "$data" --restarts 0 --out "$work/time.json"
expect 6 "no column 'clock'" -- "$gp_fit" --data "$data" --time clock --out "$work/a.json"
# Thinning and the selection by held-out time blocks: bad text is refused before the fit; without a
# basis there is one candidate and every row is kept (the summary says why); with one, the JSON
# report and the model file give every candidate's score, the choice and the rows kept.
expect 2 "--thin must be auto, none or a spacing in seconds above 0, got '0'" -- "$gp_fit" --data "$data" --thin 0 --out "$work/a.json"
expect 2 "--select must be blocked:K with K at least 2, or none, got 'blocked:1'" -- "$gp_fit" --data "$data" --select blocked:1 --out "$work/a.json"
[ -e "$work/a.json" ] && fail "a refused --thin or --select left a model file"
expect 0 'no selection: one candidate, the kernel alone' -- "$gp_fit" --data "$data" --restarts 0 --out "$work/plain.json"
expect 0 'rows kept: 500 of 500 \(thinning: not thinned: without a basis' -- "$gp_fit" --data "$data" --restarts 0 --out "$work/plain.json"
json=$("$gp_fit" --data "$data" --basis linear --thin 0.1 --select blocked:4 --restarts 0 --json --quiet --out "$work/sel.json") ||
  fail "gp-fit --select blocked:4 exited $?"
python3 - "$json" <<'PY' || fail "gp-fit --select --json: the thinning or the selection is missing"
import json, sys
r = json.loads(sys.argv[1])
t, s = r["thinning"], r["selection"]
assert t["spacing"] == 0.1 and t["rows"] == 500 and 0 < t["rows_kept"] < 500, t
assert s["blocks"] == 4 and s["guard"] > 0, s
c = s["outputs"][0]["candidates"]
assert [x["name"] for x in c] == ["basis alone", "basis + kernel"], c
assert s["outputs"][0]["chosen"] in ("basis alone", "basis + kernel")
PY
json_check "$work/sel.json" 'd["provenance"]["selection"]["blocks"] == 4 and d["provenance"]["thinning"]["spacing"] == 0.1'
json_check "$work/sel.json" 'len(d["provenance"]["outputs"][0]["selection"]["candidates"]) == 2'
json_check "$work/sel.json" 'd["provenance"]["dataset"]["rows"] == 500 and d["provenance"]["thinning"]["rows"] < 500'
expect 0 'held-out NLPD: basis alone' -- "$gp_fit" --data "$data" --basis linear --restarts 0 --out "$work/sel.json"
# --noise ou: noise correlated in time over the t column. Refused without a time column and with a
# sparse method, before any file is written; fitted, the model keeps the kernel's parameters and
# s_n^2 + s_c^2, and records s_c^2 and l_c.
expect 2 'pink not in {white,ou}' -- "$gp_fit" --data "$data" --noise pink --out "$work/ou.json"
expect 2 "--noise ou needs the rows' times \(a time column\)" -- "$gp_fit" --data "$data" --noise ou --time none --out "$work/ou.json"
expect 2 '--noise ou needs the exact method' -- "$gp_fit" --data "$data" --noise ou --method vfe --inducing 20 --out "$work/ou.json"
[ -e "$work/ou.json" ] && fail "a refused --noise left a model file"
json=$("$gp_fit" --data "$data" --noise ou --restarts 0 --json --quiet --out "$work/ou.json") || fail "gp-fit --noise ou exited $?"
python3 - "$json" "$work/ou.json" <<'PY' || fail "gp-fit --noise ou: the correlated noise is not reported and recorded"
import json, math, sys
r, m = json.loads(sys.argv[1]), json.load(open(sys.argv[2]))
value = r["outputs"][0]["hyperparameters"]
assert {"correlated_noise_variance", "correlated_noise_time_scale", "noise_variance"} <= set(value), value
c = m["provenance"]["outputs"][0]["correlated_noise"]
assert math.isclose(c["time_scale"], value["correlated_noise_time_scale"], rel_tol=1e-9), (c, value)
assert c["variance"] > 0
PY
# SOURCE_DATE_EPOCH fixes fitted_at; anything but whole non-negative seconds is refused before the fit.
expect 2 "SOURCE_DATE_EPOCH must be whole seconds since 1970, got '12x'" -- env SOURCE_DATE_EPOCH=12x "$gp_fit" --data "$data" --out "$work/epoch.json"
[ -e "$work/epoch.json" ] && fail "a bad SOURCE_DATE_EPOCH left a model file"
SOURCE_DATE_EPOCH=1800000000 "$gp_fit" --data "$data" --restarts 0 --quiet --out "$work/epoch.json" >/dev/null 2>&1 ||
  fail "gp-fit with SOURCE_DATE_EPOCH"
json_check "$work/epoch.json" 'd["provenance"]["fitted_at"] == "2027-01-15T08:00:00Z"'
expect 3 'cannot open' -- "$gp_fit" --data "$work/missing.csv" --out "$work/a.json"
[ -e "$work/a.json" ] && { echo "FAIL: a failed run left $work/a.json"; failures=$((failures + 1)); }

# A good fit, as JSON on stdout, then as CBOR; the summary names every field the issue asks for.
expect 0 '"log_marginal_likelihood"' -- "$gp_fit" --data "$data" --restarts 1 --json --quiet --out "$work/m.json"
for field in hyperparameters iterations evaluations optimizer stop_reason bound_hits jitter fit_seconds; do
  grep -q "\"$field\"" < <("$gp_fit" --data "$data" --restarts 0 --json --quiet --out "$work/m2.json") ||
    { echo "FAIL: --json lacks $field"; failures=$((failures + 1)); }
done
expect 0 'output residual_1: LML' -- "$gp_fit" --data "$data" --restarts 0 --quiet --out "$work/m.cbor"
expect 0 '"objective": "loo"' -- "$gp_fit" --data "$data" --objective loo --restarts 0 --json --quiet --out "$work/loo.json"
head -c 200 "$work/m.json" | grep -q '"format": "gpcomp-model"' || { echo "FAIL: model file header"; failures=$((failures + 1)); }
expect 0 'length_scale\[0\]' -- "$gp_fit" --data "$data" --optimizer none --init signal_variance=1,noise_variance=0.01 --quiet --out "$work/none.json"

# The first run a user makes (no arguments: the noisy bundled pendulum) converges inside its
# bounds: no warning, a stop reason that says so. The noise-free set warns about the noise floor
# only, and reports the inputs its length-scale bounds cap as nearly linear, not as warnings.
out=$(cd "$work" && "$gp_fit" --out "$work/default.json" 2>&1) || fail "gp-fit with no arguments exited $?"
grep -q 'warning' <<<"$out" && fail "the default fit warns: $(grep warning <<<"$out" | head -3)"
grep -q '  stop: converged: ' <<<"$out" || fail "the default fit does not say it converged: $(grep stop: <<<"$out")"
out=$("$gp_fit" --data "$datasets/pendulum_clean.csv" --restarts 0 --out "$work/clean.json" 2>&1) || fail "clean fit"
[ "$(grep -c 'warning' <<<"$out")" -eq 1 ] || fail "the noise-free fit should warn once (noise floor): $(grep warning <<<"$out")"
grep -q 'noise_variance (lower) bound reached' <<<"$out" || fail "no noise-floor warning on noise-free data"
grep -q 'inputs acting nearly linearly on residual_1 .*: dq_1, ddq_1' <<<"$out" || fail "dq_1, ddq_1 not reported as nearly linear"
json=$("$gp_fit" --data "$datasets/pendulum_clean.csv" --restarts 0 --json --quiet --out "$work/clean.json" 2>/dev/null)
for field in inputs_without_effect inputs_nearly_linear suspicious_bound_hits; do
  grep -q "\"$field\"" <<<"$json" || fail "--json lacks $field"
done

# A failed run must not clobber an existing model.
cp "$work/m.json" "$work/before.json"
expect 11 'unknown kernel' -- "$gp_fit" --data "$data" --kernel nope --out "$work/m.json"
cmp -s "$work/m.json" "$work/before.json" || { echo "FAIL: failed run changed the model"; failures=$((failures + 1)); }
ls "$work" | grep -q tmp && { echo "FAIL: temporary file left behind"; failures=$((failures + 1)); }

# Methods: the automatic choice is named, sparse fits report their objective, the model file
# carries the method, bad combinations exit 2.
expect 0 'method exact: 500 rows \(exact up to 5000\)' -- "$gp_fit" --data "$data" --restarts 0 --quiet --out "$work/auto.json"
expect 0 'method vfe \(M = 20\)' -- "$gp_fit" --data "$data" --method vfe --inducing 20 --restarts 0 --quiet --out "$work/vfe.json"
expect 0 'output residual_1: VFE bound' -- "$gp_fit" --data "$data" --method vfe --inducing 20 --restarts 0 --quiet --out "$work/vfe.json"
grep -q '"method": "vfe"' "$work/vfe.json" || fail "the vfe model file lacks its method"
expect 0 'method fitc \(M = 15\)' -- "$gp_fit" --data "$data" --method fitc --inducing 15 --optimize-inducing \
  --inducing-init random --max-iters 40 --restarts 0 --quiet --out "$work/fitc.cbor"
expect 0 'method sod \(subset of 100 rows\)' -- "$gp_fit" --data "$data" --method sod --inducing 100 --subset greedy \
  --restarts 0 --quiet --out "$work/sod.json"
expect 0 '"method": "vfe"' -- "$gp_fit" --data "$data" --method vfe --inducing 20 --restarts 0 --json --quiet --out "$work/vfe2.json"
expect 2 "unknown method 'magic'" -- "$gp_fit" --data "$data" --method magic --out "$work/a.json"
expect 2 'inducing 100000 is more than the 500 rows' -- "$gp_fit" --data "$data" --method vfe --inducing 100000 --out "$work/a.json"
expect 2 'objective loo needs an exact GP' -- "$gp_fit" --data "$data" --method vfe --objective loo --out "$work/a.json"
expect 2 'inducing must be at least 1' -- "$gp_fit" --data "$data" --method vfe --inducing -3 --out "$work/a.json"
expect 2 'block-rows must be at least 1' -- "$gp_fit" --data "$data" --method vfe --block-rows 0 --out "$work/a.json"
expect 2 "unknown subset selection 'best'" -- "$gp_fit" --data "$data" --method sod --subset best --out "$work/a.json"
expect 2 "unknown inducing initialisation 'grid'" -- "$gp_fit" --data "$data" --method vfe --inducing-init grid --out "$work/a.json"
# Explicit basis functions: beta's posterior by column in --json and the summary; bad names,
# priors and combinations refused with the flag named.
expect 0 '"column": "dq_1"' -- "$gp_fit" --data "$data" --basis linear --restarts 0 --json --quiet --out "$work/basis.json"
grep -q '"version": 4' "$work/basis.json" || fail "a model with a basis is not written as version 4"
expect 0 'basis column .*beta mean' -- "$gp_fit" --data "$data" --basis constant --basis-prior vague --restarts 0 --quiet --out "$work/basis2.json"
expect 2 "unknown basis 'quadratic' \(choose one of: none, constant, linear, rbd\)" -- "$gp_fit" --data "$data" --basis quadratic --out "$work/a.json"
expect 2 "basis prior 'normal:-1': expected 'vague' or 'normal:SD'" -- "$gp_fit" --data "$data" --basis linear --basis-prior normal:-1 --out "$work/a.json"
expect 0 'basis column' -- "$gp_fit" --data "$data" --basis linear --method vfe --inducing 20 --restarts 0 --out "$work/vfe_basis.json"
expect 2 '--basis with objective loo is not supported yet' -- "$gp_fit" --data "$data" --basis linear --objective loo --out "$work/a.json"

# --basis rbd: the nominal URDF's regressor beside the GP.
urdf="$(dirname "$0")/../data/planar2_nominal.urdf"
awk 'NR<=2 || (NR-3)%16==0' "$datasets/planar2.csv" > "$work/planar2_125.csv"
rbd=(--data "$work/planar2_125.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2 --restarts 0)
expect 0 'beta mean \+- sd \(physical units' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --out "$work/rbd.json"
expect 0 '"basis_units": "physical"' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --basis-share none --json --quiet --out "$work/rbd_none.json"
json_check "$work/rbd.json" 'd["basis"] == "rbd"' 'd["version"] == 5' '"fc_joint1" in d["basis_columns"]' \
  'len(d["rigid_body"]["joints"]) == 2' 'd["outputs"][1]["basis"]["joint"] == 1' 'len(d["rigid_body"]["coulomb_velocity"]) == 2' \
  'all(1e-4 <= v <= 10 for v in d["rigid_body"]["coulomb_velocity"])' '"tau0_joint1" in d["basis_columns"]'
# Each joint's v_c is learned (and reported) by default; a number fixes it; the offsets can go.
expect 0 'Coulomb velocity v_c .* \(learned\)' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --out "$work/rbd_learned.json"
expect 0 'Coulomb velocity v_c .* \(fixed\)' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --coulomb-velocity 0.02 \
  --torque-offset none --out "$work/rbd_fixed.json"
json_check "$work/rbd_fixed.json" 'd["rigid_body"]["coulomb_velocity"] == [0.02, 0.02]' \
  'not any(c.startswith("tau0_") for c in d["basis_columns"])'
expect 0 '"coulomb_velocity_learned": true' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --coulomb-velocity learn:0.05 \
  --json --quiet --out "$work/rbd_from.json"
expect 0 'Coulomb velocity v_c .* \(learned\)' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --coulomb-velocity shared \
  --out "$work/rbd_shared.json"
json_check "$work/rbd_shared.json" 'd["rigid_body"]["coulomb_velocity"][0] == d["rigid_body"]["coulomb_velocity"][1]'
expect 2 "coulomb-velocity 'joint' is not learn, learn:V0, shared, shared:V0 or a velocity V > 0" -- "$gp_fit" "${rbd[@]}" \
  --basis rbd --urdf "$urdf" --coulomb-velocity joint --out "$work/a.json"
expect 2 "coulomb-velocity 'learn:-1'" -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --coulomb-velocity learn:-1 --out "$work/a.json"
# --torque-offset run: an offset per run around the joint's, its spread fitted and recorded. It
# needs two or more runs (a --run column or a time that goes back) and the exact method.
awk -F, 'NR==1 {print; next} NR==2 {print $0 ",run"; next} {print $0 "," (NR < 66 ? 1 : 2)}' "$work/planar2_125.csv" \
  > "$work/planar2_runs.csv"
runs=(--data "$work/planar2_runs.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2 --restarts 0
      --basis rbd --urdf "$urdf" --torque-offset run)
expect 0 'offset sd between runs' -- "$gp_fit" "${runs[@]}" --run run --out "$work/rbd_runs.json"
json=$("$gp_fit" "${runs[@]}" --run run --json --quiet --out "$work/rbd_runs.json") || fail "gp-fit --torque-offset run exited $?"
python3 - "$json" "$work/rbd_runs.json" <<'PY' || fail "gp-fit --torque-offset run: the offset's spread is not reported and recorded"
import json, math, sys
r, m = json.loads(sys.argv[1]), json.load(open(sys.argv[2]))
for o, p in zip(r["outputs"], m["provenance"]["outputs"]):
    v = o["hyperparameters"]["run_offset_variance"]
    assert math.isclose(p["run_offset"]["variance"], v, rel_tol=1e-12), (p, v)
    assert o["run_offset_sd"] > 0, o
    assert "tau0_" + o["name"].replace("residual_", "joint") in [b["column"] for b in o["basis"]], o["basis"]
PY
expect 2 "torque-offset run needs rows of two or more runs \(these are one run\)" -- "$gp_fit" "${rbd[@]}" --basis rbd \
  --urdf "$urdf" --torque-offset run --out "$work/a.json"
expect 2 "torque-offset run needs the rows' runs \(a run or a time column\)" -- "$gp_fit" "${runs[@]}" --time none \
  --out "$work/a.json"
expect 2 "torque-offset run needs the exact method" -- "$gp_fit" "${runs[@]}" --run run --method vfe --inducing 20 \
  --out "$work/a.json"
[ -e "$work/a.json" ] && fail "a refused --torque-offset run left a model file"
expect 2 "torque-offset must be joint, run or none, got 'joints'" -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" \
  --torque-offset joints --out "$work/a.json"
expect 2 '--basis rbd needs --urdf' -- "$gp_fit" "${rbd[@]}" --basis rbd --out "$work/a.json"
expect 2 '--urdf belongs to --basis rbd' -- "$gp_fit" "${rbd[@]}" --urdf "$urdf" --out "$work/a.json"
expect 3 'cannot open the URDF file' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$work/none.urdf" --out "$work/a.json"
expect 2 "--basis-inputs 'q=q_1,q_2;dq=dq_1': q, dq and ddq must all be given" -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --basis-inputs 'q=q_1,q_2;dq=dq_1' --out "$work/a.json"
expect 2 "no input q_joint2 or q_2 for joint 'joint2'; the chain's joints are joint1, joint2; the model's inputs are q_1, dq_1, ddq_1" -- \
  "$gp_fit" --data "$data" --basis rbd --urdf "$urdf" --out "$work/a.json"
expect 2 'with a vague prior, share none' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --basis-prior vague --out "$work/a.json"
expect 0 'basis column' -- "$gp_fit" "${rbd[@]}" --basis rbd --urdf "$urdf" --basis-prior vague --basis-share none --out "$work/rbd_vague.json"
expect 0 'noise_variance' -- "$gp_fit" "${rbd[@]}" --kernel none --basis rbd --urdf "$urdf" --out "$work/rbd_blr.json"
json_check "$work/rbd_blr.json" 'd["outputs"][0]["kernel"] == "none"' 'len(d["outputs"][0]["log_parameters"]) == 1'
expect 2 '--kernel none needs explicit basis functions \(--basis\)' -- "$gp_fit" --data "$data" --kernel none --out "$work/a.json"
[ -e "$work/a.json" ] && fail "a failed run left $work/a.json"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
