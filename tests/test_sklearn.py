"""scikit-learn citizenship: get_params/set_params, clone, grid search, cross-validation."""

import numpy as np
import pytest

import parametric_hmm as ph
from conftest import reach, training_set

sklearn = pytest.importorskip("sklearn")
from sklearn.base import clone  # noqa: E402
from sklearn.model_selection import GridSearchCV, cross_val_score  # noqa: E402

TOY = dict(min_duration=5, max_duration=25, n_samples=None)


@pytest.mark.parametrize(
    "estimator",
    [
        ph.LeftRightHMM(n_states=4, covariance_type="diag", min_duration=[1, 2, 3, 4]),
        ph.ParametricHMM(n_states=7, layout="linear", extrapolation=0.2),
        ph.ParametricHMM(layout="linear", ridge="loo"),
        ph.MovementRecognizer(
            {"point": ph.ParametricHMM(n_states=7), "grasp": ph.LeftRightHMM()},
            priors={"point": 0.3, "grasp": 0.7},
            observation_noise=0.01,
        ),
    ],
    ids=["LeftRightHMM", "ParametricHMM", "ParametricHMM-ridge", "MovementRecognizer"],
)
def test_clone_gives_an_unfitted_estimator_with_equal_hyperparameters(estimator):
    copy = clone(estimator)
    assert type(copy) is type(estimator) and copy is not estimator
    shallow, original = copy.get_params(deep=False), estimator.get_params(deep=False)
    assert set(shallow) == set(original)
    for name, value in original.items():
        if isinstance(value, dict):
            assert set(shallow[name]) == set(value)
        else:
            np.testing.assert_equal(shallow[name], value)
    assert repr(copy) == repr(estimator)


def test_set_params_changes_hyperparameters_and_names_the_valid_ones():
    model = ph.ParametricHMM()
    assert model.set_params(n_states=12, local_iter=0) is model
    assert model.get_params()["n_states"] == 12 and model.local_iter == 0
    assert model.get_params()["ridge"] == 0.0
    model.set_params(layout="linear", ridge="loo")
    assert model.get_params()["ridge"] == "loo" and "ridge='loo'" in repr(model)
    with pytest.raises(ValueError, match=r"'n_state' is not a hyperparameter of ParametricHMM"):
        model.set_params(n_state=3)
    recognizer = ph.MovementRecognizer({"a": ph.LeftRightHMM()}, observation_noise=0.0)
    recognizer.set_params(observation_noise=0.02)
    assert recognizer.get_params()["observation_noise"] == 0.02


class UnreadableData:
    """Training data that fails the test as soon as fit reads any of it."""

    def _refuse(self, *args, **kwargs):
        raise AssertionError("fit read the data before checking the hyperparameters")

    __getitem__ = __iter__ = __len__ = __array__ = _refuse


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"layout": "gird"}, r"layout must be one of \('auto', 'grid', 'scattered', 'linear'\)"),
        ({"local_iter": -1}, "local_iter must be an integer >= 0"),
        ({"extrapolation": -0.1}, "extrapolation must be >= 0"),
        ({"covariance_type": "tied"}, "covariance_type must be one of"),
        ({"n_samples": 30}, r"n_samples must be None or an integer the model can produce"),
        ({"duration_floor": 1.0}, r"duration_floor must lie in \[0, 1\)"),
        ({"n_iter": 0}, "n_iter must be a positive integer"),
        ({"layout": "linear", "ridge": -0.5}, r"ridge must be a finite number >= 0 or 'loo'"),
        ({"layout": "linear", "ridge": float("nan")}, r"ridge must be a finite number >= 0"),
        ({"layout": "linear", "ridge": float("inf")}, r"ridge must be a finite number >= 0"),
        ({"layout": "linear", "ridge": "LOO"}, r"ridge must be .* or 'loo', got 'LOO'"),
        ({"layout": "linear", "ridge": True}, r"ridge must be .* or 'loo', got True"),
        ({"layout": "linear", "ridge": [0.1]}, r"ridge must be .* or 'loo', got \[0.1\]"),
        (
            {"layout": "grid", "ridge": 0.5},
            r"ridge=0.5 penalises the slope of the linear layout, but layout='grid': "
            r"pass layout='linear'",
        ),
        ({"ridge": "loo"}, r"ridge='loo' .* but layout='auto': pass layout='linear'"),
    ],
)
def test_bad_hyperparameters_fail_before_any_training(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ph.ParametricHMM(**kwargs).fit(UnreadableData(), UnreadableData())


def negative_position_error(model, sequences, parameters):
    """Scorer: minus the median distance of the estimated from the true settings."""
    estimates = np.array([model.estimate(X).setting for X in sequences])
    return -float(np.median(np.linalg.norm(estimates - parameters, axis=1)))


def test_grid_search_over_n_states_refits_and_scores_each_candidate():
    sequences, parameters = training_set(repetitions=4, seed=3)
    repetition = np.arange(len(sequences)) % 4
    folds = [(np.flatnonzero(repetition != k), np.flatnonzero(repetition == k)) for k in (0, 1)]
    search = GridSearchCV(
        ph.ParametricHMM(**TOY),
        {"n_states": [5, 10]},
        cv=folds,
        scoring=negative_position_error,
        refit=True,
    )
    search.fit(sequences, parameters)
    # Each entry of the table is the score of a fresh fit on that fold.
    for c, n_states in enumerate([5, 10]):
        for k, (train, test) in enumerate(folds):
            model = ph.ParametricHMM(n_states=n_states, **TOY).fit(
                [sequences[i] for i in train], parameters[train]
            )
            expected = negative_position_error(
                model, [sequences[i] for i in test], parameters[test]
            )
            assert search.cv_results_[f"split{k}_test_score"][c] == pytest.approx(expected)
    assert search.best_params_["n_states"] in (5, 10)
    assert search.best_estimator_.n_states == search.best_params_["n_states"]
    assert search.best_score_ > -0.05  # a few centimetres at most on the toy reach


def test_cross_validated_recognizer_classifies_held_out_movements():
    point, point_settings = training_set("point", repetitions=2, seed=4)
    grasp, grasp_settings = training_set("grasp", repetitions=2, seed=5)
    sequences = point + grasp
    labels = ["point"] * len(point) + ["grasp"] * len(grasp)
    settings = np.concatenate([point_settings, grasp_settings])
    recognizer = ph.MovementRecognizer(
        {
            "point": ph.ParametricHMM(n_states=10, **TOY),
            "grasp": ph.ParametricHMM(n_states=10, **TOY),
        }
    )
    repetition = np.tile(np.arange(len(point)) % 2, 2)
    folds = [(np.flatnonzero(repetition != k), np.flatnonzero(repetition == k)) for k in (0, 1)]
    scores = cross_val_score(
        recognizer, sequences, labels, cv=folds, params={"parameters": settings}
    )
    np.testing.assert_array_equal(scores, [1.0, 1.0])
    assert not hasattr(recognizer, "models_")  # cross_val_score fitted clones, not the original
    held_out = reach([0.5, 0.3], kind="grasp", rng=np.random.default_rng(6))
    fitted = clone(recognizer).fit(sequences, labels, settings)
    assert fitted.predict([held_out]) == ["grasp"]
