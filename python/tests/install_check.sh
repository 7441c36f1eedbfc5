#!/usr/bin/env bash
# The README's install command, checked: pip installs the built package (PACKAGE_DIR, the build's
# python/ folder) into a fresh virtual environment (VENV_DIR), offline; then, from outside the
# build tree, the installed gpcomp imports, loads a model and predicts.
# Usage: GPCOMP_PYTHON=python3 install_check.sh PACKAGE_DIR VENV_DIR
set -euo pipefail
package=$1
venv=$2
model=$(cd "$(dirname "$0")/../.." && pwd)/tests/data/c_api_model.json
rm -rf "$venv"
# --system-site-packages: numpy (and scikit-learn) from Debian, not from the network.
"${GPCOMP_PYTHON:-python3}" -m venv --system-site-packages "$venv"
"$venv/bin/python" -m pip install --quiet --no-index --no-build-isolation "$package"
cd "$venv"
env -u PYTHONPATH "$venv/bin/python" - "$model" "$venv" <<'PY'
import sys, numpy as np, gpcomp
model_path, venv = sys.argv[1], sys.argv[2]
assert gpcomp.__file__.startswith(venv), f"imported {gpcomp.__file__}, not the installed package"
model = gpcomp.load_model(model_path)
mean, std = model.predict(np.zeros((4, len(model.input_names))), return_std=True)
assert mean.shape == (4, len(model.output_names)) and np.isfinite(std).all()
import gpcomp.sklearn
print("installed", gpcomp.__version__, "at", gpcomp.__file__)
PY
