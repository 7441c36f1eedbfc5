"""A scikit-learn estimator over gpcomp's engine.

GPCompRegressor fits one GP per target with gpcomp.fit (gp-fit's options, same defaults) and
predicts with the runtime predictor; it works in Pipeline, GridSearchCV and cross_val_score.
Its fitted ``model_`` is a gpcomp.Model: ``model_.save("model.json")`` writes the file a C++
controller loads.
"""

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

import gpcomp

try:  # scikit-learn >= 1.6
    from sklearn.utils.validation import validate_data as _validate_data
except ImportError:  # scikit-learn 1.2 to 1.5: the estimator's own method
    def _validate_data(estimator, *args, **kwargs):
        return estimator._validate_data(*args, **kwargs)


class GPCompRegressor(RegressorMixin, BaseEstimator):
    """Gaussian-process regression with gpcomp (one GP per target column).

    Parameters are gpcomp.fit's options of the same names (see help(gpcomp.fit)); ``kind``
    chooses what predict(return_std=True) gives: the standard deviation of the latent function
    ("latent", the default, as gpcomp's runtime) or of a new noisy observation ("observation",
    what scikit-learn's GaussianProcessRegressor gives with a WhiteKernel).

    Attributes after fit: ``model_`` (gpcomp.Model), ``n_features_in_``, ``feature_names_in_``
    (when X has string column names, e.g. a pandas DataFrame), ``report_`` (the fit report).
    """

    def __init__(self, kernel="se_ard", *, method="auto", inducing=0, objective="lml", optimizer="auto",
                 restarts=0, seed=0, max_iters=1000, bounds=None, priors=None, basis="none", kind="latent",
                 threads=0):
        self.kernel = kernel
        self.method = method
        self.inducing = inducing
        self.objective = objective
        self.optimizer = optimizer
        self.restarts = restarts
        self.seed = seed
        self.max_iters = max_iters
        self.bounds = bounds
        self.priors = priors
        self.basis = basis
        self.kind = kind
        self.threads = threads

    def fit(self, X, y):
        X, y = _validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        if X.shape[0] < 2:
            # scikit-learn's phrasing for this case (check_fit2d_1sample); the engine needs two.
            raise gpcomp.errors.TooFewRowsError(f"GPCompRegressor needs at least 2 samples, got n_samples = {X.shape[0]}")
        names = [str(n) for n in self.feature_names_in_] if hasattr(self, "feature_names_in_") else None
        self._y_ndim = y.ndim
        self.model_ = gpcomp.fit(X, y, kernel=self.kernel, method=self.method, inducing=self.inducing,
                                 objective=self.objective, optimizer=self.optimizer, restarts=self.restarts,
                                 seed=self.seed, max_iters=self.max_iters, bounds=self.bounds, priors=self.priors,
                                 basis=self.basis, threads=self.threads, input_names=names)
        self.report_ = self.model_.report
        self.model_.predict(X[:1], kind=self.kind, threads=self.threads)  # checks kind and threads now, not at predict
        return self

    def predict(self, X, return_std=False):
        """Mean, or (mean, std); shape (n,) for a 1-D y at fit time, else (n, m)."""
        check_is_fitted(self, "model_")
        X = _validate_data(self, X, reset=False, dtype=np.float64)
        result = self.model_.predict(X, return_std=return_std, kind=self.kind, threads=self.threads)
        if self._y_ndim == 1:
            result = tuple(r[:, 0] for r in result) if return_std else result[:, 0]
        return result

    def _more_tags(self):  # scikit-learn < 1.6
        return {"multioutput": True}

    def __sklearn_tags__(self):  # scikit-learn >= 1.6
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags
