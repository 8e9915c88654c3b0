"""LeftRightHMM.score_gradient against central finite differences."""

import numpy as np
import pytest

import parametric_hmm as ph

H = 1e-6


def random_model(covariance_type, seed=0, n_states=3, n_dims=2):
    rng = np.random.default_rng(seed)
    means = rng.normal(size=(n_states, n_dims))
    if covariance_type == "full":
        factors = rng.normal(scale=0.4, size=(n_states, n_dims, n_dims))
        covars = factors @ np.swapaxes(factors, 1, 2) + 0.5 * np.eye(n_dims)
    elif covariance_type == "diag":
        covars = rng.uniform(0.4, 1.5, (n_states, n_dims))
    else:
        covars = rng.uniform(0.4, 1.5, n_states)
    probs = rng.uniform(0.2, 1.0, (n_states, 4))
    probs[:, 0] = 0.0  # durations 2..4
    probs /= probs.sum(axis=1, keepdims=True)
    return ph.LeftRightHMM.from_parameters(means, covars, probs, covariance_type=covariance_type)


def log_likelihood(model, X, complete, means=None, covars=None, eta=None):
    probs = model.duration_probs_
    if eta is not None:
        weights = np.where(probs > 0, np.exp(eta - eta.max(axis=1, keepdims=True)), 0.0)
        probs = weights / weights.sum(axis=1, keepdims=True)
    changed = ph.LeftRightHMM.from_parameters(
        model.means_ if means is None else means,
        model.covars_ if covars is None else covars,
        probs,
        covariance_type=model.covariance_type,
    )
    return changed.score(X) if complete else changed.score_prefix(X)


def numeric_gradient(function, array):
    gradient = np.zeros_like(array)
    for index in np.ndindex(array.shape):
        step = np.zeros_like(array)
        step[index] = H
        gradient[index] = (function(array + step) - function(array - step)) / (2 * H)
    return gradient


@pytest.mark.parametrize("covariance_type", ["full", "diag", "spherical"])
@pytest.mark.parametrize("complete", [True, False], ids=["complete", "prefix"])
def test_score_gradient_equals_central_finite_differences(covariance_type, complete):
    model = random_model(covariance_type)
    rng = np.random.default_rng(1)
    X = rng.normal(size=(7 if complete else 5, 2))
    result = model.score_gradient(X, complete=complete)
    expected = model.score(X) if complete else model.score_prefix(X)
    assert result.log_likelihood == pytest.approx(expected, rel=1e-12)

    numeric_means = numeric_gradient(
        lambda m: log_likelihood(model, X, complete, means=m), model.means_
    )
    np.testing.assert_allclose(result.means, numeric_means, rtol=1e-5, atol=1e-7)

    if covariance_type == "full":
        # A symmetric change S of Sigma changes l by sum(G * S): test along random S.
        for seed in range(3):
            S = np.random.default_rng(seed).normal(size=model.covars_.shape)
            S = S + np.swapaxes(S, 1, 2)
            numeric = (
                log_likelihood(model, X, complete, covars=model.covars_ + H * S)
                - log_likelihood(model, X, complete, covars=model.covars_ - H * S)
            ) / (2 * H)
            assert np.sum(result.covars * S) == pytest.approx(numeric, rel=1e-5)
    else:
        numeric_covars = numeric_gradient(
            lambda c: log_likelihood(model, X, complete, covars=c), model.covars_
        )
        np.testing.assert_allclose(result.covars, numeric_covars, rtol=1e-5, atol=1e-7)

    with np.errstate(divide="ignore"):
        eta = np.where(model.duration_probs_ > 0, np.log(model.duration_probs_), 0.0)
    numeric_eta = numeric_gradient(lambda e: log_likelihood(model, X, complete, eta=e), eta)
    np.testing.assert_allclose(result.log_durations, numeric_eta, rtol=1e-5, atol=1e-7)
    assert np.all(result.log_durations[model.duration_probs_ == 0] == 0)


def test_score_gradient_of_an_impossible_sequence_says_why():
    model = random_model("diag")
    with pytest.raises(ValueError, match="accepts 6 to 12 frames"):
        model.score_gradient(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="cannot be the start of one"):
        model.score_gradient(np.zeros((13, 2)), complete=False)


def test_observation_noise_adds_its_variance_and_returns_a_new_model():
    model = random_model("full")
    noisy = model.with_observation_noise(0.1)
    assert noisy is not model and model.with_observation_noise(0.0) is model
    np.testing.assert_allclose(noisy.covars_, model.covars_ + 0.01 * np.eye(2))
    diag = random_model("diag").with_observation_noise(0.1)
    np.testing.assert_allclose(diag.covars_, random_model("diag").covars_ + 0.01)
    with pytest.raises(ValueError, match="observation noise must be >= 0"):
        model.with_observation_noise(-0.1)
