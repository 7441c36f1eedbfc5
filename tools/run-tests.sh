#!/usr/bin/env bash
# The test command (README, .ci/run): installs what is missing, then builds and runs the whole
# suite twice: a Release build (build/) and an AddressSanitizer + UndefinedBehaviorSanitizer
# build (build-asan/, -O1 so it stays quick, Eigen's assertions on).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh report   # report: Chromium, for the HTML report test
jobs=$(nproc)

echo "== Release build and tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
ctest --test-dir build -j"$jobs" --output-on-failure

echo "== ASan + UBSan build and tests"
# -g1: line tables and function names, what sanitizer reports need; full -g doubled compile times.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCMAKE_C_FLAGS_DEBUG="-O1 -g1" \
  -DGPCOMP_SANITIZE=ON -DGPCOMP_BUILD_BENCHMARKS=OFF
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -j"$jobs" --output-on-failure
echo "== all tests passed (Release and sanitizers)"
