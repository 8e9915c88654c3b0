"""Synthesis of a ParametricHMM: the trajectory Gaussian at a setting, its mean and samples.

A mixin of :class:`~parametric_hmm.ParametricHMM` (docs/design.md §1.4,
§2.5): the model at a setting, with the exemplars' state-covariance roots
blended, becomes a Gaussian over the whole trajectory
(:mod:`parametric_hmm.trajectory.distribution`), conditioned on start, goal and via points.
"""

from __future__ import annotations

import numpy as np

from .._core import gaussian
from .._core.blas import serial_blas
from .._validation import check_count
from ..trajectory import (
    DEFAULT_PRIOR,
    condition,
    constraints,
    marginal_std,
    sample,
    symmetric_roots,
    trajectory_gaussian,
)
from .blending import weighted_sum

__all__ = ["Synthesis"]


class Synthesis:
    """Synthesizing movements (mixed into :class:`ParametricHMM`)."""

    def trajectory_distribution(
        self,
        p,
        *,
        n_frames=None,
        rate=None,
        durations=None,
        clip=False,
        prior=DEFAULT_PRIOR,
        timing="setting",
    ):
        """The Gaussian over the whole movement at setting p (:mod:`parametric_hmm.trajectory`).

        Parameters
        ----------
        p : array of shape (d,)
        n_frames : int, optional
            Output length; by default the exemplars' original lengths
            interpolated at p (converted to ``rate`` if given).
        rate : float, optional
            Output frame rate (Hz); needs the training rate to be known.
        durations : int array of shape (n_states,), optional
            Output frames per state instead of the expected durations
            (``n_frames`` is then their sum).
        clip : bool
            As for :meth:`model_at`.
        prior : TrajectoryPrior
            Smoothing time of the mean and correlation time of the deviations.
        timing : {"setting", "average"}
            ``"setting"``: the expected state durations and length of
            ``model_at(p)``. ``"average"``: those of every exemplar averaged,
            the same at every setting, for movements whose timing varies from
            demonstration to demonstration but not with the setting (with one
            demonstration per exemplar, blending it by the setting's weights
            passes that scatter on; see the README's LASA section).

        Returns
        -------
        TrajectoryGaussian
        """
        if timing not in ("setting", "average"):
            raise ValueError(f"timing must be 'setting' or 'average', got {timing!r}.")
        interp = self.interpolation(p, clip=clip)
        model = self.blend(interp.indices, interp.weights)
        support = np.arange(1, self._duration_probs.shape[-1] + 1)
        if timing == "average":
            expected = np.mean(self._duration_probs @ support, axis=0)
            length = float(np.mean(self.exemplar_lengths_))
        else:
            expected = model.duration_probs_ @ support
            length = float(interp.weights @ self.exemplar_lengths_[interp.indices])
        if n_frames is None and durations is None:
            if rate is not None:
                if self.rate_ is None:
                    raise ValueError(
                        "the training frame rate is unknown (fit without rate=): "
                        "give n_frames instead of rate."
                    )
                length *= rate / self.rate_
            n_frames = max(2, round(length))
        covariances = gaussian.as_full(model.covars_, self.covariance_type, self.n_dims)
        roots = weighted_sum(interp.weights, self._state_roots()[interp.indices])
        return trajectory_gaussian(
            model.means_,
            covariances,
            expected,
            n_frames,
            durations=durations,
            prior=prior,
            roots=roots,
        )

    def _state_roots(self):
        """Symmetric roots of every exemplar's state covariances, (E, N, D, D), computed once.

        The trajectory distribution at p colours its deviations with their
        blend (:func:`~parametric_hmm.trajectory.distribution.trajectory_gaussian`), which
        saves an eigendecomposition of every blended state per synthesis.
        """
        if self._roots is None:
            self._roots = np.stack(
                [
                    symmetric_roots(gaussian.as_full(c, self.covariance_type, self.n_dims))
                    for c in self._covars
                ]
            )
        return self._roots

    def _conditioned(self, p, start, goal, via, **options):
        """The trajectory distribution at p and its conditioning on start, goal and via."""
        distribution = self.trajectory_distribution(p, **options)
        frames, dims, values = constraints(
            *distribution.mean.shape, start=start, goal=goal, via=via
        )
        return distribution, condition(distribution, frames, dims, values)

    @serial_blas
    def synthesize(
        self,
        p,
        *,
        start=None,
        goal=None,
        via=None,
        n_frames=None,
        rate=None,
        durations=None,
        return_std=False,
        clip=False,
        prior=DEFAULT_PRIOR,
        timing="setting",
    ):
        """The movement at setting p, optionally through a given start, goal and via points.

        The mean of :meth:`trajectory_distribution`: the blended state means
        on their expected-duration frames, tracked with minimum jerk, and
        conditioned exactly on the given points (the free coordinates follow
        the model's correlations: a start of the hand moves the elbow too).

        Parameters
        ----------
        p : array of shape (d,)
        start, goal : array of shape (n_dims,), optional
            First / last frame, in data units; NaN where a coordinate is free.
        via : list of (fraction, array of shape (n_dims,)), optional
            Points to pass, at the frame nearest ``fraction * (n_frames - 1)``.
        n_frames, rate, durations, clip, prior, timing
            As for :meth:`trajectory_distribution`.
        return_std : bool
            Also return the conditional marginal standard deviations (0 at
            constrained coordinates).

        Returns
        -------
        trajectory : array of shape (n_frames, n_dims)
        std : array of shape (n_frames, n_dims), only with ``return_std``
        """
        distribution, conditioned = self._conditioned(
            p,
            start,
            goal,
            via,
            n_frames=n_frames,
            rate=rate,
            durations=durations,
            clip=clip,
            prior=prior,
            timing=timing,
        )
        if return_std:
            return conditioned.mean, marginal_std(distribution, conditioned)
        return conditioned.mean

    @serial_blas
    def sample_trajectories(
        self,
        p,
        n_samples=1,
        *,
        start=None,
        goal=None,
        via=None,
        n_frames=None,
        rate=None,
        durations=None,
        clip=False,
        prior=DEFAULT_PRIOR,
        timing="setting",
        random_state=None,
    ):
        """Smooth random movements at setting p, spread as the demonstrations there.

        Draws of :meth:`trajectory_distribution` conditioned as in
        :meth:`synthesize` (every draw passes exactly through the given points).

        Returns
        -------
        array of shape (n_samples, n_frames, n_dims)
        """
        n_samples = check_count(n_samples, "n_samples")
        distribution, conditioned = self._conditioned(
            p,
            start,
            goal,
            via,
            n_frames=n_frames,
            rate=rate,
            durations=durations,
            clip=clip,
            prior=prior,
            timing=timing,
        )
        rng = np.random.default_rng(random_state)
        return sample(distribution, conditioned, n_samples, rng)
