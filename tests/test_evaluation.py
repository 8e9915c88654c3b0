"""Tests of parametric_hmm.evaluation against independent computations."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import parametric_hmm as ph
from parametric_hmm import evaluation as ev
from parametric_hmm.evaluation import warping

# ---------------------------------------------------------------------------
# Independent references
# ---------------------------------------------------------------------------


def _all_paths(n, m):
    """Every monotone continuous warping path from (0, 0) to (n - 1, m - 1)."""
    if (n, m) == (1, 1):
        return [[(0, 0)]]
    paths = []
    for di, dj in ((1, 1), (1, 0), (0, 1)):
        if n - di >= 1 and m - dj >= 1:
            paths += [[*path, (n - 1, m - 1)] for path in _all_paths(n - di, m - dj)]
    return paths


def _brute_force_dtw(a, b, window=None):
    """(minimal sum of squared frame distances, its path) over all paths in the band."""
    best_cost, best_path = np.inf, None
    for path in _all_paths(len(a), len(b)):
        if window is not None and any(abs(i - j) > window for i, j in path):
            continue
        cost = sum(float(np.sum((a[i] - b[j]) ** 2)) for i, j in path)
        if cost < best_cost:
            best_cost, best_path = cost, path
    return best_cost, np.array(best_path)


def _planar_curve(n_frames, n_points=7, seed=0):
    """Points moving strictly along x with per-point y, at a constant height z = 0.

    Frame differences then lie in the x-y plane, so an offset along z cannot
    be reduced by warping: DTW matches frames lock-step.
    """
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n_frames)
    x = 0.4 * s[:, None] + rng.uniform(-0.2, 0.2, n_points)
    y = 0.05 * np.sin(np.pi * s)[:, None] + rng.uniform(0.0, 0.3, n_points)
    return np.stack([x, y, np.zeros_like(x)], axis=2).reshape(n_frames, 3 * n_points)


def _rest_to_rest(n_frames, n_dims=6, seed=0):
    """Smooth movement from rest to rest (minimum-jerk timing), metres."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n_frames)[:, None]
    phase = 10 * s**3 - 15 * s**4 + 6 * s**5
    start, goal = rng.uniform(-0.3, 0.3, (2, n_dims))
    return (
        start + (goal - start) * phase + 0.05 * np.sin(np.pi * phase) * rng.uniform(-1, 1, n_dims)
    )


finite = st.floats(-10.0, 10.0, allow_nan=False, width=64)


def _sequences(n_dims):
    return arrays(np.float64, st.tuples(st.integers(1, 12), st.just(n_dims)), elements=finite)


# ---------------------------------------------------------------------------
# dtw
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(25))
def test_dtw_equals_brute_force_over_all_monotone_paths(seed):
    rng = np.random.default_rng(seed)
    n, m, n_dims = rng.integers(1, 6), rng.integers(1, 6), rng.integers(1, 4)
    a, b = rng.normal(size=(n, n_dims)), rng.normal(size=(m, n_dims))
    window = None if seed % 2 else abs(n - m) + int(rng.integers(0, 2))
    best_cost, best_path = _brute_force_dtw(a, b, window)
    result = ev.dtw(a, b, window=window)
    assert result.cost == pytest.approx(np.sqrt(best_cost), rel=1e-12, abs=1e-15)
    np.testing.assert_array_equal(result.path, best_path)
    assert result.path.dtype == np.int64


def test_dtw_of_a_small_example_repeats_the_matched_frame():
    result = ev.dtw([0.0, 1.0, 2.0], [0.0, 1.0, 1.0, 2.0])
    assert result.cost == 0.0
    assert result.path.tolist() == [[0, 0], [1, 1], [1, 2], [2, 3]]


def test_dtw_of_1d_input_equals_one_column_frames():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=7), rng.normal(size=9)
    flat, column = ev.dtw(a, b), ev.dtw(a[:, None], b[:, None])
    assert flat.cost == column.cost
    np.testing.assert_array_equal(flat.path, column.path)


def test_dtw_matches_dtaidistance_on_longer_sequences():
    dtw_ndim = pytest.importorskip("dtaidistance.dtw_ndim")
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(60, 3)), rng.normal(size=(45, 3))
    result = ev.dtw(a, b)
    assert result.cost == pytest.approx(dtw_ndim.distance(a, b), rel=1e-12)
    np.testing.assert_array_equal(result.path, np.array(dtw_ndim.warping_path(a, b)))
    # dtaidistance's window w allows |i - j| < w for equal lengths: ours is w - 1.
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    for window in (0, 1, 4):
        banded = ev.dtw(a, b, window=window).cost
        assert banded == pytest.approx(dtw_ndim.distance(a, b, window=window + 1), rel=1e-12)


@pytest.mark.parametrize(("n", "m", "window"), [(40, 55, 55), (40, 55, 15), (30, 30, 0), (1, 9, 8)])
def test_loop_and_numpy_kernels_are_bit_identical(n, m, window):
    rng = np.random.default_rng(n * m + window)
    a, b = rng.normal(size=(n, 4)), rng.normal(size=(m, 4))
    (loop_acc, loop_back), (numpy_acc, numpy_back) = (
        warping.IMPLEMENTATIONS["loops"],
        warping.IMPLEMENTATIONS["numpy"],
    )
    acc = loop_acc(a, b, window)
    np.testing.assert_array_equal(acc, numpy_acc(a, b, window))
    np.testing.assert_array_equal(loop_back(acc), numpy_back(acc))
    # cells outside the band stay unreachable
    i, j = np.indices((n, m))
    assert np.all(np.isinf(acc[1:, 1:][np.abs(i - j) > window]))


def test_numpy_backend_is_chosen_by_the_environment_and_agrees():
    code = (
        "import numpy as np\n"
        "from parametric_hmm.evaluation import warping\n"
        "assert warping._ACTIVE is warping.IMPLEMENTATIONS['numpy']\n"
        "rng = np.random.default_rng(0)\n"
        "r = warping.dtw(rng.normal(size=(20, 3)), rng.normal(size=(25, 3)), window=8)\n"
        "print(repr(r.cost), r.path.tolist())\n"
    )
    env = {**os.environ, "PARAMETRIC_HMM_BACKEND": "numpy"}
    output = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    rng = np.random.default_rng(0)
    here = ev.dtw(rng.normal(size=(20, 3)), rng.normal(size=(25, 3)), window=8)
    assert output.strip() == f"{here.cost!r} {here.path.tolist()}"


@settings(max_examples=60, deadline=None)
@given(a=_sequences(2), b=_sequences(2))
def test_dtw_cost_is_symmetric_and_path_is_a_valid_warping(a, b):
    forward, backward = ev.dtw(a, b), ev.dtw(b, a)
    assert forward.cost == pytest.approx(backward.cost, rel=1e-12, abs=1e-12)
    path = forward.path
    assert path[0].tolist() == [0, 0]
    assert path[-1].tolist() == [len(a) - 1, len(b) - 1]
    steps = np.diff(path, axis=0)
    assert np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(axis=1) >= 1)
    matched = np.sum((a[path[:, 0]] - b[path[:, 1]]) ** 2)
    assert forward.cost == pytest.approx(np.sqrt(matched), rel=1e-10, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(a=_sequences(3))
def test_dtw_of_a_sequence_with_itself_is_zero_along_the_diagonal(a):
    result = ev.dtw(a, a)
    assert result.cost == 0.0
    np.testing.assert_array_equal(result.path, np.repeat(np.arange(len(a))[:, None], 2, axis=1))


@settings(max_examples=60, deadline=None)
@given(
    pair=st.integers(1, 12).flatmap(
        lambda n: st.tuples(
            arrays(np.float64, (n, 2), elements=finite),
            arrays(np.float64, (n, 2), elements=finite),
        )
    ),
    window=st.integers(0, 12),
)
def test_dtw_cost_never_exceeds_lock_step_and_shrinks_with_the_band(pair, window):
    a, b = pair
    lock_step = np.sqrt(np.sum((a - b) ** 2))
    assert ev.dtw(a, b, window=0).cost == pytest.approx(lock_step, rel=1e-12, abs=1e-12)
    banded = ev.dtw(a, b, window=window).cost
    assert banded <= lock_step * (1 + 1e-12) + 1e-12
    assert ev.dtw(a, b).cost <= banded * (1 + 1e-12) + 1e-12


@pytest.mark.parametrize(
    ("a", "b", "window", "error", "match"),
    [
        (
            np.zeros((3, 2)),
            np.zeros((4, 3)),
            None,
            ValueError,
            r"same number of dimensions.*2 and 3",
        ),
        (
            np.zeros((3, 2, 1)),
            np.zeros((4, 2)),
            None,
            ValueError,
            r"a must have shape.*\(3, 2, 1\)",
        ),
        (np.zeros((0, 2)), np.zeros((4, 2)), None, ValueError, "a is empty"),
        (np.zeros((3, 2)), [[0.0, np.nan]], None, ValueError, r"b contains NaN.*rows \[0\]"),
        (np.zeros((3, 2)), np.zeros((8, 2)), 4, ValueError, r"window=4 is narrower.*window >= 5"),
        (np.zeros((3, 2)), np.zeros((3, 2)), -1, ValueError, "window must be an integer >= 0"),
        (np.zeros((3, 2)), np.zeros((3, 2)), 1.5, TypeError, "window must be an integer"),
        (np.zeros((3, 2)), [["x", "y"]], None, TypeError, "b must be a numeric array"),
    ],
)
def test_dtw_rejects_bad_input(a, b, window, error, match):
    with pytest.raises(error, match=match):
        ev.dtw(a, b, window=window)


# ---------------------------------------------------------------------------
# synthesis_error
# ---------------------------------------------------------------------------


def test_synthesis_error_of_identical_curves_is_zero():
    curve = _planar_curve(50)
    result = ev.synthesis_error(curve, curve.copy(), n_points=7)
    assert result.rms == 0.0
    np.testing.assert_array_equal(result.per_point, np.zeros(7))


def test_synthesis_error_of_a_constant_offset_is_its_length():
    curve = _planar_curve(60)
    offset = np.tile([0.0, 0.0, 0.03], 7)  # 3 cm up: orthogonal to every frame difference
    result = ev.synthesis_error(curve + offset, curve)
    assert result.rms == pytest.approx(0.03, rel=1e-12)
    np.testing.assert_allclose(result.per_point, 0.03, rtol=1e-12)


def test_synthesis_error_is_invariant_to_a_time_warp_of_one_curve():
    curve = _planar_curve(40)
    repeats = np.random.default_rng(1).integers(1, 4, len(curve))
    warped = np.repeat(curve, repeats, axis=0)
    assert ev.synthesis_error(warped, curve).rms == 0.0
    assert ev.synthesis_error(curve, warped).rms == 0.0
    offset = np.tile([0.0, 0.0, -0.02], 7)
    shifted = ev.synthesis_error(curve + offset, curve)
    warped_shifted = ev.synthesis_error(warped + offset, curve)
    assert warped_shifted.rms == pytest.approx(shifted.rms, rel=1e-12)
    np.testing.assert_allclose(warped_shifted.per_point, shifted.per_point, rtol=1e-12)


@pytest.mark.parametrize(
    ("trim", "kept"), [(0.0, slice(0, 10)), (0.1, slice(1, 9)), (0.2, slice(2, 8))]
)
def test_synthesis_error_per_point_equals_a_hand_computation(trim, kept):
    # Two points moving along x; the synthesis is lifted along z by a
    # different amount in every frame and for every point, so the warping
    # is lock-step and each pair's squared distance is the squared lift.
    reference = np.zeros((10, 6))
    reference[:, 0] = np.linspace(0.0, 0.5, 10)
    reference[:, 3] = np.linspace(0.2, 0.3, 10)
    rng = np.random.default_rng(2)
    lift = rng.uniform(-0.05, 0.05, (10, 2))
    synth = reference.copy()
    synth[:, [2, 5]] += lift
    result = ev.synthesis_error(synth, reference, trim=trim)
    per_point = np.sqrt(np.mean(lift[kept] ** 2, axis=0))
    np.testing.assert_allclose(result.per_point, per_point, rtol=1e-12)
    assert result.rms == pytest.approx(np.sqrt(np.mean(per_point**2)), rel=1e-12)


def test_synthesis_error_trims_by_the_reference_frames_of_the_path():
    # The synthesis dwells 5 frames on the reference's first frame; all 5
    # pairs fall in the reference's first 10 % and are ignored.
    reference = np.zeros((10, 3))
    reference[:, 0] = np.linspace(0.0, 0.5, 10)
    source = np.r_[np.zeros(4, dtype=int), np.arange(10)]
    lift = np.random.default_rng(4).uniform(0.01, 0.05, len(source))
    synth = reference[source]
    synth[:, 2] += lift
    result = ev.synthesis_error(synth, reference, trim=0.1)
    kept = (source >= 1) & (source <= 8)
    assert result.rms == pytest.approx(np.sqrt(np.mean(lift[kept] ** 2)), rel=1e-12)


def test_synthesis_error_of_planar_data_uses_two_coordinates_per_point():
    s = np.linspace(0.0, 1.0, 30)
    reference = np.column_stack([s, np.zeros_like(s)])  # LASA-like: one 2-D point
    synth = reference + np.array([0.0, 0.4])
    by_dim = ev.synthesis_error(synth, reference, point_dim=2)
    by_count = ev.synthesis_error(synth, reference, n_points=1)
    assert by_dim.rms == by_count.rms == pytest.approx(0.4, rel=1e-12)
    assert by_dim.per_point.shape == (1,)


@pytest.mark.parametrize(
    ("kwargs", "shape", "error", "match"),
    [
        ({}, (10, 20), ValueError, r"20 coordinates cannot be split.*point_dim=3"),
        ({"n_points": 3}, (10, 20), ValueError, r"cannot hold n_points=3"),
        ({"n_points": 6, "point_dim": 3}, (10, 21), ValueError, r"n_points=6 with point_dim=3.*18"),
        ({"trim": 0.5}, (10, 21), ValueError, r"trim must be a fraction in \[0, 0.5\) \(got 0.5\)"),
        ({"trim": -0.1}, (10, 21), ValueError, r"trim must be a fraction"),
        ({"trim": "10%"}, (10, 21), ValueError, r"trim must be a fraction"),
        ({"trim": 0.3}, (2, 21), ValueError, r"trim=0.3 leaves no frame of the 2-frame reference"),
        ({"point_dim": 0}, (10, 21), ValueError, r"point_dim must be a positive integer"),
        ({"n_points": 7.0}, (10, 21), TypeError, r"n_points must be an integer"),
    ],
)
def test_synthesis_error_rejects_bad_layout_and_trim(kwargs, shape, error, match):
    curve = np.zeros(shape)
    with pytest.raises(error, match=match):
        ev.synthesis_error(curve, curve, **kwargs)


def test_synthesis_error_rejects_mismatched_or_non_finite_curves():
    with pytest.raises(
        ValueError, match=r"synth and reference must have the same number.*21 and 18"
    ):
        ev.synthesis_error(np.zeros((5, 21)), np.zeros((5, 18)))
    bad = np.zeros((5, 21))
    bad[3, 4] = np.inf
    with pytest.raises(
        ValueError, match=r"reference contains NaN or infinite values in rows \[3\]"
    ):
        ev.synthesis_error(np.zeros((5, 21)), bad)
    with pytest.raises(ValueError, match=r"synth must have shape \(n_frames, n_dims\)"):
        ev.synthesis_error(np.zeros(21), np.zeros((5, 21)))


# ---------------------------------------------------------------------------
# average_movement
# ---------------------------------------------------------------------------


def test_mean_trajectory_places_means_at_expected_duration_centres():
    # 5 states of exactly 2 frames: centres at 0.5, 2.5, ..., 8.5 of a
    # 10-frame timeline; linear means give a linear curve held at the ends.
    n_states = 5
    durations = np.zeros((n_states, 4))
    durations[:, 1] = 1.0
    means = np.arange(n_states, dtype=float)[:, None] * [1.0, -2.0]
    curve = ph.LeftRightHMM.from_parameters(
        means, np.ones((5, 2)), durations, covariance_type="diag"
    ).mean_trajectory(10)
    times = np.clip(np.arange(10.0), 0.5, 8.5)
    np.testing.assert_allclose(curve, ((times - 0.5) / 2)[:, None] * [1.0, -2.0], atol=1e-12)
    # unequal durations: a 3-frame state then a 1-frame one, rescaled output
    durations = np.array([[0, 0, 1, 0], [1, 0, 0, 0]], dtype=float)
    curve = ph.LeftRightHMM.from_parameters(
        np.array([[0.0], [3.0]]), np.ones(2), durations, covariance_type="spherical"
    ).mean_trajectory(7)
    times = np.clip(np.linspace(0.0, 3.0, 7), 1.0, 3.0)
    np.testing.assert_allclose(curve[:, 0], 3.0 * (times - 1.0) / 2.0, atol=1e-12)


def test_average_of_identical_repetitions_returns_them():
    base = _rest_to_rest(100)
    average = ev.average_movement([base] * 4)
    assert average.shape == base.shape
    np.testing.assert_allclose(average, base, atol=2e-4)  # 0.2 mm on a 0.3 m movement


def test_average_of_one_curve_at_different_lengths_returns_it_at_the_mean_length():
    repetitions = [_rest_to_rest(n, seed=3) for n in (80, 100, 120, 140)]
    average = ev.average_movement(repetitions)
    np.testing.assert_allclose(average, _rest_to_rest(110, seed=3), atol=2e-4)
    assert ev.average_movement(repetitions, n_frames=37).shape == (37, 6)


def test_average_aligns_phases_better_than_the_frame_wise_mean():
    # Repetitions of one looping path performed with different timing: the
    # frame-wise mean averages different phases and cuts the loops short.
    s = np.linspace(0.0, 1.0, 1000)
    phase = 2 * np.pi * (10 * s**3 - 15 * s**4 + 6 * s**5)
    path = 0.2 * np.column_stack(
        [np.cos(phase), np.sin(phase), np.cos(2 * phase), np.sin(2 * phase)]
    )
    rng = np.random.default_rng(0)
    repetitions = []
    for n_frames in (90, 100, 110, 100):
        t = np.linspace(0.0, 1.0, n_frames)
        warp = t + rng.uniform(-0.12, 0.12) * np.sin(np.pi * t)
        repetitions.append(path[np.round(warp * 999).astype(int)])
    average = ev.average_movement(repetitions, n_frames=100)
    frame_wise = np.mean([ph.resample(x, 100) for x in repetitions], axis=0)
    ours = ev.synthesis_error(average, path[::10], point_dim=2).rms
    naive = ev.synthesis_error(frame_wise, path[::10], point_dim=2).rms
    assert ours < 0.2 * naive


@pytest.mark.parametrize(
    ("sequences", "kwargs", "error", "match"),
    [
        ([], {}, ValueError, "sequences is empty"),
        (np.zeros((10, 3)), {}, TypeError, r"not one 2-D array; wrap a single repetition"),
        (
            [np.zeros((10, 3)), np.zeros((10, 2))],
            {},
            ValueError,
            r"sequences\[0\] and sequences\[1\]",
        ),
        ([np.zeros((10, 3)), np.zeros((1, 3))], {}, ValueError, r"sequences\[1\] has 1 frame"),
        ([np.full((10, 3), np.nan)], {}, ValueError, r"sequences\[0\] contains NaN"),
        ([np.zeros((10, 3))], {"n_states": 1}, ValueError, "n_states must be an integer >= 2"),
        ([np.zeros((10, 3))], {"n_frames": 1}, ValueError, "n_frames must be an integer >= 2"),
    ],
)
def test_average_movement_rejects_bad_input(sequences, kwargs, error, match):
    with pytest.raises(error, match=match):
        ev.average_movement(sequences, **kwargs)


# ---------------------------------------------------------------------------
# position_error, classification_rate, confusion_matrix
# ---------------------------------------------------------------------------


def test_position_error_is_the_euclidean_distance_per_row():
    estimated = np.array([[0.03, 0.04], [1.0, 1.0], [-0.5, 0.2]])
    true = np.array([[0.0, 0.0], [1.0, 1.0], [-0.5, 0.0]])
    np.testing.assert_allclose(ev.position_error(estimated, true), [0.05, 0.0, 0.2], rtol=1e-12)
    np.testing.assert_allclose(ev.position_error([[2.0]], [[-1.0]]), [3.0])


def test_position_error_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match=r"same shape \(got \(2, 2\) and \(2, 3\)\)"):
        ev.position_error(np.zeros((2, 2)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"estimated must have shape \(n_items, n_dims\)"):
        ev.position_error(np.zeros(2), np.zeros(2))


def test_classification_rate_counts_equal_labels():
    assert ev.classification_rate(["point", "grasp", "point", None], ["point"] * 4) == 0.5
    assert ev.classification_rate(np.array(["a", "b"]), ("a", "b")) == 1.0
    assert ev.classification_rate([None], [None]) == 1.0


@pytest.mark.parametrize(
    ("predicted", "true", "error", "match"),
    [
        (["a"], ["a", "b"], ValueError, r"same length \(got 1 and 2\)"),
        ([], [], ValueError, "predicted is empty"),
        ("ab", ["a", "b"], TypeError, "not a single string"),
        (["a"], 3, TypeError, r"true must be a sequence of labels \(got int\)"),
    ],
)
def test_label_metrics_reject_bad_input(predicted, true, error, match):
    with pytest.raises(error, match=match):
        ev.classification_rate(predicted, true)
    with pytest.raises(error, match=match):
        ev.confusion_matrix(predicted, true)


def test_confusion_matrix_counts_true_rows_against_predicted_columns():
    true = ["point", "point", "point", "grasp", "grasp"]
    predicted = ["point", "grasp", None, "grasp", "grasp"]
    result = ev.confusion_matrix(predicted, true)
    assert result.labels == ("grasp", "point", None)
    np.testing.assert_array_equal(result.matrix, [[2, 0, 0], [1, 1, 1], [0, 0, 0]])
    ordered = ev.confusion_matrix(predicted, true, labels=[None, "point", "grasp"])
    np.testing.assert_array_equal(ordered.matrix, [[0, 0, 0], [1, 1, 1], [0, 0, 2]])


def test_confusion_matrix_rejects_incomplete_or_unsortable_labels():
    with pytest.raises(ValueError, match=r"labels \['grasp'\] occur but are not in"):
        ev.confusion_matrix(["point", "grasp"], ["point", "point"], labels=["point"])
    with pytest.raises(ValueError, match="labels contains duplicates"):
        ev.confusion_matrix(["a"], ["a"], labels=["a", "a"])
    with pytest.raises(TypeError, match="cannot be sorted; pass labels="):
        ev.confusion_matrix([1, "a"], [1, "a"])


@settings(max_examples=60, deadline=None)
@given(
    pairs=st.lists(
        st.tuples(st.sampled_from(["a", "b", "c", None]), st.sampled_from(["a", "b", "c"])),
        min_size=1,
        max_size=30,
    )
)
def test_confusion_matrix_trace_over_total_is_the_classification_rate(pairs):
    predicted, true = (list(column) for column in zip(*pairs, strict=True))
    result = ev.confusion_matrix(predicted, true)
    assert result.matrix.sum() == len(pairs)
    assert np.trace(result.matrix) / len(pairs) == pytest.approx(
        ev.classification_rate(predicted, true), abs=1e-15
    )
    for k, label in enumerate(result.labels):
        assert result.matrix[k].sum() == true.count(label)
        assert result.matrix[:, k].sum() == predicted.count(label)
