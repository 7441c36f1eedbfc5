#!/usr/bin/env bash
# The convention check (gp-residual --check) on the real Baxter log, which is not part of the
# project: ../shared/data/baxter/baxter_trajectories.csv beside the repository (its README there);
# says so and exits 0 when it is absent. The nominal model is datasets/urdf/baxter_left_arm.urdf
# (chain left_s0, left_s1, left_e0, left_e1, left_w0, left_w1, left_w2). Two runs: the log's
# columns 1..7 in the order its README states (s0, s1, e0, e1, w0, w1, w2), as a new user would
# map them, and in the order a hand-made gravity regression found (e0, e1, s0, s1, w0, w1, w2:
# chain joint s0 is log column 3). dq is logged; ddq is differentiated (central, 100 Hz).
# Usage: bash tools/bench/baxter_check.sh [BUILD_DIR]   (docs/how-to/robot-log.md, the Baxter log)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
log=../shared/data/baxter/baxter_trajectories.csv
if [ ! -f "$log" ]; then
  echo "baxter_check.sh: $log is not there (it is not part of the project); nothing to do"
  exit 0
fi
columns() {
  local prefix=$1 out=""
  shift
  for k in "$@"; do out+="${out:+,}$prefix$k"; done
  echo "$out"
}
check() {
  "$build/tools/gp-residual/gp-residual" --log "$log" --urdf datasets/urdf/baxter_left_arm.urdf --run traj --dt 0.01 \
    --q "$(columns q "$@")" --dq "$(columns dq "$@")" --tau "$(columns tau "$@")" --check
}
echo "== log columns 1..7 as the log's README orders them (s0, s1, e0, e1, w0, w1, w2)"
check 1 2 3 4 5 6 7
echo "== log columns 3 4 1 2 5 6 7 for the chain's s0 .. w2 (the order the gravity regression found)"
check 3 4 1 2 5 6 7
