"""The trajectory distribution of an HMM: one Gaussian over a whole movement.

A left-right HMM with Gaussian states says what each *frame* looks like, not
how frames hang together. This module turns the state sequence of a model
(the states on their expected-duration frames, or a given duration per
state) into a Gaussian over the whole trajectory ``c`` of shape
(n_frames, n_dims), from which a movement is synthesized (its mean),
conditioned exactly on start, goal and via points, and sampled.

**Mean: minimum-jerk tracking of the state means.** Coordinate j of the mean
minimises, in time normalised to the movement's duration (u in [0, 1]),

``sum_t w_tj (c_tj - mu_{q_t, j})^2 + (tau / h)^6 sum_t (Delta^3 c_tj)^2``,
``h = 1 / (n_frames - 1)``,

the discrete form of ``int w (c - mu)^2 du + tau^6 int (c''')^2 du``: a
linear-quadratic tracking of the piecewise-constant state means ``mu_{q_t}``
under a jerk penalty (minimum jerk is the classic model of human reaching,
Flash & Hogan 1985). The tracking weight ``w_tj = 1 / var_{q_t, j}``
(normalised to mean 1 per coordinate, so ``tau`` is free of units) holds
precise states (rest, target) tightly and lets the smoother cut through
states that the movement crosses quickly. ``tau`` (``TrajectoryPrior.
smoothing``, a fraction of the duration) is the time constant of the
equivalent third-order Butterworth filter. Each coordinate is one symmetric
banded system of bandwidth 3 (``solveh_banded``, cost linear in frames).

**Covariance: smooth deviations coloured by the state covariances.**
``c = m + S e`` where ``S`` is block-diagonal with ``S_t``, symmetric square
roots of the state covariances blended smoothly over about three states
around frame t (a ``ParametricHMM`` passes the blend of its exemplars'
roots, computed once per model, rather than the roots of the blended
covariances: no eigendecomposition per synthesis), and every whitened
coordinate of ``e`` is an independent unit-variance Matérn-5/2 process with
correlation time ``ell`` (``TrajectoryPrior.correlation``):
``Cov(c_t, c_s) = R_ts S_t S_s``. So a frame's covariance is (a local
average of) its state's covariance, which is how far the demonstrations at a
setting spread at that phase, and deviations persist over ``ell``. The
Matérn-5/2 process has the banded precision
``A = (I + ell^2 / (5 h^2) L)^3``, ``L`` the second difference with
reflecting ends, normalised to unit marginal variance; its correlation
``(1 + r + r^2/3) exp(-r)``, ``r = sqrt(5) lag / ell``, is positive and
monotone (a jerk penalty's correlation oscillates) and its paths are twice
differentiable. ``A`` is diagonal in the DCT-II basis, so its solves, its
marginal variances and its samples are exact fast cosine transforms,
O(T log T), with no ill-conditioned banded factor (``A``'s condition number
is about 1e14 at 1000 frames). The precision of ``c`` is block-banded with
``n_dims x n_dims`` blocks, but this factored form is never assembled:
conditioning needs only the columns of ``R`` at the constrained frames and
``S``, so its cost is linear in frames (up to the logarithm) and cubic only
in the number of constrained coordinates.

Conditioning on start, goal and via points, the marginals and the samples
are in :mod:`.conditioning`.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .._core.blas import serial_blas
from .minimum_jerk import smoothed_mean

__all__ = [
    "DEFAULT_PRIOR",
    "TrajectoryGaussian",
    "TrajectoryPrior",
    "frame_states",
    "symmetric_roots",
    "temporal_correlation",
    "trajectory_gaussian",
]


class TrajectoryPrior(NamedTuple):
    """Smoothness of the trajectory distribution, in fractions of the movement's duration.

    Parameters
    ----------
    smoothing : float, default 0.006
        Time constant ``tau`` of the minimum-jerk tracking of the state means.
    correlation : float, default 0.1
        Correlation time ``ell`` of the deviations from the mean (Matérn 5/2).
    stationary : bool, default False
        Colour the deviations by the root of the *average* state covariance at every
        frame instead of each state's own.
    """

    smoothing: float = 0.006
    """Time constant ``tau`` of the minimum-jerk tracking of the state means."""
    correlation: float = 0.1
    """Correlation time ``ell`` of the deviations from the mean (Matérn 5/2)."""
    stationary: bool = False
    """Colour the deviations by the root of the *average* state covariance at every
    frame instead of each state's own: a deviation at one frame then carries over
    at its size (a small start offset is not magnified in fast states), at the
    price of marginals that no longer follow the phase."""


DEFAULT_PRIOR = TrajectoryPrior()
"""Smoothing 0.006 and correlation 0.1 of the duration, the prior of ``synthesize``."""


class TrajectoryGaussian(NamedTuple):
    """The Gaussian ``N(mean, C)``, ``C[t, :, s, :] = correlation[t, s] scales[t] @ scales[s]``.

    Parameters
    ----------
    mean : ndarray of shape (n_frames, n_dims)
        The minimum-jerk tracking of the state means.
    scales : ndarray of shape (n_frames, n_dims, n_dims)
        Symmetric ``S_t``; ``S_t @ S_t`` is frame t's covariance.
    spectrum : ndarray of shape (n_frames,)
        ``g``: ``A^{-1} = Q^T diag(g) Q`` in the orthonormal DCT-II basis Q.
    temporal_scale : ndarray of shape (n_frames,)
        ``s = 1 / sqrt(diag(A^{-1}))``: ``R = diag(s) A^{-1} diag(s)``, unit diagonal.
    """

    mean: np.ndarray
    """(n_frames, n_dims) the minimum-jerk tracking of the state means."""
    scales: np.ndarray
    """(n_frames, n_dims, n_dims) symmetric ``S_t``; ``S_t @ S_t`` is frame t's covariance."""
    spectrum: np.ndarray
    """(n_frames,) ``g``: ``A^{-1} = Q^T diag(g) Q`` in the orthonormal DCT-II basis Q."""
    temporal_scale: np.ndarray
    """(n_frames,) ``s = 1 / sqrt(diag(A^{-1}))``: ``R = diag(s) A^{-1} diag(s)``, unit diagonal."""


# --------------------------------------------------------------------------
# Time layout
# --------------------------------------------------------------------------


def frame_states(expected_durations, n_frames, durations=None):
    """The state of every output frame and the state centres, in output frames.

    With expected durations ``E`` (model frames), state i starts at
    ``s_i = sum_{k<i} E_k`` and is centred at ``s_i + (E_i - 1) / 2``; the
    output frames span ``[0, sum E - 1]`` evenly (as
    :meth:`LeftRightHMM.mean_trajectory` places them) and each belongs to the
    state whose interval ``[s_i - 1/2, s_i + E_i - 1/2)`` holds it. With
    ``durations`` (an integer number of output frames per state) the layout
    is exactly that sequence and ``n_frames`` is its sum.

    Parameters
    ----------
    expected_durations : array of shape (n_states,)
    n_frames : int or None
    durations : int array of shape (n_states,), optional

    Returns
    -------
    states : int array of shape (n_frames,)
    centres : array of shape (n_states,)
    """
    expected = np.asarray(expected_durations, dtype=float)
    if durations is not None:
        durations = np.asarray(durations)
        if durations.shape != expected.shape or not np.issubdtype(durations.dtype, np.integer):
            raise ValueError(
                f"durations must be {len(expected)} integers (frames per state), got {durations!r}."
            )
        if np.any(durations < 1):
            raise ValueError(f"every state needs at least one frame, got durations {durations}.")
        if n_frames is not None and n_frames != durations.sum():
            raise ValueError(
                f"n_frames={n_frames} disagrees with the durations, which sum to "
                f"{durations.sum()}; give one of them."
            )
        starts = np.cumsum(durations) - durations
        return np.repeat(np.arange(len(durations)), durations), starts + (durations - 1) / 2.0
    total = expected.sum()
    starts = np.cumsum(expected) - expected
    span = max(total - 1.0, 1e-12)
    times = np.linspace(0.0, total - 1.0, n_frames)
    states = np.searchsorted(starts[1:] - 0.5, times, side="right")
    centres = (starts + (expected - 1.0) / 2.0) * (n_frames - 1) / span
    return states, centres


# --------------------------------------------------------------------------
# The covariance: a Matérn-5/2 process coloured by the state covariances
# --------------------------------------------------------------------------


@lru_cache(maxsize=64)
def _temporal_process(n_frames, correlation):
    """Spectrum of the Matérn precision in the DCT basis and its marginal normalisation.

    ``L`` (second differences with reflecting ends) is diagonalised by the
    orthonormal DCT-II, ``L = Q^T diag(lambda) Q`` with ``lambda_k = 2 - 2
    cos(pi k / T)``, so ``A^{-1} = Q^T diag(g) Q`` with ``g_k = (1 + a
    lambda_k)^{-3}``. Working with ``g`` is exact and well conditioned: a
    banded Cholesky factor of ``A`` itself would see condition numbers of
    ``(1 + 4a)^3``, about 1e14 for 1000 frames. ``diag(A^{-1})_t =
    sum_k g_k Q_kt^2`` is one FFT (``Q_kt^2 = (1 + cos(pi k (2t + 1) / T))
    / T`` for k > 0).
    """
    k = np.arange(n_frames)
    a = (correlation * (n_frames - 1)) ** 2 / 5.0
    spectrum = (1.0 + a * (2.0 - 2.0 * np.cos(np.pi * k / n_frames))) ** -3
    twiddled = np.fft.ifft(spectrum * np.exp(1j * np.pi * k / n_frames)).real
    diagonal = (spectrum.sum() - spectrum[0]) / n_frames + twiddled
    spectrum.setflags(write=False)
    scale = 1.0 / np.sqrt(diagonal)
    scale.setflags(write=False)
    return spectrum, scale


def temporal_correlation(gaussian, frames):
    """Columns ``R[:, frames]`` of the temporal correlation.

    ``R = diag(s) A^{-1} diag(s)``: unit diagonal, ``R e_f = s * Q^T (g * Q (s_f e_f))``.

    Parameters
    ----------
    gaussian : TrajectoryGaussian
        The distribution.
    frames : array of int
        The frames whose columns to return.

    Returns
    -------
    ndarray of shape (n_frames, len(frames))
    """
    from scipy.fft import dct, idct  # here, not at import: only synthesis needs it

    spectrum, scale = gaussian.spectrum, gaussian.temporal_scale
    unit = np.zeros((len(scale), len(frames)))
    unit[frames, np.arange(len(frames))] = scale[frames]
    columns = idct(spectrum[:, None] * dct(unit, norm="ortho", axis=0), norm="ortho", axis=0)
    return scale[:, None] * columns


def symmetric_roots(covariances):
    """Symmetric positive semi-definite square roots ``S`` with ``S @ S = covariance``.

    Parameters
    ----------
    covariances : array of shape (..., n_dims, n_dims)

    Returns
    -------
    array of the same shape
    """
    values, vectors = np.linalg.eigh(covariances)
    return (vectors * np.sqrt(np.maximum(values, 0.0))[..., None, :]) @ np.swapaxes(vectors, -1, -2)


def _blended_scales(roots, totals, centres, n_frames):
    """``S_t``: the states' roots blended smoothly over time.

    Gaussian kernels on the state centres, one mean state duration wide,
    normalised to sum to one at every frame: a convex combination of
    positive definite roots is positive definite, and the weights are
    infinitely smooth in t, so a conditioning correction ``R_ts S_t S_s^-1``
    has no steps where the states change (weights that reproduce each state
    exactly at its centre, such as a smoothstep between centres, put visible
    plateaus into it). A frame's covariance is thus a local average over
    about three states, as the timing uncertainty of the states blurs them.

    Parameters
    ----------
    roots : array of shape (n_states, n_dims, n_dims)
        Symmetric roots of the state covariances (or a blend of such roots).
    totals : array of shape (n_states,)
        Total variance (trace of the covariance) of each state.
    centres : array of shape (n_states,)
    n_frames : int
    """
    width = max(n_frames / len(centres), 1.0)
    exponent = -0.5 * ((np.arange(n_frames)[:, None] - centres[None, :]) / width) ** 2
    # Relative to each frame's nearest centre: no underflow to 0/0 far from all of them.
    kernel = np.exp(exponent - exponent.max(axis=1, keepdims=True))
    kernel /= kernel.sum(axis=1, keepdims=True)
    n_dims = roots.shape[1]
    scales = (kernel @ roots.reshape(len(roots), -1)).reshape(n_frames, n_dims, n_dims)
    # A blend of roots squares to less than the blend of the covariances
    # (t^2 is operator convex): restore the blended total variance, one
    # smooth scalar per frame, or fast phases would lose a quarter of it.
    scales *= np.sqrt(kernel @ totals / np.einsum("tij,tij->t", scales, scales))[:, None, None]
    return scales


@serial_blas
def trajectory_gaussian(
    state_means,
    state_covariances,
    expected_durations,
    n_frames=None,
    *,
    durations=None,
    prior=DEFAULT_PRIOR,
    roots=None,
):
    """The Gaussian over a whole trajectory of a left-right HMM's state sequence.

    Parameters
    ----------
    state_means : array of shape (n_states, n_dims)
    state_covariances : array of shape (n_states, n_dims, n_dims)
    expected_durations : array of shape (n_states,)
        Expected frames per state (model frames; only their ratios matter).
    n_frames : int
        Output frames (>= 2); not needed with ``durations``.
    durations : int array of shape (n_states,), optional
        A chosen number of output frames per state instead of the expected ones.
    prior : TrajectoryPrior
    roots : array of shape (n_states, n_dims, n_dims), optional
        Symmetric roots to colour the deviations with, by default
        :func:`symmetric_roots` of ``state_covariances``.
        :meth:`ParametricHMM.trajectory_distribution` passes the blend of the
        exemplars' roots (computed once per model), which is the root of
        the exemplar's covariance at an exemplar setting and a smooth, valid
        root in between, without an eigendecomposition per synthesis.

    Returns
    -------
    TrajectoryGaussian
    """
    if n_frames is not None and (int(n_frames) != n_frames or n_frames < 2):
        raise ValueError(f"n_frames must be an integer >= 2, got {n_frames!r}.")
    if n_frames is None and durations is None:
        raise ValueError("give n_frames or durations.")
    if prior.smoothing < 0 or prior.correlation < 0:
        raise ValueError(f"the prior's times must be >= 0, got {prior}.")
    states, centres = frame_states(expected_durations, n_frames, durations)
    n_frames = len(states)
    variances = np.diagonal(state_covariances, axis1=1, axis2=2)
    mean = smoothed_mean(state_means, variances, centres, n_frames, prior.smoothing)
    spectrum, scale = _temporal_process(n_frames, float(prior.correlation))
    if prior.stationary:
        average = np.mean(state_covariances[states], axis=0)
        scales = np.broadcast_to(symmetric_roots(average), (n_frames, *average.shape))
    else:
        if roots is None:
            roots = symmetric_roots(state_covariances)
        scales = _blended_scales(roots, variances.sum(axis=1), centres, n_frames)
    return TrajectoryGaussian(mean, scales, spectrum, scale)
