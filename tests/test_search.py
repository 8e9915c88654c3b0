"""The Gauss-Newton setting search on known objectives, and the weight model it uses."""

import copy
import itertools

import numpy as np
import pytest
from scipy.stats import multivariate_normal

import parametric_hmm as ph
from conftest import reach
from parametric_hmm._core import kernels
from parametric_hmm.hmm import gradient as hmm_gradient
from parametric_hmm.layouts import RectilinearGrid, multilinear_weights
from parametric_hmm.parametric.estimation import weight_gradient
from parametric_hmm.parametric.exemplars import ExemplarStack
from parametric_hmm.search.cell_model import corner_terms, maximise_in_cell
from parametric_hmm.search.setting_search import WeightModel, estimate_setting

SETTINGS = np.array([[x, y] for x in (0.0, 0.4, 0.8) for y in (0.2, 0.35, 0.5)])


def quadratic_objective(linear, quadratic, calls):
    """An objective that *is* its weight model: ``c . v - 0.5 v^T B v`` in all weights."""

    def objective(interp, with_model=False):
        calls.append(interp.weights)
        v = np.zeros(len(linear))
        v[interp.indices] = interp.weights
        value = linear @ v - 0.5 * v @ quadratic @ v
        gradient = (linear - quadratic @ v)[interp.indices]
        if with_model:
            return value, gradient, WeightModel(linear, quadratic)
        return value, gradient

    return objective


def raster_maximum(grid, linear, quadratic, step=0.002):
    """The largest value of ``c . v - 0.5 v^T B v`` on a fine raster of grid coordinates."""
    lower, upper = grid.grid_bounds
    axes = [np.arange(lo, hi + 1e-12, step) for lo, hi in zip(lower, upper, strict=True)]
    raster = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, grid.n_dims)
    v = grid.weight_matrix(raster)
    return np.max(v @ linear - 0.5 * np.einsum("ni,ij,nj->n", v, quadratic, v))


@pytest.mark.parametrize("seed", range(6))
def test_search_of_an_exact_quadratic_weight_model_reaches_the_raster_maximum(seed):
    # A random quadratic in the nine weights: its maximum over the grid is
    # inside a cell, on a face (where the gradient jumps) or on the border.
    rng = np.random.default_rng(seed)
    grid = RectilinearGrid(SETTINGS)
    factor = rng.normal(size=(12, 9))
    quadratic = factor.T @ factor + 0.1 * np.eye(9)
    linear = quadratic @ rng.dirichlet(np.ones(9)) + rng.normal(scale=0.5, size=9)
    calls = []
    objective = quadratic_objective(linear, quadratic, calls)
    estimate = estimate_setting(
        objective, grid, initial_model=WeightModel(linear, quadratic), search="gauss-newton"
    )
    best = raster_maximum(grid, linear, quadratic)
    assert estimate.converged
    assert estimate.log_likelihood >= best - 1e-9
    assert estimate.n_evaluations == len(calls)
    assert estimate.n_evaluations <= 8  # the model is exact: a few steps and face checks


@pytest.mark.parametrize(
    "settings",
    [
        np.array([[0.0], [0.4], [0.8], [1.1]]),  # 1-D, four levels
        np.array(list(itertools.product((0.0, 0.4, 0.8), (0.2, 0.5), (0.0, 1.0)))),  # 3-D
    ],
    ids=["1-D", "3-D"],
)
def test_search_of_an_exact_weight_model_on_1d_and_3d_grids(settings):
    rng = np.random.default_rng(len(settings))
    grid = RectilinearGrid(settings)
    n = len(settings)
    factor = rng.normal(size=(n + 3, n))
    quadratic = factor.T @ factor + 0.1 * np.eye(n)
    linear = quadratic @ rng.dirichlet(np.ones(n)) + rng.normal(scale=0.5, size=n)
    calls = []
    estimate = estimate_setting(
        quadratic_objective(linear, quadratic, calls),
        grid,
        initial_model=WeightModel(linear, quadratic),
    )
    best = raster_maximum(grid, linear, quadratic, step=0.002 if grid.n_dims == 1 else 0.02)
    assert estimate.converged
    assert estimate.log_likelihood >= best - 1e-9


def test_a_maximum_on_a_cell_face_is_found_where_the_gradient_jumps():
    # Weight on the middle column only, pulled towards both sides: the
    # piecewise-linear blend peaks exactly on the face x = 1 (grid units).
    grid = RectilinearGrid(SETTINGS)
    quadratic = np.eye(9) * 1e-3
    linear = np.zeros(9)
    linear[[3, 4, 5]] = 1.0  # the exemplars with x = 0.4 (grid x = 1)
    calls = []
    estimate = estimate_setting(
        quadratic_objective(linear, quadratic, calls),
        grid,
        start=grid.to_setting(np.array([0.3, 1.0])),
    )
    assert estimate.converged
    assert estimate.setting[0] == pytest.approx(0.4, abs=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_cell_maximiser_beats_a_raster_of_the_cell(seed):
    rng = np.random.default_rng(seed)
    factor = rng.normal(size=(6, 4))
    quadratic = factor.T @ factor
    linear = rng.normal(scale=3.0, size=4)
    lower, upper = np.array([0.0, -0.1]), np.array([1.0, 1.0])
    start = np.array([0.5, 0.5])
    u, gain = maximise_in_cell(linear, quadratic, np.zeros((2, 2)), start.copy(), lower, upper)

    def value(u):
        v = multilinear_weights(u)[0]
        return linear @ v - 0.5 * v @ quadratic @ v

    axes = [np.linspace(lo, hi, 201) for lo, hi in zip(lower, upper, strict=True)]
    best = max(value(np.array(g)) for g in itertools.product(*axes))
    assert np.all(u >= lower) and np.all(u <= upper)
    assert value(u) >= best - 1e-9
    assert gain == pytest.approx(value(u) - value(start), abs=1e-9)


@pytest.mark.parametrize("n_dims", [1, 2, 3])
def test_corner_terms_are_the_weights_and_their_finite_difference_derivatives(n_dims):
    u = np.random.default_rng(n_dims).uniform(size=n_dims)
    m = 2**n_dims
    weights, jacobian, hessian = np.empty(m), np.empty((m, n_dims)), np.empty((m, n_dims, n_dims))
    corner_terms(u, weights, jacobian, hessian)
    expected, expected_jacobian = multilinear_weights(u)
    np.testing.assert_allclose(weights, expected, rtol=1e-14)
    np.testing.assert_allclose(jacobian, expected_jacobian, rtol=1e-14)
    h = 1e-6
    numeric = np.stack(
        [
            (multilinear_weights(u + h * e)[1] - multilinear_weights(u - h * e)[1]) / (2 * h)
            for e in np.eye(n_dims)
        ],
        axis=-1,
    )
    np.testing.assert_allclose(hessian, numeric, atol=1e-8)


@pytest.mark.parametrize("complete", [True, False])
@pytest.mark.parametrize("p", [[0.25, 0.3], [0.83, 0.21]])
def test_weight_model_is_the_expected_emission_likelihood_with_posteriors_held(
    monkeypatch, toy_point_model, complete, p
):
    # Independent: posteriors from a forward-backward pass of the blended model,
    # then sum_t,i w_ti log N(x_t; sum_c v_c mu_i^c, Sigma_i) by scipy for
    # several v; its changes must equal those of the quadratic weight model.
    model = toy_point_model
    X = model.time_normalise(
        reach([0.3, 0.33], noise=0.03, rng=np.random.default_rng(19))[: 100 if complete else 60],
        complete=complete,
    )
    interp = model.interpolation(np.array(p))
    blended = model.blend(interp.indices, interp.weights).with_observation_noise(0.02)
    with np.errstate(divide="ignore"):
        log_durations = np.log(blended.duration_probs_)
    posteriors = kernels.forward_backward(
        blended.log_emissions(X), log_durations, complete=complete
    ).state_posteriors

    stack = ExemplarStack(
        model.exemplar_models_,
        model.layout_,
        covariance_type=model.covariance_type,
        min_covar=model.min_covar,
    )

    def expected(v):
        means = np.einsum("c,cid->id", v, stack.means)
        return sum(
            posteriors[:, i] @ multivariate_normal(means[i], blended.covars_[i]).logpdf(X)
            for i in range(model.n_states)
        )

    w0 = np.zeros(len(stack.means))
    w0[interp.indices] = interp.weights
    rng = np.random.default_rng(3)
    changes = [w0 + rng.normal(scale=0.05, size=len(w0)) for _ in range(3)]
    for backend in ("numba", "numpy"):
        monkeypatch.setattr(hmm_gradient, "BACKEND", backend)
        _, _, weight_model = weight_gradient(
            stack, X, interp.indices, interp.weights, 0.02, complete, with_model=True
        )

        def modelled(v, weight_model=weight_model):
            return weight_model.linear @ v - 0.5 * v @ weight_model.quadratic @ v

        for v in changes:
            assert modelled(v) - modelled(w0) == pytest.approx(
                expected(v) - expected(w0), rel=1e-8, abs=1e-8
            )


def test_search_strategies_are_validated_and_agree(toy_point_model):
    X = reach([0.55, 0.27], rng=np.random.default_rng(5))
    results = {
        search: toy_point_model.estimate(X, search=search)
        for search in ("gauss-newton", "hierarchical", "best-exemplar")
    }
    for result in results.values():
        np.testing.assert_allclose(result.setting, results["gauss-newton"].setting, atol=2e-4)
    assert results["gauss-newton"].n_evaluations < results["hierarchical"].n_evaluations
    with pytest.raises(ValueError, match="search must be one of"):
        toy_point_model.estimate(X, search="grid")
    with pytest.raises(ValueError, match="search must be one of"):
        ph.MovementRecognizer({"point": toy_point_model}, search="grid").recognize(X)


def test_an_evaluation_budget_returns_the_best_setting_evaluated(toy_point_model):
    X = reach([0.55, 0.27], rng=np.random.default_rng(5))
    full = toy_point_model.estimate(X)
    start = np.array([0.2, 0.45])
    one = toy_point_model.estimate(X, start=start, max_evaluations=1)
    assert one.n_evaluations == 1 and not one.converged
    np.testing.assert_allclose(one.setting, start, atol=1e-12)
    assert one.log_likelihood == pytest.approx(
        toy_point_model.model_at(start).score(toy_point_model.time_normalise(X)), rel=1e-12
    )
    # Each one-pass call started where the last would have gone on reaches the
    # full search's optimum.
    estimate, calls = one, 0
    while not estimate.converged and calls < 30:
        assert estimate.next_setting is not None
        estimate = toy_point_model.estimate(X, start=estimate.next_setting, max_evaluations=1)
        assert estimate.n_evaluations == 1
        calls += 1
    assert estimate.converged and estimate.next_setting is None
    assert estimate.log_likelihood >= full.log_likelihood - 1e-3
    np.testing.assert_allclose(estimate.setting, full.setting, atol=1e-3)
    assert full.next_setting is None
    for bad in (0, 1.5, -2, "2", True):
        with pytest.raises(ValueError, match="max_evaluations must be a positive integer"):
            toy_point_model.estimate(X, max_evaluations=bad)


def counting_estimates(models, calls):
    """Shallow copies of the models whose ``estimate`` appends (max_evaluations, n_evaluations)."""
    counted = {}
    for label, model in models.items():
        counted[label] = copy.copy(model)

        def estimate(X, *, _estimate=model.estimate, **options):
            result = _estimate(X, **options)
            calls.append((options.get("max_evaluations"), result.n_evaluations))
            return result

        counted[label].estimate = estimate
    return counted


def test_provisional_estimates_track_the_prefix_at_a_fixed_cost(paper_models):
    session = ph.datasets.simulate_session(3, tracker_noise=0.02, drop_rate=0.0, seed=21)
    calls = []
    recognizer = ph.MovementRecognizer(
        counting_estimates(paper_models, calls), observation_noise=0.02
    )
    online = ph.StreamingRecognizer(recognizer, rate=session.rate)
    budgets, gaps = set(), []
    for t, frame in enumerate(session.frames):
        online.update(frame)
        calls.clear()
        provisional = online.current()
        call_budgets = {budget for budget, _ in calls}
        budgets |= call_budgets
        if provisional is None or None in call_budgets or t % 5:
            continue  # the first call of a movement searches to convergence
        # Every later call costs one likelihood pass per type.
        assert [passes for _, passes in calls] == [1] * len(paper_models)
        X = np.array(online._frames)
        full = recognizer.recognize(X, complete=False)
        assert provisional.label == full.label
        for label, model in paper_models.items():
            # Within one pass per type the estimate is a point the model was evaluated at,
            assert provisional.log_likelihoods[label] == pytest.approx(
                model.model_at(provisional.settings[label], clip=True)
                .with_observation_noise(0.02)
                .score_prefix(model.time_normalise(X, complete=False)),
                rel=1e-9,
            )
            gaps.append(full.log_likelihoods[label] - provisional.log_likelihoods[label])
    assert len(gaps) > 100 and budgets == {None, 1}
    # ... that follows the growing prefix's maximum a Gauss-Newton step behind:
    # mostly within hundredths of a nat of a fresh full search (which now and
    # then lands on a lower local maximum, so some gaps are negative).
    assert np.median(gaps) < 0.05 and np.quantile(gaps, 0.8) < 1.0
    with pytest.raises(ValueError, match="provisional_evaluations must be a positive integer"):
        ph.StreamingRecognizer(recognizer, rate=60.0, provisional_evaluations=0)
