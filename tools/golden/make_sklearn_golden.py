#!/usr/bin/python3
"""Generate golden reference values for the gpcomp C++ tests with scikit-learn.

Writes tests/data/sklearn_golden.json (path relative to the repository root;
override with the first command-line argument).  The C++ tests only read that
JSON file; they never run Python.

Conventions reproduced here (they are those of the C++ side):
  * Inputs: the raw X is stored; the C++ code standardises each column with
    z = (x - mean) / std using the POPULATION std (ddof=0).  This script does
    the same and hands the standardised Xs to scikit-learn.
  * Outputs: scikit-learn's normalize_y=True (mean, population std).  The log
    marginal likelihood (LML) and its gradient are those of
    GaussianProcessRegressor.log_marginal_likelihood(theta, eval_gradient=True),
    i.e. of the NORMALISED y (no Jacobian term for the scaling).
  * Hyperparameters are natural logs, in C++ order: for each leaf kernel
    signal_variance, then length_scale[0..d-1] (ARD) or length_scale
    (isotropic), then alpha (rational quadratic only); the linear kernel has
    signal_variance, offset.  noise_variance is always last.
  * GaussianProcessRegressor(alpha=0.0): the only noise is the WhiteKernel.

Run:  /usr/bin/python3 tools/golden/make_sklearn_golden.py
The output is deterministic: running it twice gives a byte-identical file.
"""

import json
import os
import sys

import numpy as np
import sklearn
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import (
    RBF,
    ConstantKernel,
    DotProduct,
    Matern,
    RationalQuadratic,
    WhiteKernel,
)

SEED = 20240611          # fixed seed for the data set and the test inputs
N_TRAIN = 40
N_TEST = 5
NOISE_SD = 0.05          # sd of the noise added to the synthetic output
FD_STEP = 1e-5           # central finite-difference step in log space
FD_RTOL = 1e-5           # relative tolerance of the gradient check
FD_ATOL = 1e-7           # absolute floor for near-zero gradient components

REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DEFAULT_OUT = os.path.join(REPO_ROOT, "tests", "data", "sklearn_golden.json")

# Fixed, deliberately non-optimal hyperparameters (natural units) so that the
# LML gradients are clearly non-zero.
LENGTH_SCALES = [0.7, 1.3, 2.0]
SIGNAL_VARIANCE = 1.5
NOISE_VARIANCE = 0.05


# --------------------------------------------------------------------------
# Data
# --------------------------------------------------------------------------
def make_dataset(rng):
    """Raw inputs in [-2,2] x [0,5] x [-1,1] and a smooth nonlinear output
    with non-zero mean and non-unit scale (so normalize_y matters)."""
    lo = np.array([-2.0, 0.0, -1.0])
    hi = np.array([2.0, 5.0, 1.0])

    def draw(n):
        return lo + (hi - lo) * rng.uniform(size=(n, 3))

    def f(X):
        # mean ~ 5.8, std ~ 2.5: both normalize_y shifts and scalings matter
        return (3.0
                + 5.0 * np.sin(X[:, 0]) * np.cos(0.6 * X[:, 1])
                + 2.0 * X[:, 2] ** 2
                + 0.75 * X[:, 1])

    X = draw(N_TRAIN)
    y = f(X) + NOISE_SD * rng.standard_normal(N_TRAIN)
    X_test = draw(N_TEST)
    return X, y, X_test


def standardise(X, mean, std):
    """Column-wise z-score with the training mean and population std."""
    return (X - mean) / std


# --------------------------------------------------------------------------
# Kernel builders.  Each leaf builder returns
#   (sklearn kernel, our parameter names, our log parameters,
#    expected sklearn hyperparameter names (in sklearn's theta order),
#    perm, factors)
# where sklearn_theta[j] = factors[j] * our_log_params[perm[j]].
#  * perm: sklearn orders a leaf's hyperparameters ALPHABETICALLY by name
#    (Kernel.hyperparameters iterates dir(self)), so RationalQuadratic's
#    theta is [log alpha, log length_scale] -- the reverse of ours.
#  * factors: 1 except for the linear kernel's offset: DotProduct(sigma_0)
#    gives sigma_0^2 + x.x', so offset = sigma_0^2, log sigma_0 = 0.5 log offset.
# --------------------------------------------------------------------------
def leaf_stationary(kind, signal_variance, length_scale, rq_alpha=None):
    if kind == "se_ard":
        base = RBF(length_scale=list(length_scale))
    elif kind == "matern12_ard":
        base = Matern(length_scale=list(length_scale), nu=0.5)
    elif kind == "matern32_ard":
        base = Matern(length_scale=list(length_scale), nu=1.5)
    elif kind == "matern52_ard":
        base = Matern(length_scale=list(length_scale), nu=2.5)
    elif kind == "rq":
        base = RationalQuadratic(length_scale=length_scale, alpha=rq_alpha)
    else:
        raise ValueError(kind)
    kernel = ConstantKernel(signal_variance) * base
    if kind == "rq":
        names = ["signal_variance", "length_scale", "alpha"]
        values = [signal_variance, length_scale, rq_alpha]
        sk_names = ["constant_value", "alpha", "length_scale"]
        perm = [0, 2, 1]
    else:
        names = ["signal_variance"] + [
            "length_scale[%d]" % i for i in range(len(length_scale))]
        values = [signal_variance] + list(length_scale)
        sk_names = ["constant_value"] + ["length_scale"] * len(length_scale)
        perm = list(range(len(names)))
    return kernel, names, list(np.log(values)), sk_names, perm, [1.0] * len(names)


def leaf_linear(signal_variance, offset):
    # ConstantKernel(c) * DotProduct(sigma_0) = c * (sigma_0^2 + x.x')
    kernel = ConstantKernel(signal_variance) * DotProduct(sigma_0=np.sqrt(offset))
    names = ["signal_variance", "offset"]
    values = [signal_variance, offset]
    sk_names = ["constant_value", "sigma_0"]
    return kernel, names, list(np.log(values)), sk_names, [0, 1], [1.0, 0.5]


def with_noise(spec, leaves, combine):
    """Combine leaves (left to right) with '+' or '*' and add WhiteKernel.
    sklearn's Sum/Product theta is k1.theta followed by k2.theta, so leaves
    stay in order and the noise comes last; only the within-leaf
    permutation (perm, shifted by the leaf's offset) is needed."""
    kernel = None
    names, logp, sk_names, perm, factors = [], [], [], [], []
    for k, n, p, s, pm, f in leaves:
        if kernel is None:
            kernel = k
        else:
            kernel = (kernel + k) if combine == "+" else (kernel * k)
        perm += [len(names) + i for i in pm]
        names += n
        logp += p
        sk_names += s
        factors += f
    kernel = kernel + WhiteKernel(noise_level=NOISE_VARIANCE)
    perm.append(len(names))
    names.append("noise_variance")
    logp.append(float(np.log(NOISE_VARIANCE)))
    sk_names.append("noise_level")
    factors.append(1.0)
    return dict(spec=spec, kernel=kernel, names=names,
                log_params=np.array(logp, dtype=float),
                sk_names=sk_names, perm=np.array(perm), factors=np.array(factors))


def build_cases():
    se = lambda: leaf_stationary("se_ard", SIGNAL_VARIANCE, LENGTH_SCALES)
    return [
        with_noise("se_ard", [se()], "+"),
        with_noise("matern12_ard",
                   [leaf_stationary("matern12_ard", SIGNAL_VARIANCE, LENGTH_SCALES)], "+"),
        with_noise("matern32_ard",
                   [leaf_stationary("matern32_ard", SIGNAL_VARIANCE, LENGTH_SCALES)], "+"),
        with_noise("matern52_ard",
                   [leaf_stationary("matern52_ard", SIGNAL_VARIANCE, LENGTH_SCALES)], "+"),
        with_noise("rq", [leaf_stationary("rq", SIGNAL_VARIANCE, 1.1, rq_alpha=0.8)], "+"),
        with_noise("se_ard + linear", [se(), leaf_linear(0.3, 0.5)], "+"),
        with_noise("se_ard * linear", [se(), leaf_linear(0.4, 1.2)], "*"),
    ]


# --------------------------------------------------------------------------
# Checks
# --------------------------------------------------------------------------
def check_theta_order(case, kernel):
    """sklearn's theta must list the leaves left to right, noise last, so that
    it lines up (after the offset conversion) with our parameter order."""
    sk = []
    for hp in kernel.hyperparameters:
        assert not hp.fixed, hp
        sk += [hp.name.split("__")[-1]] * hp.n_elements
    assert sk == case["sk_names"], (case["spec"], sk, case["sk_names"])


def fd_gradient(gp, theta):
    g = np.empty_like(theta)
    for i in range(theta.size):
        tp, tm = theta.copy(), theta.copy()
        tp[i] += FD_STEP
        tm[i] -= FD_STEP
        g[i] = (gp.log_marginal_likelihood(tp, eval_gradient=False)
                - gp.log_marginal_likelihood(tm, eval_gradient=False)) / (2 * FD_STEP)
    return g


def assert_close(what, analytic, numeric):
    err = np.abs(analytic - numeric)
    tol = FD_RTOL * np.abs(analytic) + FD_ATOL
    assert np.all(err <= tol), (what, analytic, numeric, err)


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------
def main():
    out_path = sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT
    rng = np.random.default_rng(SEED)
    X, y, X_test = make_dataset(rng)

    x_mean = X.mean(axis=0)
    x_std = X.std(axis=0, ddof=0)          # population std, as in C++
    Xs = standardise(X, x_mean, x_std)
    Xs_test = standardise(X_test, x_mean, x_std)

    cases_json = []
    for case in build_cases():
        # Our log parameters -> sklearn theta (permute within RQ, rescale offset).
        theta_sk = case["factors"] * case["log_params"][case["perm"]]
        kernel = case["kernel"].clone_with_theta(theta_sk)
        check_theta_order(case, kernel)
        assert np.allclose(kernel.theta, theta_sk, rtol=0, atol=1e-14)

        # optimizer=None: fit() only stores data / normalises y, keeping the
        # hyperparameters exactly as given.
        gp = GaussianProcessRegressor(kernel=kernel, alpha=0.0, optimizer=None,
                                      normalize_y=True)
        gp.fit(Xs, y)
        lml, grad_sk = gp.log_marginal_likelihood(theta_sk, eval_gradient=True)

        # Trustworthiness: analytic gradient vs central finite difference.
        assert_close(case["spec"], grad_sk, fd_gradient(gp, theta_sk))

        # Chain rule back to our order: d/d(our[perm[j]]) = factors[j] * grad_sk[j].
        grad_ours = np.empty_like(grad_sk)
        grad_ours[case["perm"]] = case["factors"] * grad_sk

        # Check the conversion too: finite difference directly in OUR
        # parametrisation, mapped through perm/factors to sklearn's theta.
        def lml_ours(p, case=case, gp=gp):
            return gp.log_marginal_likelihood(case["factors"] * p[case["perm"]],
                                              eval_gradient=False)
        fd_ours = np.empty_like(grad_ours)
        for i in range(fd_ours.size):
            pp, pm = case["log_params"].copy(), case["log_params"].copy()
            pp[i] += FD_STEP
            pm[i] -= FD_STEP
            fd_ours[i] = (lml_ours(pp) - lml_ours(pm)) / (2 * FD_STEP)
        assert_close(case["spec"] + " (our parametrisation)", grad_ours, fd_ours)

        mean, std = gp.predict(Xs_test, return_std=True)
        cases_json.append({
            "kernel": case["spec"],
            "parameter_names": case["names"],
            "log_parameters": [float(v) for v in case["log_params"]],
            "sklearn_kernel": repr(kernel),
            "sklearn_theta": [float(v) for v in theta_sk],
            "log_marginal_likelihood": float(lml),
            "gradient": [float(v) for v in grad_ours],
            "test_inputs": X_test.tolist(),
            "predictive_mean": [float(v) for v in mean],
            "rational_quadratic": "sklearn orders a leaf's hyperparameters alphabetically, so "
                                  "RationalQuadratic's theta is [log alpha, log length_scale]; "
                                  "log_parameters/gradient here are in OUR order "
                                  "[signal_variance, length_scale, alpha]; sklearn_theta is in "
                                  "sklearn's order",
            "composition": "sklearn Sum/Product theta = k1.theta then k2.theta: leaves left to "
                           "right, WhiteKernel noise last, same as ours",
            "predictive_std": [float(v) for v in std],
        })

    # ---- Full sklearn fit of se_ard (ConstantKernel * RBF(ARD) + WhiteKernel)
    bounds = {
        "signal_variance": [1e-3, 1e3],
        "length_scale": [1e-2, 1e2],
        "noise_variance": [1e-6, 1e1],
    }
    opt_kernel = (ConstantKernel(1.0, constant_value_bounds=tuple(bounds["signal_variance"]))
                  * RBF(length_scale=[1.0] * X.shape[1],
                        length_scale_bounds=tuple(bounds["length_scale"]))
                  + WhiteKernel(0.1, noise_level_bounds=tuple(bounds["noise_variance"])))
    gp = GaussianProcessRegressor(kernel=opt_kernel, alpha=0.0, normalize_y=True,
                                  n_restarts_optimizer=5, random_state=0)
    gp.fit(Xs, y)
    theta_opt = gp.kernel_.theta
    lml_opt, grad_opt = gp.log_marginal_likelihood(theta_opt, eval_gradient=True)
    assert np.isclose(lml_opt, gp.log_marginal_likelihood_value_, rtol=1e-12)
    opt_names = (["signal_variance"]
                 + ["length_scale[%d]" % i for i in range(X.shape[1])]
                 + ["noise_variance"])
    bounds_natural = {"signal_variance": bounds["signal_variance"]}
    for i in range(X.shape[1]):
        bounds_natural["length_scale[%d]" % i] = bounds["length_scale"]
    bounds_natural["noise_variance"] = bounds["noise_variance"]
    at_bound = [bool(np.isclose(t, np.log(bounds_natural[n][0]))
                     or np.isclose(t, np.log(bounds_natural[n][1])))
                for n, t in zip(opt_names, theta_opt)]

    result = {
        "generator": "tools/golden/make_sklearn_golden.py",
        "sklearn_version": sklearn.__version__,
        "numpy_version": np.__version__,
        "conventions": {
            "input_standardisation": "z = (x - mean) / std per column, population std (ddof=0); "
                                     "raw inputs are stored, mean/std are given in dataset",
            "output_normalisation": "sklearn normalize_y=True (mean, population std); LML and "
                                    "gradient are of the normalised y; predictive mean/std are "
                                    "in the user units of y",
            "parameters": "natural log; per leaf: signal_variance, length_scale[0..d-1] or "
                          "length_scale, alpha (rq); linear: signal_variance, offset; "
                          "noise_variance last; leaves left to right",
            "linear_kernel": "k = signal_variance * (x.x' + offset) = ConstantKernel(c) * "
                             "DotProduct(sigma_0) with offset = sigma_0^2; log offset = "
                             "2 log sigma_0; gradient w.r.t. log offset = 0.5 * sklearn "
                             "gradient w.r.t. log sigma_0 (already converted here)",
            "predictive_std": "sklearn predict(return_std=True): includes the WhiteKernel "
                              "noise variance (std of a noisy observation, not of latent f)",
            "gpr_alpha": 0.0,
            "kernels": "se: exp(-r^2/2); matern12: exp(-r); matern32: (1+sqrt3 r)exp(-sqrt3 r); matern52: "
                       "(1+sqrt5 r+5r^2/3)exp(-sqrt5 r); rq: (1+r^2/(2 alpha))^-alpha; "
                       "r = scaled distance |(x-x')/l|",
            "gradient_check": "analytic sklearn gradient vs central finite difference "
                              "(step %g in log space): |g-fd| <= %g*|g| + %g"
                              % (FD_STEP, FD_RTOL, FD_ATOL),
        },
        "dataset": {
            "seed": SEED,
            "inputs": X.tolist(),
            "output": [float(v) for v in y],
            "input_mean": [float(v) for v in x_mean],
            "input_std": [float(v) for v in x_std],
            "output_mean": float(np.mean(y)),
            "output_std": float(np.std(y, ddof=0)),
        },
        "cases": cases_json,
        "optimum": {
            "kernel": "se_ard",
            "sklearn_kernel": repr(gp.kernel_),
            "initial_natural": {"signal_variance": 1.0, "length_scale": 1.0,
                                "noise_variance": 0.1},
            "n_restarts_optimizer": 5,
            "random_state": 0,
            "parameter_names": opt_names,
            "log_parameters": [float(v) for v in theta_opt],
            "log_marginal_likelihood": float(gp.log_marginal_likelihood_value_),
            "gradient": [float(v) for v in grad_opt],
            "at_bound": at_bound,
            "bounds_natural": bounds_natural,
        },
    }

    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    with open(out_path, "w") as fh:
        json.dump(result, fh, indent=1)
        fh.write("\n")
    print("wrote %s (%d cases)" % (out_path, len(cases_json)))


if __name__ == "__main__":
    main()
