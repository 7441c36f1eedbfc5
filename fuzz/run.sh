#!/usr/bin/env bash
# Runs fuzz targets of a GPCOMP_BUILD_FUZZERS build (fuzz/build.sh) for a bounded time, as many at
# once as there are cores, each on a fresh copy of its seeds, corpus and past findings (fuzz/seeds,
# fuzz/corpus, fuzz/regressions; new inputs go to the copy, BUILD_DIR/fuzz-run/TARGET/corpus, never
# into the source tree; tools/fuzz-campaign.sh merges them back). Usage: bash fuzz/run.sh BUILD_DIR SECONDS [TARGET...] (all built targets by
# default). A crash, sanitizer report, leak, hang (-timeout) or memory blow-up (-rss_limit_mb)
# fails it; the input that caused it is left in BUILD_DIR/fuzz-run/TARGET/ (crash-*, leak-*,
# timeout-*, oom-*). Prints one line per target: inputs run, coverage (edges, features), corpus.
set -euo pipefail
cd "$(dirname "$0")/.."
source fuzz/target_flags.sh
build=$1
seconds=$2
shift 2
if ! [[ $seconds =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "fuzz/run.sh: SECONDS must be a whole number of at least 1 (libFuzzer reads 0 as no limit)" >&2
  exit 2
fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for program in "$build"/fuzz/fuzz_*; do [ -x "$program" ] && targets+=("$(basename "$program")"); done
fi
if [ ${#targets[@]} -eq 0 ]; then
  echo "fuzz/run.sh: no fuzz targets in $build/fuzz (build them with fuzz/build.sh $build)" >&2
  exit 2
fi
jobs=$(nproc)

run_one() {
  local target=$1
  local dir=$build/fuzz-run/$target
  rm -rf "$dir"
  mkdir -p "$dir/corpus"
  local folder
  for folder in seeds corpus regressions; do
    if [ -d fuzz/$folder/"$target" ]; then find fuzz/$folder/"$target" -maxdepth 1 -type f -exec cp -t "$dir/corpus/" {} +; fi
  done
  # -timeout: one input may take 10 s at most; -rss_limit_mb: the process 2 GiB.
  # shellcheck disable=SC2046 # the flags are words
  "$build/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$dir/" $(fuzz_flags "$target") "$dir/corpus" > "$dir/log" 2>&1
}

mkdir -p "$build/fuzz-run"
for target in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  # The status goes to a file: wait -n has already reaped the job when the loop below looks.
  (if run_one "$target"; then echo 0; else echo $?; fi > "$build/fuzz-run/$target.status") &
done
wait
failed=()
for target in "${targets[@]}"; do
  log=$build/fuzz-run/$target/log
  if [ "$(cat "$build/fuzz-run/$target.status")" = 0 ]; then
    runs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
    done_line=$(grep 'DONE' "$log" | tail -n 1 || true)
    cov=$(echo "$done_line" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || echo '?')
    ft=$(echo "$done_line" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*' || echo '?')
    corp=$(echo "$done_line" | grep -o 'corp: [0-9]*/[0-9]*[a-zA-Z]*' | sed 's/corp: //' || echo '?')
    echo "fuzz/run.sh: $target: $seconds s, $runs inputs, cov $cov, ft $ft, corpus $corp, no finding"
  else
    failed+=("$target")
    echo "fuzz/run.sh: $target: FINDING (log: $log)"
    tail -n 60 "$log"
  fi
done
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz/run.sh: findings in ${failed[*]}" >&2
  exit 1
fi
