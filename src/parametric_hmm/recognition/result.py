"""What a recognition returns, and the posterior over movement types it reports."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._aliases import deprecated_name

__all__ = ["Recognition", "is_fitted", "posterior_probabilities"]


class Recognition(NamedTuple):
    """Result of :meth:`MovementRecognizer.recognize`.

    Parameters
    ----------
    label : str or None
        The most likely movement type; ``None`` if rejected.
    setting : ndarray of shape (d,) or None
        Estimated setting of that type (``None`` for plain HMMs or rejection).
    log_likelihoods : dict of str to float
        label -> maximised log-likelihood.
    settings : dict of str to ndarray or None
        label -> estimated setting (``None`` for plain HMMs).
    probabilities : dict of str to float
        label -> posterior probability (Bayes with the priors).
    """

    label: str | None
    """The most likely movement type; ``None`` if rejected."""
    setting: np.ndarray | None
    """(d,) estimated setting of that type (``None`` for plain HMMs or rejection)."""
    log_likelihoods: dict
    """label -> maximised log-likelihood."""
    settings: dict
    """label -> estimated setting (``None`` for plain HMMs)."""
    probabilities: dict
    """label -> posterior probability (Bayes with the priors)."""

    @property
    def parameter(self) -> np.ndarray | None:
        """Deprecated name of :attr:`setting`."""
        deprecated_name("parameter", "setting")
        return self.setting

    @property
    def parameters(self) -> dict:
        """Deprecated name of :attr:`settings`."""
        deprecated_name("parameters", "settings")
        return self.settings


def posterior_probabilities(log_likelihoods, log_priors):
    """label -> posterior probability (Bayes), from label -> log-likelihood and log prior.

    The probabilities sum to one; if no type can produce the movement (every
    likelihood zero), they are the priors.
    """
    labels = list(log_likelihoods)
    joint = np.array([log_likelihoods[k] + log_priors[k] for k in labels])
    if np.all(joint == -np.inf):
        joint = np.array([log_priors[k] for k in labels])
    posterior = np.exp(joint - joint.max())  # a few types: no scipy call needed
    return dict(zip(labels, (posterior / posterior.sum()).tolist(), strict=True))


def is_fitted(model) -> bool:
    """Whether a type's model has parameters (its ``n_dims`` raises if not)."""
    try:
        return model.n_dims > 0
    except (ValueError, AttributeError):
        return False
