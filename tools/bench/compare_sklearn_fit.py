#!/usr/bin/python3
"""End-to-end fit time and LML: gp-fit against scikit-learn's GaussianProcessRegressor.

Same data, same kernel (SE-ARD + noise: ConstantKernel * RBF(ARD) + WhiteKernel), the same
bounds, the same number of restarts; scikit-learn with normalize_y=True and its L-BFGS-B, inputs
z-scored as gp-fit does. Both LMLs are of the standardised targets, so they compare directly.
gp-fit is timed as a whole process (loading the CSV and writing the model included).

Usage: tools/bench/compare_sklearn_fit.py [--gp-fit build/tools/gp-fit/gp-fit] [--restarts 3]
       [--threads 2] [--cases pendulum,pendulum_clean,planar2] [--json FILE]
Needs Debian's python3-sklearn (scikit-learn 1.2); the test suite does not use this script.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import sklearn
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = {
    "pendulum": ("datasets/pendulum.csv", ["q_1", "dq_1", "ddq_1"], "residual_1"),
    "pendulum_clean": ("datasets/pendulum_clean.csv", ["q_1", "dq_1", "ddq_1"], "residual_1"),
    "planar2": ("datasets/planar2.csv", ["q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"], "residual_1"),
}
# gp-fit's default bounds (natural units, standardised data).
SIGNAL_BOUNDS = (1e-5, 1e5)
LENGTH_BOUNDS = (1e-3, 1e3)
NOISE_BOUNDS = (1e-8, 10.0)


def load(path, inputs, output):
    with open(path) as f:
        lines = [line for line in f if line.strip() and not line.startswith("#")]
    header = lines[0].strip().split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    x = data[:, [header.index(c) for c in inputs]]
    y = data[:, header.index(output)]
    return x, y


def sklearn_fit(x, y, restarts, seed):
    z = (x - x.mean(axis=0)) / np.where(x.std(axis=0) > 0, x.std(axis=0), 1.0)
    d = z.shape[1]
    kernel = (ConstantKernel(1.0, SIGNAL_BOUNDS) * RBF(np.ones(d), LENGTH_BOUNDS)
              + WhiteKernel(0.01, NOISE_BOUNDS))
    gpr = GaussianProcessRegressor(kernel=kernel, normalize_y=True, n_restarts_optimizer=restarts,
                                   random_state=seed)
    start = time.perf_counter()
    gpr.fit(z, y)
    seconds = time.perf_counter() - start
    return seconds, float(gpr.log_marginal_likelihood_value_), str(gpr.kernel_)


def gpcomp_fit(gp_fit, path, inputs, output, restarts, threads, seed):
    with tempfile.TemporaryDirectory() as tmp:
        command = [gp_fit, "--data", path, "--inputs", ",".join(inputs), "--outputs", output,
                   "--kernel", "se_ard", "--restarts", str(restarts), "--threads", str(threads),
                   "--seed", str(seed), "--json", "--quiet", "--out", os.path.join(tmp, "model.json")]
        start = time.perf_counter()
        run = subprocess.run(command, capture_output=True, text=True, check=True)
        seconds = time.perf_counter() - start
    summary = json.loads(run.stdout)
    out = summary["outputs"][0]
    return seconds, out["log_marginal_likelihood"], out["hyperparameters"], out["evaluations"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--gp-fit", default=os.path.join(ROOT, "build/tools/gp-fit/gp-fit"))
    parser.add_argument("--restarts", type=int, default=3)
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cases", default="pendulum,planar2")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args()

    print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}; restarts {args.restarts}, "
          f"gp-fit threads {args.threads}; {os.cpu_count()} CPUs")
    print(f"{'case':<10}{'N':>6}{'d':>4}{'sklearn s':>12}{'gp-fit s':>11}{'speed-up':>10}"
          f"{'sklearn LML':>14}{'gp-fit LML':>14}")
    results = []
    for name in args.cases.split(","):
        path, inputs, output = CASES[name]
        path = os.path.join(ROOT, path)
        x, y = load(path, inputs, output)
        sk_seconds, sk_lml, sk_kernel = sklearn_fit(x, y, args.restarts, args.seed)
        gp_seconds, gp_lml, gp_hyper, gp_evals = gpcomp_fit(args.gp_fit, path, inputs, output, args.restarts,
                                                            args.threads, args.seed)
        print(f"{name:<10}{len(y):>6}{x.shape[1]:>4}{sk_seconds:>12.2f}{gp_seconds:>11.2f}"
              f"{sk_seconds / gp_seconds:>9.1f}x{sk_lml:>14.4f}{gp_lml:>14.4f}")
        results.append({"case": name, "rows": len(y), "inputs": x.shape[1], "sklearn_seconds": sk_seconds,
                        "gpfit_seconds": gp_seconds, "speedup": sk_seconds / gp_seconds, "sklearn_lml": sk_lml,
                        "gpfit_lml": gp_lml, "sklearn_kernel": sk_kernel, "gpfit_hyperparameters": gp_hyper,
                        "gpfit_evaluations": gp_evals})
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"sklearn_version": sklearn.__version__, "restarts": args.restarts,
                       "threads": args.threads, "results": results}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
