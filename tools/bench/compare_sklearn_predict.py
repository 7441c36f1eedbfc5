#!/usr/bin/python3
"""Single-point prediction time: gpcomp's Predictor against scikit-learn 1.2 on the same GP.

    compare_sklearn_predict.py [--bench build/tools/bench/bench_predict] [--sizes 500,1000,2000]
                               [--dims 21,3] [--repetitions 5] [--json OUT]

For every (N, d) it asks bench_predict (--export-model) for the model that its BM_PredictMean/N/d
and BM_PredictMeanVariance/N/d benchmarks use, written as a gpcomp model file (schema in
include/gpcomp/runtime/model_io.hpp), and rebuilds that GP in scikit-learn:
  * training inputs: the file's standardised inputs Z (gpcomp standardises x itself; scikit-learn
    is handed z = (x - mean) / scale);
  * kernel ConstantKernel(s2) * RBF(l_1..l_d) + WhiteKernel(noise), all hyperparameters fixed at
    the file's values, optimizer=None, alpha (the diagonal jitter) = the file's jitter;
  * targets: the standardised y = Ky alpha, recomputed from the file's alpha, so that scikit-learn
    factorises the same Ky and finds the same alpha_ (checked).
The predictions at bench_predict's test input are checked against gpcomp's (mean; observation
variance, since scikit-learn's std includes the WhiteKernel noise), then it times, on one input:
  sklearn predict      gpr.predict(z[None, :]) as shipped (return_std=False): K(z, X) @ alpha_,
                       and also, in 1.2, an O(N^2) triangular solve whose result it discards
  sklearn K @ alpha    gpr.kernel_(z[None, :], X_train_) @ alpha_, the mean without that solve
and runs bench_predict (--benchmark_format=json, median of --repetitions runs) for gpcomp's
mean and mean + variance. Prints one table; targets: gpcomp mean >= 20x faster than sklearn
predict and >= 4x faster than K @ alpha. BLAS runs single-threaded (as gpcomp does) unless
--blas-threads says otherwise. Exit status 1 if a cross-check fails (timings never fail it).
"""
import base64
import argparse
import json
import os
import subprocess
import sys
import tempfile
import timeit


def parse_args():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bench", default=os.path.join(root, "build", "tools", "bench", "bench_predict"),
                   help="bench_predict binary (default: build/tools/bench/bench_predict)")
    p.add_argument("--sizes", default="500,1000,2000", help="training rows N, comma-separated")
    p.add_argument("--dims", default="21,3", help="input dimensions d, comma-separated")
    p.add_argument("--repetitions", type=int, default=5, help="repetitions of each measurement (median)")
    p.add_argument("--min-time", type=float, default=0.2, help="seconds per repetition")
    p.add_argument("--blas-threads", default="1", help="OPENBLAS/OMP/MKL threads for numpy")
    p.add_argument("--json", help="also write the table as JSON to this file")
    return p.parse_args()


ARGS = parse_args()
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = ARGS.blas_threads

import numpy as np  # noqa: E402  (after the thread settings)
import sklearn  # noqa: E402
from sklearn.gaussian_process import GaussianProcessRegressor  # noqa: E402
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel  # noqa: E402


def median_call_seconds(fn, repetitions, min_time):
    timer = timeit.Timer(fn)
    number, _ = timer.autorange()  # calls per run so that one run takes >= 0.2 s
    number = max(1, int(number * min_time / 0.2))
    runs = timer.repeat(repeat=repetitions, number=number)
    return float(np.median(runs)) / number


def doubles(value):
    """A model file's array: {"f64le_base64": ...} (version 3) or a list of numbers (1 and 2)."""
    if isinstance(value, dict):
        return np.frombuffer(base64.b64decode(value["f64le_base64"]), dtype="<f8").astype(float)
    return np.asarray(value, dtype=float)


def sklearn_model(model):
    """(gpr, z-transform, target mean/scale) rebuilt from a gpcomp model file (one SE-ARD output)."""
    ti = model["training_inputs"]
    z_train = doubles(ti["data"]).reshape(ti["rows"], ti["cols"])
    out = model["outputs"][0]
    if out["kernel"] != "se_ard":
        raise SystemExit(f"expected an se_ard model, found '{out['kernel']}'")
    theta = np.asarray(out["log_parameters"], dtype=float)
    d = z_train.shape[1]
    s2, length_scales, noise = np.exp(theta[0]), np.exp(theta[1:1 + d]), np.exp(theta[1 + d])
    jitter = float(out["jitter"])
    alpha = doubles(out["alpha"])
    # y = Ky alpha with Ky = s2 exp(-r2 / 2) + (noise + jitter) I: the standardised targets.
    scaled = z_train / length_scales
    sq = np.sum(scaled ** 2, axis=1)
    r2 = np.maximum(sq[:, None] + sq[None, :] - 2.0 * scaled @ scaled.T, 0.0)
    ky = s2 * np.exp(-0.5 * r2) + (noise + jitter) * np.eye(len(alpha))
    y = ky @ alpha
    kernel = (ConstantKernel(s2, constant_value_bounds="fixed") * RBF(length_scales, length_scale_bounds="fixed")
              + WhiteKernel(noise, noise_level_bounds="fixed"))
    gpr = GaussianProcessRegressor(kernel=kernel, alpha=jitter, optimizer=None, normalize_y=False)
    gpr.fit(z_train, y)
    alpha_error = float(np.max(np.abs(gpr.alpha_ - alpha)) / np.max(np.abs(alpha)))
    std = model["input_standardization"]
    return {
        "gpr": gpr,
        "mean": np.asarray(std["mean"], dtype=float),
        "scale": np.asarray(std["scale"], dtype=float),
        "target_mean": float(out["target_mean"]),
        "target_scale": float(out["target_scale"]),
        "alpha_error": alpha_error,
    }


def run_gpcomp_bench(sizes, dims):
    pattern = "^BM_PredictMean(Variance)?/N:({})/d:({})$".format("|".join(map(str, sizes)), "|".join(map(str, dims)))
    cmd = [ARGS.bench, f"--benchmark_filter={pattern}", "--benchmark_format=json",
           f"--benchmark_repetitions={ARGS.repetitions}", "--benchmark_report_aggregates_only=true",
           f"--benchmark_min_time={ARGS.min_time}"]
    print("running: " + " ".join(cmd), file=sys.stderr)
    report = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
    times = {}
    for b in report["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name, n, d = b["run_name"].split("/")
        times[(name, int(n.split(":")[1]), int(d.split(":")[1]))] = b["real_time"] * scale[b["time_unit"]]
    return times, report.get("context", {})


def main():
    sizes = [int(s) for s in ARGS.sizes.split(",")]
    dims = [int(s) for s in ARGS.dims.split(",")]
    if not os.access(ARGS.bench, os.X_OK):
        raise SystemExit(f"{ARGS.bench}: not found (build the bench_predict target, or pass --bench)")
    rows, ok = [], True
    with tempfile.TemporaryDirectory() as tmp:
        for d in dims:
            for n in sizes:
                path = os.path.join(tmp, f"model_{n}_{d}.json")
                exported = json.loads(subprocess.run(
                    [ARGS.bench, f"--export-model={path}", f"--rows={n}", f"--dims={d}"],
                    check=True, capture_output=True, text=True).stdout)
                with open(path) as f:
                    m = sklearn_model(json.load(f))
                os.remove(path)
                gpr = m["gpr"]
                z = ((np.asarray(exported["x"]) - m["mean"]) / m["scale"])[None, :]
                mean_s, std_s = gpr.predict(z, return_std=True)
                mean_sk = m["target_mean"] + m["target_scale"] * mean_s[0]
                var_sk = m["target_scale"] ** 2 * std_s[0] ** 2
                mean_gp, var_gp = exported["mean"][0], exported["observation_variance"][0]
                mean_err = abs(mean_sk - mean_gp) / (abs(mean_gp) + m["target_scale"])
                var_err = abs(var_sk - var_gp) / var_gp
                check = bool(m["alpha_error"] < 1e-6 and mean_err < 1e-8 and var_err < 1e-5)
                ok = ok and check
                x_train, alpha = gpr.X_train_, gpr.alpha_
                t_predict = median_call_seconds(lambda: gpr.predict(z), ARGS.repetitions, ARGS.min_time)
                t_kalpha = median_call_seconds(lambda: gpr.kernel_(z, x_train) @ alpha, ARGS.repetitions, ARGS.min_time)
                t_predict_std = median_call_seconds(lambda: gpr.predict(z, return_std=True), ARGS.repetitions,
                                                    ARGS.min_time)
                rows.append({"N": n, "d": d, "sklearn_predict_us": 1e6 * t_predict,
                             "sklearn_kalpha_us": 1e6 * t_kalpha, "sklearn_predict_std_us": 1e6 * t_predict_std,
                             "check": {"alpha_rel": m["alpha_error"], "mean_rel": mean_err, "var_rel": var_err,
                                       "ok": check}})
                print(f"N={n} d={d}: sklearn done (alpha rel err {m['alpha_error']:.1e}, mean {mean_err:.1e}, "
                      f"var {var_err:.1e})", file=sys.stderr)
    times, context = run_gpcomp_bench(sizes, dims)
    for r in rows:
        r["gpcomp_mean_us"] = times[("BM_PredictMean", r["N"], r["d"])]
        r["gpcomp_mean_variance_us"] = times[("BM_PredictMeanVariance", r["N"], r["d"])]
        r["speedup_vs_predict"] = r["sklearn_predict_us"] / r["gpcomp_mean_us"]
        r["speedup_vs_kalpha"] = r["sklearn_kalpha_us"] / r["gpcomp_mean_us"]
        r["speedup_variance_vs_predict_std"] = r["sklearn_predict_std_us"] / r["gpcomp_mean_variance_us"]

    print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}, BLAS threads {ARGS.blas_threads}; "
          f"bench_predict on {context.get('num_cpus', '?')} CPUs at {context.get('mhz_per_cpu', '?')} MHz; "
          f"median of {ARGS.repetitions}; times in us, single input")
    header = ("   N   d | gpcomp mean  mean+var | sk predict  sk K@alpha  sk pred+std | "
              "x predict (>=20)  x K@alpha (>=4)  var: x pred+std | check")
    print(header)
    print("-" * len(header))
    for r in rows:
        print(f"{r['N']:4d} {r['d']:3d} | {r['gpcomp_mean_us']:11.2f} {r['gpcomp_mean_variance_us']:9.1f} | "
              f"{r['sklearn_predict_us']:10.1f} {r['sklearn_kalpha_us']:11.1f} {r['sklearn_predict_std_us']:12.1f} | "
              f"{r['speedup_vs_predict']:11.1f} {'ok ' if r['speedup_vs_predict'] >= 20 else 'MISS'} "
              f"{r['speedup_vs_kalpha']:12.1f} {'ok ' if r['speedup_vs_kalpha'] >= 4 else 'MISS'} "
              f"{r['speedup_variance_vs_predict_std']:15.1f} | {'ok' if r['check']['ok'] else 'FAILED'}")
    if ARGS.json:
        with open(ARGS.json, "w") as f:
            json.dump({"rows": rows, "context": context, "sklearn": sklearn.__version__}, f, indent=1)
    if not ok:
        print("compare_sklearn_predict: scikit-learn and gpcomp disagree", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
