"""Preprocessing: spline resampling, centring on a body point, trimming rest."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import parametric_hmm as ph
from parametric_hmm.datasets import center_on, trim_rest


def test_resample_reproduces_a_cubic_polynomial_exactly():
    t = np.linspace(0.0, 1.0, 37)
    X = np.column_stack([t**3 - 2 * t, 0.5 * t**2 + 1.0])
    out = ph.resample(X, 101)
    s = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(out, np.column_stack([s**3 - 2 * s, 0.5 * s**2 + 1.0]), atol=1e-12)
    np.testing.assert_array_equal(out[[0, -1]], X[[0, -1]])


@pytest.mark.parametrize(("n_in", "n_out"), [(4, 9), (5, 3), (60, 100), (137, 100), (1500, 77)])
def test_resample_equals_scipys_not_a_knot_cubic_spline(n_in, n_out):
    X = np.cumsum(np.random.default_rng(n_in).normal(size=(n_in, 5)), axis=0)
    expected = CubicSpline(np.linspace(0, 1, n_in), X, axis=0)(np.linspace(0, 1, n_out))
    np.testing.assert_allclose(ph.resample(X, n_out), expected, rtol=1e-12, atol=1e-12)


def test_resample_to_the_same_length_is_a_copy_and_short_inputs_are_linear():
    X = np.arange(12.0).reshape(6, 2)
    np.testing.assert_array_equal(ph.resample(X, 6), X)
    np.testing.assert_allclose(ph.resample(X[:2], 5)[:, 0], [0.0, 0.5, 1.0, 1.5, 2.0])


@pytest.mark.parametrize(
    ("X", "n", "message"),
    [
        (np.zeros(5), 10, r"shape \(n_frames, n_dims\)"),
        (np.zeros((1, 2)), 10, "at least 2 frames"),
        (np.array([[0.0], [np.nan]]), 10, "fill gaps"),
        (np.zeros((5, 2)), 1, "integer >= 2"),
    ],
)
def test_resample_rejects_bad_input(X, n, message):
    with pytest.raises(ValueError, match=message):
        ph.resample(X, n)


def test_center_on_makes_the_chosen_point_the_origin():
    X = np.arange(18.0).reshape(3, 6)
    centred = center_on(X, ["sternum", "wrist"], "sternum")
    np.testing.assert_array_equal(centred[:, :3], 0.0)
    np.testing.assert_array_equal(centred[:, 3:], X[:, 3:] - X[:, :3])
    with pytest.raises(ValueError, match="not among the point names"):
        center_on(X, ["sternum", "wrist"], "elbow")


def test_trim_rest_keeps_one_rest_frame_at_each_end():
    movement = np.concatenate([np.zeros(10), np.linspace(0, 1, 20), np.ones(15)])[:, None]
    trimmed = trim_rest(movement, threshold=0.01)
    assert trimmed[0, 0] == 0.0 and trimmed[-1, 0] == 1.0
    # The ramp's own first and last frames are rest frames too: 18 moving frames remain.
    assert len(trimmed) == 18 + 2
    with pytest.raises(ValueError, match="never moves"):
        trim_rest(np.zeros((10, 2)))
