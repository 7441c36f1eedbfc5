#!/usr/bin/env bash
# Before/after timings of the benchmark programs of two builds, interleaved on one machine in one
# sitting (this machine is shared and noisy: compare ratios, never numbers from different runs).
#   tools/bench/compare_builds.sh BEFORE_BENCH_DIR AFTER_BENCH_DIR [ROUNDS]
# e.g. BEFORE_BENCH_DIR = a build of the parent commit's tools/bench. Each round runs bench_lml
# (d = 21), bench_sparse (all but the inducing-gradient case) and bench_predict (d = 21) of both
# builds, 3 repetitions each; the table gives, per benchmark, the smallest of the rounds' medians.
set -euo pipefail
before=$1 after=$2 rounds=${3:-3}
out=$(mktemp -d)
common=(--benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_format=json)
for round in $(seq "$rounds"); do
  for side in before after; do
    dir=$before; [ "$side" = after ] && dir=$after
    "$dir/bench_lml" "${common[@]}" --benchmark_filter='(Cholesky|LmlGradient|LmlValue)/N:(1000|2000|4000)/d:21' > "$out/lml_${side}_$round.json"
    "$dir/bench_sparse" "${common[@]}" --benchmark_filter='Value|Gradient/44484/512' > "$out/sparse_${side}_$round.json"
    "$dir/bench_predict" "${common[@]}" --benchmark_min_time=0.2 --benchmark_filter='d:21' > "$out/predict_${side}_$round.json"
  done
done
python3 - "$out" <<'PY'
import collections, glob, json, sys
best = collections.defaultdict(dict)
for path in glob.glob(sys.argv[1] + "/*.json"):
    side = path.rsplit("/", 1)[1].split("_")[1]
    for b in json.load(open(path))["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        us = b["real_time"] * {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
        best[b["run_name"]][side] = min(us, best[b["run_name"]].get(side, float("inf")))
print(f"| benchmark | before [us] | after [us] | after / before |\n|---|---|---|---|")
for name, t in sorted(best.items()):
    print(f"| {name} | {t['before']:.2f} | {t['after']:.2f} | {t['after'] / t['before']:.3f} |")
PY
rm -r "$out"
