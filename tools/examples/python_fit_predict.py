#!/usr/bin/python3
"""Fit in Python, deploy in C++: the gpcomp package's round trip on the bundled pendulum data.

    python_fit_predict.py [--runtime PATH] [--out DIR] [--data CSV]

Fits a GP to the first 80 % of the pendulum residual log (a time series: the last 20 % is the
test set), scores it with gpcomp.metrics, saves the model file (JSON and CBOR), reloads it through
the C++ runtime twice (gpcomp.load_model, and the C API of libgpcomp_runtime.so through ctypes, as
a controller would: --runtime, else $GPCOMP_RUNTIME_LIB) and checks that the predictions agree:
the model files' the same doubles; the controller's single-point calls the same means as Python's
batch path, and variances within 1e-12 of the prior variance. Exits 1 if anything differs.
"""
import argparse
import os
import pathlib
import sys

import numpy as np

import gpcomp

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import ctypes_predict  # noqa: E402  (the C API from Python, standard library only)


def read_csv(path):
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    return lines[0].strip().split(","), np.loadtxt(lines[1:], delimiter=",", ndmin=2)


def main():
    here = pathlib.Path(__file__).resolve().parents[2]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=here / "datasets" / "pendulum.csv")
    parser.add_argument("--runtime", default=os.environ.get("GPCOMP_RUNTIME_LIB"),
                        help="libgpcomp_runtime.so (default: $GPCOMP_RUNTIME_LIB, else the system's search path)")
    parser.add_argument("--out", default="python-example", help="folder for the model files")
    args = parser.parse_args()

    names, values = read_csv(args.data)
    X = values[:, [names.index(n) for n in ("q_1", "dq_1", "ddq_1")]]
    y = values[:, names.index("residual_1")]
    train = slice(0, int(0.8 * len(y)))
    test = slice(train.stop, len(y))

    model = gpcomp.fit(X[train], y[train], kernel="se_ard", restarts=3, input_names=["q_1", "dq_1", "ddq_1"],
                       output_names=["residual_1"])
    out = model.report["outputs"][0]
    print(f"fit: {model.report['rows']} rows, LML {out['log_marginal_likelihood']:.4f}, "
          f"{model.report['seconds']:.2f} s, noise sd {np.sqrt(out['hyperparameters']['noise_variance']):.4f} (standardised)")

    mean, std = model.predict(X[test], return_std=True, kind="observation")
    [m] = gpcomp.metrics(y[test], mean, std, training_mean=[y[train].mean()], training_variance=[y[train].var()],
                         names=["residual_1"])
    print(f"test ({len(y[test])} rows): RMSE {m['rmse']:.4f}, SMSE {m['smse']:.4f}, MSLL {m['msll']:.3f}, "
          f"2-sigma coverage {100 * m['coverage_2sigma']:.1f} %")

    folder = pathlib.Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    failures = 0
    latent_mean, latent_std = model.predict(X[test], return_std=True)
    for name in ("pendulum.json", "pendulum.cbor"):
        path = folder / name
        model.save(path)
        again = gpcomp.load_model(path).predict(X[test], return_std=True)
        same = np.array_equal(again[0], latent_mean) and np.array_equal(again[1], latent_std)
        print(f"{path}: gpcomp.load_model predicts {'the same doubles' if same else 'DIFFERENT values'}")
        failures += not same

    lib = ctypes_predict.load_library(args.runtime)
    with ctypes_predict.Model(lib, folder / "pendulum.json") as c_model:
        c_rows = [c_model.predict(list(x)) for x in X[test]]
    c_mean = np.array([r[0] for r in c_rows])
    c_variance = np.array([r[1] for r in c_rows])
    # Python predicts through the batch path: the same means, bit for bit, and variances within
    # 1e-12 of the prior variance (the latent variance far from the data, where k(x, Z) = 0).
    prior = model.predict(np.full((1, X.shape[1]), 1e6), return_std=True)[1][0, 0] ** 2
    apart = np.max(np.abs(c_variance - latent_std ** 2)) / prior
    same = np.array_equal(c_mean, latent_mean) and apart <= 1e-12
    print(f"C API (ctypes, {len(c_rows)} calls to gpcomp_predict): "
          f"{'the same means, variances' if same else 'DIFFERENT values:'} {apart:.1e} of the prior apart")
    failures += not same
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
