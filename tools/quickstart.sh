#!/usr/bin/env bash
# The main job (README quick start): installs what is missing, builds the tools and fits the
# residual GP of the bundled pendulum dataset, writing build/pendulum-model.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target gp-fit gp-sim
build/tools/gp-fit/gp-fit --out build/pendulum-model.json
echo "model written to build/pendulum-model.json"
