"""gpcomp.metrics, gpcomp.cross_validate and gpcomp.residuals: gp-eval's formulas, gp-cv's
ranking and gp-residual's table from arrays."""
import json
import math

import numpy as np
import pytest

import gpcomp
from conftest import SOURCE_DIR, read_csv, run_tool


def test_metrics_formulas():
    rng = np.random.default_rng(4)
    y = rng.normal(size=200)
    mean = y + rng.normal(scale=0.3, size=200)
    std = np.full(200, 0.3)
    [m] = gpcomp.metrics(y, mean, std, training_mean=[0.1], training_variance=[1.2])
    e = y - mean
    assert m["count"] == 200
    assert math.isclose(m["rmse"], np.sqrt((e ** 2).mean()), rel_tol=1e-13)
    assert math.isclose(m["mae"], np.abs(e).mean(), rel_tol=1e-13)
    assert math.isclose(m["smse"], (e ** 2).mean() / y.var(), rel_tol=1e-12)
    nlpd = (0.5 * np.log(2 * np.pi * std ** 2) + e ** 2 / (2 * std ** 2)).mean()
    assert math.isclose(m["nlpd"], nlpd, rel_tol=1e-12)
    trivial = 0.5 * np.log(2 * np.pi * 1.2) + (y - 0.1) ** 2 / (2 * 1.2)
    assert math.isclose(m["msll"], nlpd - trivial.mean(), rel_tol=1e-12)
    assert m["coverage_1sigma"] == (np.abs(e) <= std).mean()
    two = gpcomp.metrics(np.column_stack([y, 2 * y]), np.column_stack([mean, 2 * mean]), names=["a", "b"])
    assert [t["name"] for t in two] == ["a", "b"] and two[0]["nlpd"] is None
    with pytest.raises(gpcomp.errors.UsageError, match="shape"):
        gpcomp.metrics(y, mean[:-1])
    with pytest.raises(gpcomp.errors.BadParameterError):
        gpcomp.metrics(y, mean, np.zeros(200))
    with pytest.raises(gpcomp.errors.UsageError, match="std must have y's shape"):
        gpcomp.metrics(y, mean, std[:-1])
    with pytest.raises(gpcomp.errors.UsageError, match="go together"):
        gpcomp.metrics(y, mean, std, training_mean=[0.0])
    with pytest.raises(gpcomp.errors.UsageError, match="one value per output"):
        gpcomp.metrics(y, mean, std, training_mean=[0.0, 1.0], training_variance=[1.0, 1.0])
    with pytest.raises(gpcomp.errors.UsageError, match="one name per output"):
        gpcomp.metrics(y, mean, names=["a", "b"])


def test_cross_validate_is_gp_cvs_ranking(pendulum):
    X, y, path = pendulum
    kernels = "se_ard;matern52_ard"
    tool = json.loads(run_tool("gp-cv", "--data", path, "--kernel", kernels, "--folds", "3", "--restarts", "0",
                               "--loo", "--json", "--quiet"))
    result = gpcomp.cross_validate(X, y, kernels=kernels, folds=3, restarts=0, loo=True,
                                   input_names=["q_1", "dq_1", "ddq_1"], output_names=["residual_1"])
    assert result["kernels"] == tool["kernels"]
    assert result["best"] == tool["best"] and result["fold_sizes"] == tool["fold_sizes"]
    assert result["best_model"].kernels == [tool["best"]]
    groups = np.repeat(np.arange(5), 100)
    by_run = gpcomp.cross_validate(X, y, kernels=["se_ard"], folds=5, groups=groups, restarts=0)
    assert by_run["fold_sizes"] == [100] * 5
    named = gpcomp.cross_validate(X, y, kernels=["se_ard"], folds=5, groups=np.repeat(list("edcba"), 100), restarts=0)
    assert named["kernels"] == by_run["kernels"]
    with pytest.raises(gpcomp.errors.UsageError, match="one label per row"):
        gpcomp.cross_validate(X, y, kernels=["se_ard"], groups=groups[:-1])
    with pytest.raises(gpcomp.errors.BadKernelSpecError):
        gpcomp.cross_validate(X, y, kernels=["se_ard", "nonsense"])


def test_residuals_are_gp_residuals(tmp_path):
    urdf = SOURCE_DIR / "tests" / "data" / "pendulum_nominal.urdf"
    run_tool("gp-sim", "generate", "pendulum", "--raw-log", "--out", tmp_path / "log.csv")
    run_tool("gp-residual", "--log", tmp_path / "log.csv", "--urdf", urdf, "--q", "q_1", "--tau", "tau_1", "--time", "t",
             "--trim", "2", "--out", tmp_path / "res.csv", "--quiet")
    names, values = read_csv(tmp_path / "log.csv")
    table = gpcomp.residuals((names, values), urdf=urdf, q=["q_1"], tau=["tau_1"], time="t", trim=2)
    tool_names, tool_values = read_csv(tmp_path / "res.csv")
    assert list(table) == tool_names
    # gp-residual prints 17 significant digits: the same doubles.
    assert np.array_equal(np.column_stack(list(table.values())), tool_values)
    with pytest.raises(gpcomp.errors.MissingColumnError, match="no column 'torque'"):
        gpcomp.residuals((names, values), urdf=urdf, q=["q_1"], tau=["torque"], time="t")
    with pytest.raises(gpcomp.errors.UsageError, match="time"):
        gpcomp.residuals((names, values), urdf=urdf, q=["q_1"], tau=["tau_1"])
    with pytest.raises(gpcomp.errors.UsageError, match="^q names 2 columns") as caught:
        gpcomp.residuals((names, values), urdf=urdf, q=["q_1", "q_1"], tau=["tau_1"], time="t")
    assert "--" not in str(caught.value)
    with pytest.raises(gpcomp.errors.BadHeaderError, match="'q_1' is used twice"):
        gpcomp.residuals((names + ["q_1"], np.column_stack([values, values[:, 1]])), urdf=urdf, q=["q_1"], tau=["tau_1"],
                         time="t")
    holed = values.copy()
    holed[42, names.index("tau_1")] = np.nan
    with pytest.raises(gpcomp.errors.NonFiniteError, match="log:42: column 'tau_1'"):
        gpcomp.residuals((names, holed), urdf=urdf, q=["q_1"], tau=["tau_1"], time="t")
    backwards = values.copy()
    backwards[10, names.index("t")] = backwards[8, names.index("t")]
    with pytest.raises(gpcomp.errors.BadTimeError, match="log:10"):
        gpcomp.residuals((names, backwards), urdf=urdf, q=["q_1"], tau=["tau_1"], time="t")
    with pytest.raises(gpcomp.errors.MissingFileError):
        gpcomp.residuals((names, values), urdf=tmp_path / "none.urdf", q=["q_1"], tau=["tau_1"], time="t")
    # The settings are checked before the URDF is read, in the keywords' spelling.
    with pytest.raises(gpcomp.errors.UsageError, match="^gravity needs 3 values, got 2"):
        gpcomp.residuals((names, values), urdf=tmp_path / "none.urdf", q=["q_1"], tau=["tau_1"], time="t", gravity=(0, -9.81))
    with pytest.raises(gpcomp.errors.UsageError, match="^lowpass must be positive"):
        gpcomp.residuals((names, values), urdf=tmp_path / "none.urdf", q=["q_1"], tau=["tau_1"], time="t", lowpass=-1)
    with pytest.raises(gpcomp.errors.UsageError, match="feature 'tau'"):
        gpcomp.residuals((names, values), urdf=tmp_path / "none.urdf", q=["q_1"], tau=["tau_1"], time="t", features="q,tau")


def test_read_bag_is_gp_residuals_export(tmp_path):
    bags = SOURCE_DIR / "tests" / "data" / "bags"
    urdf = SOURCE_DIR / "tests" / "data" / "planar2_nominal.urdf"
    run_tool("gp-residual", "--bag", bags / "planar2_lz4.mcap", "--out", tmp_path / "log.csv", "--quiet")
    table = gpcomp.read_bag(bags / "planar2_lz4.mcap")
    names, values = read_csv(tmp_path / "log.csv")
    assert list(table) == names
    assert np.array_equal(np.column_stack(list(table.values())), values)
    # Joints by name, topics merged, and then gp-residual's residuals.
    chain = gpcomp.read_bag(bags / "planar2_split.mcap", topic=["/arm/positions", "/arm/efforts"], joints=["joint1", "joint2"])
    assert list(chain) == ["t", "q_joint1", "q_joint2", "dq_joint1", "dq_joint2", "tau_joint1", "tau_joint2"]
    run_tool("gp-residual", "--bag", bags / "planar2_split.mcap", "--topic", "/arm/positions,/arm/efforts", "--urdf", urdf,
             "--out", tmp_path / "res.csv", "--quiet")
    res = gpcomp.residuals(chain, urdf=urdf, q=["q_joint1", "q_joint2"], dq=["dq_joint1", "dq_joint2"],
                           tau=["tau_joint1", "tau_joint2"], time="t")
    assert np.array_equal(np.column_stack(list(res.values())), read_csv(tmp_path / "res.csv")[1])
    receive = gpcomp.read_bag(bags / "planar2_db3", time_source="receive")
    assert receive["t"][2] == 0.00202
    with pytest.raises(gpcomp.errors.MissingColumnError, match="no topic /nope"):
        gpcomp.read_bag(bags / "planar2_zstd.mcap", topic="/nope")
    with pytest.raises(gpcomp.errors.BadLogError, match="carries std_msgs/msg/String"):
        gpcomp.read_bag(bags / "planar2_zstd.mcap", topic="/chatter")
    with pytest.raises(gpcomp.errors.UsageError, match="^time source 'x'"):
        gpcomp.read_bag(bags / "planar2_zstd.mcap", time_source="x")
