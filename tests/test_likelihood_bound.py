"""The upper bound on a model's log-likelihood over its grid, against exhaustive search."""

import copy
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import parametric_hmm as ph
from conftest import reach
from parametric_hmm.parametric.likelihood_bound import _best_path

SETTINGS_1D = np.array([[0.0], [0.4], [0.8]])
SETTINGS_2D = np.array([[x, y] for x in (0.0, 0.4, 0.8) for y in (0.2, 0.5)])


def arm(p, kind="point", n_frames=60, noise=0.005, rng=None):
    """Shoulder, elbow and hand of a reach toward p (9 coordinates: more than a cell's
    vertex means span, so the bound has something to measure)."""
    p = np.append(p, 0.35) if len(p) == 1 else np.asarray(p)
    t = np.linspace(0.0, 1.0, n_frames)
    profile = np.sin(np.pi * t) ** 2
    height = 0.0 if kind == "grasp" else 0.2
    hand = np.column_stack([p[0] * profile, p[1] * profile, 0.4 - (0.4 - height) * profile])
    bend = np.column_stack([np.sin(2 * np.pi * t), np.cos(np.pi * t), profile**2])
    elbow = 0.5 * hand + 0.05 * bend + [0.1, -0.2, 0.0]  # not affine in the hand
    shoulder = 0.1 * hand + 0.02 * bend[:, ::-1] + [0.0, -0.4, 0.5]
    frames = np.hstack([shoulder, elbow, hand])
    rng = np.random.default_rng(0) if rng is None else rng
    return frames + rng.normal(0.0, noise, frames.shape)


def arm_model(settings, covariance_type="full", kind="point"):
    rng = np.random.default_rng(3)
    sequences = [arm(p, kind, rng=rng) for p in settings for _ in range(4)]
    parameters = np.repeat(settings, 4, axis=0)
    model = ph.ParametricHMM(
        n_states=6, min_duration=6, max_duration=14, n_samples=None,
        covariance_type=covariance_type,
    )  # fmt: skip
    return model.fit(sequences, parameters)


@pytest.fixture(scope="module")
def arm_models():
    return {
        (len(s[0]), covariance): arm_model(s, covariance)
        for s in (SETTINGS_1D, SETTINGS_2D)
        for covariance in ("full", "diag")
    }


def raster_maximum(model, X, noise, complete, per_axis=41):
    """The largest exact log-likelihood on a raster of the whole grid, extrapolation included."""
    grid = model.layout_
    lower, upper = grid.grid_bounds
    axes = [np.linspace(lo, hi, per_axis) for lo, hi in zip(lower, upper, strict=True)]
    best = -np.inf
    for g in itertools.product(*axes):
        hmm = model.model_at(grid.to_setting(np.array(g)), clip=True)
        hmm = hmm.with_observation_noise(noise)
        best = max(best, hmm.score(X) if complete else hmm.score_prefix(X))
    return best


@pytest.mark.parametrize("n_dims", [1, 2])
@pytest.mark.parametrize("covariance", ["full", "diag"])
@pytest.mark.parametrize("noise", [0.0, 0.02])
@pytest.mark.parametrize("complete", [True, False])
def test_the_bound_lies_above_the_likelihood_everywhere_on_the_grid(
    arm_models, n_dims, covariance, noise, complete
):
    model = arm_models[(n_dims, covariance)]
    rng = np.random.default_rng(7)
    inside, beyond = [0.3, 0.4][:n_dims], [0.85, 0.55][:n_dims]  # beyond: extrapolated
    for p, kind in ((inside, "point"), (inside, "grasp"), (beyond, "point")):
        X = arm(p, kind, noise=0.005 + noise, rng=rng)
        if not complete:
            X = X[:25]
        bound = model.log_likelihood_bound(X, observation_noise=noise, complete=complete)
        estimate = model.estimate(X, observation_noise=noise, complete=complete)
        assert np.isfinite(bound)
        assert bound >= raster_maximum(
            model, X, noise, complete, per_axis=41 if n_dims == 1 else 13
        )
        assert bound >= estimate.log_likelihood


@settings(max_examples=25, deadline=None)
@given(
    offset=st.lists(st.floats(-0.3, 0.3), min_size=9, max_size=9),
    scale=st.floats(0.5, 2.0),
    setting=st.floats(-0.1, 0.9),
    length=st.integers(8, 60),
)
def test_the_bound_holds_for_arbitrary_movements(arm_models, offset, scale, setting, length):
    model = arm_models[(1, "full")]
    X = arm([setting], rng=np.random.default_rng(1)) * scale + np.array(offset)
    complete = length == 60
    X = X[:length]
    bound = model.log_likelihood_bound(X, complete=complete)
    assert bound >= raster_maximum(model, X, 0.0, complete, per_axis=31)


def test_the_bound_tells_a_movement_of_another_type(arm_models):
    """What pruning needs: the wrong type's bound far below the right type's maximum."""
    point, grasp = arm_models[(1, "full")], arm_model(SETTINGS_1D, kind="grasp")
    for kind, own, other in (("point", point, grasp), ("grasp", grasp, point)):
        X = arm([0.3], kind, rng=np.random.default_rng(2))
        best = own.estimate(X).log_likelihood
        assert other.log_likelihood_bound(X) < best - 750 < best <= own.log_likelihood_bound(X)


def test_the_bound_is_vacuous_but_valid_where_a_cell_spans_every_coordinate(toy_point_model):
    """One 3-D point on a 2-D grid: a cell's four vertex means span all three coordinates,
    so only the largest density is left; both kinds get the same, valid bound."""
    point, grasp = reach([0.3, 0.3]), reach([0.3, 0.3], kind="grasp")
    bound = toy_point_model.log_likelihood_bound(point)
    assert toy_point_model.log_likelihood_bound(grasp) == pytest.approx(bound, rel=1e-12)
    assert bound >= toy_point_model.estimate(point).log_likelihood


def test_no_finite_bound_where_an_extrapolated_blend_can_become_singular(arm_models):
    fitted = arm_models[(1, "full")]
    exemplars = copy.deepcopy(fitted.exemplar_models_)
    exemplars[1].covars_ = exemplars[1].covars_ * 100.0
    # 1.1 Sigma_0 - 0.1 Sigma_1 at the outer vertex is indefinite now.
    model = ph.ParametricHMM.from_exemplars(
        fitted.global_model_,
        exemplars,
        fitted.exemplar_settings_,
        fitted.exemplar_lengths_,
        fitted_ridge=fitted.ridge_,
        **fitted.get_params(),
    )
    assert model.log_likelihood_bound(arm([0.2])) == np.inf


@pytest.mark.parametrize("complete", [True, False])
def test_best_path_is_the_best_segmentation_by_enumeration(complete):
    rng = np.random.default_rng(11)
    n_frames, n_states, max_duration = 9, 3, 4
    for _ in range(20):
        values = rng.normal(size=(n_frames, n_states))
        allowed = rng.random((n_states, max_duration)) < 0.7
        allowed[:, 0] |= ~allowed.any(axis=1)  # every state some duration
        log_durations = np.where(allowed, 0.0, -np.inf)
        expected = -np.inf
        # Every way to split the frames among the states in order.
        for durations in itertools.product(range(1, max_duration + 1), repeat=n_states):
            for used in range(1, n_states + 1):
                head = durations[:used]
                total = sum(head)
                if complete and (used < n_states or total != n_frames):
                    continue
                if not complete and not (total - head[-1] < n_frames <= total):
                    continue  # the prefix ends inside the last segment used
                if not all(allowed[i, d - 1] for i, d in enumerate(head[:-1])):
                    continue
                last = head[-1]
                if complete and not allowed[used - 1, last - 1]:
                    continue
                if (
                    not complete
                    and n_frames - (total - last) > np.flatnonzero(allowed[used - 1]).max() + 1
                ):
                    continue
                states = np.repeat(np.arange(used), head)[:n_frames]
                expected = max(expected, values[np.arange(n_frames), states].sum())
        first = np.zeros(n_states, dtype=np.int64)
        last_frame = np.full(n_states, n_frames - 1, dtype=np.int64)
        got = _best_path(values, log_durations, complete, first, last_frame)
        assert (
            got == pytest.approx(expected, abs=1e-12) if np.isfinite(expected) else got == expected
        )
