"""gpcomp.LocalGp: one expert agrees with a numpy exact GP (R&W Algorithm 2.1) on the points it
keeps after the oldest were dropped; the experts start as the frozen model; bad input raises."""
import json

import numpy as np
import pytest

import gpcomp
from conftest import SOURCE_DIR

MODEL = SOURCE_DIR / "tests" / "data" / "c_api_model.json"  # exact SE-ARD, 3 inputs, 2 outputs, 40 rows


def numpy_gp(document, Z_raw, Y_raw, X):
    """Mean and latent std of each output of an exact GP on (Z_raw, Y_raw) at the file's hyperparameters."""
    s = document["input_standardization"]
    mean, scale = np.asarray(s["mean"]), np.asarray(s["scale"])
    Z, z = (Z_raw - mean) / scale, (X - mean) / scale
    means, stds = [], []
    for o, out in enumerate(document["outputs"]):
        h = dict(zip(out["parameter_names"], np.exp(out["log_parameters"])))
        ls = np.array([h[f"length_scale[{k}]"] for k in range(Z.shape[1])])
        k = lambda a, b: h["signal_variance"] * np.exp(-0.5 * (((a[:, None, :] - b[None, :, :]) / ls) ** 2).sum(axis=2))
        K = k(Z, Z) + (h["noise_variance"] + out["jitter"]) * np.eye(len(Z))
        y = (Y_raw[:, o] - out["target_mean"]) / out["target_scale"]
        k_star = k(z, Z)
        means.append(out["target_mean"] + out["target_scale"] * k_star @ np.linalg.solve(K, y))
        latent = h["signal_variance"] - np.einsum("ij,ji->i", k_star, np.linalg.solve(K, k_star.T))
        stds.append(out["target_scale"] * np.sqrt(latent))
    return np.column_stack(means), np.column_stack(stds)


@pytest.fixture(scope="module")
def model():
    return gpcomp.load_model(MODEL)


def stream(rows, seed):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(rows, 3))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1], np.cos(X[:, 2]) - 0.5 * X[:, 0]]) + 0.05 * rng.normal(size=(rows, 2))
    return X, Y


def test_starts_as_the_frozen_model(model):
    local = gpcomp.LocalGp(model, expert_size=40)
    assert local.size == 40 and local.experts == 1
    X, _ = stream(30, 1)
    mean, std = local.predict(X, return_std=True)
    frozen_mean, frozen_std = model.predict(X, return_std=True)
    np.testing.assert_allclose(mean, frozen_mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(std, frozen_std, rtol=1e-8, atol=1e-9)


def test_one_expert_matches_numpy_on_the_points_it_keeps(model):
    local = gpcomp.LocalGp(model, expert_size=60, max_points=60, max_experts=1)
    X, Y = stream(500, 2)
    assert local.add(X, Y) == {"added": 500, "skipped": 0, "rejected": 0, "bad_input": 0}
    assert local.size == 60
    assert local.counts["dropped"] == 40 + 500 - 60
    document = json.loads(MODEL.read_text())
    test, _ = stream(25, 3)
    mean, std = local.predict(test, return_std=True)
    expected_mean, expected_std = numpy_gp(document, X[-60:], Y[-60:], test)
    # The fixture's signal-to-noise ratio (up to 2e7) leaves numpy's dense solve about 1e-8 of rounding.
    np.testing.assert_allclose(mean, expected_mean, rtol=0, atol=1e-6)
    np.testing.assert_allclose(std, expected_std, rtol=0, atol=1e-6)


def test_splits_and_keeps_the_pool_bound(model):
    local = gpcomp.LocalGp(model, expert_size=20, max_points=100, trigger="error", kappa=0.5)
    X, Y = stream(2000, 4)
    counts = local.add(X, Y)
    assert counts["added"] + counts["skipped"] == 2000
    assert local.size <= 100 and local.experts == 5
    assert local.counts["splits"] == 4
    assert local.kept_bytes <= local.pool_bytes


def test_bad_input_raises(model):
    local = gpcomp.LocalGp(model)
    with pytest.raises(gpcomp.errors.UsageError, match="expert_size"):
        gpcomp.LocalGp(model, expert_size=0)
    with pytest.raises(gpcomp.errors.UsageError, match="trigger must be"):
        gpcomp.LocalGp(model, trigger="sometimes")
    with pytest.raises(gpcomp.errors.UsageError, match="kind must be"):
        gpcomp.LocalGp(model, kind="both")
    with pytest.raises(gpcomp.errors.UsageError, match="same rows"):
        local.add(np.zeros((3, 3)), np.zeros((2, 2)))
    X = np.zeros((3, 3))
    X[1, 2] = np.nan
    with pytest.raises(gpcomp.Error, match="X row 1"):
        local.predict(X)
    assert local.add(X, np.zeros((3, 2)))["bad_input"] == 1
