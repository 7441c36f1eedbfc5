"""gpcomp: Gaussian-process residual dynamics for robot control, from Python.

The same C++ engine as the command-line tools (gp-fit, gp-eval, gp-cv, gp-residual) and the
runtime predictor a controller links; a model fitted here is the model file gp-fit would write
for the same data and options, and a controller loads it unchanged.

    import gpcomp
    model = gpcomp.fit(X, y, kernel="se_ard")   # one GP per column of y
    mean, std = model.predict(X_test, return_std=True)
    model.save("model.json")                                # or .cbor
    model = gpcomp.load_model("model.json")

See also gpcomp.metrics (gp-eval), gpcomp.cross_validate (gp-cv), gpcomp.residuals
(gp-residual), gpcomp.sklearn.GPCompRegressor (a scikit-learn estimator) and gpcomp.errors.
"""

from . import errors
from . import _core
from .errors import Error

__version__ = _core.__version__

__all__ = ["Model", "Predictor", "LocalGp", "load_model", "model_from_bytes", "cv_defaults", "fit", "cross_validate", "metrics", "read_bag", "residuals", "fit_defaults",
           "errors", "Error", "__version__"]

def _names(values, default=None):
    """Column names of a pandas DataFrame or Series (None otherwise)."""
    columns = getattr(values, "columns", None)
    if columns is not None:
        return [str(c) for c in columns]
    name = getattr(values, "name", None)
    if name is not None and hasattr(values, "to_numpy"):
        return [str(name)]
    return default


def _name_list(names, what):
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise errors.UsageError(f"{what} must be a list of strings, got {names!r}")
    return list(names)


def _array(values):
    import numpy as np

    return np.asarray(values.to_numpy() if hasattr(values, "to_numpy") else values, dtype=np.float64)


class Predictor:
    """Batch prediction from a frozen model: gpcomp::runtime::Predictor::predict_batch in C++.

    predict(X) runs the rows of X (n x d, float64) through the runtime's batch path (blocks of
    rows, one triangular solve per block) with the GIL released, on ``threads`` threads (0:
    every core); its means are the single-point C++ predict's bit for bit, its variances within
    1e-12 of the prior variance. It returns the mean (n x m) and, with return_std=True, the
    standard deviation (n x m) of the latent function (kind="latent") or of a new noisy
    observation (kind="observation").
    Thread-safe: concurrent calls on one Predictor take turns.
    """

    def __init__(self, model, kind="latent", threads=0):
        if not isinstance(model, Model):
            raise errors.UsageError(f"model must be a gpcomp.Model (gpcomp.fit, gpcomp.load_model), got {type(model).__name__}")
        self._predictor = _core.Predictor(model._model, str(kind), int(threads))

    @property
    def kind(self):
        return self._predictor.kind

    @property
    def threads(self):
        return self._predictor.threads

    def predict(self, X, return_std=False):
        """Mean (n x m), or (mean, std) with return_std=True."""
        return self._predictor.predict(_array(X), bool(return_std))


class LocalGp:
    """Local GP experts that keep learning: gpcomp::runtime::LocalGp in C++.

    A tree of exact GPs at the model's hyperparameters, each of at most ``expert_size`` points,
    ``max_points`` in all, starting from the model's training rows. add(X, y) adds the rows of a
    log in order (an expert that is full splits; when the pool is full the receiving expert drops
    its oldest point) and returns how many were added, skipped by the trigger, rejected or bad.
    predict(X) blends the experts that cover each row. The keyword options are
    gpcomp::runtime::LocalOptions' (expert_size, max_points, max_experts, overlap, blend,
    precision_weights, trigger "always" | "error" | "variance" | "error_or_variance", kappa,
    variance_ratio, kind "latent" | "observation"), with its defaults.
    Thread-safe: concurrent calls on one LocalGp take turns.
    """

    def __init__(self, model, **options):
        if not isinstance(model, Model):
            raise errors.UsageError(f"model must be a gpcomp.Model (gpcomp.fit, gpcomp.load_model), got {type(model).__name__}")
        self._local = _core.LocalGp(model._model, **options)

    def add(self, X, y):
        """Adds the rows of X (n x d) with targets y (n x m, or n for one output), in order."""
        return self._local.add(_array(X), _array(y))

    def predict(self, X, return_std=False):
        """Mean (n x m), or (mean, std) with return_std=True."""
        return self._local.predict(_array(X), bool(return_std))

    @property
    def size(self):
        """Points kept."""
        return self._local.size

    @property
    def experts(self):
        return self._local.experts

    @property
    def counts(self):
        """Points added, skipped, rejected, dropped (to make room) and splits since construction."""
        return self._local.counts

    @property
    def pool_bytes(self):
        return self._local.pool_bytes

    @property
    def kept_bytes(self):
        return self._local.kept_bytes


class Model:
    """A frozen gpcomp model: one GP per output, as in a model file.

    Made by gpcomp.fit (then ``report`` is the fit report, the dict ``gp-fit --json`` prints)
    or gpcomp.load_model (``report`` is None). Pickles as its model-file bytes.
    """

    def __init__(self, core_model):
        self._model = core_model
        self._predictors = {}

    @property
    def report(self):
        """The fit report (dict), or None for a loaded model."""
        return self._model.report

    @property
    def input_names(self):
        return list(self._model.input_names)

    @property
    def output_names(self):
        return list(self._model.output_names)

    @property
    def method(self):
        """exact, sod, fitc or vfe."""
        return self._model.method

    @property
    def kernels(self):
        """The kernel spec of each output."""
        return list(self._model.kernels)

    @property
    def has_variance(self):
        """False when saved without the Cholesky factors (means only)."""
        return self._model.has_variance

    def predict(self, X, return_std=False, kind="latent", threads=0):
        """Mean (n x m), or (mean, std) with return_std=True; see Predictor (kept per kind and threads)."""
        key = (kind, threads)
        predictor = self._predictors.get(key)
        if predictor is None:
            predictor = self._predictors[key] = Predictor(self, kind, threads)
        return predictor.predict(X, return_std)

    def save(self, path):
        """Writes the model file atomically: JSON, or CBOR when the path ends in .cbor."""
        self._model.save(str(path))

    def to_dict(self):
        """The model file's JSON object."""
        return self._model.to_dict()

    def to_bytes(self, encoding="cbor"):
        """The model file's bytes (what save writes): "cbor" or "json"."""
        return self._model.to_bytes(encoding)

    def __reduce__(self):
        return (_from_core, (self._model,))

    def __repr__(self):
        return (f"gpcomp.Model(method={self.method!r}, inputs={len(self.input_names)}, "
                f"outputs={self.output_names!r}, kernels={self.kernels!r})")


def _from_core(core_model):
    return Model(core_model)


def load_model(path):
    """Reads a model file (JSON, or CBOR for .cbor), checking its checksum, shapes and values."""
    return Model(_core._load_model(str(path)))


def model_from_bytes(data, encoding="cbor"):
    """A model from a model file's bytes (Model.to_bytes), checked as load_model checks a file."""
    return Model(_core._model_from_bytes(bytes(data), encoding))


def fit_defaults():
    """gp-fit's defaults, by keyword (the defaults of gpcomp.fit)."""
    return _core.fit_defaults()


def cv_defaults():
    """gp-cv's defaults, by keyword (the defaults of gpcomp.cross_validate)."""
    return _core.cv_defaults()


def _assignments(value, render, what):
    """A dict {name: value} -> gp-fit's "name=value,..." text (str passes through)."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if not hasattr(value, "items"):
        raise errors.UsageError(f"{what} must be a dict {{name: ...}} or gp-fit's text form, got {value!r}")
    return ",".join(f"{name}={render(v)}" for name, v in value.items())


def _bounds_text(bounds):
    def pair(bound):
        if len(bound) != 2:
            raise errors.UsageError(f"bounds: expected (lo, hi), got {bound!r}")
        return f"{float(bound[0])!r}:{float(bound[1])!r}"

    return _assignments(bounds, pair, "bounds")


def _init_text(init):
    return _assignments(init, lambda v: repr(float(v)), "init")


def _coulomb_text(value):
    # "learn", "shared" (with ":V0" or not), or a number (fixed v_c), as gp-fit's --coulomb-velocity reads it.
    if isinstance(value, bool):  # not a number here: let the library refuse it by name
        return str(value)
    return value if isinstance(value, str) else repr(float(value))


def _fit_options(objective, method, inducing, inducing_init, subset, optimize_inducing, block_rows, optimizer,
                 restarts, seed, max_iters, bounds, priors, init, basis, basis_prior, urdf, base, tip, gravity,
                 coulomb_velocity, torque_offset, basis_inputs, basis_share, noise):
    return {
        "objective": objective, "noise": noise, "method": method, "inducing": int(inducing), "inducing_init": inducing_init,
        "subset": subset, "optimize_inducing": bool(optimize_inducing), "block_rows": int(block_rows),
        "optimizer": optimizer, "restarts": int(restarts), "seed": int(seed), "max_iters": int(max_iters),
        "bounds": _bounds_text(bounds), "priors": _assignments(priors, str, "priors"), "init": _init_text(init),
        "basis": basis, "basis_prior": basis_prior, "urdf": str(urdf), "base": base, "tip": tip,
        "gravity": [float(g) for g in gravity], "coulomb_velocity": _coulomb_text(coulomb_velocity),
        "torque_offset": str(torque_offset), "basis_inputs": basis_inputs, "basis_share": basis_share,
    }


def fit(X, y, *, kernel="se_ard", objective="lml", noise="white", method="auto", inducing=0, inducing_init="kmeans",
        subset="random", optimize_inducing=False, block_rows=256, optimizer="auto", restarts=0, seed=0,
        max_iters=1000, bounds=None, priors=None, init=None, basis="none", basis_prior="normal:10", urdf="",
        base="", tip="", gravity=(0.0, 0.0, -9.81), coulomb_velocity="learn", torque_offset="joint", basis_inputs="",
        basis_share="outputs", threads=0, keep_variance=True, input_names=None, output_names=None, time=None, run=None, thin="auto",
        select="blocked:5"):
    """Fits one GP per output by maximising the log marginal likelihood (or the LOO objective,
    or the sparse methods' objective): gp-fit on arrays.

    X: n x d inputs; y: n targets, or n x m for m outputs (one GP each). numpy arrays or pandas
    DataFrames/Series, whose column names become the model's input and output names (else
    input_names / output_names, else x1..xd and y1..ym). Returns a gpcomp.Model whose
    ``report`` is what ``gp-fit --json`` prints. The options are gp-fit's flags, with the same
    defaults (gpcomp.fit_defaults()):

      kernel            Kernel spec, e.g. se_ard, 'matern52_ard + linear', 'se_ard * linear'
      objective         What to maximise: lml (log marginal likelihood) or loo (leave-one-out log
                        predictive probability, R&W 5.4.2; about twice the cost per evaluation)
      noise             white (i.i.d.), or ou: also noise correlated in time over `time` within
                        each run, s_c^2 exp(-|t - t'| / l_c), fitted with the hyperparameters
                        (correlated_noise_variance, correlated_noise_time_scale) and left out at
                        prediction, where the model's noise variance is s_n^2 + s_c^2; exact only.
                        With `select`, the basis + kernel with it is a third candidate.
                        cross_validate takes no times yet, so it takes white noise only
      method            exact GP, sod (exact GP on `inducing` rows), fitc or vfe (sparse,
                        `inducing` inducing inputs); auto: exact up to 5000 rows, vfe beyond
      inducing          M: inducing inputs (fitc, vfe; default 512) or subset rows (sod; 2000)
      inducing_init     Inducing inputs from kmeans (k-means++ and Lloyd steps) or random rows
      subset            sod rows: random, or greedy (farthest-point)
      optimize_inducing fitc / vfe: optimise the inducing inputs with the hyperparameters
      block_rows        fitc / vfe: rows per block of the sufficient statistics
      optimizer         auto (nlopt:lbfgs and ceres:bfgs from each start, the better
                        end kept; nlopt:lbfgs alone above 50,000 rows), ceres:bfgs,
                        ceres:lbfgs, nlopt:lbfgs, nlopt:slsqp, nlopt:mma, nlopt:tnewton,
                        nlopt:bobyqa, none
      restarts          Random restarts after the data-driven start, per output
      seed              Seed of the restart draws and of the inducing inputs or subset
      max_iters         Iteration limit per start and optimiser (auto: each of its two;
                        NLopt: evaluations)
      bounds            Bounds in natural units: {name: (lo, hi)} or "name=lo:hi,..."
                        (e.g. {"noise_variance": (1e-6, 1.0)})
      priors            Priors (MAP): {name: "lognormal:MU:SIGMA" or "gamma:SHAPE:RATE"}
      init              Initial values: {name: value}, "name=value,..." or a JSON file's path
      basis             Explicit basis h^T beta beside the GP, beta integrated out: none,
                        constant, linear ([1, z]), rbd (the joint-torque regressor of `urdf`)
      basis_prior       Prior of beta, standardised units: normal:SD or vague
      urdf, base, tip   basis rbd: the nominal URDF and the chain's base and tip links
      gravity           basis rbd: gravity in the base frame [m/s^2]
      coulomb_velocity  basis rbd: v_c of the Coulomb friction columns tanh(dq / v_c): "learn"
                        (each joint's, by the marginal likelihood), "learn:V0", "shared" (one for
                        every joint), "shared:V0", or a fixed number
      torque_offset     basis rbd: "joint" (a constant torque column per joint), "run" (that
                        column, the mean over runs, and an offset per run around it: a random
                        effect, run_offset_variance, fitted with the hyperparameters; exact only,
                        needs `time`, and `run` where a new run does not restart the time; the
                        report's run_offset_sd is its sd in the output's units) or "none"
      basis_inputs      basis rbd: the inputs of each joint, "q=a,b;dq=c,d;ddq=e,f"
      basis_share       basis rbd: outputs (one set of inertial parameters for all) or none
      threads           Threads (0: all cores): exact fits run the starts' optimiser runs
                        concurrently, sparse fits each evaluation's row blocks; the result does not
                        depend on it
      keep_variance     False omits the Cholesky factors (the model then predicts means only)
      time              The rows' times [s], one per row (gp-fit --time); None: no time
      run               One run label per row (numbers or strings); a time that goes back or
                        jumps starts a run too
      thin              With a time: keep rows at least this far apart within each run: auto
                        (the shortest time over the outputs at which the autocorrelation of
                        the residual the basis alone leaves crosses 0.1; without a basis,
                        every row), none, or seconds
      select            With a time, a basis and a kernel: choose each output's model (the basis
                        alone, the basis + the kernel, and with noise="ou" the basis + the kernel
                        with correlated noise) by its NLPD on K held-out time blocks with a guard
                        gap of the autocorrelation time: "blocked:K" or "none"

    The report holds the thinning ("thinning": spacing, rows kept, why) and the selection
    ("selection": every candidate's held-out NLPD, SMSE and coverage, and the choice).

    Raises a gpcomp.errors class per failure kind (UsageError, BadKernelSpecError,
    NonFiniteError, TooFewRowsError, NumericalError, ...), with the engine's message.
    """
    options = _fit_options(objective, method, inducing, inducing_init, subset, optimize_inducing, block_rows,
                           optimizer, restarts, seed, max_iters, bounds, priors, init, basis, basis_prior, urdf,
                           base, tip, gravity, coulomb_velocity, torque_offset, basis_inputs, basis_share, noise)
    given = {k: v for k, v in options.items() if v != _DEFAULTS.get(k)}
    shown = [f"kernel={kernel!r}"] + [f"{k}={v!r}" for k, v in given.items()]
    if not keep_variance:
        shown.append("keep_variance=False")
    for name, value in (("thin", thin), ("select", select)):
        if value != _DEFAULTS[name]:
            shown.append(f"{name}={value!r}")
    call = "gpcomp.fit(" + ", ".join(shown) + ")"
    inputs = _name_list(input_names, "input_names") if input_names is not None else _names(X, [])
    outputs = _name_list(output_names, "output_names") if output_names is not None else _names(y, [])
    times = None if time is None else _array(time)
    labels = None
    if run is not None:
        import numpy as np

        labels = np.unique(np.asarray(run), return_inverse=True)[1].astype(np.float64)
    core = _core._fit(_array(X), _array(y), inputs, outputs, str(kernel), int(threads), bool(keep_variance),
                      options, times, labels, str(thin), str(select), call)
    return Model(core)


_DEFAULTS = _core.fit_defaults()


def cross_validate(X, y, *, kernels=("se_ard", "matern52_ard", "se_ard + linear"), folds=5, scheme="blocked",
                   groups=None, loo=False, threads=0, objective="lml", noise="white", method="auto", inducing=0,
                   inducing_init="kmeans", subset="random", optimize_inducing=False, block_rows=256,
                   optimizer="auto", restarts=0, seed=0, max_iters=1000, bounds=None, priors=None, init=None,
                   basis="none", basis_prior="normal:10", urdf="", base="", tip="", gravity=(0.0, 0.0, -9.81),
                   coulomb_velocity="learn", torque_offset="joint", basis_inputs="", basis_share="outputs", input_names=None,
                   output_names=None):
    """Ranks kernels by K-fold cross-validation (and closed-form LOO): gp-cv on arrays.

    kernels: a list of specs, or gp-cv's "a;b;c". folds: K. scheme: blocked (contiguous rows:
    robot logs are time series) or random (seeded). groups: one run label per row (folds of
    whole runs, like gp-cv --groups; any labels numpy can compare: numbers or strings). loo: also the closed-form leave-one-out at the all-data
    hyperparameters (exact GPs). The fit options are gpcomp.fit's, with gp-cv's default of one
    restart per fit. Returns gp-cv's ranking as a dict: "best", "fold_sizes", "kernels" (best
    first: kernel, rank, msll, smse (mean, sd over folds), log_marginal_likelihood, outputs,
    per-fold metrics, loo), and "best_model": the best kernel's all-data gpcomp.Model.
    """
    import numpy as np

    options = _fit_options(objective, method, inducing, inducing_init, subset, optimize_inducing, block_rows,
                           optimizer, restarts, seed, max_iters, bounds, priors, init, basis, basis_prior, urdf, base,
                           tip, gravity, coulomb_velocity, torque_offset, basis_inputs, basis_share, noise)
    kernel_list = kernels.split(";") if isinstance(kernels, str) else _name_list(kernels, "kernels")
    inputs = _name_list(input_names, "input_names") if input_names is not None else _names(X, [])
    outputs = _name_list(output_names, "output_names") if output_names is not None else _names(y, [])
    labels = None
    if groups is not None:
        # Runs are stretches of equal labels: any labels map to numbers that are equal where they are.
        labels = np.unique(np.asarray(groups), return_inverse=True)[1].astype(np.float64)
    result = _core._cross_validate(_array(X), _array(y), inputs, outputs, [k.strip() for k in kernel_list],
                                   int(folds), str(scheme), labels, bool(loo), int(threads), options)
    result["best_model"] = Model(result["best_model"])
    return result


def metrics(y, mean, std=None, *, training_mean=None, training_variance=None, names=None):
    """gp-eval's metrics of predictions: one dict per output (column of y).

    y, mean, std: n, or n x m (std: of a noisy observation, > 0; None: the std metrics are
    None). training_mean / training_variance: per output, MSLL's trivial model N(mean, var)
    from the training data. Keys: count, rmse, mae, max_abs_error, smse, r_squared,
    explained_vs_zero, nlpd, msll, coverage_1sigma, coverage_2sigma, calibration, ...
    """
    import numpy as np

    def optional(values):
        return None if values is None else np.atleast_1d(_array(values))

    return _core._metrics(_array(y), _array(mean), optional(std), optional(training_mean),
                          optional(training_variance), list(names) if names is not None else _names(y, []))


def read_bag(path, *, topic="/joint_states", time_source="header", joints=None):
    """A ROS 2 bag's sensor_msgs/msg/JointState messages as a table (gp-residual --bag without --urdf).

    path: a bag folder (metadata.yaml), a .db3 or an .mcap file. topic: a topic or a list of them
    (merged: each quantity of a joint from the first topic that carries it). time_source:
    "header" (the message stamp) or "receive" (the recorder's time). joints: the joints to read,
    in order (default: every joint with positions, in the order first met). Returns a dict
    {column: array}: t [s from the first row], q_<joint>, dq_<joint> (when every joint has
    velocities), tau_<joint>, ready for residuals(log, q=["q_<joint>", ...], time="t", ...).
    """
    columns, table, _, _ = _core._read_bag(str(path), _topics(topic), time_source, list(joints or []))
    return {name: table[:, j].copy() for j, name in enumerate(columns)}


def _topics(topic):
    return [topic] if isinstance(topic, str) else list(topic)


def residuals(log, *, urdf, q, tau, dq=None, ddq=None, time=None, dt=0.0, run=None, differentiate="central",
              lowpass=0.0, max_gap=2.0, trim=0, features="q,dq,ddq", base="", tip="", gravity=(0.0, 0.0, -9.81)):
    """gp-residual on arrays: a robot log -> residual = tau - tau_nom(q, dq, ddq) per joint.

    log: a pandas DataFrame, a dict {column: 1-D array}, or a tuple (names, 2-D array).
    urdf: the nominal model's URDF (base and tip links: default root and only leaf). q, tau
    (and optionally dq, ddq): column names per joint, base to tip; missing derivatives are
    differentiated ("central" or "savgol:W:P", after an optional zero-phase low-pass of
    `lowpass` Hz). time: a time column, or dt the sample period; run: a column numbering the
    runs. trim rows are left out at both ends of every run. Returns a dict {column: array} of
    gp-residual's columns (t, q_*, dq_*, ddq_*, residual_*, trajectory when several runs), in
    order. Errors that name a row say "log:<row>" (0-based).
    """
    import numpy as np

    if isinstance(log, tuple):
        names, values = list(log[0]), _array(log[1])
    elif hasattr(log, "columns"):
        names, values = [str(c) for c in log.columns], _array(log)
    else:
        names = list(log.keys())
        values = np.column_stack([_array(log[n]) for n in names]) if names else np.zeros((0, 0))
    settings = _core._ResidualSettings()
    settings.q, settings.tau = list(q), list(tau)
    settings.dq, settings.ddq = list(dq or []), list(ddq or [])
    settings.time, settings.dt, settings.run = time or "", float(dt), run or ""
    settings.differentiate, settings.features = differentiate, features
    settings.lowpass, settings.max_gap, settings.trim = float(lowpass), float(max_gap), int(trim)
    chain = _core._ChainSettings()
    chain.base, chain.tip, chain.gravity = base, tip, [float(g) for g in gravity]
    settings.chain = chain
    columns, table = _core._residuals(values, names, str(urdf), settings)
    return {name: table[:, j].copy() for j, name in enumerate(columns)}
