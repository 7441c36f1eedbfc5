"""Shared fixtures: where the build and the sources are, the tools, and the bundled data."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("GPCOMP_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY_DIR = pathlib.Path(os.environ.get("GPCOMP_BINARY_DIR", SOURCE_DIR / "build"))


def tool(name):
    path = BINARY_DIR / "tools" / name / name
    if not path.exists():
        pytest.skip(f"{path} not built (GPCOMP_BUILD_TOOLS=OFF)")
    return str(path)


def run_tool(name, *args):
    """Runs a gpcomp tool; returns its stdout, failing the test on a non-zero exit."""
    done = subprocess.run([tool(name), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, f"{name} {' '.join(map(str, args))}: exit {done.returncode}\n{done.stderr}"
    return done.stdout


def read_csv(path):
    """(names, rows x columns array) of a gpcomp CSV (a '#' comment line, then the header)."""
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    names = lines[0].strip().split(",")
    values = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    return names, values


@pytest.fixture(scope="session")
def pendulum():
    """The bundled pendulum dataset: X = (q, dq, ddq), y = residual, and the CSV's path."""
    path = SOURCE_DIR / "datasets" / "pendulum.csv"
    names, values = read_csv(path)
    X = values[:, [names.index(n) for n in ("q_1", "dq_1", "ddq_1")]]
    y = values[:, names.index("residual_1")]
    return X, y, path


@pytest.fixture(scope="session")
def planar2():
    """The bundled two-link dataset: X = its six inputs, Y = the two joints' residuals."""
    path = SOURCE_DIR / "datasets" / "planar2.csv"
    names, values = read_csv(path)
    inputs = ["q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"]
    X = values[:, [names.index(n) for n in inputs]]
    Y = values[:, [names.index("residual_1"), names.index("residual_2")]]
    return X, Y, path, inputs
