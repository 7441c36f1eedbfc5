# Type stubs of the gpcomp package (the docstrings are in __init__.py).
from os import PathLike
from typing import Any, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from . import errors as errors
from .errors import Error as Error

__version__: str

ArrayLike = npt.ArrayLike
Path = str | PathLike[str]

class Predictor:
    def __init__(self, model: Model, kind: str = "latent", threads: int = 0) -> None: ...
    @property
    def kind(self) -> str: ...
    @property
    def threads(self) -> int: ...
    def predict(self, X: ArrayLike, return_std: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]: ...

class Model:
    def __init__(self, core_model: Any) -> None: ...  # internal: made by fit, load_model, model_from_bytes
    @property
    def report(self) -> dict[str, Any] | None: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def method(self) -> str: ...
    @property
    def kernels(self) -> list[str]: ...
    @property
    def has_variance(self) -> bool: ...
    def predict(self, X: ArrayLike, return_std: bool = False, kind: str = "latent",
                threads: int = 0) -> np.ndarray | tuple[np.ndarray, np.ndarray]: ...
    def save(self, path: Path) -> None: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_bytes(self, encoding: str = "cbor") -> bytes: ...

def load_model(path: Path) -> Model: ...
def model_from_bytes(data: bytes, encoding: str = "cbor") -> Model: ...
def fit_defaults() -> dict[str, Any]: ...
def cv_defaults() -> dict[str, Any]: ...
def fit(X: ArrayLike, y: ArrayLike, *, kernel: str = "se_ard", objective: str = "lml", noise: str = "white",
        method: str = "auto",
        inducing: int = 0, inducing_init: str = "kmeans", subset: str = "random", optimize_inducing: bool = False,
        block_rows: int = 256, optimizer: str = "auto", restarts: int = 0, seed: int = 0,
        max_iters: int = 1000, bounds: Mapping[str, tuple[float, float]] | str | None = None,
        priors: Mapping[str, str] | str | None = None, init: Mapping[str, float] | str | None = None,
        basis: str = "none", basis_prior: str = "normal:10", urdf: Path = "", base: str = "", tip: str = "",
        gravity: Sequence[float] = (0.0, 0.0, -9.81), coulomb_velocity: float | str = "learn",
        torque_offset: str = "joint", basis_inputs: str = "", basis_share: str = "outputs", threads: int = 0, keep_variance: bool = True,
        input_names: Sequence[str] | None = None, output_names: Sequence[str] | None = None,
        time: ArrayLike | None = None, run: ArrayLike | None = None, thin: str = "auto",
        select: str = "blocked:5") -> Model: ...
def cross_validate(X: ArrayLike, y: ArrayLike, *, kernels: Sequence[str] | str = ("se_ard", "matern52_ard", "se_ard + linear"),
                   folds: int = 5, scheme: str = "blocked", groups: ArrayLike | None = None, loo: bool = False,
                   threads: int = 0, objective: str = "lml", noise: str = "white", method: str = "auto", inducing: int = 0,
                   inducing_init: str = "kmeans", subset: str = "random", optimize_inducing: bool = False,
                   block_rows: int = 256, optimizer: str = "auto", restarts: int = 0, seed: int = 0,
                   max_iters: int = 1000, bounds: Mapping[str, tuple[float, float]] | str | None = None,
                   priors: Mapping[str, str] | str | None = None, init: Mapping[str, float] | str | None = None,
                   basis: str = "none", basis_prior: str = "normal:10", urdf: Path = "", base: str = "",
                   tip: str = "", gravity: Sequence[float] = (0.0, 0.0, -9.81), coulomb_velocity: float | str = "learn",
                   torque_offset: str = "joint", basis_inputs: str = "", basis_share: str = "outputs", input_names: Sequence[str] | None = None,
                   output_names: Sequence[str] | None = None) -> dict[str, Any]: ...
def metrics(y: ArrayLike, mean: ArrayLike, std: ArrayLike | None = None, *, training_mean: ArrayLike | None = None,
            training_variance: ArrayLike | None = None, names: Sequence[str] | None = None) -> list[dict[str, Any]]: ...
def read_bag(path: Path, *, topic: str | Sequence[str] = "/joint_states", time_source: str = "header",
             joints: Sequence[str] | None = None) -> dict[str, np.ndarray]: ...
def residuals(log: Any, *, urdf: Path, q: Sequence[str], tau: Sequence[str], dq: Sequence[str] | None = None,
              ddq: Sequence[str] | None = None, time: str | None = None, dt: float = 0.0, run: str | None = None,
              differentiate: str = "central", lowpass: float = 0.0, max_gap: float = 2.0, trim: int = 0,
              features: str = "q,dq,ddq", base: str = "", tip: str = "",
              gravity: Sequence[float] = (0.0, 0.0, -9.81)) -> dict[str, np.ndarray]: ...
