"""LeftRightHMM: densities, inference through the public API, Baum-Welch, bad input."""

import itertools
import pickle

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import multivariate_normal

import parametric_hmm as ph
from conftest import reach
from parametric_hmm._core import gaussian, kernels


def random_covariances(rng, n_states, n_dims, covariance_type, scale=0.3):
    if covariance_type == "full":
        factors = rng.normal(scale=scale, size=(n_states, n_dims, n_dims))
        return factors @ np.swapaxes(factors, 1, 2) + 0.05 * np.eye(n_dims)
    if covariance_type == "diag":
        return rng.uniform(0.05, 0.5, size=(n_states, n_dims))
    return rng.uniform(0.05, 0.5, size=n_states)


def random_model(rng, n_states=3, n_dims=2, min_duration=2, max_duration=4, covariance_type="full"):
    probs = np.zeros((n_states, max_duration))
    probs[:, min_duration - 1 :] = rng.random((n_states, max_duration - min_duration + 1)) + 0.1
    probs /= probs.sum(axis=1, keepdims=True)
    means = np.cumsum(rng.normal(size=(n_states, n_dims)), axis=0)
    covars = random_covariances(rng, n_states, n_dims, covariance_type)
    return ph.LeftRightHMM.from_parameters(means, covars, probs, covariance_type=covariance_type)


@pytest.mark.parametrize("covariance_type", ["full", "diag", "spherical"])
def test_log_densities_equal_scipy_multivariate_normal(covariance_type):
    rng = np.random.default_rng(0)
    n_states, n_dims = 4, 5
    means = rng.normal(size=(n_states, n_dims))
    covars = random_covariances(rng, n_states, n_dims, covariance_type)
    X = rng.normal(size=(30, n_dims))
    factors = gaussian.factorize(means, covars, covariance_type)
    full = gaussian.as_full(covars, covariance_type, n_dims)
    expected = np.stack(
        [multivariate_normal(means[i], full[i]).logpdf(X) for i in range(n_states)], axis=1
    )
    np.testing.assert_allclose(gaussian.log_densities(X, factors), expected, rtol=1e-10)
    for kind in ("loops", "numpy"):
        kernel = gaussian.DENSITY_IMPLEMENTATIONS[kind][
            "full" if covariance_type == "full" else "diag"
        ]
        everywhere = np.zeros(n_states, np.int64), np.full(n_states, len(X) - 1)
        result = kernel(X, factors.means, factors.whitening, factors.log_normalizer, *everywhere)
        np.testing.assert_allclose(result, expected, rtol=1e-10)
        # Frame windows: the same values inside, -inf outside, in both forms.
        first, last = np.array([2, 0, 5, 12]), np.array([7, 3, 29, 11])  # state 3: no frame
        windowed = kernel(X, factors.means, factors.whitening, factors.log_normalizer, first, last)
        t = np.arange(len(X))[:, None]
        inside = (t >= first) & (t <= last)
        np.testing.assert_allclose(windowed[inside], expected[inside], rtol=1e-10)
        assert np.all(windowed[~inside] == -np.inf)


@pytest.mark.parametrize("covariance_type", ["full", "diag"])
def test_weighted_covariances_equal_a_direct_weighted_average(covariance_type):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(40, 3))
    weights = rng.random((40, 2))
    means = weights.T @ X / weights.sum(axis=0)[:, None]
    np.testing.assert_allclose(gaussian.weighted_means(X, weights), means, rtol=1e-12)
    covars = gaussian.weighted_covariances(X, weights, means, covariance_type, min_covar=1e-3)
    for i in range(2):
        residual = X - means[i]
        direct = (weights[:, i, None] * residual).T @ residual / weights[:, i].sum()
        direct += 1e-3 * np.eye(3)
        np.testing.assert_allclose(
            covars[i], direct if covariance_type == "full" else np.diag(direct), rtol=1e-12
        )


def brute_force(model, X):
    """Every segmentation's log joint, and its state path."""
    log_b = model.log_emissions(X)
    with np.errstate(divide="ignore"):
        log_d = np.log(model.duration_probs_)
    joints, paths = [], []
    for durations in itertools.product(range(1, log_d.shape[1] + 1), repeat=model.n_states):
        if sum(durations) != len(X):
            continue
        states = np.repeat(np.arange(model.n_states), durations)
        joint = sum(log_d[i, d - 1] for i, d in enumerate(durations))
        joints.append(joint + log_b[np.arange(len(X)), states].sum())
        paths.append(states)
    return np.array(joints), paths


@pytest.mark.parametrize("complete", [True, False])
@pytest.mark.parametrize("n_frames", [3, 7, 10, 14])
def test_occupied_frames_are_the_hull_of_every_possible_path(complete, n_frames):
    # Duration supports 1..3, 2..3 and {1, 3} (a hole), enumerated exhaustively.
    probs = np.array([[0.3, 0.3, 0.4], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]])
    log_durations = np.where(probs > 0, np.log(np.where(probs > 0, probs, 1.0)), -np.inf)
    n_states, max_duration = log_durations.shape
    seen = [set() for _ in range(n_states)]
    for durations in itertools.product(range(1, max_duration + 1), repeat=n_states):
        if any(log_durations[i, d - 1] == -np.inf for i, d in enumerate(durations)):
            continue
        states = np.repeat(np.arange(n_states), durations)
        if complete and len(states) != n_frames:
            continue
        if not complete and len(states) < n_frames:
            continue  # a prefix of n_frames: the path must reach at least that far
        for t, i in enumerate(states[:n_frames]):
            seen[i].add(t)
    first, last = kernels.occupied_frames(log_durations, n_frames, complete)
    if not any(seen):
        return  # no path of this length (complete, 3 frames): nothing to bound
    for i in range(n_states):
        if seen[i]:
            assert first[i] <= min(seen[i]) and max(seen[i]) <= last[i]
            if i < 2:  # supports without holes: the windows are tight
                assert (first[i], last[i]) == (min(seen[i]), max(seen[i]))
        else:  # a prefix that cannot reach the state yet
            assert first[i] > last[i]


@pytest.mark.parametrize("covariance_type", ["full", "diag", "spherical"])
def test_score_posteriors_and_decode_equal_brute_force(covariance_type):
    rng = np.random.default_rng(2)
    model = random_model(rng, covariance_type=covariance_type)
    X = model.sample(1, random_state=3)[0]
    joints, paths = brute_force(model, X)
    assert model.score(X) == pytest.approx(logsumexp(joints), abs=1e-10)
    weights = np.exp(joints - logsumexp(joints))
    expected = np.zeros((len(X), model.n_states))
    for weight, path in zip(weights, paths, strict=False):
        expected[np.arange(len(X)), path] += weight
    np.testing.assert_allclose(model.posteriors(X), expected, atol=1e-10)
    log_prob, states = model.decode(X)
    assert log_prob == pytest.approx(joints.max(), abs=1e-10)
    np.testing.assert_array_equal(states, paths[int(np.argmax(joints))])


def test_score_is_minus_infinity_outside_the_feasible_lengths():
    rng = np.random.default_rng(4)
    model = random_model(rng, n_states=3, min_duration=2, max_duration=4)
    assert model.length_range == (6, 12)
    for n_frames, feasible in [(5, False), (6, True), (12, True), (13, False)]:
        score = model.score(rng.normal(size=(n_frames, 2)))
        assert np.isfinite(score) == feasible
    # A prefix may be shorter than a movement but never longer.
    assert np.isfinite(model.score_prefix(rng.normal(size=(2, 2))))
    assert model.score_prefix(rng.normal(size=(13, 2))) == -np.inf


def test_prefix_of_a_complete_movement_is_at_least_its_score():
    rng = np.random.default_rng(5)
    model = random_model(rng)
    X = model.sample(1, random_state=6)[0]
    # Finished movements are among the prefixes, which add unfinished ones.
    assert model.score_prefix(X) >= model.score(X)


def test_score_many_equals_individual_scores():
    rng = np.random.default_rng(7)
    model = random_model(rng, n_states=4)
    sequences = [*model.sample(6, random_state=8), rng.normal(size=(3, 2))]
    np.testing.assert_allclose(
        model.score_many(sequences), [model.score(X) for X in sequences], rtol=1e-12
    )


def test_sample_lengths_and_states_follow_the_duration_bounds():
    rng = np.random.default_rng(9)
    model = random_model(rng, n_states=5, min_duration=2, max_duration=4)
    sequences, states = model.sample_with_states(50, random_state=10)
    for X, labels in zip(sequences, states, strict=False):
        assert X.shape == (len(labels), 2)
        counts = np.bincount(labels, minlength=5)
        assert np.all((counts >= 2) & (counts <= 4))
        assert np.all(np.diff(labels) >= 0)


def test_fit_recovers_means_and_duration_distributions_from_sampled_data():
    rng = np.random.default_rng(11)
    n_states, n_dims = 5, 3
    means = np.cumsum(np.full((n_states, n_dims), 2.0), axis=0)
    covars = np.full((n_states, n_dims), 0.1)
    probs = np.zeros((n_states, 6))
    probs[:, 2:] = rng.dirichlet(np.ones(4) * 3, size=n_states)
    truth = ph.LeftRightHMM.from_parameters(means, covars, probs, covariance_type="diag")
    data = truth.sample(400, random_state=12)
    model = ph.LeftRightHMM(
        n_states=n_states, min_duration=3, max_duration=6, covariance_type="diag", n_iter=100
    ).fit(data)
    assert model.converged_
    np.testing.assert_allclose(model.means_, means, atol=0.05)
    np.testing.assert_allclose(model.covars_, covars, atol=0.02)
    np.testing.assert_allclose(model.duration_probs_, probs, atol=0.05)
    assert model.score_many(data).sum() >= truth.score_many(data).sum() - 1e-6 * len(data)


@pytest.mark.parametrize("covariance_type", ["full", "diag", "spherical"])
def test_baum_welch_never_decreases_the_log_likelihood(covariance_type):
    rng = np.random.default_rng(13)
    truth = random_model(rng, n_states=4, n_dims=3, covariance_type="full")
    data = truth.sample(30, random_state=14)
    model = ph.LeftRightHMM(
        n_states=4,
        min_duration=2,
        max_duration=4,
        covariance_type=covariance_type,
        min_covar=1e-9,
        n_iter=25,
        tol=0.0,
    )
    model.fit(data)  # tol=0: runs until the gain is lost in rounding
    history = np.array(model.log_likelihood_history_)
    assert len(history) > 5
    assert np.all(np.diff(history) >= -1e-12 * np.abs(history[1:]))
    assert history[-1] > history[0]


def test_fit_warns_when_n_iter_is_reached_before_convergence():
    rng = np.random.default_rng(13)
    data = random_model(rng, n_states=4, n_dims=3).sample(30, random_state=14)
    model = ph.LeftRightHMM(n_states=4, min_duration=2, max_duration=4, n_iter=2, tol=1e-12)
    with pytest.warns(ph.ConvergenceWarning, match="did not converge in n_iter=2 iterations"):
        model.fit(data)
    assert not model.converged_
    assert len(model.log_likelihood_history_) == 2


def test_fit_with_fixed_means_keeps_them_and_starts_from_init():
    rng = np.random.default_rng(15)
    truth = random_model(rng, n_states=3, n_dims=2)
    data = truth.sample(20, random_state=16)
    start = ph.LeftRightHMM(n_states=3, min_duration=2, max_duration=4, n_iter=20).fit(data)
    local = ph.LeftRightHMM(n_states=3, min_duration=2, max_duration=4, n_iter=3)
    local.fit_from(data[:5], init=start, fixed=("means",), n_iter=3)
    np.testing.assert_array_equal(local.means_, start.means_)
    assert not np.allclose(local.covars_, start.covars_)
    one_step = ph.LeftRightHMM(n_states=3, min_duration=2, max_duration=4)
    one_step.fit_from(data[:5], init=start, n_iter=1)
    assert one_step.log_likelihood_history_[0] == pytest.approx(start.score_many(data[:5]).sum())


def test_constant_coordinates_are_handled_by_the_covariance_floor():
    rng = np.random.default_rng(17)
    data = [
        np.column_stack([np.linspace(0, 1, 30), np.zeros(30)]) + rng.normal(0, [0.01, 0], (30, 2))
        for _ in range(4)
    ]
    model = ph.LeftRightHMM(n_states=5, min_duration=4, max_duration=8, n_iter=10, tol=1e-2)
    model.fit(data)
    assert np.all(np.isfinite(model.covars_))
    assert np.all(np.isfinite(model.score_many(data)))


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------


@pytest.fixture
def fitted():
    return random_model(np.random.default_rng(20))


def test_fit_names_a_sequence_of_infeasible_length_and_suggests_resampling():
    model = ph.LeftRightHMM(n_states=20, min_duration=4, max_duration=6)
    data = [np.zeros((100, 2)), np.zeros((50, 2))]
    with pytest.raises(ValueError, match=r"sequence 1 has 50 frames .* 80 to 120 .*ph\.resample"):
        model.fit(data)


@pytest.mark.parametrize(
    ("X", "message"),
    [
        (np.zeros((10, 3)), "has 3 dimensions, the model expects 2"),
        (np.zeros(10), r"must have shape \(n_frames, n_dims\)"),
        (np.zeros((0, 2)), "is empty"),
        (
            np.array([[0.0, 1.0], [np.nan, 0.0]] * 4),
            r"NaN or infinite values in rows \[1, 3, 5, 7\]",
        ),
    ],
)
def test_bad_sequences_raise_clear_errors(fitted, X, message):
    for method in (fitted.score, fitted.score_prefix, fitted.posteriors, fitted.decode):
        with pytest.raises(ValueError, match=message):
            method(X)


def test_posteriors_and_decode_of_an_infeasible_length_raise(fitted):
    with pytest.raises(ValueError, match=r"has 3 frames but the model accepts 6 to 12"):
        fitted.posteriors(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"has 30 frames but the model accepts 6 to 12"):
        fitted.decode(np.zeros((30, 2)))


def test_unfitted_model_says_how_to_get_parameters():
    with pytest.raises(ValueError, match=r"call fit\(sequences\)"):
        ph.LeftRightHMM().score(np.zeros((100, 2)))


def test_fit_rejects_an_empty_list_and_a_bare_array():
    with pytest.raises(ValueError, match="sequences is empty"):
        ph.LeftRightHMM().fit([])
    with pytest.raises(TypeError, match=r"wrap one as \[X\]"):
        ph.LeftRightHMM().fit(np.zeros((100, 2)))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"min_duration": 5, "max_duration": 4}, "must not exceed max_duration"),
        ({"min_duration": 0}, "integers >= 1"),
        ({"covariance_type": "tied"}, "covariance_type must be one of"),
        ({"max_duration": [4, 5]}, r"shape \(20,\)"),
    ],
)
def test_bad_hyperparameters_raise_on_fit(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ph.LeftRightHMM(**kwargs).fit([np.zeros((100, 2))])


def test_from_parameters_validates_shapes_definiteness_and_row_sums():
    means = np.zeros((2, 2))
    probs = np.array([[0.5, 0.5], [0.2, 0.8]])
    with pytest.raises(ValueError, match=r"covars must have shape \(2, 2, 2\)"):
        ph.LeftRightHMM.from_parameters(means, np.ones((2, 2)), probs)
    with pytest.raises(ValueError, match=r"states \[1\] is not positive definite"):
        ph.LeftRightHMM.from_parameters(means, np.stack([np.eye(2), -np.eye(2)]), probs)
    with pytest.raises(ValueError, match="rows must sum to 1"):
        ph.LeftRightHMM.from_parameters(means, np.stack([np.eye(2)] * 2), probs * 0.9)
    with pytest.raises(ValueError, match=r"states \[0\] are not"):
        ph.LeftRightHMM.from_parameters(
            means, np.array([0.0, 1.0]), probs, covariance_type="spherical"
        )


def test_from_parameters_reads_duration_bounds_from_the_support():
    probs = np.array([[0.0, 0.5, 0.5, 0.0], [0.0, 0.0, 0.0, 1.0]])
    model = ph.LeftRightHMM.from_parameters(
        np.zeros((2, 1)), np.ones(2), probs, covariance_type="spherical"
    )
    np.testing.assert_array_equal(model.min_duration, [2, 4])
    np.testing.assert_array_equal(model.max_duration, [3, 4])
    assert model.length_range == (6, 7)


@pytest.mark.parametrize("covariance_type", ["full", "diag"])
def test_whitened_moments_equal_a_direct_computation(covariance_type):
    rng = np.random.default_rng(21)
    means = rng.normal(size=(3, 4))
    covars = random_covariances(rng, 3, 4, covariance_type)
    X, weights = rng.normal(size=(25, 4)), rng.random((25, 3))
    factors = gaussian.factorize(means, covars, covariance_type)
    first, second = gaussian.whitened_moments(X, weights, factors)
    full = gaussian.as_full(covars, covariance_type, 4)
    for i in range(3):
        z = np.linalg.solve(np.linalg.cholesky(full[i]), (X - means[i]).T).T
        np.testing.assert_allclose(first[i], weights[:, i] @ z, rtol=1e-10)
        expected = (weights[:, i, None] * z).T @ z
        np.testing.assert_allclose(
            second[i], expected if covariance_type == "full" else np.diag(expected), rtol=1e-10
        )
    if covariance_type == "full":
        args = (X, weights, factors.means, factors.whitening)
        for a, b in zip(
            gaussian.MOMENT_IMPLEMENTATIONS["loops"](*args),
            gaussian.MOMENT_IMPLEMENTATIONS["numpy"](*args),
            strict=True,
        ):
            np.testing.assert_allclose(a, b, rtol=1e-10)


def test_compiled_whitening_equals_the_lapack_cholesky_and_solve():
    rng = np.random.default_rng(22)
    covars = random_covariances(rng, 5, 6, "full")
    whitening, log_det, ok = gaussian._whitening_loops(covars)
    assert ok
    cholesky = np.linalg.cholesky(covars)
    np.testing.assert_allclose(whitening, gaussian._invert_lower(cholesky), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(log_det, np.log(np.diagonal(cholesky, axis1=1, axis2=2)).sum(1))
    covars[2] = -np.eye(6)
    assert not gaussian._whitening_loops(covars)[2]


def test_a_pickled_model_leaves_its_inference_cache_behind_and_scores_the_same(toy_point_model):
    hmm = toy_point_model.model_at([0.3, 0.3])
    X = reach([0.3, 0.3], rng=np.random.default_rng(4))
    score = hmm.score(X)  # fills the cache of factors
    assert hmm._cache is not None
    copied = pickle.loads(pickle.dumps(hmm))
    assert copied._cache is None and hmm._cache is not None  # the original keeps its own
    assert copied.score(X) == score


def test_from_parameters_takes_hyperparameters_and_a_training_record():
    rng = np.random.default_rng(30)
    source = random_model(rng, n_states=3, n_dims=2)
    model = ph.LeftRightHMM.from_parameters(
        source.means_,
        source.covars_,
        source.duration_probs_,
        log_likelihood_history=[-5.0, -4.0],
        converged=True,
        min_duration=1,
        max_duration=5,
        n_iter=7,
        n_jobs=2,
    )
    assert (model.n_iter, model.n_jobs, model.max_duration) == (7, 2, 5)
    assert model.log_likelihood_history_ == [-5.0, -4.0] and model.converged_
    assert source.log_likelihood_history_ == [] and not source.converged_
    np.testing.assert_array_equal(model.duration_probs_[:, :4], source.duration_probs_)  # as given
    np.testing.assert_array_equal(model.duration_probs_[:, 4], 0.0)
    with pytest.raises(
        ValueError, match=r"support \[2, 2, 2\]..\[4, 4, 4\] do not fit min_duration=\[3, 3, 3\]"
    ):
        ph.LeftRightHMM.from_parameters(
            source.means_, source.covars_, source.duration_probs_, min_duration=3
        )
    with pytest.raises(ValueError, match="n_states=4 but means has 3 states"):
        ph.LeftRightHMM.from_parameters(
            source.means_, source.covars_, source.duration_probs_, n_states=4
        )
    with pytest.raises(TypeError, match="n_state"):
        ph.LeftRightHMM.from_parameters(
            source.means_, source.covars_, source.duration_probs_, n_state=3
        )


def test_fit_from_checks_its_start_and_options():
    rng = np.random.default_rng(31)
    start = random_model(rng, n_states=3, n_dims=2)
    data = start.sample(5, random_state=32)
    model = ph.LeftRightHMM(n_states=3, min_duration=2, max_duration=4)
    with pytest.raises(TypeError, match="init must be a fitted LeftRightHMM, got dict"):
        model.fit_from(data, init={})
    with pytest.raises(ValueError, match="has no parameters yet"):
        model.fit_from(data, init=ph.LeftRightHMM(n_states=3))
    with pytest.raises(ValueError, match="fixed may only name"):
        model.fit_from(data, init=start, fixed=("weights",))
    with pytest.raises(TypeError, match="fixed must be an iterable of parameter names"):
        model.fit_from(data, init=start, fixed="means")
    with pytest.raises(ValueError, match="n_iter must be a positive integer, got 0"):
        model.fit_from(data, init=start, n_iter=0)
    with pytest.raises(ValueError, match=r"shrinkage weight must lie in \[0, 1\], got 2"):
        model.fit_from(data, init=start, shrinkage=(start.covars_, 2))
    with pytest.raises(ValueError, match="fixed parameters need a starting model"):
        model.fit(data, fixed=("means",))
    assert not hasattr(model, "means_")  # nothing started
    assert model.fit_from(data, init=start, n_iter=2) is model
    assert len(model.log_likelihood_history_) <= 2


def test_the_constructor_n_jobs_is_used_and_the_keyword_overrides_it(monkeypatch):
    from parametric_hmm.hmm import model as model_module
    from parametric_hmm.hmm import training

    seen = []

    def record(original):
        def spy(function, items, *, n_jobs=None, **options):
            seen.append(n_jobs)
            return original(function, items, n_jobs=None, **options)

        return spy

    monkeypatch.setattr(training, "map_chunks", record(training.map_chunks))
    monkeypatch.setattr(model_module, "map_chunks", record(model_module.map_chunks))
    rng = np.random.default_rng(33)
    data = random_model(rng, n_states=3, n_dims=2).sample(4, random_state=34)
    model = ph.LeftRightHMM(n_states=3, min_duration=2, max_duration=4, n_iter=1, n_jobs=3)
    with pytest.warns(ph.ConvergenceWarning):
        model.fit(data)
    assert seen == [3]
    with pytest.warns(ph.ConvergenceWarning):
        model.fit(data, n_jobs=2)
    assert seen == [3, 2]
    serial = model.score_many(data, n_jobs=1)  # 1: no worker pool at all
    assert seen == [3, 2]
    np.testing.assert_array_equal(model.score_many(data), serial)
    assert seen == [3, 2, 3]
