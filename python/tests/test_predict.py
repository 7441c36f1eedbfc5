"""gpcomp.Predictor: agrees with a numpy reimplementation of R&W Algorithm 2.1 on the model
file's own numbers, whatever the layout of X or the thread count; bad input raises."""
import base64
import threading

import numpy as np
import pytest

import gpcomp
from conftest import SOURCE_DIR

MODEL = SOURCE_DIR / "tests" / "data" / "c_api_model.json"  # exact SE-ARD, 3 inputs, 2 outputs


def f64(member):
    if isinstance(member, dict) and "f64le_base64" in member:
        return np.frombuffer(base64.b64decode(member["f64le_base64"]), dtype="<f8")
    return np.asarray(member, dtype=np.float64)


def numpy_prediction(document, X, observation):
    """Mean and variance of each output from the file: mean = m + s k*^T alpha, var = s^2 (k** - |L^-1 k*|^2)."""
    t = document["training_inputs"]
    Z = f64(t["data"]).reshape(t["rows"], t["cols"])
    z = (X - np.asarray(document["input_standardization"]["mean"])) / np.asarray(document["input_standardization"]["scale"])
    means, variances = [], []
    for out in document["outputs"]:
        assert out["kernel"] == "se_ard"
        h = dict(zip(out["parameter_names"], np.exp(out["log_parameters"])))  # the file's rule
        ls = np.array([h[f"length_scale[{k}]"] for k in range(Z.shape[1])])
        sq = (((z[:, None, :] - Z[None, :, :]) / ls) ** 2).sum(axis=2)
        k_star = h["signal_variance"] * np.exp(-0.5 * sq)
        means.append(out["target_mean"] + out["target_scale"] * k_star @ f64(out["alpha"]))
        n = out["cholesky"]["n"]
        L = np.zeros((n, n))
        L[np.tril_indices(n)] = f64(out["cholesky"]["packed_lower"])
        v = np.linalg.solve(L, k_star.T)
        latent = h["signal_variance"] - (v ** 2).sum(axis=0)
        variances.append(out["target_scale"] ** 2 * (latent + (h["noise_variance"] if observation else 0.0)))
    return np.column_stack(means), np.column_stack(variances)


@pytest.fixture(scope="module")
def model_and_document():
    import json

    return gpcomp.load_model(MODEL), json.loads(MODEL.read_text())


def test_matches_numpy(model_and_document):
    model, document = model_and_document
    X = np.random.default_rng(1).normal(size=(300, 3))
    for kind in ("latent", "observation"):
        mean, std = model.predict(X, return_std=True, kind=kind)
        ref_mean, ref_var = numpy_prediction(document, X, kind == "observation")
        # alpha is large (a long length scale, a large signal variance): k*^T alpha cancels, and
        # numpy sums in another order.
        np.testing.assert_allclose(mean, ref_mean, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(std ** 2, ref_var, rtol=1e-6, atol=1e-10)
    latent = model.predict(X, return_std=True)[1]
    observation = model.predict(X, return_std=True, kind="observation")[1]
    assert (observation > latent).all()


def test_layouts_dtypes_threads_agree(model_and_document):
    model, _ = model_and_document
    X = np.random.default_rng(2).normal(size=(2000, 3))
    one = gpcomp.Predictor(model, threads=1).predict(X, return_std=True)
    many = gpcomp.Predictor(model, threads=3).predict(X, return_std=True)
    fortran = gpcomp.Predictor(model, threads=2).predict(np.asfortranarray(X), return_std=True)
    wide = np.zeros((2000, 6))
    wide[:, ::2] = X
    strided = gpcomp.Predictor(model).predict(wide[:, ::2], return_std=True)  # a non-contiguous view
    for other in (many, fortran, strided):
        assert all(np.array_equal(a, b) for a, b in zip(one, other))
    rows = np.vstack([model.predict(X[i:i + 1]) for i in range(0, 2000, 97)])
    assert np.array_equal(rows, one[0][::97])
    as_float32 = model.predict(X.astype(np.float32))
    assert np.array_equal(as_float32, model.predict(X.astype(np.float32).astype(np.float64)))
    assert model.predict(X[:0]).shape == (0, 2)


def test_a_c_contiguous_array_is_read_in_place(model_and_document):
    # numpy reports its allocations to tracemalloc: a copy of X would show in the peak.
    import tracemalloc

    model, _ = model_and_document
    X = np.random.default_rng(5).normal(size=(200_000, 3))  # 4.8 MB
    predictor = gpcomp.Predictor(model, threads=1)
    predictor.predict(X[:10])
    peaks = {}
    for name, layout in (("c", X), ("fortran", np.asfortranarray(X))):
        tracemalloc.start()
        predictor.predict(layout)
        peaks[name] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    means = X.shape[0] * 2 * 8  # the result, 3.2 MB
    assert peaks["c"] < means + X.nbytes // 10, peaks
    assert peaks["fortran"] >= means + X.nbytes, peaks  # converted once: the copy shows


def test_shared_between_python_threads(model_and_document):
    model, _ = model_and_document
    predictor = gpcomp.Predictor(model, threads=2)
    X = np.random.default_rng(3).normal(size=(1500, 3))
    expected = predictor.predict(X, return_std=True)
    results = [None] * 4

    def work(i):
        results[i] = predictor.predict(X, return_std=True)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert all(np.array_equal(a, b) for a, b in zip(expected, r))


def test_bad_input_raises(model_and_document):
    model, _ = model_and_document
    X = np.zeros((10, 3))
    with pytest.raises(gpcomp.errors.UsageError, match="X has 2 columns; the model takes 3 inputs"):
        model.predict(X[:, :2])
    with pytest.raises(gpcomp.errors.UsageError, match="2-D"):
        model.predict(X[0])
    bad = X.copy()
    bad[3, 1] = np.inf
    with pytest.raises(gpcomp.errors.NonFiniteError, match="X row 3"):
        model.predict(bad)
    with pytest.raises(ValueError, match="kind"):
        model.predict(X, kind="noisy")
    with pytest.raises(ValueError, match="threads"):
        gpcomp.Predictor(model, threads=-1)
    with pytest.raises(ValueError, match="threads"):
        gpcomp.Predictor(model, threads=100_000)
    with pytest.raises(gpcomp.errors.UsageError, match="gpcomp.Model"):
        gpcomp.Predictor(object())


def test_one_version_everywhere():
    # The package's version is the CMake project's (gpcomp::version(), what --version and a model's
    # provenance say); pip installs it under the pyproject's, which must be the same.
    import re
    cmake = re.search(r"project\(gpcomp VERSION ([0-9.]+)", (SOURCE_DIR / "CMakeLists.txt").read_text()).group(1)
    pyproject = re.search(r'^version = "([0-9.]+)"', (SOURCE_DIR / "python" / "pyproject.toml").read_text(), re.M).group(1)
    assert gpcomp.__version__ == cmake == pyproject
    X = np.random.default_rng(0).standard_normal((20, 1))
    assert gpcomp.fit(X, X[:, 0], restarts=0).to_dict()["provenance"]["tool"] == f"gpcomp-python {cmake}"
