"""Movements from a fitted left-right HMM: its mean trajectory, and random draws.

The public entry points are :meth:`LeftRightHMM.mean_trajectory
<parametric_hmm.hmm.model.LeftRightHMM.mean_trajectory>` and
:meth:`~parametric_hmm.hmm.model.LeftRightHMM.sample`, which document the
construction; these functions take a fitted model.
"""

from __future__ import annotations

import numpy as np

from .._core import gaussian

__all__ = ["mean_trajectory", "sample_with_states"]


def mean_trajectory(model, n_frames, return_std):
    """The state means joined at their expected-duration times (PCHIP), and optionally the std."""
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
