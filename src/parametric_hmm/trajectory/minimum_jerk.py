"""The mean of the trajectory distribution: minimum-jerk tracking of the state means.

Coordinate j of the mean minimises, in time normalised to the movement's
duration, ``sum_t w_tj (c_tj - target_tj)^2 + (tau / h)^6 sum_t (Delta^3 c_tj)^2``
(:mod:`parametric_hmm.trajectory.distribution` explains the choice): the target passes
through the state means at their centres by a monotone cubic, the weights
are the states' inverse variances, and all coordinates are solved in one
banded system, linear in frames.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg import solveh_banded

__all__ = ["smoothed_mean"]

# Third differences: the jerk penalty of the mean.
_JERK = np.array([-1.0, 3.0, -3.0, 1.0])


@lru_cache(maxsize=64)
def _jerk_gram(n_frames):
    """Lower banded form of ``D^T D`` for third differences D (read-only, cached)."""
    band = _difference_gram(n_frames, _JERK)
    band.setflags(write=False)
    return band


def _difference_gram(n_frames, coefficients):
    """Lower banded form of ``D^T D`` for the difference operator with the given taps."""
    order = len(coefficients) - 1
    band = np.zeros((order + 1, n_frames))
    last_row = n_frames - order - 1  # rows r = 0..last_row of D
    index = np.arange(n_frames)
    for offset in range(order + 1):
        for a in range(order + 1 - offset):
            row = index - a
            valid = (row >= 0) & (row <= last_row)
            band[offset, valid] += coefficients[a] * coefficients[a + offset]
    return band


def _interval(centres, n_frames):
    """Each frame's interval between state centres and its place in it (clipped to the ends)."""
    times = np.clip(np.arange(n_frames, dtype=float), centres[0], centres[-1])
    interval = np.clip(np.searchsorted(centres, times, side="right") - 1, 0, len(centres) - 2)
    step = centres[interval + 1] - centres[interval]
    return interval, ((times - centres[interval]) / step)[:, None], step[:, None]


def _between_centres(values, centres, n_frames, interval=None):
    """Per-frame values linear between the state centres, held beyond the first and last."""
    if len(centres) == 1:
        return np.repeat(values, n_frames, axis=0)
    k, u, _ = _interval(centres, n_frames) if interval is None else interval
    return (1.0 - u) * values[k] + u * values[k + 1]


def _pchip_slopes(centres, values):
    """Slopes of the monotone cubic, as ``scipy.interpolate.PchipInterpolator`` takes them.

    Interior: the weighted harmonic mean of the neighbouring secants, 0 where
    they differ in sign or one is flat; ends: the one-sided three-point
    estimate, limited to keep the end monotone (Fritsch & Carlson 1980).
    """
    steps = np.diff(centres)[:, None]
    secants = np.diff(values, axis=0) / steps
    if len(centres) == 2:
        return np.concatenate([secants, secants])
    slopes = np.zeros_like(values)
    left, right = secants[:-1], secants[1:]
    w1, w2 = 2.0 * steps[1:] + steps[:-1], steps[1:] + 2.0 * steps[:-1]
    same_sign = np.sign(left) * np.sign(right) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / left + w2 / right)
    slopes[1:-1] = np.where(same_sign, harmonic, 0.0)
    for end, h0, h1, s0, s1 in (
        (0, steps[0], steps[1], secants[0], secants[1]),
        (-1, steps[-1], steps[-2], secants[-1], secants[-2]),
    ):
        slope = ((2.0 * h0 + h1) * s0 - h0 * s1) / (h0 + h1)
        slope = np.where(np.sign(slope) != np.sign(s0), 0.0, slope)
        overshoot = (np.sign(s0) != np.sign(s1)) & (np.abs(slope) > 3.0 * np.abs(s0))
        slopes[end] = np.where(overshoot, 3.0 * s0, slope)
    return slopes


def _monotone_through(values, centres, n_frames, interval=None):
    """The monotone cubic (PCHIP) through the values at the centres, held beyond the ends.

    Written out rather than built with ``PchipInterpolator``, whose input
    checks cost a tenth of a synthesis; the test compares the two.
    ``interval``: :func:`_interval` of the centres, if already at hand.
    """
    if len(centres) == 1:
        return np.repeat(values, n_frames, axis=0)
    slopes = _pchip_slopes(centres, values)
    k, u, step = _interval(centres, n_frames) if interval is None else interval
    # Cubic Hermite basis on [centres[k], centres[k + 1]].
    h00, h10 = (1.0 + 2.0 * u) * (1.0 - u) ** 2, u * (1.0 - u) ** 2
    h01, h11 = u**2 * (3.0 - 2.0 * u), u**2 * (u - 1.0)
    return h00 * values[k] + h01 * values[k + 1] + step * (h10 * slopes[k] + h11 * slopes[k + 1])


def smoothed_mean(state_means, state_variances, centres, n_frames, smoothing):
    """Minimum-jerk tracking of the state means, one banded solve for all coordinates.

    The target passes through each state mean at its centre, by a monotone
    cubic (PCHIP) in between (a staircase of whole-state plateaus would
    have to be smoothed much more to lose its steps, and precise states
    would widen into plateaus); the tracking weights are the inverse
    variances, linear between the centres and normalised to mean 1 per
    coordinate.

    Parameters
    ----------
    state_means, state_variances : arrays of shape (n_states, n_dims)
    centres : array of shape (n_states,)
        State centres in output frames.
    n_frames : int
    smoothing : float
        Time constant ``tau`` as a fraction of the duration; 0 gives the
        monotone cubic target itself.

    Returns
    -------
    array of shape (n_frames, n_dims)
    """
    interval = _interval(centres, n_frames) if len(centres) > 1 else None
    target = _monotone_through(state_means, centres, n_frames, interval)
    if smoothing == 0 or n_frames < len(_JERK):
        return target
    n_dims = target.shape[1]
    weights = _between_centres(1.0 / state_variances, centres, n_frames, interval)
    weights /= weights.mean(axis=0)
    penalty = (smoothing * (n_frames - 1)) ** 6
    # Coordinate-major: D independent T x T systems in one banded matrix.
    band = np.tile(penalty * _jerk_gram(n_frames), n_dims)
    band[0] += weights.T.ravel()
    solution = solveh_banded(band, (weights * target).T.ravel(), lower=True, check_finite=False)
    return solution.reshape(n_dims, n_frames).T
