#!/usr/bin/env bash
# Installs the Debian packages gpcomp needs that are not installed yet. Safe to re-run: when
# everything is present it does nothing and needs no network. Uses sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config clang libfuzzer-14-dev clang-tidy
  libeigen3-dev libceres-dev libnlopt-cxx-dev nlohmann-json3-dev libcli11-dev
  libopenblas-dev liblapacke-dev
  liborocos-kdl-dev liburdfdom-dev
  libsqlite3-dev liblz4-dev libzstd-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  python3 python3-numpy python3-sklearn
  python3-dev python3-venv pybind11-dev python3-pybind11 python3-pytest python3-pandas
)
# liborocos-kdl-dev (KDL's recursive Newton-Euler inverse dynamics) and liburdfdom-dev (URDF parser):
# the nominal model of gp-residual and gp-sim --urdf (library gpcomp_dynamics). Not
# libkdl-parser-dev: Debian builds it against ROS (rosconsole, roscpp, log4cxx); the URDF -> KDL
# mapping it would provide is src/dynamics/urdf_chain.cpp.
# libsqlite3-dev, liblz4-dev, libzstd-dev and libyaml-cpp-dev read ROS 2 bags (library gpcomp_bag):
# the sqlite3 storage, MCAP's lz4 and zstd chunks, and the bag folder's metadata.yaml.
# python3-dev, pybind11-dev and python3-pybind11 build the Python package (python/); python3-pytest,
# python3-pandas (DataFrame column names) and python3-venv (the install check) test it.
# gnuplot-nox draws the plots of gp-eval's HTML report (SVG, no X11).
# clang and libfuzzer-14-dev build the fuzz targets (fuzz/, libFuzzer needs clang); GCC builds
# everything else, the ThreadSanitizer build included. clang-tidy checks the length of every
# function (the lint.function_size test, tools/check-function-size.sh).
# Extra groups: "report" adds a headless browser used to check the HTML reports; "mpi" adds Open MPI
# and ScaLAPACK (tools/bench/scalapack_potrf.sh; the MPI fits of issue 17), and procps (pgrep, for
# the MPI test that stops one process). "docs" adds Sphinx with MyST (Markdown pages), the Read the
# Docs theme, Breathe and Doxygen (the C++ API): tools/build-docs.sh builds the site with them.
for group in "$@"; do
  case "$group" in
    report) packages+=(chromium) ;;
    mpi) packages+=(libopenmpi-dev openmpi-bin libscalapack-openmpi-dev procps) ;;
    docs) packages+=(python3-sphinx python3-myst-parser python3-sphinx-rtd-theme python3-breathe doxygen) ;;
    *) echo "install-deps.sh: unknown group '$group' (known: report, mpi, docs)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps.sh: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
