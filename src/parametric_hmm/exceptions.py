"""The errors and warnings the package raises beyond Python's own."""

from __future__ import annotations

__all__ = ["ConvergenceWarning", "NotFittedError", "OutOfRangeError"]


class OutOfRangeError(ValueError):
    """The setting lies outside the domain a layout may extrapolate to."""


class NotFittedError(ValueError, AttributeError):
    """A method needs a fitted model: call ``fit`` first.

    A ``ValueError`` and an ``AttributeError``, like scikit-learn's own
    ``NotFittedError``, so ``except ValueError`` and ``hasattr`` both see it.
    """


class ConvergenceWarning(UserWarning):
    """Baum-Welch stopped at ``n_iter`` before the log-likelihood converged."""
