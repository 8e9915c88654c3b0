"""scikit-learn's estimator checks that apply to sequence models, and their equivalents.

The models take lists of (n_frames, n_dims) movements, not a 2-D array of
i.i.d. rows, so ``check_estimator`` as a whole does not apply. These of
scikit-learn's own checks run unchanged on ``LeftRightHMM`` and
``MovementRecognizer``:

- ``check_get_params_invariance``: ``get_params(deep=False)`` is a subset of the deep one;
- ``check_set_params``: ``set_params`` stores any value and ``get_params`` returns it;
- ``check_no_attributes_set_in_init``: ``__init__`` sets only the hyperparameters;
- ``check_parameters_default_constructible``: defaults are immutable plain values;
- ``check_estimator_repr``, ``check_estimator_cloneable``: repr and clone work.

``check_estimators_unfitted`` runs in its older form: predicting before
``fit`` raises an error that is both a ValueError and an AttributeError
(:class:`parametric_hmm.exceptions.NotFittedError`, built like
scikit-learn's). The current check demands scikit-learn's own class, which
would make scikit-learn a run-time dependency.

The checks that fit or predict on 2-D arrays of rows (``check_fit2d_*``,
``check_dont_overwrite_parameters``, ``check_fit_check_is_fitted``,
``check_estimators_overwrite_params``, ``check_n_features_in``, the
classifier and dtype checks, ...) do not apply: a row is not a movement.
Their intent is tested here on movements: fitting adds only attributes
ending in ``_`` and changes no hyperparameter, ``check_is_fitted`` fails
before ``fit`` and passes after, and a clone round trip gives an unfitted
estimator that refits to the same parameters.

``ParametricHMM`` runs the same checks.
"""

import copy

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.exceptions import NotFittedError

sklearn = pytest.importorskip("sklearn")
from sklearn.base import clone  # noqa: E402
from sklearn.exceptions import NotFittedError as SklearnNotFittedError  # noqa: E402
from sklearn.utils import estimator_checks  # noqa: E402
from sklearn.utils.validation import check_is_fitted  # noqa: E402

APPLICABLE = [
    "check_get_params_invariance",
    "check_set_params",
    "check_no_attributes_set_in_init",
    "check_parameters_default_constructible",
    "check_estimator_repr",
    "check_estimator_cloneable",
]


def _hmm():
    return ph.LeftRightHMM(n_states=3, min_duration=2, max_duration=4, n_iter=30)


def _recognizer():
    return ph.MovementRecognizer({"a": _hmm(), "b": _hmm()}, priors={"a": 0.4, "b": 0.6})


def _movements(seed=0):
    """(sequences, labels): 20 movements of each of two 3-state 2-D types."""
    rng = np.random.default_rng(seed)
    probs = np.full((3, 4), 0.0)
    probs[:, 1:] = 1 / 3
    sequences, labels = [], []
    for label, sign in (("a", 1.0), ("b", -1.0)):
        means = sign * np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]])
        model = ph.LeftRightHMM.from_parameters(
            means, np.full(3, 0.05), probs, covariance_type="spherical"
        )
        sequences += model.sample(20, random_state=rng)
        labels += [label] * 20
    return sequences, labels


def _cases():
    yield "LeftRightHMM", _hmm
    yield "MovementRecognizer", _recognizer
    yield "ParametricHMM", lambda: ph.ParametricHMM(n_states=5)


@pytest.mark.parametrize(
    ("make", "check"),
    [
        pytest.param(make, check, id=f"{name}-{check}")
        for name, make in _cases()
        for check in APPLICABLE
    ],
)
def test_scikit_learn_check(make, check):
    estimator = make()
    getattr(estimator_checks, check)(type(estimator).__name__, estimator)


def test_predicting_before_fit_raises_a_value_and_attribute_error():
    recognizer = _recognizer()
    sequences, _ = _movements()
    for method in (recognizer.predict, recognizer.predict_proba, recognizer.recognize_many):
        with pytest.raises(ValueError, match="not trained yet") as error:
            method(sequences[:2])
        assert isinstance(error.value, AttributeError)
    with pytest.raises(AttributeError):
        recognizer.classes_  # noqa: B018


def test_parametric_hmm_is_not_fitted_before_fit():
    with pytest.raises(SklearnNotFittedError):
        check_is_fitted(ph.ParametricHMM())


def test_left_right_hmm_is_fitted_only_after_fit_and_methods_say_so():
    model = _hmm()
    with pytest.raises(SklearnNotFittedError):
        check_is_fitted(model)
    assert not hasattr(model, "means_") and not hasattr(model, "n_dims")
    X = np.zeros((8, 2))
    for method in (model.score, model.score_prefix, model.decode, model.posteriors):
        with pytest.raises(NotFittedError, match=r"has no parameters yet: call fit\(sequences\)"):
            method(X)
    with pytest.raises(ValueError, match="has no parameters yet"):  # a ValueError too
        model.sample()
    sequences, _ = _movements()
    model.fit(sequences[:20])
    check_is_fitted(model)
    check_is_fitted(ph.LeftRightHMM.from_parameters(model.means_, model.covars_, [[1.0]] * 3))


@pytest.mark.parametrize("make", [_hmm, _recognizer], ids=["LeftRightHMM", "MovementRecognizer"])
def test_fit_adds_only_fitted_attributes_and_keeps_the_hyperparameters(make):
    estimator = make()
    sequences, labels = _movements()
    before = {k: copy.deepcopy(v) for k, v in vars(estimator).items()}
    if isinstance(estimator, ph.MovementRecognizer):
        estimator.fit(sequences, labels)
    else:
        estimator.fit(sequences[:20])
    added = set(vars(estimator)) - set(before)
    assert added and all(name.endswith("_") and not name.startswith("_") for name in added)
    for name in estimator.get_params(deep=False):
        if name == "models":  # the templates stay unfitted: fit trains copies
            assert all(not hasattr(m, "means_") for m in estimator.models.values())
        else:
            np.testing.assert_equal(getattr(estimator, name), before[name])


def test_clone_round_trip_refits_to_the_same_parameters():
    sequences, _ = _movements()
    model = _hmm().set_params(n_jobs=2).fit(sequences[:20])
    copy_ = clone(model)
    assert copy_.get_params() == model.get_params() and copy_.n_jobs == 2
    assert not hasattr(copy_, "means_")
    copy_.fit(sequences[:20])
    np.testing.assert_array_equal(copy_.means_, model.means_)
    np.testing.assert_array_equal(copy_.duration_probs_, model.duration_probs_)


def test_clone_of_a_recognizer_of_fitted_models_is_unfitted_and_refits():
    # scikit-learn's clone copies every estimator among the hyperparameters
    # unfitted, the models dict included: the clone must be fit before use.
    sequences, labels = _movements()
    by_label = {k: [X for X, y in zip(sequences, labels, strict=True) if y == k] for k in "ab"}
    fitted = {k: _hmm().fit(movements) for k, movements in by_label.items()}
    recognizer = ph.MovementRecognizer(fitted, priors={"a": 0.4, "b": 0.6}, n_jobs=None)
    check_is_fitted(recognizer)
    np.testing.assert_array_equal(recognizer.classes_, ["a", "b"])
    copy_ = clone(recognizer)
    with pytest.raises(SklearnNotFittedError):
        check_is_fitted(copy_)
    with pytest.raises(NotFittedError, match=r"not trained yet: call fit\(sequences, labels"):
        copy_.recognize(sequences[0])
    assert not hasattr(copy_, "classes_")
    copy_.fit(sequences, labels)
    assert copy_.predict(sequences) == recognizer.predict(sequences)
    np.testing.assert_array_equal(
        copy_.predict_proba(sequences), recognizer.predict_proba(sequences)
    )
