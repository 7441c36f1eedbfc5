from typing import Any, Mapping

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, RegressorMixin

from . import Model

class GPCompRegressor(RegressorMixin, BaseEstimator):
    model_: Model
    report_: dict[str, Any]
    n_features_in_: int
    feature_names_in_: np.ndarray
    def __init__(self, kernel: str = "se_ard", *, method: str = "auto", inducing: int = 0, objective: str = "lml",
                 optimizer: str = "auto", restarts: int = 0, seed: int = 0, max_iters: int = 1000,
                 bounds: Mapping[str, tuple[float, float]] | str | None = None, priors: Mapping[str, str] | str | None = None,
                 basis: str = "none", kind: str = "latent", threads: int = 0) -> None: ...
    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> GPCompRegressor: ...
    def predict(self, X: npt.ArrayLike, return_std: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]: ...
