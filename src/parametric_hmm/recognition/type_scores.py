"""Scoring one movement under each type's model: the pieces a recognizer composes.

Pure functions of a model and its input. :func:`model_input` time-normalises
a movement once per length for the types of one call, :func:`fit_type`
maximises one type's likelihood (over its settings, for a
:class:`~parametric_hmm.ParametricHMM`), and :func:`joint_bounds` gives the
upper bounds by which a recognizer skips types that cannot win.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..parametric.model import ParametricHMM

__all__ = ["TypeFit", "fit_type", "joint_bounds", "model_input"]


class TypeFit(NamedTuple):
    """One type's maximised likelihood of a movement."""

    log_likelihood: float
    setting: np.ndarray | None
    """(d,) the maximising setting; ``None`` for a plain LeftRightHMM."""
    n_frames: int
    """Frames the likelihood was computed on (after time normalisation)."""
    next_setting: np.ndarray | None
    """Where a search cut short by its budget would go on, else ``None``."""


def model_input(model, X, complete, normalised):
    """X as ``model`` scores it: time-normalised for a ParametricHMM, once per length.

    ``normalised`` (length -> array) is shared by the types of one call.
    """
    if not isinstance(model, ParametricHMM) or model.n_samples is None:
        return X
    length = model.n_samples if complete else model.prefix_length(len(X))
    if length not in normalised:
        normalised[length] = model.time_normalise(X, complete=complete)
    return normalised[length]


def fit_type(model, X, complete, *, search, observation_noise, start=None, max_evaluations=None):
    """The maximised log-likelihood of ``X`` (the model's input, :func:`model_input`)."""
    if isinstance(model, ParametricHMM):
        estimate = model.estimate(
            X,
            start=start,
            search=search,
            observation_noise=observation_noise,
            complete=complete,
            max_evaluations=max_evaluations,
            time_normalised=model.n_samples is not None,
        )
        return TypeFit(estimate.log_likelihood, estimate.setting, len(X), estimate.next_setting)
    noisy = model.with_observation_noise(observation_noise)
    value = noisy.score(X) if complete else noisy.score_prefix(X)
    return TypeFit(value, None, len(X), None)


def joint_bounds(models, inputs, complete, log_priors, *, observation_noise):
    """label -> upper bound on its maximised log-likelihood plus log prior (inf: none)."""
    bounds = dict.fromkeys(models, np.inf)
    for label, model in models.items():
        if isinstance(model, ParametricHMM):
            bound = model.log_likelihood_bound(
                inputs[label],
                observation_noise=observation_noise,
                complete=complete,
                time_normalised=model.n_samples is not None,
            )
            bounds[label] = bound + log_priors[label]
    return bounds
