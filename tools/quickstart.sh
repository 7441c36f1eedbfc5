#!/usr/bin/env bash
# The main job (README quick start): installs what is missing, builds the tools and fits the
# residual GP of the bundled pendulum dataset, writing build/pendulum-model.json; then prints the
# next two steps (evaluate on held-out data, track in closed loop) as commands to paste.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target gp-fit gp-eval gp-sim
build/tools/gp-fit/gp-fit --out build/pendulum-model.json
cat <<'NEXT'

model written to build/pendulum-model.json. Next:
  # 1. evaluate it on a held-out run (the same excitation, other sensor noise): accuracy, calibration, HTML report
  build/tools/gp-sim/gp-sim generate pendulum --noise 0.02 --seed 2 --out build/pendulum-test.csv
  build/tools/gp-eval/gp-eval --model build/pendulum-model.json --data build/pendulum-test.csv --report-dir build/pendulum-report
  # 2. track with it: computed-torque control with the nominal model, nominal + GP, and the true model
  build/tools/gp-sim/gp-sim track pendulum --model build/pendulum-model.json
NEXT
