"""Movements from a fitted left-right HMM: its mean trajectory, and random draws.

Functions of a fitted model; :meth:`LeftRightHMM.mean_trajectory
<parametric_hmm.hmm.model.LeftRightHMM.mean_trajectory>` and
:meth:`~parametric_hmm.hmm.model.LeftRightHMM.sample` call them.
"""

from __future__ import annotations

import numpy as np

from .._core import gaussian

__all__ = ["mean_trajectory", "sample_with_states"]


def mean_trajectory(model, n_frames, return_std):
    """The state means joined at their expected-duration times (PCHIP), and optionally the std.

    State i starts at ``s_i = sum_{k<i} E[d_k]`` frames and its mean sits at
    its centre ``s_i + (E[d_i] - 1) / 2``; the output frames span
    ``[0, sum_k E[d_k] - 1]`` evenly and are joined by a monotone cubic
    (PCHIP) interpolant, which never overshoots the means. Before the first
    and after the last centre the curve holds the first and last state means,
    so a movement starts and ends exactly at them.
    """
    from scipy.interpolate import PchipInterpolator

    model._check_fitted()
    probs = model.duration_probs_
    expected = probs @ np.arange(1, probs.shape[1] + 1)
    if n_frames is None:
        n_frames = max(2, round(expected.sum()))
    if int(n_frames) != n_frames or n_frames < 2:
        raise ValueError(f"n_frames must be an integer >= 2, got {n_frames!r}.")
    starts = np.cumsum(expected) - expected
    centres = starts + (expected - 1.0) / 2.0
    times = np.linspace(0.0, expected.sum() - 1.0, int(n_frames))
    held = np.clip(times, centres[0], centres[-1])
    if model.n_states == 1:
        trajectory = np.repeat(model.means_, len(times), axis=0)
    else:
        trajectory = PchipInterpolator(centres, model.means_, axis=0)(held)
    if not return_std:
        return trajectory
    n_dims = model.n_dims
    full = gaussian.as_full(model.covars_, model.covariance_type, n_dims)
    state_std = np.sqrt(np.diagonal(full, axis1=1, axis2=2))
    std = np.column_stack([np.interp(held, centres, state_std[:, k]) for k in range(n_dims)])
    return trajectory, std


def sample_with_states(model, n_sequences, rng):
    """(list of (n_frames_k, n_dims) movements, list of their (n_frames_k,) state labels)."""
    n_dims = model.n_dims
    chol = np.linalg.cholesky(gaussian.as_full(model.covars_, model.covariance_type, n_dims))
    durations = np.arange(1, model.duration_probs_.shape[1] + 1)
    sequences, labels = [], []
    for _ in range(n_sequences):
        lengths = [rng.choice(durations, p=p / p.sum()) for p in model.duration_probs_]
        states = np.repeat(np.arange(model.n_states), lengths)
        noise = rng.standard_normal((states.size, n_dims))
        X = model.means_[states] + np.einsum("tij,tj->ti", chol[states], noise)
        sequences.append(X)
        labels.append(states)
    return sequences, labels
