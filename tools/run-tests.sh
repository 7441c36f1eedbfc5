#!/usr/bin/env bash
# The test command (README, .ci/run): installs what is missing, then builds and runs the whole
# suite twice: a Release build (build/) and an AddressSanitizer + UndefinedBehaviorSanitizer
# build (build-asan/, -O1 so it stays quick, Eigen's assertions on); then runs the libFuzzer
# targets for 90 s each (build-fuzz/, clang) and the threaded tests under ThreadSanitizer
# (build-tsan/, only the test programs that run threads). The Release stage also builds and checks
# the documentation site (the docs.* tests: tools/build-docs.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh report mpi docs  # report: Chromium, for the HTML tests; mpi: Open MPI; docs: Sphinx
jobs=$(nproc)

echo "== Release build and tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGPCOMP_MPI=ON
cmake --build build -j"$jobs"
ctest --test-dir build -j"$jobs" --output-on-failure

echo "== ASan + UBSan build and tests"
# -g1: line tables and function names, what sanitizer reports need; full -g doubled compile times.
# The libraries build at -O1; the test programs and tools at -O0 (GPCOMP_PROGRAM_FLAGS): they are
# GoogleTest and CLI code, which compiles in half the time unoptimised.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCMAKE_C_FLAGS_DEBUG="-O1 -g1" \
  -DGPCOMP_PROGRAM_FLAGS=-O0 -DGPCOMP_SANITIZE=ON -DGPCOMP_BUILD_BENCHMARKS=OFF -DGPCOMP_PYTHON=OFF
cmake --build build-asan -j"$jobs"
# The planar2 closed-loop scenarios (20 s of simulated tracking each, one to two minutes under the
# sanitizers) run in Release only: their code (the loop, the online GP, the certificate, the gain
# schedule) is what the pendulum's closed-loop tests and the OnlineGp, Certificate and
# GainSchedule suites run here too, on smaller cases.
long_in_release='ClosedLoop\.Planar2|TrackingCertificate\.HoldsOnPlanar2|GainSchedule\.RaisesTheGains'
# fuzz/lsan.supp: a leak inside urdfdom on URDFs with loops of links (the file says more).
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp ctest --test-dir build-asan -j"$jobs" --output-on-failure -E "$long_in_release"

echo "== libFuzzer targets"
# The parsers of untrusted input (fuzz/), with ASan + UBSan, each for 90 s on a copy of its
# committed corpus and past findings, two at a time; any finding fails the test command (fuzz/run.sh
# says where its input is). Longer campaigns: tools/fuzz-campaign.sh (docs/development/testing.md).
bash fuzz/build.sh build-fuzz
bash fuzz/run.sh build-fuzz 90

echo "== ThreadSanitizer"
# The threaded paths: parallel starts in fit_gp (test_fit), the kernel gradient contraction
# (test_kernel), the exact GP's LML + gradient (test_exact_gp), cross-validation folds
# (test_cross_validation), sparse row groups (test_sparse_gp), the retrainer's queue and model swap
# (test_online_gp), the blocks of batch prediction (test_batch_prediction); only these programs
# are built.
# OpenBLAS's own threads are not instrumented and would only add noise: one thread.
tsan_tests=(test_fit test_kernel test_exact_gp test_cross_validation test_sparse_gp test_online_gp test_batch_prediction)
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCMAKE_C_FLAGS_DEBUG="-O1 -g1" \
  -DGPCOMP_PROGRAM_FLAGS=-O0 -DGPCOMP_TSAN=ON -DGPCOMP_BUILD_TOOLS=OFF -DGPCOMP_BUILD_BENCHMARKS=OFF -DGPCOMP_PYTHON=OFF
cmake --build build-tsan -j"$jobs" --target "${tsan_tests[@]}"
OPENBLAS_NUM_THREADS=1 TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
  ctest --test-dir build-tsan -j"$jobs" --output-on-failure --timeout 300 -L "^($(IFS='|'; echo "${tsan_tests[*]}"))\$"
echo "== all tests passed (Release, sanitizers, fuzzing, ThreadSanitizer)"
