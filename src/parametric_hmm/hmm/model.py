"""LeftRightHMM: a left-right Gaussian HMM with bounded state durations.

The model of docs/design.md §1.1. A sequence starts in state 0, occupies every
state in order for between ``min_duration`` and ``max_duration`` frames and
ends exactly when the last state ends, so it accepts lengths from
``sum(min_duration)`` to ``sum(max_duration)``. The duration distribution of
each state is learned (``duration_probs_``); emissions are Gaussian.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np

from .._core import gaussian, kernels
from .._validation import check_count, check_frames, check_sequences
from ..base import ParamsMixin, fresh_copy
from ..exceptions import ConvergenceWarning
from ..execution.local import map_chunks
from .gradient import ScoreGradient, gradients

__all__ = ["LeftRightHMM", "ScoreGradient"]


# --------------------------------------------------------------------------
# Hyperparameter checks
# --------------------------------------------------------------------------


def _duration_bounds(value, n_states, name):
    bounds = (
        np.broadcast_to(np.asarray(value), (n_states,))
        if np.ndim(value) == 0
        else np.asarray(value)
    )
    if bounds.shape != (n_states,):
        raise ValueError(
            f"{name} must be a scalar or have shape ({n_states},), got {bounds.shape}."
        )
    if not np.all(bounds == np.round(bounds)) or np.any(bounds < 1):
        raise ValueError(f"{name} must hold integers >= 1, got {bounds.tolist()}.")
    return bounds.astype(np.int64)


# --------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------


class LeftRightHMM(ParamsMixin):
    """Left-right Gaussian HMM whose states last a bounded number of frames.

    Parameters
    ----------
    n_states : int
        Number of states N in the chain.
    min_duration, max_duration : int or array of shape (n_states,)
        Frames each state must occupy, inclusive bounds.
    covariance_type : {"full", "diag", "spherical"}
    min_covar : float
        Floor added to every variance in the M-step (data units squared).
    n_iter : int
        Maximum number of Baum-Welch iterations.
    tol : float
        Convergence threshold on the gain in mean log-likelihood per frame.
    random_state : int or numpy Generator, optional
        Seed for :meth:`sample` when none is given there.

    Attributes
    ----------
    Treat the fitted arrays as read-only: to change a parameter, assign a new
    array (the inference cache is keyed on the arrays' identity).

    means_ : array of shape (n_states, n_dims)
    covars_ : array, shape depends on ``covariance_type``
    duration_probs_ : array of shape (n_states, max(max_duration))
        ``duration_probs_[i, d-1]`` is the probability that state i lasts d
        frames; zero outside ``[min_duration, max_duration]``, rows sum to one.
    log_likelihood_history_ : list of float
        Total training log-likelihood at every Baum-Welch iteration.
    converged_ : bool
    """

    def __init__(
        self,
        *,
        n_states: int = 20,
        min_duration: int | np.ndarray = 4,
        max_duration: int | np.ndarray = 6,
        covariance_type: str = "full",
        min_covar: float = 1e-6,
        n_iter: int = 50,
        tol: float = 1e-4,
        random_state: int | np.random.Generator | None = None,
    ):
        self.n_states = n_states
        self.min_duration = min_duration
        self.max_duration = max_duration
        self.covariance_type = covariance_type
        self.min_covar = min_covar
        self.n_iter = n_iter
        self.tol = tol
        self.random_state = random_state
        self.means_ = None
        self.covars_ = None
        self.duration_probs_ = None
        self.log_likelihood_history_ = []
        self.converged_ = False
        self._cache = None

    # ---------------------------------------------------------------- set-up

    def _bounds(self):
        """Validated hyperparameters; returns the per-state (min_duration, max_duration)."""
        check_count(self.n_states, "n_states")
        check_count(self.n_iter, "n_iter")
        if not self.tol >= 0:
            raise ValueError(f"tol must be >= 0, got {self.tol!r}.")
        low = _duration_bounds(self.min_duration, self.n_states, "min_duration")
        high = _duration_bounds(self.max_duration, self.n_states, "max_duration")
        if np.any(low > high):
            raise ValueError(
                f"min_duration must not exceed max_duration (got {low.tolist()} > {high.tolist()})."
            )
        gaussian.check_covariance_type(self.covariance_type)
        if not self.min_covar >= 0:
            raise ValueError(f"min_covar must be >= 0, got {self.min_covar!r}.")
        return low, high

    @property
    def length_range(self) -> tuple[int, int]:
        """(shortest, longest) number of frames a complete movement may have."""
        low, high = self._bounds()
        return int(low.sum()), int(high.sum())

    @property
    def n_dims(self) -> int:
        """Dimension of a frame."""
        self._check_fitted()
        return self.means_.shape[1]

    @classmethod
    def from_parameters(
        cls, means, covars, duration_probs, *, covariance_type="full", min_covar=1e-6
    ):
        """A model from known parameters (validated).

        The duration bounds are read from the support of ``duration_probs``:
        ``min_duration[i]`` (``max_duration[i]``) is the shortest (longest)
        duration with positive probability.
        """
        means = np.array(means, dtype=float)
        if means.ndim != 2:
            raise ValueError(f"means must have shape (n_states, n_dims), got {means.shape}.")
        n_states, n_dims = means.shape
        if not np.all(np.isfinite(means)):
            raise ValueError("means contain NaN or infinite values.")
        probs = _check_duration_probs(duration_probs, n_states)
        support = probs > 0
        low = support.argmax(axis=1) + 1
        high = probs.shape[1] - support[:, ::-1].argmax(axis=1)
        model = cls(
            n_states=n_states,
            min_duration=low,
            max_duration=high,
            covariance_type=covariance_type,
            min_covar=min_covar,
        )
        model.means_ = means
        model.covars_ = gaussian.check_covariances(covars, covariance_type, n_states, n_dims)
        model.duration_probs_ = probs
        return model

    def with_observation_noise(self, sigma: float) -> LeftRightHMM:
        """This model observed through i.i.d. Gaussian noise on every coordinate.

        ``sigma**2`` (``sigma``: standard deviation, data units) is added to
        every state variance, which makes the likelihood the exact one of
        noisy observations. Returns a new model sharing the means and
        durations; ``self`` when ``sigma`` is 0.
        """
        if not sigma >= 0:
            raise ValueError(f"observation noise must be >= 0, got {sigma!r}.")
        if not sigma:
            return self
        self._check_fitted()
        noisy = fresh_copy(self)
        noisy.means_ = self.means_
        noisy.covars_ = gaussian.add_variance(self.covars_, float(sigma) ** 2)
        noisy.duration_probs_ = self.duration_probs_
        return noisy

    def _check_fitted(self):
        if self.means_ is None:
            raise ValueError(
                "this LeftRightHMM has no parameters yet: call fit(sequences) or build it "
                "with LeftRightHMM.from_parameters(...)."
            )

    def __getstate__(self):
        """State for pickling (the process pool's transport) and copying, without the
        inference cache: it is rebuilt on first use, and leaving it out halves the
        bytes a recognizer sends to its worker processes."""
        state = self.__dict__.copy()
        state["_cache"] = None
        return state

    def _inference_args(self):
        """(Gaussian factors, log duration table): the only place parameters meet kernels."""
        self._check_fitted()
        # The cache holds the parameter arrays themselves (compared by identity),
        # so a replaced array can never be mistaken for a freed one at the same
        # address. Change parameters by assigning new arrays, not in place.
        key = (self.means_, self.covars_, self.duration_probs_)
        cached = self._cache
        if cached is None or any(a is not b for a, b in zip(cached[0], key, strict=True)):
            factors = gaussian.factorize(self.means_, self.covars_, self.covariance_type)
            with np.errstate(divide="ignore"):
                log_durations = np.log(self.duration_probs_)
            self._cache = (key, factors, log_durations)
        return self._cache[1], self._cache[2]

    def log_emissions(self, X) -> np.ndarray:
        """``log N(x_t | state i)`` of every frame, array of shape (n_frames, n_states)."""
        factors, _ = self._inference_args()
        return gaussian.log_densities(check_frames(X, n_dims=self.n_dims), factors)

    # ------------------------------------------------------------- inference

    def score(self, X) -> float:
        """``log P(X | model)`` for a complete movement; ``-inf`` if len(X) is infeasible.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        """
        factors, log_durations = self._inference_args()
        X = check_frames(X, n_dims=self.n_dims)
        frames = kernels.occupied_frames(log_durations, len(X), True)
        log_b = gaussian.log_densities(X, factors, frames)
        return float(kernels.forward(log_b, log_durations)[-1, -1])

    def score_prefix(self, X) -> float:
        """``log P(X is the beginning of a movement)``: the frames so far, any state at the end.

        Use it for movements still under way (online recognition). ``-inf``
        once X is longer than the longest complete movement.
        """
        factors, log_durations = self._inference_args()
        X = check_frames(X, n_dims=self.n_dims)
        frames = kernels.occupied_frames(log_durations, len(X), False)
        log_b = gaussian.log_densities(X, factors, frames)
        return kernels.prefix_log_likelihood(log_b, log_durations)

    def score_gradient(self, X, *, complete: bool = True) -> ScoreGradient:
        """The log-likelihood and its exact gradients, from one forward-backward pass.

        By Fisher's identity the gradient of a log-likelihood is the
        posterior expectation of the gradient of the complete-data log
        density. With state posteriors ``g_ti``, whitened residuals
        ``z_ti = W_i (x_t - mu_i)`` (``Sigma_i^{-1} = W_i^T W_i``) and
        posterior mass ``n_i = sum_t g_ti``:

        ``dl/dmu_i = W_i^T sum_t g_ti z_ti``,
        ``dl/dSigma_i = 0.5 W_i^T (sum_t g_ti z_ti z_ti^T - n_i I) W_i``,
        and for the duration log-weights ``dl/deta_i(d) = c_i(d) - P_i(d) sum_d' c_i(d')``
        with ``c_i(d) = dl/dlog P_i(d)``: the expected number of finished
        visits of length d, plus for an unfinished movement the survival
        term ``P_i(d) sum_{e<=d} k_i(e) / S_i(e)`` of the visit still under
        way (``k_i(e)``: probability that state i has lasted e frames at the
        end; ``S_i(e)`` its survival probability).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        complete : bool
            ``True``: X is a whole movement (:meth:`score`); ``False``: the
            start of one, any state at the end (:meth:`score_prefix`).

        Returns
        -------
        ScoreGradient

        Raises
        ------
        ValueError
            If X has probability zero (an infeasible length).
        """
        factors, log_durations = self._inference_args()
        X = check_frames(X, n_dims=self.n_dims)
        gradient = gradients(
            X, factors, log_durations, self.duration_probs_, self.covariance_type, complete
        )
        if gradient is None:
            self._raise_infeasible(X, complete=complete)
        return gradient

    def score_many(self, sequences, *, n_jobs: int | None = None) -> np.ndarray:
        """Log-likelihoods of many complete movements in one call, array of shape (K,).

        ``n_jobs`` threads (``-1``: every core) score chunks of the sequences
        at once; the kernels release the GIL, and the values are identical.
        """
        factors, log_durations = self._inference_args()
        sequences = check_sequences(sequences, self.n_dims)
        if n_jobs not in (None, 1):
            scores = map_chunks(LeftRightHMM.score_many, sequences, shared=self, n_jobs=n_jobs)
            return np.array(scores, dtype=float)
        offsets = np.cumsum([0] + [len(X) for X in sequences])
        log_b = gaussian.log_densities(np.concatenate(sequences), factors)
        return kernels.score_batch(log_b, offsets, log_durations)

    def posteriors(self, X) -> np.ndarray:
        """State posteriors ``P(state at frame t = i | X)``, array of shape (n_frames, n_states).

        Raises
        ------
        ValueError
            If X has a length the model cannot produce.
        """
        X = check_frames(X, n_dims=self.n_dims)
        factors, log_durations = self._inference_args()
        result = kernels.forward_backward(gaussian.log_densities(X, factors), log_durations)
        if result.log_likelihood == -np.inf:
            self._raise_infeasible(X)
        return result.state_posteriors

    def decode(self, X) -> tuple[float, np.ndarray]:
        """Most probable state sequence (Viterbi).

        Returns
        -------
        log_prob : float
            ``log P(X, states | model)`` of the best segmentation.
        states : int array of shape (n_frames,)
        """
        factors, log_durations = self._inference_args()
        X = check_frames(X, n_dims=self.n_dims)
        result = kernels.viterbi(gaussian.log_densities(X, factors), log_durations)
        if result.log_probability == -np.inf:
            self._raise_infeasible(X)
        return result.log_probability, result.states

    def _raise_infeasible(self, X, name="X", *, complete=True):
        low, high = self.length_range
        if not complete:
            low = 1
        if low <= len(X) <= high:
            raise ValueError(
                f"{name} has probability zero under the model although its length {len(X)} is "
                f"feasible ({low}..{high}); an emission density underflowed: check units."
            )
        if not complete:
            raise ValueError(
                f"{name} has {len(X)} frames, more than the longest movement of the model "
                f"({high} frames), so it cannot be the start of one."
            )
        raise ValueError(
            f"{name} has {len(X)} frames but the model accepts {low} to {high} frames "
            f"({self.n_states} states x {self.min_duration}..{self.max_duration} frames); "
            f"time-normalise it first, e.g. ph.resample(X, {(low + high) // 2})."
        )

    # ------------------------------------------------------------ trajectory

    def mean_trajectory(self, n_frames: int | None = None, *, return_std: bool = False):
        """The curve through the state means placed at their expected-duration times.

        State i starts at ``s_i = sum_{k<i} E[d_k]`` frames and its mean sits at
        its centre ``s_i + (E[d_i] - 1) / 2``; the output frames span
        ``[0, sum_k E[d_k] - 1]`` evenly and are joined by a monotone cubic
        (PCHIP) interpolant, which never overshoots the means. Before the
        first and after the last centre the curve holds the first and last
        state means, so a movement starts and ends exactly at them.

        Parameters
        ----------
        n_frames : int, optional
            Output length; by default the expected length ``sum_k E[d_k]``.
        return_std : bool
            Also return per-frame standard deviations, the state standard
            deviations interpolated linearly between the same times.

        Returns
        -------
        trajectory : array of shape (n_frames, n_dims)
        std : array of shape (n_frames, n_dims), only with ``return_std``
        """
        from scipy.interpolate import PchipInterpolator

        self._check_fitted()
        probs = self.duration_probs_
        expected = probs @ np.arange(1, probs.shape[1] + 1)
        if n_frames is None:
            n_frames = max(2, round(expected.sum()))
        if int(n_frames) != n_frames or n_frames < 2:
            raise ValueError(f"n_frames must be an integer >= 2, got {n_frames!r}.")
        starts = np.cumsum(expected) - expected
        centres = starts + (expected - 1.0) / 2.0
        times = np.linspace(0.0, expected.sum() - 1.0, int(n_frames))
        held = np.clip(times, centres[0], centres[-1])
        if self.n_states == 1:
            trajectory = np.repeat(self.means_, len(times), axis=0)
        else:
            trajectory = PchipInterpolator(centres, self.means_, axis=0)(held)
        if not return_std:
            return trajectory
        full = gaussian.as_full(self.covars_, self.covariance_type, self.n_dims)
        state_std = np.sqrt(np.diagonal(full, axis1=1, axis2=2))
        std = np.column_stack(
            [np.interp(held, centres, state_std[:, k]) for k in range(self.n_dims)]
        )
        return trajectory, std

    # -------------------------------------------------------------- sampling

    def sample(self, n_sequences: int = 1, random_state=None) -> list:
        """Draw complete movements from the model.

        Returns
        -------
        list of arrays of shape (n_frames_k, n_dims)
            Lengths vary with the sampled state durations.
        """
        sequences, _ = self.sample_with_states(n_sequences, random_state)
        return sequences

    def sample_with_states(self, n_sequences=1, random_state=None):
        """Like :meth:`sample`, also returning each sequence's state labels."""
        self._check_fitted()
        rng = np.random.default_rng(self.random_state if random_state is None else random_state)
        n_dims = self.n_dims
        chol = np.linalg.cholesky(gaussian.as_full(self.covars_, self.covariance_type, n_dims))
        durations = np.arange(1, self.duration_probs_.shape[1] + 1)
        sequences, labels = [], []
        for _ in range(n_sequences):
            lengths = [rng.choice(durations, p=p / p.sum()) for p in self.duration_probs_]
            states = np.repeat(np.arange(self.n_states), lengths)
            noise = rng.standard_normal((states.size, n_dims))
            X = self.means_[states] + np.einsum("tij,tj->ti", chol[states], noise)
            sequences.append(X)
            labels.append(states)
        return sequences, labels

    # -------------------------------------------------------------- training

    def fit(
        self,
        sequences,
        y=None,
        *,
        init: LeftRightHMM | None = None,
        fixed=(),
        n_jobs: int | None = None,
    ) -> LeftRightHMM:
        """Estimate the parameters by Baum-Welch.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims)
            Complete movements; every length must lie in :attr:`length_range`.
        y : None
            Ignored (scikit-learn's ``fit(X, y)`` convention).
        init : LeftRightHMM, optional
            Start from this model's parameters instead of a uniform
            segmentation of every sequence into ``n_states`` equal parts.
        fixed : iterable of {"means", "covars", "durations"}
            Parameters kept at their initial values.
        n_jobs : int, optional
            Threads for the E-step's passes over the sequences (``-1``: every
            core); the fitted parameters are identical to the serial ones.

        Returns
        -------
        self
        """
        if not self._fit_em(sequences, init=init, fixed=fixed, n_iter=self.n_iter, n_jobs=n_jobs):
            warnings.warn(
                f"Baum-Welch did not converge in n_iter={self.n_iter} iterations "
                f"(last gain per frame above tol={self.tol}); increase n_iter.",
                ConvergenceWarning,
                stacklevel=2,
            )
        return self

    def _fit_em(self, sequences, *, init, fixed, n_iter, shrinkage=None, n_jobs=None):
        """Baum-Welch loop; returns whether it converged. Used by fit and ParametricHMM.

        ``shrinkage = (target_covars, alpha)`` replaces every M-step covariance
        by ``(1 - alpha) * Sigma + alpha * target``: a regulariser for exemplars
        with few repetitions (then EM is no longer guaranteed monotone).
        """
        low, high = self._bounds()
        fixed = set(fixed)
        unknown = fixed - {"means", "covars", "durations"}
        if unknown:
            raise ValueError(
                f"fixed may only name 'means', 'covars' and 'durations', got {sorted(unknown)}."
            )
        sequences = check_sequences(sequences, None if init is None else init.n_dims)
        shortest, longest = int(low.sum()), int(high.sum())
        for k, X in enumerate(sequences):
            if not shortest <= len(X) <= longest:
                raise ValueError(
                    f"sequence {k} has {len(X)} frames but the model accepts {shortest} to "
                    f"{longest} frames ({self.n_states} states x {self.min_duration}.."
                    f"{self.max_duration} frames); time-normalise it first, e.g. "
                    f"ph.resample(X, {(shortest + longest) // 2})."
                )
        if init is None:
            if fixed:
                raise ValueError("fixed parameters need a starting model: pass init=model.")
            self._initialize(sequences, low, high)
        else:
            self._copy_parameters(init, low, high)
        X_all = np.concatenate(sequences)
        offsets = np.cumsum([0] + [len(X) for X in sequences])
        n_frames = len(X_all)
        self.log_likelihood_history_ = []
        self.converged_ = False
        for _ in range(n_iter):
            posteriors, duration_counts, log_likelihood = self._e_step(X_all, offsets, n_jobs)
            history = self.log_likelihood_history_
            if history and (log_likelihood - history[-1]) < self.tol * n_frames:
                history.append(log_likelihood)
                self.converged_ = True
                break
            history.append(log_likelihood)
            self._m_step(X_all, posteriors, duration_counts, fixed)
            if shrinkage is not None and "covars" not in fixed:
                target, alpha = shrinkage
                self.covars_ = (1.0 - alpha) * self.covars_ + alpha * target
        return self.converged_

    def _initialize(self, sequences, low, high):
        """Uniform segmentation: every sequence cut into n_states equal parts."""
        n_frames = sum(len(X) for X in sequences)
        weights = np.zeros((n_frames, self.n_states))
        row = 0
        for X in sequences:
            states = (np.arange(len(X)) * self.n_states) // len(X)
            weights[row + np.arange(len(X)), states] = 1.0
            row += len(X)
        X_all = np.concatenate(sequences)
        self.means_ = gaussian.weighted_means(X_all, weights)
        self.covars_ = gaussian.weighted_covariances(
            X_all, weights, self.means_, self.covariance_type, self.min_covar
        )
        # Uniform over the allowed range: a duration with zero initial
        # probability would stay impossible in every later EM iteration.
        durations = np.arange(1, high.max() + 1)
        support = (durations >= low[:, None]) & (durations <= high[:, None])
        self.duration_probs_ = support / support.sum(axis=1, keepdims=True)

    def _copy_parameters(self, init, low, high):
        init._check_fitted()
        if init.n_states != self.n_states or init.covariance_type != self.covariance_type:
            raise ValueError(
                f"init has {init.n_states} {init.covariance_type!r} states, this model "
                f"{self.n_states} {self.covariance_type!r} states."
            )
        probs = init.duration_probs_
        durations = np.arange(1, probs.shape[1] + 1)
        outside = (durations < low[:, None]) | (durations > high[:, None])
        if probs.shape[1] > high.max() or np.any(probs[outside] > 0):
            raise ValueError(
                "init's duration distributions lie outside this model's duration bounds."
            )
        self.means_ = init.means_.copy()
        self.covars_ = init.covars_.copy()
        self.duration_probs_ = np.zeros((self.n_states, high.max()))
        self.duration_probs_[:, : probs.shape[1]] = probs

    def _e_step(self, X_all, offsets, n_jobs=None):
        factors, log_durations = self._inference_args()
        # The sequences' emission and forward-backward passes are independent
        # kernel calls (n_jobs threads run them at once); the sums below run
        # in sequence order, so the result is the serial one exactly.
        bounds = list(itertools.pairwise(offsets))
        passes = map_chunks(
            _forward_backward_chunk, bounds, shared=(X_all, factors, log_durations), n_jobs=n_jobs
        )
        posteriors = np.empty((len(X_all), len(log_durations)))
        duration_counts = np.zeros_like(log_durations)
        total = 0.0
        for k, ((start, stop), result) in enumerate(zip(bounds, passes, strict=True)):
            if result.log_likelihood == -np.inf:
                self._raise_infeasible(X_all[start:stop], name=f"sequence {k}")
            posteriors[start:stop] = result.state_posteriors
            duration_counts += result.duration_posteriors
            total += result.log_likelihood
        return posteriors, duration_counts, total

    def _m_step(self, X_all, posteriors, duration_counts, fixed):
        # Every state is visited at least min_duration frames per sequence, so
        # its posterior mass is positive and the divisions below are safe.
        means = self.means_ if "means" in fixed else gaussian.weighted_means(X_all, posteriors)
        if "covars" not in fixed:
            self.covars_ = gaussian.weighted_covariances(
                X_all, posteriors, means, self.covariance_type, self.min_covar
            )
        self.means_ = np.array(means)
        if "durations" not in fixed:
            self.duration_probs_ = duration_counts / duration_counts.sum(axis=1, keepdims=True)


def _forward_backward_chunk(shared, bounds):
    """Forward-backward results of the sequences X_all[start:stop], (start, stop) in bounds."""
    X_all, factors, log_durations = shared
    first = bounds[0][0]
    log_b = gaussian.log_densities(X_all[first : bounds[-1][1]], factors)
    return [
        kernels.forward_backward(log_b[start - first : stop - first], log_durations)
        for start, stop in bounds
    ]


def _check_duration_probs(duration_probs, n_states):
    probs = np.array(duration_probs, dtype=float)
    if probs.ndim != 2 or probs.shape[0] != n_states:
        raise ValueError(
            f"duration_probs must have shape (n_states={n_states}, max_duration), "
            f"got {probs.shape}."
        )
    if not np.all(np.isfinite(probs)) or np.any(probs < 0):
        raise ValueError("duration_probs must be finite and non-negative.")
    sums = probs.sum(axis=1)
    if not np.allclose(sums, 1.0, rtol=0, atol=1e-8):
        raise ValueError(
            f"duration_probs rows must sum to 1 (got row sums of {np.round(sums, 6).tolist()})."
        )
    return probs / sums[:, None]
