"""The exemplar models of a parametric HMM stacked into arrays, with their layout.

:class:`ExemplarStack` is what setting estimation, the likelihood bound and
synthesis work on (:mod:`.estimation`, :mod:`.synthesis`): the exemplars'
state means, covariances and duration tables as arrays over exemplars, the
layout that blends them, and the derived quantities those computations reuse
(covariance roots, the estimation start's terms), computed on first use.
:class:`~parametric_hmm.ParametricHMM` builds one after ``fit`` and after
loading a model file, and passes it on; nothing else of the model is read.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._core import gaussian
from ..trajectory.distribution import symmetric_roots
from .blending import blend_covariances, blend_duration_probs, blend_means

__all__ = ["EXEMPLAR_SETS", "BlendedParameters", "ExemplarStack"]

EXEMPLAR_SETS = ("all", "corners")
"""Which exemplars a blend may use: every one, or the layout's outermost ones only."""


class BlendedParameters(NamedTuple):
    """State parameters of one blend of exemplars."""

    means: np.ndarray
    """(n_states, n_dims)"""
    covars: np.ndarray
    """in the shape of the exemplars' covariances"""
    duration_probs: np.ndarray
    """(n_states, max_duration)"""


class ExemplarStack:
    """Exemplar models as stacked arrays, with the layout that blends them.

    Parameters
    ----------
    models : list of LeftRightHMM
        The fitted exemplar models, one per exemplar setting.
    layout : RectilinearGrid, ScatteredLayout or LinearLayout
        The exemplars' layout (:mod:`parametric_hmm.layouts`).
    covariance_type : {"full", "diag", "spherical"}
    min_covar : float
        The covariance floor a blend keeps (:func:`.blending.blend_covariances`).
    """

    def __init__(self, models, layout, *, covariance_type: str, min_covar: float):
        self.means = np.stack([m.means_ for m in models])
        """(n_exemplars, n_states, n_dims)"""
        self.covars = np.stack([m.covars_ for m in models])
        """(n_exemplars, n_states, ...) in the shape of ``covariance_type``"""
        self.duration_probs = np.stack([m.duration_probs_ for m in models])
        """(n_exemplars, n_states, max_duration)"""
        self.duration_support = self.duration_probs > 0
        self.log_duration_probs = np.log(np.where(self.duration_support, self.duration_probs, 1))
        """log of ``duration_probs``, 0 where a duration is impossible"""
        self.layout = layout
        self.covariance_type = covariance_type
        self.min_covar = float(min_covar)
        self.cache: dict = {}
        """Quantities derived once per noise level or length (start models, bound terms)."""
        self._corners = None
        self._roots = None

    @property
    def n_dims(self) -> int:
        return self.means.shape[2]

    def exemplar_set(self, exemplars: str = "all"):
        """The layout over ``"all"`` exemplars or over the ``"corners"`` (outermost) only."""
        if exemplars == "all":
            return self.layout
        if exemplars == "corners":
            if self._corners is None:
                self._corners = self.layout.corners()
            return self._corners
        raise ValueError(f"exemplars must be 'all' or 'corners', got {exemplars!r}.")

    def blend(self, indices, weights) -> BlendedParameters:
        """The blended state parameters (docs/design.md §1.3).

        Means and covariances blend linearly (:func:`.blending.blend_covariances`
        keeps a covariance positive definite under negative weights), durations
        in the log domain (:func:`.blending.blend_duration_probs`).
        """
        return BlendedParameters(
            blend_means(self.means, indices, weights),
            blend_covariances(self.covars, indices, weights, self.covariance_type, self.min_covar),
            blend_duration_probs(self.duration_probs, indices, weights),
        )

    def state_roots(self) -> np.ndarray:
        """Symmetric roots of every exemplar's state covariances, (E, N, D, D), computed once.

        The trajectory distribution at a setting colours its deviations with
        their blend (:func:`~parametric_hmm.trajectory.trajectory_gaussian`),
        which saves an eigendecomposition of every blended state per synthesis.
        """
        if self._roots is None:
            full = [gaussian.as_full(c, self.covariance_type, self.n_dims) for c in self.covars]
            self._roots = np.stack([symmetric_roots(c) for c in full])
        return self._roots

    def expected_durations(self) -> np.ndarray:
        """Expected frames per state of every exemplar, (n_exemplars, n_states)."""
        return self.duration_probs @ np.arange(1, self.duration_probs.shape[-1] + 1)
