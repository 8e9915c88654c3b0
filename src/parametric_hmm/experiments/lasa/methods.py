"""The compared synthesis methods, in the registry :data:`METHODS`.

Each is ``method(train_sequences, train_starts, new_start, n_frames, dt) ->
trajectory``, so a new method is one small function.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from parametric_hmm.datasets import resample
from parametric_hmm.trajectory.distribution import TrajectoryPrior

N_WEIGHTS_PER_DIM = 25
"""Basis functions per dimension for ProMP and DMP (the same for both)."""

PHMM_SETTINGS: dict[str, object] = {
    "n_states": 20,
    "min_duration": 4,
    "max_duration": 6,
    "n_samples": 100,
    "covariance_type": "full",
    "layout": "scattered",
}
"""Hyperparameters of every PHMM in the benchmark (the paper's, scattered layout)."""


Method = Callable[[Sequence[np.ndarray], np.ndarray, np.ndarray, int, float], np.ndarray]


def mean_demo(train_sequences, train_starts, new_start, n_frames, dt):
    """The frame-wise mean of the training demonstrations resampled to ``n_frames``.

    Ignores the start.
    """
    return np.mean([resample(sequence, n_frames) for sequence in train_sequences], axis=0)


def nearest_demo(train_sequences, train_starts, new_start, n_frames, dt):
    """The training demonstration whose start is nearest (Euclidean) to ``new_start``."""
    nearest = int(np.argmin(np.linalg.norm(np.asarray(train_starts) - new_start, axis=1)))
    return resample(train_sequences[nearest], n_frames)


def promp(train_sequences, train_starts, new_start, n_frames, dt):
    """ProMP mean trajectory conditioned on passing through ``new_start`` at time 0.

    ``movement_primitives.promp.ProMP`` with ``N_WEIGHTS_PER_DIM`` weights per
    dimension and its documented defaults (EM ``imitate`` with ``n_iter=1000,
    min_delta=1e-5``, RBF overlap 0.7), on normalised time [0, 1]; exact
    conditioning (``y_cov=0``) on the start at ``t=0``. Time arrays are passed
    as copies because ``ProMP`` normalises them in place.
    """
    from movement_primitives.promp import ProMP

    n_dims = np.shape(train_sequences[0])[1]
    model = ProMP(n_dims=n_dims, n_weights_per_dim=N_WEIGHTS_PER_DIM)
    times = [np.linspace(0.0, 1.0, len(sequence)) for sequence in train_sequences]
    model.imitate(times, [np.asarray(sequence, dtype=float) for sequence in train_sequences])
    conditioned = model.condition_position(np.asarray(new_start, dtype=float), t=0.0, t_max=1.0)
    return conditioned.mean_trajectory(np.linspace(0.0, 1.0, n_frames))


def dmp(train_sequences, train_starts, new_start, n_frames, dt):
    """DMP with the mean forcing weights of the training demonstrations, from ``new_start``.

    ``movement_primitives.dmp.DMP`` with ``N_WEIGHTS_PER_DIM`` weights per
    dimension and its documented defaults (``alpha_y=25``, ``beta_y=6.25``,
    no smooth scaling, RK4 integration). Each demonstration is imitated on its
    own time axis (frame period ``dt``); the weights are averaged (the forcing
    term lives in phase, so this is independent of the durations); the DMP
    runs from ``new_start`` to the mean training goal over the mean training
    duration and is resampled to ``n_frames`` (``open_loop`` may return one
    step more or fewer).
    """
    from movement_primitives.dmp import DMP

    n_dims = np.shape(train_sequences[0])[1]
    durations = [(len(sequence) - 1) * dt for sequence in train_sequences]
    weights = []
    for sequence, duration in zip(train_sequences, durations, strict=True):
        single = DMP(
            n_dims=n_dims, execution_time=duration, dt=dt, n_weights_per_dim=N_WEIGHTS_PER_DIM
        )
        single.imitate(np.linspace(0.0, duration, len(sequence)), np.asarray(sequence, float))
        weights.append(single.get_weights())
    model = DMP(
        n_dims=n_dims,
        execution_time=float(np.mean(durations)),
        dt=dt,
        n_weights_per_dim=N_WEIGHTS_PER_DIM,
    )
    model.set_weights(np.mean(weights, axis=0))
    goal = np.mean([sequence[-1] for sequence in train_sequences], axis=0)
    model.configure(start_y=np.asarray(new_start, dtype=float), goal_y=goal)
    _, trajectory = model.open_loop()
    return resample(trajectory, n_frames)


def fit_phmm(train_sequences: Sequence[np.ndarray], train_starts: np.ndarray, **overrides):
    """Fit a :class:`~parametric_hmm.ParametricHMM` (:data:`PHMM_SETTINGS`) on the demos."""
    from parametric_hmm import ParametricHMM

    settings = {**PHMM_SETTINGS, **overrides}
    return ParametricHMM(**settings).fit(list(train_sequences), np.asarray(train_starts))


def phmm(train_sequences, train_starts, new_start, n_frames, dt):
    """Our parametric HMM over the start positions, synthesized at ``new_start``.

    A held-out start often lies outside the convex hull of the six training
    starts; beyond the default extrapolation (barycentric weights down to
    -0.1) the model is evaluated at the nearest allowed setting
    (``clip=True``) instead of refusing.
    """
    model = fit_phmm(train_sequences, train_starts)
    start = np.asarray(new_start, dtype=float)
    return np.asarray(model.synthesize(start, n_frames=n_frames, clip=True))


def phmm_linear(train_sequences, train_starts, new_start, n_frames, dt):
    """Our parametric HMM with the affine least-squares layout (``layout="linear"``).

    Every demonstration takes part in every synthesis with the weights of a
    linear regression on the start, instead of the three of one Delaunay
    triangle; held-out starts beyond the widened bounding box are clipped.
    """
    model = fit_phmm(train_sequences, train_starts, layout="linear")
    start = np.asarray(new_start, dtype=float)
    return np.asarray(model.synthesize(start, n_frames=n_frames, clip=True))


START_PRIOR = TrajectoryPrior(correlation=0.25, stationary=True)
"""Trajectory prior of the start-conditioned PHMM.

One exemplar per demonstration leaves the state covariances with only the
spread *within* a demonstration, so a small start offset scaled by the
states' own spread would be magnified mid-movement; the stationary scale
carries it over at its size, decaying with a correlation time of a quarter
of the movement (chosen on every third shape, see the manual's LASA page).
"""


def phmm_linear_start(train_sequences, train_starts, new_start, n_frames, dt):
    """``phmm_linear`` conditioned to pass exactly through ``new_start`` (as ProMP is)."""
    model = fit_phmm(train_sequences, train_starts, layout="linear")
    start = np.asarray(new_start, dtype=float)
    return np.asarray(
        model.synthesize(start, start=start, n_frames=n_frames, clip=True, prior=START_PRIOR)
    )


AVERAGE_TIMING_PRIOR = START_PRIOR._replace(smoothing=0.02)
"""Trajectory prior of ``phmm_average_timing``: :data:`START_PRIOR` with a smoother mean.

A timing the start does not predict is hedged by a mean that cuts the
demonstrations' turns a little more (time constant 0.02 of the duration
instead of 0.006; chosen on every third shape, see the manual's LASA page).
"""


def phmm_start_goal(train_sequences, train_starts, new_start, n_frames, dt):
    """``phmm_average_timing`` conditioned on the mean training goal as well as the start.

    Every LASA demonstration ends at the shape's attractor; the DMP is given
    that goal (the mean of the training demonstrations' last frames), and
    this method conditions the trajectory Gaussian on the same point, so the
    synthesis runs exactly from the new start to it.
    """
    goal = _mean_goal(train_sequences)
    return _average_timing(train_sequences, train_starts, new_start, n_frames, goal=goal)


def _mean_goal(train_sequences):
    """The mean of the training demonstrations' last frames (the DMP's goal)."""
    return np.mean([np.asarray(sequence, dtype=float)[-1] for sequence in train_sequences], axis=0)


def phmm_average_timing(train_sequences, train_starts, new_start, n_frames, dt):
    """``phmm_linear_start`` with the exemplars' average timing (``timing="average"``).

    The start predicts where a LASA demonstration goes (the linear layout's
    regression of the state means on it) but not how fast: blending the six
    demonstrations' state durations with the regression weights passes their
    timing scatter on, while their average timing is the same for every
    start (chosen on every third shape, see the manual's LASA page).
    """
    return _average_timing(train_sequences, train_starts, new_start, n_frames)


def phmm_ridge(train_sequences, train_starts, new_start, n_frames, dt):
    """``phmm_start_goal`` with the regression on the start ridge-penalised by leave-one-out.

    The linear layout fits an affine function of the start (three
    coefficients per coordinate) to six demonstrations, so its slope carries
    much of their scatter. Here the slope is shrunk toward the
    demonstrations' mean (``ridge="loo"``:
    :class:`~parametric_hmm.layouts.grid.LinearLayout` with the ``ridge`` that
    predicts each training demonstration's state means best from the others,
    :func:`~parametric_hmm.layouts.grid.loo_ridge`, exact leave-one-out residuals,
    candidates 0 and 1e-3..1e3): per fold and from the training
    demonstrations only, chosen in ``fit`` and kept by ``ph.save``. The start
    and the goal are then met exactly by the conditioning, as in
    ``phmm_start_goal`` (chosen on every third shape, see the manual's LASA page).
    """
    goal = _mean_goal(train_sequences)
    return _average_timing(
        train_sequences, train_starts, new_start, n_frames, goal=goal, ridge="loo"
    )


def _average_timing(train_sequences, train_starts, new_start, n_frames, goal=None, ridge=0.0):
    """The linear-layout PHMM at the start, conditioned on it (and on ``goal``), average timing.

    ``ridge``: the layout's slope penalty (``"loo"`` for ``phmm_ridge``).
    """
    model = fit_phmm(train_sequences, train_starts, layout="linear", ridge=ridge)
    start = np.asarray(new_start, dtype=float)
    return np.asarray(
        model.synthesize(
            start,
            start=start,
            goal=goal,
            n_frames=n_frames,
            clip=True,
            prior=AVERAGE_TIMING_PRIOR,
            timing="average",
        )
    )


METHODS: dict[str, Method] = {
    "phmm": phmm,
    "phmm_linear": phmm_linear,
    "phmm_linear_start": phmm_linear_start,
    "phmm_average_timing": phmm_average_timing,
    "phmm_start_goal": phmm_start_goal,
    "phmm_ridge": phmm_ridge,
    "promp": promp,
    "dmp": dmp,
    "mean_demo": mean_demo,
    "nearest_demo": nearest_demo,
}
"""The compared methods, by the keys used in ``results.json``."""

METHOD_SETTINGS: dict[str, str] = {
    "phmm": "ParametricHMM("
    + ", ".join(f"{key}={value!r}" for key, value in PHMM_SETTINGS.items())
    + "), one exemplar per training demonstration, parameter = start position",
    "phmm_linear": "as phmm, with layout='linear' (affine least-squares blend of all six)",
    "phmm_linear_start": "as phmm_linear, conditioned exactly on the start (trajectory prior: "
    "stationary scale, correlation time 0.25 of the duration)",
    "phmm_average_timing": "as phmm_linear_start, with the state durations averaged over the six "
    "demonstrations instead of blended at the start (timing='average'), mean smoothing 0.02 "
    "of the duration",
    "phmm_start_goal": "as phmm_average_timing, conditioned on the mean training goal as well "
    "(the goal the DMP is given)",
    "phmm_ridge": "as phmm_start_goal, with ridge='loo': the linear layout's slope "
    "ridge-penalised toward the training mean by the amount with the least leave-one-out "
    "error on the training demonstrations' state means (grid.loo_ridge, candidates 0 and "
    "1e-3..1e3 of the settings' mean scatter), chosen at fit time",
    "promp": f"movement_primitives 0.9.1 ProMP, {N_WEIGHTS_PER_DIM} weights per dimension, "
    "documented defaults, conditioned exactly on the start at t=0",
    "dmp": f"movement_primitives 0.9.1 DMP, {N_WEIGHTS_PER_DIM} weights per dimension, "
    "documented defaults, mean of the training weights, new start, mean training goal",
    "mean_demo": "mean of the training demonstrations in normalised time",
    "nearest_demo": "training demonstration with the nearest start position",
}
"""What each method is, as written to ``results.json``."""


def _choose_methods(methods: Sequence[str] | None) -> dict[str, Method]:
    if methods is None:
        return dict(METHODS)
    unknown = [name for name in methods if name not in METHODS]
    if unknown or not methods:
        raise ValueError(
            f"methods must be a non-empty list of {', '.join(METHODS)} (got {list(methods)})"
        )
    return {name: METHODS[name] for name in methods}
