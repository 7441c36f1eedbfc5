#!/usr/bin/env bash
# The bag-reading benchmark: writes a bag of N JointState messages of 7 joints (default 100,000;
# 1 kHz, MCAP with zstd chunks of 1 MiB) with the fixture script's independent writer
# (tests/data/bags/make_fixtures.mjs; npm ci installs its pinned packages the first time), then
# runs bench_bag on it. Usage: bash tools/bench/bag_read.sh [BUILD_DIR] [N]   (docs/benchmarks.md)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
count=${2:-100000}
bag=$(mktemp -d)/joint_states.mcap
trap 'rm -rf "$(dirname "$bag")"' EXIT
if [ ! -d tests/data/bags/node_modules ]; then (cd tests/data/bags && npm ci --no-audit --no-fund); fi
node tests/data/bags/make_fixtures.mjs --large "$count" "$bag"
ls -l "$bag"
GPCOMP_BENCH_BAG=$bag "$build/tools/bench/bench_bag" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
