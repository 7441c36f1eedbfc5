#!/usr/bin/env bash
# Issue 17, part 3: ScaLAPACK's pdpotrf on this machine at N = 8000 against LAPACK's dpotrf, so
# that a distributed exact GP is planned on numbers. Needs the "mpi" group of install-deps.sh
# (Open MPI, ScaLAPACK). Not part of the test command.
#   tools/bench/scalapack_potrf.sh [N] [NB] [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:-8000}
nb=${2:-128}
out=${3:-build}/scalapack_potrf
mkdir -p "$(dirname "$out")"
mpicxx -std=c++20 -O2 -Wall -Wextra -DOMPI_SKIP_MPICXX tools/bench/scalapack_potrf.cpp -o "$out" \
  -lscalapack-openmpi -llapacke -lopenblas -lgfortran
root=()
if [ "$(id -u)" -eq 0 ]; then root=(--allow-run-as-root); fi
# One BLAS thread per rank (the ranks are the parallelism), then LAPACK on one and on all cores.
for p in 1 2; do
  OPENBLAS_NUM_THREADS=1 mpirun "${root[@]}" --oversubscribe -np "$p" "$out" "$n" "$nb"
done
# mpirun binds a lone rank to one core: unbind it, or OpenBLAS's threads share that core.
echo "OpenBLAS on $(nproc) threads (LAPACK, and pdpotrf on one rank):"
OPENBLAS_NUM_THREADS=$(nproc) mpirun "${root[@]}" --bind-to none -np 1 "$out" "$n" "$nb"
