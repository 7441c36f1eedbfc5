"""gpcomp.fit: the same model file as gp-fit, its report, options and errors."""
import inspect
import json
import pickle

import numpy as np
import pytest

import gpcomp
from conftest import SOURCE_DIR, run_tool


PENDULUM_URDF = SOURCE_DIR / "tests" / "data" / "pendulum_nominal.urdf"


def without_provenance(document):
    return {k: v for k, v in document.items() if k not in ("provenance", "checksum")}


@pytest.mark.parametrize("options,flags", [
    ({"restarts": 1}, ["--restarts", "1"]),
    ({"kernel": "matern52_ard + linear", "restarts": 0, "optimizer": "nlopt:lbfgs"},
     ["--kernel", "matern52_ard + linear", "--restarts", "0", "--optimizer", "nlopt:lbfgs"]),
    ({"restarts": 0, "bounds": {"noise_variance": (1e-4, 1.0)}, "basis": "linear"},
     ["--restarts", "0", "--bounds", "noise_variance=0.0001:1.0", "--basis", "linear"]),
    ({"restarts": 0, "basis": "rbd", "urdf": str(PENDULUM_URDF), "coulomb_velocity": "learn:0.02"},
     ["--restarts", "0", "--basis", "rbd", "--urdf", str(PENDULUM_URDF), "--coulomb-velocity", "learn:0.02"]),
    ({"restarts": 0, "basis": "rbd", "urdf": str(PENDULUM_URDF), "coulomb_velocity": 0.05, "torque_offset": "none"},
     ["--restarts", "0", "--basis", "rbd", "--urdf", str(PENDULUM_URDF), "--coulomb-velocity", "0.05",
      "--torque-offset", "none"]),
])
def test_same_model_file_as_gp_fit(pendulum, tmp_path, options, flags):
    X, y, path = pendulum
    out = tmp_path / "gp_fit.json"
    # Python is given no time here, so neither is gp-fit (with one it would thin and select).
    report = json.loads(run_tool("gp-fit", "--data", path, "--out", out, "--json", "--quiet", "--time", "none", *flags))
    from_tool = json.loads(out.read_text())
    model = gpcomp.fit(X, y, input_names=["q_1", "dq_1", "ddq_1"], output_names=["residual_1"], **options)
    # Bit for bit: json compares the doubles exactly (they are base64 of the IEEE bytes).
    assert without_provenance(model.to_dict()) == without_provenance(from_tool)
    assert model.report["outputs"][0]["log_marginal_likelihood"] == report["outputs"][0]["log_marginal_likelihood"]
    assert model.report["outputs"][0]["hyperparameters"] == report["outputs"][0]["hyperparameters"]
    # The report has gp-fit's members but the tool's own (data and model paths, its processes).
    assert set(report) - set(model.report) == {"data", "model", "processes", "peak_memory_mib"}
    assert model.report["tool"] == "gpcomp-python"
    # Predictions through the C++ runtime, from the tool's file and from Python's model.
    reloaded = gpcomp.load_model(out)
    mean_a, std_a = model.predict(X[:50], return_std=True)
    mean_b, std_b = reloaded.predict(X[:50], return_std=True)
    assert np.array_equal(mean_a, mean_b) and np.array_equal(std_a, std_b)


def test_defaults_are_gp_fits():
    signature = inspect.signature(gpcomp.fit)
    defaults = gpcomp.fit_defaults()
    for name, value in defaults.items():
        shown = signature.parameters[name].default
        if name == "gravity":
            shown = list(shown)
        if name in ("bounds", "priors", "init"):
            shown = "" if shown is None else shown
        assert shown == value, name
    cv = inspect.signature(gpcomp.cross_validate).parameters
    for name, value in gpcomp.cv_defaults().items():
        shown = cv[name].default
        if name in ("gravity", "kernels"):
            shown = list(shown)
        if name in ("bounds", "priors", "init"):
            shown = "" if shown is None else shown
        assert shown == value, name


def test_help_reads_like_gp_fit():
    text = gpcomp.fit.__doc__
    for flag in ("restarts", "optimizer", "bounds", "priors", "inducing", "basis", "keep_variance"):
        assert f"\n      {flag}" in text, flag


def test_report_warnings_use_keyword_names(pendulum):
    X, y, _ = pendulum
    model = gpcomp.fit(X, y, restarts=0, max_iters=2)
    assert any("max_iters" in w for w in model.report["warnings"]), model.report["warnings"]
    assert not any("--" in w or "FitOptions" in w for w in model.report["warnings"])


def test_names_from_dataframes(pendulum):
    pd = pytest.importorskip("pandas")
    X, y, _ = pendulum
    frame = pd.DataFrame(X[:100], columns=["q", "dq", "ddq"])
    model = gpcomp.fit(frame, pd.Series(y[:100], name="tau_res"), restarts=0)
    assert model.input_names == ["q", "dq", "ddq"] and model.output_names == ["tau_res"]
    unnamed = gpcomp.fit(X[:100], np.column_stack([y[:100], -y[:100]]), restarts=0)
    assert unnamed.input_names == ["x1", "x2", "x3"] and unnamed.output_names == ["y1", "y2"]


def test_save_load_pickle_round_trips(pendulum, tmp_path):
    X, y, _ = pendulum
    model = gpcomp.fit(X[:200], y[:200], restarts=0)
    expected = model.predict(X, return_std=True)
    for name in ("m.json", "m.cbor"):
        model.save(tmp_path / name)
        again = gpcomp.load_model(tmp_path / name)
        assert again.report is None
        assert all(np.array_equal(a, b) for a, b in zip(expected, again.predict(X, return_std=True)))
        encoding = "cbor" if name.endswith(".cbor") else "json"
        assert model.to_bytes(encoding) == (tmp_path / name).read_bytes()
        from_bytes = gpcomp.model_from_bytes(model.to_bytes(encoding), encoding)
        assert np.array_equal(expected[1], from_bytes.predict(X, return_std=True)[1])
    with pytest.raises(gpcomp.errors.UsageError, match="encoding must be 'json' or 'cbor'"):
        model.to_bytes("xml")
    with pytest.raises(gpcomp.errors.UsageError, match="encoding must be 'json' or 'cbor'"):
        gpcomp.model_from_bytes(model.to_bytes(), "xml")
    with pytest.raises(gpcomp.errors.BadModelError, match="checksum"):
        data = bytearray(model.to_bytes("json"))
        at = data.index(b'"target_mean": ') + len(b'"target_mean": ')
        data[at] = ord("9") if data[at] != ord("9") else ord("8")
        gpcomp.model_from_bytes(bytes(data), "json")
    clone = pickle.loads(pickle.dumps(model))
    assert clone.report == model.report
    assert all(np.array_equal(a, b) for a, b in zip(expected, clone.predict(X, return_std=True)))


def test_means_only_model(pendulum):
    X, y, _ = pendulum
    model = gpcomp.fit(X[:100], y[:100], restarts=0, keep_variance=False)
    assert not model.has_variance
    model.predict(X[:5])
    with pytest.raises(gpcomp.errors.UsageError, match="return_std"):
        model.predict(X[:5], return_std=True)


def test_sparse_methods(planar2):
    X, Y, _, _ = planar2
    model = gpcomp.fit(X, Y, method="vfe", inducing=32, restarts=0, max_iters=30)
    assert model.method == "vfe" and model.report["inducing"] == 32
    mean = model.predict(X[:10])
    assert mean.shape == (10, 2) and np.isfinite(mean).all()


@pytest.mark.parametrize("call,error,message", [
    (lambda X, y: gpcomp.fit(X, y, kernel="se_ardd"), gpcomp.errors.BadKernelSpecError, "se_ardd"),
    (lambda X, y: gpcomp.fit(X, y, restarts=-1), gpcomp.errors.UsageError, "restarts must be at least 0"),
    (lambda X, y: gpcomp.fit(X, y, max_iters=0), gpcomp.errors.UsageError, "max_iters must be at least 1"),
    (lambda X, y: gpcomp.fit(X, y, method="exactly"), gpcomp.errors.UsageError, "exactly"),
    (lambda X, y: gpcomp.fit(X, y, bounds={"noise_variance": (1.0, 0.5)}), gpcomp.errors.BadParameterError,
     "bounds noise_variance: need 0 < lo < hi"),
    (lambda X, y: gpcomp.fit(X, y, priors={"noise_variance": "lognormal:0"}), gpcomp.errors.BadParameterError,
     "priors noise_variance"),
    (lambda X, y: gpcomp.fit(X, y, bounds={"not_a_parameter": (1.0, 2.0)}), gpcomp.errors.BadParameterError,
     "not_a_parameter"),
    (lambda X, y: gpcomp.fit(X, y, basis="rbd"), gpcomp.errors.UsageError, "basis rbd needs urdf"),
    (lambda X, y: gpcomp.fit(X, y[:-1]), gpcomp.errors.UsageError, "X has 500 rows and y 499"),
    (lambda X, y: gpcomp.fit(X[:, 0], y), gpcomp.errors.UsageError, "X must be a 2-D array"),
    (lambda X, y: gpcomp.fit(np.where(X == X[7, 1], np.nan, X), y), gpcomp.errors.NonFiniteError, "NaN|non-finite|not finite"),
    (lambda X, y: gpcomp.fit(X, y, kernel="se--ard"), gpcomp.errors.BadKernelSpecError, "'se--ard'"),
    (lambda X, y: gpcomp.fit(X, y, bounds=[1.0, 2.0]), gpcomp.errors.UsageError, "bounds must be a dict"),
    (lambda X, y: gpcomp.fit(X, y, input_names="abc"), gpcomp.errors.UsageError, "input_names must be a list"),
    (lambda X, y: gpcomp.fit(X, y, gravity=(0.0, -9.81)), gpcomp.errors.UsageError, "gravity needs 3 values, got 2"),
    (lambda X, y: gpcomp.fit(X, y, priors=["lognormal:0:1"]), gpcomp.errors.UsageError, "priors must be a dict"),
    (lambda X, y: gpcomp.fit(X, y, bounds={"noise_variance": (1.0,)}), gpcomp.errors.UsageError, "expected \\(lo, hi\\)"),
    (lambda X, y: gpcomp.fit(X, y, basis_share="all"), gpcomp.errors.UsageError, "basis_share must be outputs or none"),
    (lambda X, y: gpcomp.fit(X, y, coulomb_velocity="joint"), gpcomp.errors.UsageError,
     "coulomb_velocity 'joint' is not learn, learn:V0, shared, shared:V0 or a velocity"),
    (lambda X, y: gpcomp.fit(X, y, coulomb_velocity=-0.1), gpcomp.errors.UsageError, "coulomb_velocity '-0.1'"),
    (lambda X, y: gpcomp.fit(X, y, basis="rbd", urdf=str(PENDULUM_URDF), input_names=["q_1", "dq_1", "ddq_1"],
                             torque_offset="run"), gpcomp.errors.UsageError, "torque_offset run needs the rows' runs"),
    (lambda X, y: gpcomp.fit(X, y, torque_offset="runs"), gpcomp.errors.UsageError, "torque_offset must be joint, run or none"),
    (lambda X, y: gpcomp.fit(X, y, input_names=["a", "a", "b"]), gpcomp.errors.BadHeaderError, "a"),
])
def test_errors_are_typed(pendulum, call, error, message):
    X, y, _ = pendulum
    with pytest.raises(error, match=message) as caught:
        call(X, y)
    assert isinstance(caught.value, gpcomp.Error)
    assert caught.value.code == error.code


def test_error_classes_cover_every_code():
    # gpcomp._core.error_codes comes from gpcomp::error_code_name over the enum's range.
    classes = {cls.code: cls for cls in gpcomp.Error.__subclasses__()}
    assert set(classes) == set(gpcomp._core.error_codes)
    for code, name in gpcomp._core.error_codes.items():
        assert classes[code].kind == name
    assert issubclass(gpcomp.errors.NonFiniteError, ValueError)
    assert issubclass(gpcomp.errors.MissingFileError, FileNotFoundError)


def test_missing_and_corrupt_model_files(tmp_path):
    with pytest.raises(gpcomp.errors.MissingFileError):
        gpcomp.load_model(tmp_path / "absent.json")
    (tmp_path / "bad.json").write_text('{"format": "gpcomp-model"}')
    with pytest.raises(gpcomp.errors.BadModelError, match="bad.json"):
        gpcomp.load_model(tmp_path / "bad.json")


def test_time_thins_the_rows_and_selects_each_output_on_held_out_blocks():
    # y1: a line plus AR(1) noise (phi 0.8), which the linear basis alone explains; y2: the line plus
    # sin(3 x), which needs the kernel. The times are two runs of 10 ms steps.
    rng = np.random.default_rng(5)
    n = 400
    t = 0.01 * (np.arange(n) % 200)
    run = np.where(np.arange(n) < 200, "a", "b")
    x = rng.standard_normal((n, 1))
    e = np.zeros(n)
    for i in range(n):
        e[i] = rng.standard_normal() if i % 200 == 0 else 0.8 * e[i - 1] + 0.6 * rng.standard_normal()
    y = np.column_stack([1 + 2 * x[:, 0] + 0.2 * e, 1 + 2 * x[:, 0] + np.sin(3 * x[:, 0]) + 0.01 * rng.standard_normal(n)])
    model = gpcomp.fit(x, y, basis="linear", restarts=0, time=t, run=run, select="blocked:4")
    selection = model.report["selection"]
    assert selection["blocks"] == 4
    assert [o["chosen"] for o in selection["outputs"]] == ["basis alone", "basis + kernel"]
    assert "select='blocked:4'" in model.to_dict()["provenance"]["command_line"]
    # y2's residual beyond the line is sin(3 x) of white x, uncorrelated in time: the shortest
    # crossing over the outputs is under one step and every row is kept. y1 alone is thinned.
    assert model.report["thinning"]["rows_kept"] == n
    thinning = gpcomp.fit(x, y[:, 0], basis="linear", restarts=0, time=t, run=run, select="none").report["thinning"]
    assert 0 < thinning["rows_kept"] < n and thinning["spacing"] > 0.01
    plain = gpcomp.fit(x, y, basis="linear", restarts=0)
    assert plain.report["thinning"]["rows_kept"] == n and plain.report["selection"]["blocks"] == 0
    with pytest.raises(gpcomp.errors.UsageError, match="thin must be auto, none or a spacing"):
        gpcomp.fit(x, y, time=t, thin="0")
    with pytest.raises(gpcomp.errors.UsageError, match="select must be blocked:K"):
        gpcomp.fit(x, y, time=t, select="blocked:1")
    with pytest.raises(gpcomp.errors.UsageError, match="time must hold one value per row"):
        gpcomp.fit(x, y, time=t[:10])
    with pytest.raises(gpcomp.errors.UsageError, match="run must hold one value per row"):
        gpcomp.fit(x, y, time=t, run=run[:10])
    with pytest.raises(gpcomp.errors.UsageError, match="run labels need the rows' time"):
        gpcomp.fit(x, y, run=run)


def test_torque_offset_run_fits_the_offsets_spread_between_runs(pendulum):
    # Four runs of the pendulum log, each with its own sensor offset (sample sd 0.17 N m).
    X, y, _ = pendulum
    n = len(y) - len(y) % 4
    X, y = X[:n], y[:n].copy()
    run = np.repeat(np.arange(1, 5), n // 4)
    t = 0.01 * (np.arange(n) % (n // 4))
    y += np.array([0.2, -0.1, 0.25, 0.0])[run - 1]
    options = dict(basis="rbd", urdf=str(PENDULUM_URDF), input_names=["q_1", "dq_1", "ddq_1"], restarts=0, time=t,
                   run=run, thin="none")
    model = gpcomp.fit(X, y, torque_offset="run", **options)
    out = model.report["outputs"][0]
    assert 0.08 < out["run_offset_sd"] < 0.4, out["run_offset_sd"]
    recorded = model.to_dict()["provenance"]["outputs"][0]["run_offset"]
    assert recorded["variance"] == pytest.approx(out["hyperparameters"]["run_offset_variance"], rel=1e-12)
    # One offset for every run reads the spread as something else: its evidence is lower.
    joint = gpcomp.fit(X, y, torque_offset="joint", **options)
    assert joint.report["outputs"][0]["run_offset_sd"] is None
    assert out["log_marginal_likelihood"] > joint.report["outputs"][0]["log_marginal_likelihood"]


def test_noise_ou_models_the_correlated_noise_over_the_times_and_leaves_it_out_at_prediction():
    # A line plus AR(1) noise of correlation time 0.1 s (10 ms rows) and a little white noise.
    rng = np.random.default_rng(7)
    n = 300
    t = 0.01 * (np.arange(n) % 150)
    run = np.where(np.arange(n) < 150, 1, 2)
    x = rng.standard_normal((n, 1))
    phi = np.exp(-0.1)
    e = np.zeros(n)
    for i in range(n):
        e[i] = rng.standard_normal() if i % 150 == 0 else phi * e[i - 1] + np.sqrt(1 - phi**2) * rng.standard_normal()
    y = np.sin(2 * x[:, 0]) + 0.3 * e + 0.02 * rng.standard_normal(n)
    model = gpcomp.fit(x, y, kernel="se", noise="ou", restarts=0, time=t, run=run, thin="none")
    hyper = model.report["outputs"][0]["hyperparameters"]
    assert 0.02 < hyper["correlated_noise_time_scale"] < 0.5, hyper
    assert hyper["correlated_noise_variance"] > 5 * hyper["noise_variance"], hyper
    recorded = model.to_dict()["provenance"]["outputs"][0]["correlated_noise"]
    assert recorded["time_scale"] == pytest.approx(hyper["correlated_noise_time_scale"], rel=1e-12)
    assert "noise='ou'" in model.to_dict()["provenance"]["command_line"]
    # A new observation's noise includes the correlated part (standardised units x scale^2).
    _, latent = model.predict(x[:5], return_std=True)
    _, observed = model.predict(x[:5], return_std=True, kind="observation")
    assert np.all(observed**2 - latent**2 > 0.5 * 0.09)
    with pytest.raises(gpcomp.errors.UsageError, match="noise ou needs the rows' times"):
        gpcomp.fit(x, y, noise="ou")
    with pytest.raises(gpcomp.errors.UsageError, match="unknown noise 'pink'"):
        gpcomp.fit(x, y, noise="pink")
