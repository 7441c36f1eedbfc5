"""gpcomp.sklearn.GPCompRegressor: scikit-learn's own estimator checks, and the tools users
combine it with."""
import numpy as np
import pytest

sklearn = pytest.importorskip("sklearn")
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402
from sklearn.preprocessing import StandardScaler  # noqa: E402
from sklearn.utils.estimator_checks import check_estimator  # noqa: E402

import gpcomp  # noqa: E402
from gpcomp.sklearn import GPCompRegressor  # noqa: E402


def test_check_estimator():
    # Every check runs and passes: check_estimator raises on the first failure, and a skipped
    # check (scikit-learn only warns) is made an error here. A restart-free fit keeps the 41
    # checks' small fits quick; restarts change nothing they test.
    import warnings

    from sklearn.exceptions import SkipTestWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", SkipTestWarning)
        check_estimator(GPCompRegressor(restarts=0))


def test_defaults_are_gpcomp_fits():
    import inspect

    defaults = gpcomp.fit_defaults()
    for name, parameter in inspect.signature(GPCompRegressor).parameters.items():
        if name in defaults:
            assert parameter.default == (defaults[name] if name not in ("bounds", "priors") else None), name
    assert GPCompRegressor().kernel == inspect.signature(gpcomp.fit).parameters["kernel"].default


def test_predict_matches_gpcomp_fit(pendulum):
    X, y, _ = pendulum
    estimator = GPCompRegressor(restarts=1).fit(X, y)
    model = gpcomp.fit(X, y, restarts=1)
    assert estimator.model_.to_dict()["outputs"] == model.to_dict()["outputs"]
    mean, std = estimator.predict(X[:20], return_std=True)
    assert mean.shape == (20,) and std.shape == (20,)
    ref_mean, ref_std = model.predict(X[:20], return_std=True)
    assert np.array_equal(mean, ref_mean[:, 0]) and np.array_equal(std, ref_std[:, 0])
    observation = GPCompRegressor(restarts=1, kind="observation").fit(X, y).predict(X[:20], return_std=True)[1]
    assert (observation > std).all()
    assert estimator.score(X, y) > 0.9


def test_multioutput_and_feature_names(planar2):
    pd = pytest.importorskip("pandas")
    X, Y, _, inputs = planar2
    frame = pd.DataFrame(X[:300], columns=inputs)
    estimator = GPCompRegressor(restarts=0).fit(frame, Y[:300])
    assert list(estimator.feature_names_in_) == inputs and estimator.n_features_in_ == 6
    assert estimator.model_.input_names == inputs
    assert estimator.predict(frame.iloc[:7]).shape == (7, 2)


def test_pipeline_grid_search_cross_val_score(pendulum):
    X, y, _ = pendulum
    X, y = X[::2], y[::2]
    pipeline = make_pipeline(StandardScaler(), GPCompRegressor(restarts=0))
    scores = cross_val_score(pipeline, X, y, cv=KFold(3))
    assert scores.shape == (3,) and (scores > 0.5).all()
    search = GridSearchCV(GPCompRegressor(restarts=0), {"kernel": ["se_ard", "matern52_ard"]}, cv=KFold(3))
    search.fit(X, y)
    assert search.best_params_["kernel"] in ("se_ard", "matern52_ard")
    assert np.isfinite(search.cv_results_["mean_test_score"]).all()


def test_bad_parameters_raise(pendulum):
    X, y, _ = pendulum
    with pytest.raises(gpcomp.errors.BadKernelSpecError):
        GPCompRegressor(kernel="rbf").fit(X, y)
    with pytest.raises(ValueError, match="kind"):
        GPCompRegressor(kind="noisy", restarts=0).fit(X, y)
    with pytest.raises(ValueError, match="threads"):
        GPCompRegressor(threads=-2, restarts=0).fit(X, y)
