"""The errors and warnings the package raises beyond Python's own."""

from __future__ import annotations

__all__ = ["ConvergenceWarning", "OutOfRangeError"]


class OutOfRangeError(ValueError):
    """The setting lies outside the domain a layout may extrapolate to."""


class ConvergenceWarning(UserWarning):
    """Baum-Welch stopped at ``n_iter`` before the log-likelihood converged."""
