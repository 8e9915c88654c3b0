"""Synthesis on exemplar stacks: the trajectory Gaussian at a setting, conditioned.

Functions of an :class:`~.exemplars.ExemplarStack` (docs/design.md §1.4,
§2.5): the blend at a setting, with the exemplars' state-covariance roots
blended, becomes a Gaussian over the whole trajectory
(:mod:`parametric_hmm.trajectory`), which :func:`conditioned` conditions
exactly on start, goal and via points.
"""

from __future__ import annotations

import numpy as np

from .._core import gaussian
from ..trajectory import (
    DEFAULT_PRIOR,
    ConditionedTrajectory,
    TrajectoryGaussian,
    condition,
    constraints,
    trajectory_gaussian,
)
from .blending import weighted_sum

__all__ = ["TIMINGS", "conditioned", "trajectory_distribution"]

TIMINGS = ("setting", "average")


def trajectory_distribution(
    stack,
    interp,
    exemplar_lengths,
    *,
    n_frames=None,
    length_scale=1.0,
    durations=None,
    prior=DEFAULT_PRIOR,
    timing="setting",
) -> TrajectoryGaussian:
    """The Gaussian over the whole movement of the blend ``interp``.

    Parameters
    ----------
    stack : ExemplarStack
    interp : Interpolation
        The blend at the setting (:meth:`ParametricHMM.interpolation`).
    exemplar_lengths : array of shape (n_exemplars,)
        Mean original length of every exemplar, frames.
    n_frames : int, optional
        Output length; by default the exemplars' lengths blended (or
        averaged, see ``timing``) times ``length_scale``.
    length_scale : float
        Output frames per training frame (a rate conversion).
    durations : int array of shape (n_states,), optional
        Frames per state instead of the expected durations.
    prior : TrajectoryPrior
    timing : {"setting", "average"}
        Expected durations and length of the blend, or of every exemplar
        averaged (the same at every setting).
    """
    if timing not in TIMINGS:
        raise ValueError(f"timing must be 'setting' or 'average', got {timing!r}.")
    blend = stack.blend(interp.indices, interp.weights)
    if timing == "average":
        expected = stack.expected_durations().mean(axis=0)
        length = float(np.mean(exemplar_lengths))
    else:
        expected = blend.duration_probs @ np.arange(1, blend.duration_probs.shape[-1] + 1)
        length = float(interp.weights @ exemplar_lengths[interp.indices])
    if n_frames is None and durations is None:
        n_frames = max(2, round(length * length_scale))
    covariances = gaussian.as_full(blend.covars, stack.covariance_type, stack.n_dims)
    roots = weighted_sum(interp.weights, stack.state_roots()[interp.indices])
    return trajectory_gaussian(
        blend.means, covariances, expected, n_frames, durations=durations, prior=prior, roots=roots
    )


def conditioned(distribution, *, start=None, goal=None, via=None) -> ConditionedTrajectory:
    """A trajectory distribution conditioned on a start, a goal and via points (data units)."""
    frames, dims, values = constraints(*distribution.mean.shape, start=start, goal=goal, via=via)
    return condition(distribution, frames, dims, values)
