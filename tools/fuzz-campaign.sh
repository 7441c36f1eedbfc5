#!/usr/bin/env bash
# A long fuzzing campaign: bash tools/fuzz-campaign.sh MINUTES [TARGET...] (all targets by default).
#   1. builds the fuzz targets (fuzz/build.sh build-fuzz);
#   2. runs each for MINUTES on a copy of its corpus and past findings (fuzz/run.sh), as many at
#      once as there are cores;
#   3. merges what each found into its committed corpus, fuzz/corpus/TARGET/, minimised (libFuzzer
#      -merge=1 over the seeds, the corpus and the new inputs: the smallest set with the same
#      coverage, less the seeds, which fuzz/seeds/TARGET/ keeps; files named by their SHA-1);
#   4. copies every finding (crash-*, leak-*, timeout-*, oom-*) into fuzz/regressions/TARGET/,
#      where the test suite replays it (fuzz_replay.TARGET) until the bug is fixed, and exits 1.
# Prints a Markdown table (target, minutes, inputs, coverage, corpus before and after) that
# docs/development/testing.md keeps for the last campaign; commit the corpus changes with it.
set -euo pipefail
shopt -s nullglob  # an empty folder gives no names, not the pattern
cd "$(dirname "$0")/.."
source fuzz/target_flags.sh
if [ $# -lt 1 ] || ! [[ $1 =~ ^[0-9]+([.][0-9]+)?$ ]]; then
  echo "usage: bash tools/fuzz-campaign.sh MINUTES [TARGET...]" >&2
  exit 2
fi
minutes=$1
shift
seconds=$(awk -v m="$minutes" 'BEGIN { printf "%d", m * 60 }')
if [ "$seconds" -lt 1 ]; then
  echo "tools/fuzz-campaign.sh: MINUTES must give at least one second (libFuzzer reads 0 as no limit)" >&2
  exit 2
fi
build=build-fuzz
mkdir -p "$build"
bash fuzz/build.sh "$build" > "$build/build.log" 2>&1 || { tail -n 40 "$build/build.log"; exit 1; }
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for program in "$build"/fuzz/fuzz_*; do [ -x "$program" ] && targets+=("$(basename "$program")"); done
fi
declare -A before
for target in "${targets[@]}"; do before[$target]=$(find fuzz/corpus/"$target" -type f 2> /dev/null | wc -l); done

status=0
bash fuzz/run.sh "$build" "$seconds" "${targets[@]}" | tee "$build/campaign.log" || status=$?

echo "| target | minutes | inputs run | edges (cov) | features (ft) | corpus files before | after |"
echo "|---|---|---|---|---|---|---|"
for target in "${targets[@]}"; do
  run_dir=$build/fuzz-run/$target
  findings=("$run_dir"/crash-* "$run_dir"/leak-* "$run_dir"/timeout-* "$run_dir"/oom-*)
  for finding in "${findings[@]}"; do
    [ -f "$finding" ] || continue
    mkdir -p fuzz/regressions/"$target"
    cp "$finding" fuzz/regressions/"$target"/
    echo "tools/fuzz-campaign.sh: $target: finding kept as fuzz/regressions/$target/$(basename "$finding")" >&2
  done
  # Minimise the union of the seeds, the committed corpus and what this run found.
  merged=$build/merged/$target
  rm -rf "$merged"
  mkdir -p "$merged" fuzz/corpus/"$target"
  # shellcheck disable=SC2046 # the flags are words
  if ! "$build/fuzz/$target" -merge=1 $(fuzz_flags "$target") "$merged" fuzz/seeds/"$target" fuzz/corpus/"$target" \
    "$run_dir/corpus" > "$build/merged/$target.log" 2>&1; then
    echo "tools/fuzz-campaign.sh: $target: the merge failed ($build/merged/$target.log); its corpus is unchanged" >&2
    status=1
    continue
  fi
  declare -A is_seed=()
  for seed in fuzz/seeds/"$target"/*; do is_seed[$(sha1sum "$seed" | cut -d' ' -f1)]=1; done
  rm -rf fuzz/corpus/"$target"
  mkdir -p fuzz/corpus/"$target"
  for input in "$merged"/*; do
    hash=$(sha1sum "$input" | cut -d' ' -f1)
    [ -n "${is_seed[$hash]:-}" ] || cp "$input" fuzz/corpus/"$target"/"$hash"
  done
  unset is_seed
  line=$(grep "fuzz/run.sh: $target:" "$build/campaign.log" || true)
  after=$(find fuzz/corpus/"$target" -type f | wc -l)
  if [[ $line == *FINDING* ]]; then
    echo "| \`$target\` | $minutes | finding | | | ${before[$target]} | $after |"
    continue
  fi
  inputs=$(echo "$line" | grep -o '[0-9]* inputs' | grep -o '[0-9]*' || echo '?')
  cov=$(echo "$line" | grep -o 'cov [0-9]*' | grep -o '[0-9]*' || echo '?')
  ft=$(echo "$line" | grep -o 'ft [0-9]*' | grep -o '[0-9]*' || echo '?')
  echo "| \`$target\` | $minutes | $inputs | $cov | $ft | ${before[$target]} | $after |"
done
exit "$status"
