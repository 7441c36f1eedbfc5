#!/usr/bin/env bash
# Runs every fuzz target of a GPCOMP_BUILD_FUZZERS build for a bounded time, as many at once as
# there are cores, each on a fresh copy of its seeds (new inputs go to the copy, never into the
# source tree). Usage: bash fuzz/run.sh BUILD_DIR SECONDS [TARGET...]  (all targets by default).
# A crash, sanitizer report, leak, hang (-timeout) or memory blow-up (-rss_limit_mb) fails it;
# the input that caused it is left in BUILD_DIR/fuzz-run/TARGET/ (crash-*, leak-*, timeout-*,
# oom-*), to be turned into a regression test (tests/test_fuzz_regressions.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1
seconds=$2
shift 2
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_csv fuzz_kernel_spec fuzz_model_json fuzz_model_cbor fuzz_fit_flags)
fi
jobs=$(nproc)

run_one() {
  local target=$1
  local dir=$build/fuzz-run/$target
  rm -rf "$dir"
  mkdir -p "$dir/corpus"
  cp fuzz/corpus/"$target"/* "$dir/corpus/"
  local extra=()
  case "$target" in
    fuzz_model_json) extra=(-max_len=65536 -dict=fuzz/dict/model.dict) ;;
    fuzz_model_cbor) extra=(-max_len=65536) ;;
    fuzz_kernel_spec) extra=(-dict=fuzz/dict/kernel_spec.dict) ;;
  esac
  # -timeout: one input may take 10 s at most; -rss_limit_mb: the process 2 GiB.
  "$build/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$dir/" "${extra[@]}" "$dir/corpus" > "$dir/log" 2>&1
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
    echo "fuzz/run.sh: $target: $seconds s, $runs inputs, no finding"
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
