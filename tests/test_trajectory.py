"""The trajectory distribution: its pieces against dense linear algebra, conditioning, samples."""

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm import trajectory as tr
from parametric_hmm._core import gaussian
from parametric_hmm.evaluation import synthesis_error
from parametric_hmm.experiments import paper
from parametric_hmm.trajectory.minimum_jerk import _monotone_through


def random_states(n_states=4, n_dims=3, seed=0):
    rng = np.random.default_rng(seed)
    means = rng.normal(size=(n_states, n_dims))
    factors = rng.normal(size=(n_states, n_dims, n_dims))
    covariances = factors @ np.swapaxes(factors, 1, 2) + 0.1 * np.eye(n_dims)
    expected = rng.uniform(2.0, 5.0, n_states)
    return means, covariances, expected


def dense_correlation(n_frames, correlation):
    """R = diag(s) A^{-1} diag(s), A = (I + a L)^3 built and inverted densely."""
    second = np.diff(np.eye(n_frames), axis=0)
    a = (correlation * (n_frames - 1)) ** 2 / 5.0
    step = np.eye(n_frames) + a * second.T @ second
    covariance = np.linalg.inv(step @ step @ step)
    scale = 1.0 / np.sqrt(np.diag(covariance))
    return scale[:, None] * covariance * scale[None, :]


def dense_covariance(gaussian):
    """C[(t, i), (s, j)] = R[t, s] (S_t S_s)[i, j] as a (T D) x (T D) matrix."""
    n_frames, n_dims = gaussian.mean.shape
    frames = np.arange(n_frames)
    correlation = tr.temporal_correlation(gaussian, frames)
    blocks = np.einsum("tij,sjk->tisk", gaussian.scales, gaussian.scales)
    return (blocks * correlation[:, None, :, None]).reshape(n_frames * n_dims, -1)


# ---------------------------------------------------------------------------
# Pieces against dense linear algebra
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("n_frames, correlation", [(7, 0.3), (40, 0.25), (301, 0.1)])
def test_temporal_correlation_is_the_normalised_inverse_of_the_banded_precision(
    n_frames, correlation
):
    gaussian = tr.trajectory_gaussian(
        *random_states(n_dims=1), n_frames, prior=tr.TrajectoryPrior(correlation=correlation)
    )
    frames = np.array([0, n_frames // 3, n_frames - 1])
    expected = dense_correlation(n_frames, correlation)[:, frames]
    np.testing.assert_allclose(tr.temporal_correlation(gaussian, frames), expected, atol=1e-10)
    # Matérn 5/2: unit variance, positive and falling away from the frame.
    column = tr.temporal_correlation(gaussian, np.array([0]))[:, 0]
    assert column[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(column > 0) and np.all(np.diff(column) < 0)


def test_mean_solves_the_weighted_jerk_penalised_least_squares_problem():
    means, covariances, expected = random_states(n_states=5, n_dims=2, seed=3)
    n_frames, smoothing = 30, 0.05
    _, centres = tr.frame_states(expected, n_frames)
    variances = np.diagonal(covariances, axis1=1, axis2=2)
    mean = tr.smoothed_mean(means, variances, centres, n_frames, smoothing)
    target = tr.smoothed_mean(means, variances, centres, n_frames, 0.0)
    jerk = np.diff(np.eye(n_frames), n=3, axis=0)
    penalty = (smoothing * (n_frames - 1)) ** 6
    for j in range(2):
        weights = np.interp(np.arange(n_frames), centres, 1.0 / variances[:, j])
        weights /= weights.mean()
        system = np.diag(weights) + penalty * jerk.T @ jerk
        np.testing.assert_allclose(
            mean[:, j], np.linalg.solve(system, weights * target[:, j]), atol=1e-10
        )
    # The target passes through every state mean at its (integer) centre.
    _, centres = tr.frame_states(expected, None, durations=np.array([3, 5, 3, 7, 1]))
    target = tr.smoothed_mean(means, variances, centres, 19, 0.0)
    np.testing.assert_allclose(target[centres.astype(int)], means, atol=1e-12)


def test_frame_states_follow_the_expected_durations_or_a_given_sequence():
    states, centres = tr.frame_states(np.array([2.0, 4.0, 2.0]), 8)
    np.testing.assert_array_equal(states, [0, 0, 1, 1, 1, 1, 2, 2])
    np.testing.assert_allclose(centres, [0.5, 3.5, 6.5])
    states, centres = tr.frame_states(np.ones(3), None, durations=np.array([1, 3, 2]))
    np.testing.assert_array_equal(states, [0, 1, 1, 1, 2, 2])
    np.testing.assert_allclose(centres, [0.0, 2.0, 4.5])
    with pytest.raises(ValueError, match="disagrees with the durations"):
        tr.frame_states(np.ones(3), 5, durations=np.array([1, 3, 2]))
    with pytest.raises(ValueError, match="at least one frame"):
        tr.frame_states(np.ones(3), None, durations=np.array([1, 0, 2]))


def test_frame_covariances_are_local_averages_of_the_state_covariances():
    means, covariances, expected = random_states()
    same = np.repeat(covariances[:1], 4, axis=0)
    gaussian = tr.trajectory_gaussian(means, same, expected, 30)
    np.testing.assert_allclose(gaussian.scales @ gaussian.scales, same[[0] * 30], rtol=1e-10)
    # Different states: positive definite everywhere, each frame's total
    # variance between the smallest and largest state's.
    gaussian = tr.trajectory_gaussian(means, covariances, expected, 30)
    assert np.all(np.linalg.eigvalsh(gaussian.scales) > 0)
    totals = np.einsum("tij,tij->t", gaussian.scales, gaussian.scales)
    state_totals = np.trace(covariances, axis1=1, axis2=2)
    assert np.all(totals <= state_totals.max() * (1 + 1e-12))
    assert np.all(totals >= state_totals.min() * (1 - 1e-12))


# ---------------------------------------------------------------------------
# Conditioning against dense Gaussian conditioning
# ---------------------------------------------------------------------------


def dense_conditioning(gaussian, frames, dims, values):
    covariance = dense_covariance(gaussian)
    n_dims = gaussian.mean.shape[1]
    fixed = frames * n_dims + dims
    free = np.setdiff1d(np.arange(len(covariance)), fixed)
    mean = gaussian.mean.ravel().copy()
    gain = np.linalg.solve(covariance[np.ix_(fixed, fixed)], covariance[fixed][:, free]).T
    mean[free] += gain @ (values - mean[fixed])
    mean[fixed] = values
    conditional = np.zeros_like(covariance)
    conditional[np.ix_(free, free)] = (
        covariance[np.ix_(free, free)] - gain @ covariance[fixed][:, free]
    )
    return mean.reshape(gaussian.mean.shape), conditional


def small_gaussian():
    means, covariances, expected = random_states(n_states=4, n_dims=3, seed=1)
    return tr.trajectory_gaussian(
        means, covariances, expected, 12, prior=tr.TrajectoryPrior(smoothing=0.05, correlation=0.3)
    )


def noise_basis(n_frames, n_dims):
    """Noise such that draw k of ``sample`` is the mean plus column k of its factor."""
    n = n_frames * n_dims

    class Basis:
        def standard_normal(self, shape):
            assert shape == (n_frames, n_dims * n)
            return np.eye(n).reshape(n_frames, n_dims * n)

    return Basis()


@pytest.mark.parametrize(
    "start, goal, via",
    [
        (np.array([0.5, -1.0, 2.0]), None, None),  # a full start
        (np.array([0.5, np.nan, np.nan]), np.array([np.nan, 1.0, np.nan]), None),  # partial
        (None, None, [(0.5, np.array([np.nan, 0.3, -0.2])), (0.9, np.array([1.0, 2.0, 3.0]))]),
    ],
)
def test_conditional_mean_and_covariance_equal_dense_gaussian_conditioning(start, goal, via):
    gaussian = small_gaussian()
    frames, dims, values = tr.constraints(12, 3, start=start, goal=goal, via=via)
    conditioned = tr.condition(gaussian, frames, dims, values)
    mean, covariance = dense_conditioning(gaussian, frames, dims, values)
    np.testing.assert_allclose(conditioned.mean, mean, atol=1e-9)
    np.testing.assert_array_equal(conditioned.mean[frames, dims], values)
    std = tr.marginal_std(gaussian, conditioned)
    np.testing.assert_allclose(std, np.sqrt(np.diag(covariance)).reshape(12, 3), atol=1e-9)
    # The samples are an affine map of the noise whose covariance is the dense one.
    draws = tr.sample(gaussian, conditioned, 36, noise_basis(12, 3))
    factor = (draws - conditioned.mean).reshape(36, -1).T
    np.testing.assert_allclose(factor @ factor.T, covariance, atol=1e-9)


def test_unconditioned_covariance_is_the_dense_one():
    gaussian = small_gaussian()
    conditioned = tr.condition(gaussian, [], [], [])
    np.testing.assert_array_equal(conditioned.mean, gaussian.mean)
    covariance = dense_covariance(gaussian)
    draws = tr.sample(gaussian, conditioned, 36, noise_basis(12, 3))
    factor = (draws - gaussian.mean).reshape(36, -1).T
    np.testing.assert_allclose(factor @ factor.T, covariance, atol=1e-9)
    std = tr.marginal_std(gaussian, conditioned)
    np.testing.assert_allclose(std.ravel(), np.sqrt(np.diag(covariance)), atol=1e-12)


def test_via_points_land_on_the_frame_nearest_their_fraction():
    frames, dims, values = tr.constraints(11, 2, via=[(0.26, [1.0, np.nan]), (1.0, [np.nan, 2.0])])
    np.testing.assert_array_equal(frames, [3, 10])
    np.testing.assert_array_equal(dims, [0, 1])
    np.testing.assert_array_equal(values, [1.0, 2.0])
    # The same value twice on one coordinate is one constraint.
    frames, _, _ = tr.constraints(11, 2, start=[1.0, 2.0], via=[(0.0, [1.0, np.nan])])
    assert len(frames) == 2


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"start": np.zeros(2)}, ValueError, r"start must have shape \(3,\)"),
        ({"goal": np.zeros((1, 3))}, ValueError, r"goal must have shape \(3,\)"),
        ({"start": np.full(3, np.nan)}, ValueError, "NaN everywhere"),
        ({"start": [0.0, np.inf, 0.0]}, ValueError, "infinite"),
        ({"via": [(1.2, np.zeros(3))]}, ValueError, r"must lie in \[0, 1\]"),
        ({"via": [(-0.1, np.zeros(3))]}, ValueError, r"must lie in \[0, 1\]"),
        ({"via": [(0.5, np.zeros(2))]}, ValueError, r"via\[0\] must have shape"),
        ({"via": np.zeros((2, 3))}, TypeError, "list of \\(fraction, point\\) pairs"),
        (
            {"start": [0.0, 1.0, np.nan], "via": [(0.0, [np.nan, 2.0, np.nan])]},
            ValueError,
            "start and via\\[0\\] both fix coordinate 1 of frame 0",
        ),
        (
            {"goal": [0.0, 1.0, 2.0], "via": [(0.99, [0.5, np.nan, np.nan])]},
            ValueError,
            "goal and via\\[0\\] both fix coordinate 0 of frame 20",
        ),
    ],
)
def test_bad_constraints_are_refused_with_a_message(kwargs, error, match):
    with pytest.raises(error, match=match):
        tr.constraints(21, 3, **kwargs)


def test_dependent_constraints_raise_a_value_error():
    means, covariances, expected = random_states(n_dims=2)
    covariances[:] = np.array([[1.0, 1.0], [1.0, 1.0]]) * 1e-3  # x0 = x1 exactly
    gaussian = tr.trajectory_gaussian(means, covariances, expected, 10)
    with pytest.raises(ValueError, match="linearly dependent"):
        tr.condition(gaussian, [0, 0], [0, 1], [0.0, 1.0])


# ---------------------------------------------------------------------------
# On the simulator: smoothness, correlations, spread, synthesis error
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def noise_free():
    data = ph.datasets.paper_protocol(seed=11, marker_noise=0.0)
    point = data["train"].select(label="point")
    return ph.ParametricHMM().fit(point), point, data["test"].select(label="point")


def peak_jerk(X, columns, rate=60.0):
    return np.linalg.norm(np.diff(X[:, columns], n=3, axis=0), axis=1).max() * rate**3


def test_synthesized_movements_are_as_smooth_as_the_demonstrations(noise_free):
    model, _, test = noise_free
    tip = test.point_columns("index_tip")
    demonstrated = np.median([peak_jerk(X, tip) for X in test])
    pairs = list(zip(test, test.settings, strict=True))
    free = [peak_jerk(model.synthesize(p, n_frames=len(X)), tip) for X, p in pairs]
    conditioned = [
        peak_jerk(model.synthesize(p, n_frames=len(X), start=X[0], goal=X[-1]), tip)
        for X, p in pairs
    ]
    assert np.median(free) <= 1.5 * demonstrated
    assert np.median(conditioned) <= 2.0 * demonstrated


def test_a_fingertip_start_moves_the_elbow_with_it(noise_free):
    model, _, test = noise_free
    tip, elbow = test.point_columns("index_tip"), test.point_columns("elbow")
    errors_free, errors_conditioned = [], []
    for X, p in zip(test, test.settings, strict=True):
        start = np.full(model.n_dims, np.nan)
        start[tip] = X[0, tip]
        free = model.synthesize(p, n_frames=len(X))
        conditioned = model.synthesize(p, n_frames=len(X), start=start)
        np.testing.assert_allclose(conditioned[0, tip], X[0, tip], atol=1e-9)
        errors_free.append(np.linalg.norm(free[0, elbow] - X[0, elbow]))
        errors_conditioned.append(np.linalg.norm(conditioned[0, elbow] - X[0, elbow]))
    assert np.median(errors_conditioned) < 0.8 * np.median(errors_free)


def test_samples_spread_as_the_demonstrations_at_their_setting(noise_free):
    model, train, _ = noise_free
    tip = train.point_columns("index_tip")
    ratios = []
    for setting in model.exemplar_settings_:
        rows = np.flatnonzero(np.all(np.abs(train.settings - setting) < 1e-3, axis=1))
        demonstrations = np.stack([ph.resample(train[k], 100) for k in rows])
        draws = model.sample_trajectories(setting, 200, n_frames=100, random_state=0)
        spread = np.sqrt(np.mean(draws[:, :, tip].var(axis=0)))
        demonstrated = np.sqrt(np.mean(demonstrations[:, :, tip].var(axis=0, ddof=1)))
        ratios.append(spread / demonstrated)
    assert 0.7 < np.median(ratios) < 1.3
    assert 0.5 < np.min(ratios) and np.max(ratios) < 1.5


def test_samples_pass_through_the_constraints_and_are_reproducible(noise_free):
    model, train, _ = noise_free
    X = train[0]
    draws = model.sample_trajectories(
        train.settings[0],
        5,
        start=X[0],
        via=[(0.5, X[len(X) // 2])],
        n_frames=80,
        random_state=3,
    )
    assert draws.shape == (5, 80, model.n_dims)
    np.testing.assert_allclose(draws[:, 0], np.broadcast_to(X[0], (5, model.n_dims)), atol=1e-9)
    np.testing.assert_allclose(draws[:, 40], np.broadcast_to(X[len(X) // 2], (5, 21)), atol=1e-9)
    again = model.sample_trajectories(
        train.settings[0],
        5,
        start=X[0],
        via=[(0.5, X[len(X) // 2])],
        n_frames=80,
        random_state=3,
    )
    np.testing.assert_array_equal(draws, again)
    with pytest.raises(ValueError, match="n_samples must be a positive integer"):
        model.sample_trajectories(train.settings[0], 0)


def test_synthesis_error_of_the_paper_protocol_is_no_worse_than_the_spline(
    paper_data, paper_models
):
    test = paper_data["test"]
    raster = paper.raster_of(test.settings)
    labels = np.array(test.labels)
    cells = [(1, 1), (2, 3), (3, 5)]  # inner positions: left, centre, right
    for kind, model in paper_models.items():
        ours, spline = [], []
        for cell in cells:
            rows = np.flatnonzero((labels == kind) & np.all(raster.cells == cell, axis=1))
            reference = paper.reference_movements([[test[k] for k in rows]])[0]
            p = test.settings[rows].mean(axis=0)
            ours.append(
                synthesis_error(
                    model.synthesize(p, n_frames=len(reference)), reference, trim=0.1
                ).rms
            )
            old = model.model_at(p).mean_trajectory(len(reference))
            spline.append(synthesis_error(old, reference, trim=0.1).rms)
        assert np.mean(ours) <= np.mean(spline) * 1.01


def test_plot_trajectory_distribution_draws_a_free_and_a_conditioned_row(toy_point_model):
    from parametric_hmm.plots import plot_trajectory_distribution

    start = np.array([0.05, np.nan, 0.42])
    figure = plot_trajectory_distribution(toy_point_model, [0.3, 0.3], start=start, point=0)
    axes = figure.get_axes()
    assert len(axes) == 6
    free_z, conditioned_z = axes[2], axes[5]
    # The conditioned mean's first value is the start (in cm); the free one is not.
    conditioned_mean = conditioned_z.get_lines()[-2].get_ydata()
    assert conditioned_mean[0] == pytest.approx(42.0, abs=1e-7)
    assert free_z.get_lines()[-1].get_ydata()[0] != pytest.approx(42.0, abs=0.1)


# ---------------------------------------------------------------------------
# The fast paths against the plain ones
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_monotone_target_is_scipys_pchip(seed):
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(seed)
    n_states = [2, 3, 5, 8, 12, 20][seed]
    centres = np.cumsum(rng.uniform(0.5, 4.0, n_states))
    values = rng.normal(size=(n_states, 3))
    values[rng.random(values.shape) < 0.25] = 0.0  # flat secants and sign changes
    values[n_states // 2] = values[n_states // 2 - 1]
    n_frames = int(centres[-1]) + 3
    times = np.clip(np.arange(n_frames), centres[0], centres[-1])
    expected = PchipInterpolator(centres, values, axis=0)(times)
    ours = _monotone_through(values, centres, n_frames)
    np.testing.assert_allclose(ours, expected, atol=1e-12)


def test_exemplar_roots_give_the_exemplars_own_distribution(toy_point_model):
    """At an exemplar's setting the blended roots are that exemplar's roots."""
    model = toy_point_model
    p = model.exemplar_settings_[0]
    ours = model.trajectory_distribution(p, n_frames=50)
    exemplar = model.model_at(p)
    covariances = gaussian.as_full(exemplar.covars_, model.covariance_type, model.n_dims)
    probs = exemplar.duration_probs_
    plain = tr.trajectory_gaussian(
        exemplar.means_, covariances, probs @ np.arange(1, probs.shape[1] + 1), 50
    )
    np.testing.assert_allclose(ours.scales, plain.scales, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.mean, plain.mean, atol=1e-12)


def test_stationary_scale_is_the_root_of_the_average_covariance_for_long_first_states():
    means, covariances, expected = random_states()
    expected[0] = 200.0  # first centre far beyond the kernel's reach of frame 0
    gaussian = tr.trajectory_gaussian(
        means, covariances, expected, 1000, prior=tr.TrajectoryPrior(stationary=True)
    )
    states, _ = tr.frame_states(expected, 1000)
    average = covariances[states].mean(axis=0)
    np.testing.assert_allclose(gaussian.scales[0] @ gaussian.scales[0], average, rtol=1e-10)
    np.testing.assert_array_equal(gaussian.scales[0], gaussian.scales[-1])


def test_average_timing_lays_every_setting_on_the_exemplars_mean_durations():
    """Two settings, one path, different speeds: "average" times both by the mean durations."""
    rng = np.random.default_rng(0)
    sequences, settings = [], []
    for setting, warp, n_frames in ((0.0, 0.6, 80), (1.0, 1.6, 120)):
        for _ in range(4):
            u = np.linspace(0.0, 1.0, n_frames) ** warp
            path = np.column_stack([np.sin(0.5 * np.pi * u), u**2])
            sequences.append(path + 0.002 * rng.normal(size=path.shape))
            settings.append([setting])
    model = ph.ParametricHMM(n_states=8, min_duration=6, max_duration=20, n_samples=100)
    model.fit(sequences, np.array(settings))
    support = np.arange(1, model.max_duration + 1)
    own = [m.duration_probs_ @ support for m in model.exemplar_models_]
    assert np.abs(own[0] - own[1]).max() > 2.0  # the exemplars' timings differ
    for k, p in enumerate((0.0, 1.0)):
        exemplar = model.exemplar_models_[k]
        for timing, expected in (("setting", own[k]), ("average", np.mean(own, axis=0))):
            plain = tr.trajectory_gaussian(exemplar.means_, exemplar.covars_, expected, 100)
            ours = model.synthesize([p], n_frames=100, timing=timing)
            np.testing.assert_allclose(ours, plain.mean, atol=1e-12)
    # The default length is the exemplars' mean length too (80 and 120 frames).
    assert len(model.synthesize([0.0], timing="average")) == 100
    assert len(model.synthesize([0.0])) == 80
    with pytest.raises(ValueError, match="timing must be 'setting' or 'average'"):
        model.synthesize([0.0], timing="mean")
