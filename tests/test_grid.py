"""Exemplar layouts: grid detection, multilinear weights, inverse cell maps, scattered sets."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parametric_hmm.exceptions import OutOfRangeError
from parametric_hmm.layouts import (
    LinearLayout,
    RectilinearGrid,
    ScatteredLayout,
    loo_ridge,
    make_layout,
    multilinear_weights,
)


def regular(shape, spacing=None, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    spacing = spacing or [0.4, 0.15, 0.3][: len(shape)]
    nodes = np.array(
        list(itertools.product(*(np.arange(n) * s for n, s in zip(shape, spacing, strict=True))))
    )
    return nodes + rng.uniform(-jitter, jitter, nodes.shape)


@pytest.mark.parametrize("shape", [(2,), (5,), (2, 2), (3, 3), (5, 7), (2, 2, 2), (3, 2, 4)])
def test_grid_is_detected_from_shuffled_irregular_settings(shape):
    settings = regular(shape, jitter=0.01)
    order = np.random.default_rng(1).permutation(len(settings))
    grid = RectilinearGrid(settings[order])
    assert grid.shape == shape
    # Every node holds the exemplar whose setting is there.
    np.testing.assert_array_equal(grid.nodes.reshape(-1, len(shape)), settings)
    assert sorted(grid.node_exemplar.ravel()) == list(range(len(settings)))


def test_settings_that_form_no_grid_are_rejected_with_a_hint():
    with pytest.raises(ValueError, match="use layout='scattered'"):
        RectilinearGrid(regular((3, 3))[:-1])
    with pytest.raises(ValueError, match="do not vary along axes"):
        RectilinearGrid(np.column_stack([np.arange(3.0), np.zeros(3)]))
    assert isinstance(make_layout(regular((3, 3))[:-1]), ScatteredLayout)


@given(u=st.lists(st.floats(-0.3, 1.3), min_size=1, max_size=3))
def test_multilinear_weights_sum_to_one_and_reproduce_multilinear_functions(u):
    u = np.array(u)
    weights, gradient = multilinear_weights(u)
    assert weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(gradient.sum(axis=0), 0.0, atol=1e-12)
    corners = np.array(list(itertools.product((0, 1), repeat=len(u))), dtype=float)
    # f(u) = prod_k (1 + 2 u_k) is multilinear: blending corner values is exact.
    values = np.prod(1 + 2 * corners, axis=1)
    assert weights @ values == pytest.approx(np.prod(1 + 2 * u))


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 10_000), u=st.tuples(st.floats(0, 1), st.floats(0, 1)))
def test_inverse_cell_map_recovers_u_in_random_irregular_quads(seed, u):
    rng = np.random.default_rng(seed)
    nodes = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]]) + rng.uniform(
        -0.2, 0.2, (4, 2)
    )
    grid = RectilinearGrid(nodes)
    p = grid.to_setting(np.array(u))
    np.testing.assert_allclose(grid.to_grid(p), u, atol=1e-9)


def test_grid_coordinates_span_cells_and_weights_are_local():
    grid = RectilinearGrid(regular((3, 3), spacing=[0.4, 0.15]))
    np.testing.assert_allclose(grid.to_grid([0.6, 0.075]), [1.5, 0.5], atol=1e-12)
    interp = grid.interpolate([0.6, 0.075])
    assert len(interp.indices) == 4
    np.testing.assert_allclose(interp.weights, 0.25)
    # At a node, the node's own exemplar has weight one.
    interp = grid.interpolate([0.4, 0.15])
    assert interp.weights[interp.indices == grid.node_exemplar[1, 1]].item() == pytest.approx(1.0)


@pytest.mark.parametrize("p", [[0.13, 0.27], [0.61, 0.05], [0.39, 0.15], [-0.02, 0.31]])
def test_weight_jacobian_equals_finite_differences(p):
    grid = RectilinearGrid(regular((3, 3), spacing=[0.4, 0.15], jitter=0.02, seed=3))
    p = np.array(p)
    interp = grid.interpolate(p)
    h = 1e-7
    for k in range(2):
        step = np.eye(2)[k] * h
        plus, minus = grid.interpolate(p + step), grid.interpolate(p - step)
        if not (
            np.array_equal(plus.indices, interp.indices)
            and np.array_equal(minus.indices, interp.indices)
        ):
            continue  # on a cell boundary the one-sided cells differ
        numeric = (plus.weights - minus.weights) / (2 * h)
        np.testing.assert_allclose(interp.jacobian[:, k], numeric, atol=1e-6)


def test_extrapolation_is_allowed_up_to_eps_then_raises_or_clips():
    grid = RectilinearGrid(regular((3, 3), spacing=[0.4, 0.15]), extrapolation=0.1)
    interp = grid.interpolate([0.83, 0.1])  # 0.075 of a cell beyond the right edge
    assert interp.weights.min() < 0
    assert interp.weights.sum() == pytest.approx(1.0)
    with pytest.raises(
        OutOfRangeError,
        match=r"outside the model's range.*-0\.04, -0\.015\] to \[0\.84, 0\.315\].*clip=True",
    ):
        grid.interpolate([0.9, 0.1])
    clipped = grid.interpolate([0.9, 0.1], clip=True)
    np.testing.assert_allclose(clipped.setting, [0.84, 0.1], atol=1e-6)


def test_corner_layout_uses_the_outermost_exemplars():
    settings = regular((3, 3))
    grid = RectilinearGrid(settings)
    coarse = grid.corners()
    assert coarse.shape == (2, 2)
    assert sorted(coarse.node_exemplar.ravel()) == sorted(
        grid.node_exemplar[[0, 0, -1, -1], [0, -1, 0, -1]]
    )
    interp = coarse.interpolate(settings[4])  # the centre: all four corners equally
    np.testing.assert_allclose(interp.weights, 0.25, atol=1e-12)


def test_scattered_layout_reproduces_linear_functions_exactly():
    rng = np.random.default_rng(4)
    settings = rng.uniform(-1, 1, (7, 2))
    layout = ScatteredLayout(settings, extrapolation=0.5)
    f = settings @ np.array([2.0, -3.0]) + 0.5
    hull_points = [settings.mean(axis=0), 0.5 * (settings[0] + settings[1])]
    for p in hull_points + [settings[2] * 1.05]:
        try:
            interp = layout.interpolate(p)
        except OutOfRangeError:
            continue
        assert interp.weights @ f[interp.indices] == pytest.approx(p @ [2.0, -3.0] + 0.5)
        np.testing.assert_allclose(interp.weights @ settings[interp.indices], p, atol=1e-12)
        np.testing.assert_allclose(
            interp.jacobian.T @ settings[interp.indices], np.eye(2), atol=1e-10
        )


def test_scattered_layout_raises_far_outside_and_clips_on_request():
    settings = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.4, 0.6]])
    layout = ScatteredLayout(settings, extrapolation=0.1)
    with pytest.raises(OutOfRangeError, match=r"barycentric weight falls below -0\.1"):
        layout.interpolate([3.0, 0.5])
    clipped = layout.interpolate([3.0, 0.5], clip=True)
    assert clipped.weights.min() == pytest.approx(-0.1, abs=1e-9)
    with pytest.raises(ValueError, match="degenerate"):
        ScatteredLayout(np.column_stack([np.arange(4.0), np.arange(4.0)]))


def test_scattered_layout_never_uses_sliver_triangles_of_nearly_collinear_settings():
    # LASA "heee" starts without demo 3 (full precision): three share x and three
    # share y up to rounding, and Delaunay adds zero-area triangles along them.
    settings = np.array(
        [
            [-31.414643271422364, 18.078238109026103],
            [-32.60010150807982, 20.152790023176635],
            [-31.41464327142237, 19.856425464012275],
            [-32.89646606724418, 21.930977378162765],
            [-31.414643271422364, 21.93097737816278],
            [-33.489195185572896, 21.930977378162765],
        ]
    )
    layout = ScatteredLayout(settings, extrapolation=0.5)
    assert not layout._usable.all()
    for p in ([-31.2, 20.0], [-32.0, 21.0], [-33.6, 22.0], [-31.0, 22.1]):
        interp = layout.interpolate(p)
        assert np.all(np.isfinite(interp.weights)) and np.all(np.isfinite(interp.jacobian))
        np.testing.assert_allclose(interp.weights @ settings[interp.indices], p, atol=1e-9)


def test_linear_layout_weights_are_the_least_squares_hat_matrix():
    rng = np.random.default_rng(5)
    settings = rng.uniform(-1, 1, (7, 2))
    layout = LinearLayout(settings, extrapolation=0.2)
    p = np.array([0.1, -0.3])
    interp = layout.interpolate(p)
    assert len(interp.indices) == 7 and interp.weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(interp.weights @ settings, p, atol=1e-12)
    # Blending exemplar values gives the least-squares affine fit's prediction (numpy's lstsq).
    values = rng.normal(size=7)
    design = np.column_stack([np.ones(7), settings])
    coefficients = np.linalg.lstsq(design, values, rcond=None)[0]
    assert interp.weights @ values == pytest.approx(coefficients @ [1.0, *p])
    np.testing.assert_allclose(interp.jacobian.T @ settings, np.eye(2), atol=1e-12)


def test_ridge_linear_layout_shrinks_the_slope_toward_the_mean():
    rng = np.random.default_rng(6)
    settings = rng.uniform(-1, 1, (6, 2))
    p = np.array([0.4, -0.7])
    plain = LinearLayout(settings).interpolate(p).weights
    np.testing.assert_allclose(LinearLayout(settings, ridge=0.0).interpolate(p).weights, plain)
    np.testing.assert_allclose(
        LinearLayout(settings, ridge=1e-12).interpolate(p).weights, plain, atol=1e-9
    )
    # The penalised least-squares prediction, written out, with an unpenalised intercept.
    ridge = 0.5
    centred = settings - settings.mean(axis=0)
    scatter = centred.T @ centred
    values = rng.normal(size=6)
    slope = np.linalg.solve(scatter + ridge * np.trace(scatter) / 2 * np.eye(2), centred.T @ values)
    interp = LinearLayout(settings, ridge=ridge).interpolate(p)
    assert interp.weights.sum() == pytest.approx(1.0)
    assert interp.weights @ values == pytest.approx(
        values.mean() + slope @ (p - settings.mean(axis=0))
    )
    np.testing.assert_allclose(interp.jacobian.T @ values, slope, atol=1e-12)
    # A huge penalty leaves the mean of the exemplars.
    np.testing.assert_allclose(
        LinearLayout(settings, ridge=1e12).interpolate(p).weights, np.full(6, 1 / 6), atol=1e-9
    )
    with pytest.raises(ValueError, match="ridge must be >= 0"):
        LinearLayout(settings, ridge=-1.0)


def test_loo_ridge_uses_exact_leave_one_out_residuals():
    rng = np.random.default_rng(7)
    settings = rng.uniform(-1, 1, (7, 2))
    # Responses exactly affine in the setting: no penalty predicts them better than none.
    affine = np.column_stack([np.ones(7), settings]) @ rng.normal(size=(3, 4))
    assert loo_ridge(settings, affine) == 0.0
    # Responses that do not depend on the setting: the slope only adds variance.
    noise = rng.normal(size=(7, 4, 2))
    assert loo_ridge(settings, noise) > 1.0
    # The chosen penalty minimises the refitted leave-one-out error among the candidates.
    responses = settings @ rng.normal(size=(2, 3)) + 2.0 * rng.normal(size=(7, 3))
    candidates = [0.0, 0.1, 1.0, 10.0]

    def spread(x):
        return np.sum((x - x.mean(axis=0)) ** 2)

    def refitted(ridge):
        # Left out, the fit keeps the full set's absolute penalty.
        error = 0.0
        for i in range(7):
            rest = np.arange(7) != i
            kept = ridge * spread(settings) / spread(settings[rest])
            layout = LinearLayout(settings[rest], ridge=kept, extrapolation=10.0)
            weights = layout.interpolate(settings[i]).weights
            error += np.sum((weights @ responses[rest] - responses[i]) ** 2)
        return error

    errors = [refitted(ridge) for ridge in candidates]
    assert loo_ridge(settings, responses, candidates) == candidates[int(np.argmin(errors))]


def test_linear_layout_range_and_degenerate_settings():
    layout = make_layout(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), "linear")
    assert isinstance(layout, LinearLayout)
    with pytest.raises(
        OutOfRangeError, match=r"outside the model's range \[-0\.1, -0\.1\] to \[1\.1, 1\.1\]"
    ):
        layout.interpolate([1.5, 0.5])
    np.testing.assert_allclose(layout.interpolate([1.5, 0.5], clip=True).setting, [1.1, 0.5])
    with pytest.raises(ValueError, match="at least d \\+ 1 settings"):
        LinearLayout(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))


def test_make_layout_passes_the_ridge_to_the_linear_layout_only():
    settings = regular((3, 3))
    assert make_layout(settings, "linear", ridge=0.5).ridge == 0.5
    assert make_layout(settings, "linear").ridge == 0.0
    for layout in ("auto", "grid", "scattered"):
        assert not isinstance(make_layout(settings, layout, ridge=0.0), LinearLayout)
        with pytest.raises(ValueError, match=rf"layout='{layout}' has none: pass layout='linear'"):
            make_layout(settings, layout, ridge=0.5)
