#!/usr/bin/python3
"""Golden values for explicit basis functions in the exact GP (Rasmussen & Williams sec. 2.7).

Writes tests/data/basis_golden.json (first argument overrides the path). A dense numpy
implementation, written from the book's equations and independent of the C++ code:

  y = h(z)^T beta + f(z) + noise,  f ~ GP(0, k_SE-ARD),  beta ~ N(0, B),  B = sd^2 I
  normal prior: y ~ N(0, C),  C = Ky + H B H^T          (eq. 2.43 with b = 0)
      LML = -1/2 y^T C^-1 y - 1/2 log|C| - N/2 log 2 pi
  vague prior (eq. 2.45): A = H^T Ky^-1 H,  C' = Ky^-1 H A^-1 H^T Ky^-1
      LML = -1/2 y^T Ky^-1 y + 1/2 y^T C' y - 1/2 log|Ky| - 1/2 log|A| - (N - p)/2 log 2 pi
  gradient in the log-hyperparameters: dense 1/2 tr((a a^T - P) dKy), P the precision of the
  total covariance (C^-1, or Ky^-1 - C' in the vague limit), a = P y; checked here against
  central differences of the LML before anything is written.
  prediction (eq. 2.42): mean = h*^T beta + k*^T Ky^-1 (y - H beta),
      var = k** - k*^T Ky^-1 k* + r^T A^-1 r,  r = h* - H^T Ky^-1 k*  (latent f + h^T beta),
      A = B^-1 + H^T Ky^-1 H; for the normal prior it is checked against a GP with kernel
      k + h^T B h.
Inputs z are used as they are (the C++ test passes them to ExactGp directly); the linear basis
is h(z) = [1, z_1, ..., z_d]. Hyperparameters are natural logs in gpcomp's order:
signal_variance, length_scale[0..d-1], noise_variance.

Run: /usr/bin/python3 tools/golden/make_basis_golden.py   (deterministic output)
"""
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def se_ard(a, b, theta):
    s2 = np.exp(theta[0])
    ell = np.exp(theta[1:1 + a.shape[1]])
    d2 = (((a[:, None, :] - b[None, :, :]) / ell) ** 2).sum(axis=2)
    return s2 * np.exp(-0.5 * d2)


def ky(z, theta):
    return se_ard(z, z, theta) + np.exp(theta[-1]) * np.eye(len(z))


def basis(z):
    return np.hstack([np.ones((len(z), 1)), z])


def lml(z, y, theta, prior, sd):
    n = len(y)
    k = ky(z, theta)
    h = basis(z)
    p = h.shape[1]
    if prior == "normal":
        c = k + sd ** 2 * h @ h.T
        _, logdet = np.linalg.slogdet(c)
        return -0.5 * y @ np.linalg.solve(c, y) - 0.5 * logdet - 0.5 * n * np.log(2 * np.pi)
    kinv = np.linalg.inv(k)
    a = h.T @ kinv @ h
    cprime = kinv @ h @ np.linalg.inv(a) @ h.T @ kinv
    _, logdet_k = np.linalg.slogdet(k)
    _, logdet_a = np.linalg.slogdet(a)
    return (-0.5 * y @ kinv @ y + 0.5 * y @ cprime @ y - 0.5 * logdet_k - 0.5 * logdet_a
            - 0.5 * (n - p) * np.log(2 * np.pi))


def precision(z, theta, prior, sd):
    k = ky(z, theta)
    h = basis(z)
    if prior == "normal":
        return np.linalg.inv(k + sd ** 2 * h @ h.T)
    kinv = np.linalg.inv(k)
    a = h.T @ kinv @ h
    return kinv - kinv @ h @ np.linalg.inv(a) @ h.T @ kinv


def dky(z, theta):
    """dKy/dtheta_j for every log-hyperparameter."""
    k = se_ard(z, z, theta)
    out = [k.copy()]
    for i in range(z.shape[1]):
        ell2 = np.exp(2 * theta[1 + i])
        out.append(k * (z[:, None, i] - z[None, :, i]) ** 2 / ell2)
    out.append(np.exp(theta[-1]) * np.eye(len(z)))
    return out


def gradient(z, y, theta, prior, sd):
    p = precision(z, theta, prior, sd)
    a = p @ y
    w = np.outer(a, a) - p
    return np.array([0.5 * np.sum(w * d) for d in dky(z, theta)])


def predict(z, y, zs, theta, prior, sd):
    k = ky(z, theta)
    kinv = np.linalg.inv(k)
    h = basis(z)
    hs = basis(zs)
    ks = se_ard(z, zs, theta)
    a = h.T @ kinv @ h
    if prior == "normal":
        a = a + np.eye(h.shape[1]) / sd ** 2
    ainv = np.linalg.inv(a)
    beta = ainv @ h.T @ kinv @ y
    mean = hs @ beta + ks.T @ kinv @ (y - h @ beta)
    r = hs.T - h.T @ kinv @ ks
    var = np.exp(theta[0]) - np.einsum("ij,ij->j", ks, kinv @ ks) + np.einsum("ij,ij->j", r, ainv @ r)
    return beta, ainv, mean, var


def main():
    out_path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "tests", "data", "basis_golden.json")
    rng = np.random.default_rng(13)
    n, d = 30, 2
    z = rng.uniform(-1.5, 1.5, size=(n, d))
    y = 0.8 + 1.3 * z[:, 0] - 0.6 * z[:, 1] + 0.4 * np.sin(2.0 * z[:, 0]) + 0.05 * rng.standard_normal(n)
    zs = rng.uniform(-3.0, 3.0, size=(5, d))  # partly outside the data: the basis extrapolates
    theta = np.log([0.5, 0.7, 1.2, 0.01])
    cases = []
    for prior, sd in (("normal", 2.0), ("vague", 0.0)):
        value = lml(z, y, theta, prior, sd)
        grad = gradient(z, y, theta, prior, sd)
        step = 1e-6
        fd = np.array([(lml(z, y, theta + step * e, prior, sd) - lml(z, y, theta - step * e, prior, sd)) / (2 * step)
                       for e in np.eye(len(theta))])
        assert np.allclose(grad, fd, rtol=1e-6, atol=1e-6), (prior, grad, fd)
        beta, cov, mean, var = predict(z, y, zs, theta, prior, sd)
        if prior == "normal":
            # The same model as a GP with kernel k + sd^2 h^T h.
            kb = ky(z, theta) + sd ** 2 * basis(z) @ basis(z).T
            ksb = se_ard(z, zs, theta) + sd ** 2 * basis(z) @ basis(zs).T
            mean_b = ksb.T @ np.linalg.solve(kb, y)
            var_b = (np.exp(theta[0]) + sd ** 2 * (basis(zs) ** 2).sum(axis=1)
                     - np.einsum("ij,ij->j", ksb, np.linalg.solve(kb, ksb)))
            assert np.allclose(mean, mean_b, rtol=1e-9, atol=1e-9) and np.allclose(var, var_b, rtol=1e-7, atol=1e-9)
        cases.append({"prior": prior, "sd": sd, "lml": value, "gradient": grad.tolist(),
                      "beta_mean": beta.tolist(), "beta_covariance": cov.tolist(),
                      "mean": mean.tolist(), "latent_variance": var.tolist()})
    doc = {"about": "tools/golden/make_basis_golden.py: dense R&W eq. 2.42-2.45, se_ard, linear basis [1, z]",
           "numpy": np.__version__, "inputs": z.tolist(), "targets": y.tolist(), "test_inputs": zs.tolist(),
           "kernel": "se_ard", "log_parameters": theta.tolist(), "cases": cases}
    with open(out_path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
