#!/usr/bin/python3
"""The Python package against scikit-learn 1.2, both called from Python on the same data.

    PYTHONPATH=build/python compare_sklearn_python.py [--predict-rows 10000] [--cases pendulum,planar2]
                                                      [--skip-fit] [--json OUT]

predict: a GP with N = 1000 training rows, d = 21 (random inputs, a smooth target), SE-ARD with
fixed hyperparameters, built in both: gpcomp.fit(optimizer="none", init=...) and
GaussianProcessRegressor(ConstantKernel * RBF(ARD) + WhiteKernel, optimizer=None,
normalize_y=True, alpha=0) on the same z-scored inputs. Their means and observation standard
deviations are checked against each other (relative 1e-8), then gpcomp's
Predictor.predict(X, return_std=True) (threads: all cores) and scikit-learn's
predict(X, return_std=True) (BLAS: all cores) are timed on --predict-rows rows (median of 5);
likewise the mean alone. The floor of the std's cost is timed too: scipy's solve_triangular
(LAPACK dtrsm, OpenBLAS on all cores) of L^-1 K*^T for the same N x rows shape, the N^2 rows
flops any exact-GP variance needs. Targets: mean + std <= 150 ms for 10,000 rows and <= 2x that
floor; mean only >= 25x scikit-learn.

fit: GPCompRegressor(restarts=R) against GaussianProcessRegressor(same kernel, gp-fit's bounds,
n_restarts_optimizer=R, normalize_y=True), R = --restarts (default 0: both libraries' default;
gpcomp's optimiser is its default, auto), on the bundled pendulum (500 x 3) and planar2
(2000 x 6, residual_1) data, inputs z-scored for scikit-learn (gpcomp does it itself); both LMLs
are of the standardised targets. Target: >= 5x faster at an LML no worse.
Exit status 1 if a cross-check fails (timings never fail it).
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import scipy.linalg
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

import gpcomp
from gpcomp.sklearn import GPCompRegressor

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = {
    "pendulum": ("datasets/pendulum.csv", ["q_1", "dq_1", "ddq_1"], "residual_1"),
    "planar2": ("datasets/planar2.csv", ["q_1", "q_2", "dq_1", "dq_2", "ddq_1", "ddq_2"], "residual_1"),
}
# gp-fit's default bounds (natural units, standardised data), given to scikit-learn too.
SIGNAL_BOUNDS, LENGTH_BOUNDS, NOISE_BOUNDS = (1e-5, 1e5), (1e-3, 1e3), (1e-8, 10.0)


def median_seconds(fn, repetitions=5):
    times = []
    for _ in range(repetitions):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def zscore(x):
    return (x - x.mean(axis=0)) / x.std(axis=0)


def compare_predict(rows):
    rng = np.random.default_rng(0)
    n, d = 1000, 21
    z = zscore(rng.normal(size=(n, d)))
    y = np.sin(z[:, 0]) + 0.5 * np.cos(z[:, 1] * z[:, 2]) + 0.05 * rng.normal(size=n)
    y = (y - y.mean()) / y.std()
    signal, lengths, noise = 1.3, np.linspace(2.0, 6.0, d), 0.01
    init = {"signal_variance": signal, "noise_variance": noise}
    init.update({f"length_scale[{k}]": lengths[k] for k in range(d)})
    model = gpcomp.fit(z, y, optimizer="none", restarts=0, init=init)
    kernel = (ConstantKernel(signal, "fixed") * RBF(lengths, "fixed") + WhiteKernel(noise, "fixed"))
    gpr = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None, normalize_y=True).fit(z, y)
    x = rng.normal(size=(rows, d))
    mean, std = model.predict(x, return_std=True, kind="observation")
    ref_mean, ref_std = gpr.predict(x, return_std=True)
    worst = max(float(np.max(np.abs(mean[:, 0] - ref_mean)) / np.max(np.abs(ref_mean))),
                float(np.max(np.abs(std[:, 0] - ref_std) / ref_std)))
    predictor = gpcomp.Predictor(model, kind="observation")
    result = {
        "N": n, "d": d, "rows": rows, "worst_relative_difference": worst, "threads": predictor.threads,
        "gpcomp_mean_std_s": median_seconds(lambda: predictor.predict(x, return_std=True)),
        "sklearn_mean_std_s": median_seconds(lambda: gpr.predict(x, return_std=True)),
        "gpcomp_mean_s": median_seconds(lambda: predictor.predict(x)),
        "sklearn_mean_s": median_seconds(lambda: gpr.predict(x)),
    }
    lower = np.linalg.cholesky(gpr.L_ @ gpr.L_.T)
    right = np.asfortranarray(rng.normal(size=(n, rows)))
    result["dtrsm_floor_s"] = median_seconds(lambda: scipy.linalg.solve_triangular(
        lower, right, lower=True, check_finite=False))
    result["floor_ratio"] = result["gpcomp_mean_std_s"] / result["dtrsm_floor_s"]
    result["speedup_mean_std"] = result["sklearn_mean_std_s"] / result["gpcomp_mean_std_s"]
    result["speedup_mean"] = result["sklearn_mean_s"] / result["gpcomp_mean_s"]
    return result


def load(path, inputs, output):
    with open(path) as f:
        lines = [line for line in f if line.strip() and not line.startswith("#")]
    header = lines[0].strip().split(",")
    data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    return data[:, [header.index(c) for c in inputs]], data[:, header.index(output)]


def compare_fit(case, restarts):
    path, inputs, output = CASES[case]
    x, y = load(os.path.join(ROOT, path), inputs, output)
    start = time.perf_counter()
    ours = GPCompRegressor(restarts=restarts).fit(x, y)
    gpcomp_s = time.perf_counter() - start
    d = x.shape[1]
    kernel = ConstantKernel(1.0, SIGNAL_BOUNDS) * RBF(np.ones(d), LENGTH_BOUNDS) + WhiteKernel(0.01, NOISE_BOUNDS)
    gpr = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=restarts, random_state=0)
    start = time.perf_counter()
    gpr.fit(zscore(x), y)
    sklearn_s = time.perf_counter() - start
    return {"case": case, "rows": len(y), "d": d, "restarts": restarts, "gpcomp_s": gpcomp_s, "sklearn_s": sklearn_s,
            "speedup": sklearn_s / gpcomp_s,
            "gpcomp_lml": ours.report_["outputs"][0]["log_marginal_likelihood"],
            "sklearn_lml": float(gpr.log_marginal_likelihood_value_)}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--predict-rows", type=int, default=10000)
    p.add_argument("--cases", default="pendulum,planar2")
    p.add_argument("--skip-fit", action="store_true")
    p.add_argument("--restarts", type=int, default=0, help="random restarts of both fits (default 0, both defaults)")
    p.add_argument("--json", help="also write the results as JSON here")
    args = p.parse_args()
    ok = True
    predict = compare_predict(args.predict_rows)
    ok &= predict["worst_relative_difference"] < 1e-8
    print(f"predict, N = {predict['N']}, d = {predict['d']}, {predict['rows']} rows "
          f"(agree to {predict['worst_relative_difference']:.1e}; gpcomp on {predict['threads']} threads):")
    print(f"  mean + std: gpcomp {1e3 * predict['gpcomp_mean_std_s']:.1f} ms, scikit-learn "
          f"{1e3 * predict['sklearn_mean_std_s']:.1f} ms: {predict['speedup_mean_std']:.1f}x; "
          f"{predict['floor_ratio']:.2f}x the dtrsm floor of {1e3 * predict['dtrsm_floor_s']:.1f} ms "
          f"(targets <= 150 ms, <= 2x the floor)")
    print(f"  mean:       gpcomp {1e3 * predict['gpcomp_mean_s']:.1f} ms, scikit-learn "
          f"{1e3 * predict['sklearn_mean_s']:.1f} ms: {predict['speedup_mean']:.1f}x (target >= 25)")
    fits = []
    if not args.skip_fit:
        for case in args.cases.split(","):
            r = compare_fit(case, args.restarts)
            fits.append(r)
            print(f"fit {case} ({r['rows']} x {r['d']}, {r['restarts']} restarts): gpcomp {r['gpcomp_s']:.2f} s, "
                  f"scikit-learn {r['sklearn_s']:.2f} s: {r['speedup']:.1f}x (target >= 5); "
                  f"LML {r['gpcomp_lml']:.4f} vs {r['sklearn_lml']:.4f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"predict": predict, "fit": fits}, f, indent=2)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
