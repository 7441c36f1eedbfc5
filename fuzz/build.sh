#!/usr/bin/env bash
# Configures and builds the libFuzzer targets (clang, ASan + UBSan, -O1) into BUILD_DIR:
# bash fuzz/build.sh build-fuzz. Used by the test command and tools/fuzz-campaign.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
  -DCMAKE_C_FLAGS_DEBUG="-O1 -g1" -DGPCOMP_BUILD_FUZZERS=ON -DGPCOMP_BUILD_TESTS=OFF -DGPCOMP_BUILD_TOOLS=OFF \
  -DGPCOMP_BUILD_BENCHMARKS=OFF -DGPCOMP_PYTHON=OFF
cmake --build "$build" -j"$(nproc)" --target fuzzers
