"""The movement-primitive way of intention prediction: a ProMP over movement and target.

Every training trial is time-normalised to ``n_steps`` frames and extended by
three constant channels holding its target (x, y, z). A probabilistic
movement primitive (``movement_primitives.promp.ProMP``, ``bench`` extra)
over these 21 + 3 channels has a Gaussian weight distribution fitted to the
trials' weights (ridge least squares on the ProMP's normalised RBF basis, the
same basis for every channel). Given observed frames of a new trial, the
weights are conditioned on them (Gaussian conditioning on every observed frame at once)
and the target channels of the conditional mean are the prediction.

The phase of an observed frame: for a complete trial its frames span phases
0 to 1; for an unfinished one, frame i has phase i / (L - 1) with L the mean
training length in frames (the expected duration), at most 1.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from parametric_hmm.datasets import resample

from .methods import PointingMethod

__all__ = ["ProMPTarget", "condition_on_frames"]


def condition_on_frames(
    mean: np.ndarray,
    precision: np.ndarray,
    activations: np.ndarray,
    values: np.ndarray,
    noise: float,
) -> np.ndarray:
    """Posterior mean of the observed channels' ProMP weights given frames of them.

    Weights are channel-major (channel c owns ``c*n_w : (c+1)*n_w``); every
    channel has the same basis, so with ``A`` the activations at the observed
    phases the observation matrix is ``I (x) A`` and the posterior mean is
    ``(P + I (x) A^T A / noise^2)^-1 (P mean + (I (x) A)^T y / noise^2)``
    (information form, ``P`` the prior precision), through a Cholesky
    factorisation of an (n_channels * n_w)-square matrix however many
    frames are observed.

    Parameters
    ----------
    mean : array of shape (n_channels * n_w,)
        Prior mean of the observed channels' weights.
    precision : array of shape (n_channels * n_w, n_channels * n_w)
        Their prior precision (inverse covariance).
    activations : array of shape (n_frames, n_w)
        Basis activations at the observed frames' phases.
    values : array of shape (n_frames, n_channels)
        The observed values.
    noise : float
        Observation noise standard deviation (data units), > 0.

    Returns
    -------
    array of shape (n_channels * n_w,)
    """
    n_channels = values.shape[1]
    information = precision + np.kron(np.eye(n_channels), activations.T @ activations) / noise**2
    projected = (activations.T @ values).T.ravel()  # (I (x) A)^T y, channel-major
    return cho_solve(cho_factor(information), precision @ mean + projected / noise**2)


class ProMPTarget(PointingMethod):
    """Predict the target by conditioning a movement-and-target ProMP on the frames seen.

    Parameters
    ----------
    n_steps : int
        Frames of the time-normalised training trials.
    n_weights_per_dim : int
        RBF basis functions per channel.
    observation_noise : float
        Standard deviation of the observed positions around the ProMP's
        mean, metres. 5 cm is the best of 2, 5, 10, 20, 50 cm in
        leave-one-participant-out on participants 1-8 (43 % against 39 % at
        2 cm).
    ridge : float
        Ridge of the per-trial weight fit and added to the weight
        covariance's diagonal.
    """

    predicts_early = True

    def __init__(
        self,
        *,
        n_steps: int = 50,
        n_weights_per_dim: int = 10,
        observation_noise: float = 0.05,
        ridge: float = 1e-6,
    ):
        self.n_steps = n_steps
        self.n_weights_per_dim = n_weights_per_dim
        self.observation_noise = observation_noise
        self.ridge = ridge

    def fit(self, train, people):
        try:
            from movement_primitives.promp import ProMP
        except ImportError:
            raise ImportError(
                'the ProMP baseline needs movement_primitives: pip install "parametric-hmm[bench]"'
            ) from None
        n_positions = train.n_dims
        self.promp_ = ProMP(n_dims=n_positions + 3, n_weights_per_dim=self.n_weights_per_dim)
        phases = np.linspace(0.0, 1.0, self.n_steps)
        basis = self.promp_._rbfs_1d_sequence(phases.copy()).T  # (n_steps, n_w)
        # ProMP.weights(T, Y) solves this ridge problem channel by channel with
        # one block-diagonal basis; solving all channels of all trials at once
        # gives the same weights (tested) without a 1200 x 240 matrix per trial.
        normal = basis.T @ basis + self.ridge * np.eye(self.n_weights_per_dim)
        factor = cho_factor(normal)
        channels = np.stack(
            [
                np.hstack([resample(X, self.n_steps), np.tile(target, (self.n_steps, 1))])
                for X, target in zip(train, train.settings, strict=True)
            ]
        )  # (K, n_steps, n_channels)
        weights = cho_solve(factor, basis.T @ channels.transpose(1, 0, 2).reshape(self.n_steps, -1))
        weights = weights.reshape(self.n_weights_per_dim, len(train), -1).transpose(1, 2, 0)
        weights = weights.reshape(len(train), -1)  # channel-major per trial
        covariance = np.cov(weights, rowvar=False)
        covariance[np.diag_indices_from(covariance)] += self.ridge
        mean = weights.mean(axis=0)
        self.promp_.from_weight_distribution(mean, covariance)
        # Only the target weights are read off, and the observations touch only
        # the position weights: precompute that block's precision and the
        # regression of the target weights on it (Cholesky solves).
        n_w = self.n_weights_per_dim
        observed, target = slice(0, n_positions * n_w), slice(n_positions * n_w, None)
        factor = cho_factor(covariance[observed, observed])
        self.precision_ = cho_solve(factor, np.eye(n_positions * n_w))
        self.regression_ = cho_solve(factor, covariance[observed, target]).T
        self.n_positions_ = n_positions
        self.mean_length_ = float(np.mean(train.lengths))
        return self

    def phases(self, n_frames: int, complete: bool) -> np.ndarray:
        """Phases in [0, 1] of the frames of a trial seen so far, shape (n_frames,)."""
        if complete:
            return np.linspace(0.0, 1.0, n_frames)
        return np.minimum(np.arange(n_frames) / max(self.mean_length_ - 1.0, 1.0), 1.0)

    def predict(self, X, person, *, complete=True):
        X = np.asarray(X, dtype=float)
        activations = np.array(
            [self.promp_._rbfs_1d_point(t) for t in self.phases(len(X), complete)]
        )
        n_w = self.n_weights_per_dim
        mean = self.promp_.weight_mean
        observed_mean = mean[: self.n_positions_ * n_w]
        posterior = condition_on_frames(
            observed_mean, self.precision_, activations, X, self.observation_noise
        )
        target_weights = mean[self.n_positions_ * n_w :] + self.regression_ @ (
            posterior - observed_mean
        )
        end = self.promp_._rbfs_1d_point(1.0)
        return target_weights.reshape(3, n_w) @ end
