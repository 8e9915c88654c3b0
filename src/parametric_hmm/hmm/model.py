"""LeftRightHMM: a left-right Gaussian HMM with bounded state durations.

The model of docs/design.md §1.1. A sequence starts in state 0, occupies every
state in order for between ``min_duration`` and ``max_duration`` frames and
ends exactly when the last state ends, so it accepts lengths from
``sum(min_duration)`` to ``sum(max_duration)``. The duration distribution of
each state is learned (``duration_probs_``); emissions are Gaussian.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._core import gaussian, kernels
from .._validation import check_frames, check_sequences
from ..base import ParamsMixin, fresh_copy
from ..exceptions import ConvergenceWarning, NotFittedError
from ..execution.local import map_chunks
from . import durations, synthesis, training
from .gradient import ScoreGradient, gradients

__all__ = ["LeftRightHMM", "ScoreGradient"]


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
    n_jobs : int, optional
        Threads for :meth:`fit`'s E-step and :meth:`score_many` (``-1``:
        every core; ``None``: one). The results are identical to the serial
        ones: the kernels release the GIL.

    Attributes
    ----------
    They exist after :meth:`fit`, :meth:`fit_from` or :meth:`from_parameters`
    (before, methods raise :class:`~parametric_hmm.exceptions.NotFittedError`).
    They are read-only: assign a new array to change one (the inference cache
    is keyed on the arrays' identity).

    means_ : array of shape (n_states, n_dims)
    covars_ : array, shape depends on ``covariance_type``
    duration_probs_ : array of shape (n_states, max(max_duration))
        ``duration_probs_[i, d-1]`` is the probability that state i lasts d
        frames; zero outside ``[min_duration, max_duration]``, rows sum to one.
    log_likelihood_history_ : list of float
        Total training log-likelihood at every Baum-Welch iteration (empty for
        a model built by :meth:`from_parameters` without a training record).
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
        n_jobs: int | None = None,
    ):
        self.n_states = n_states
        self.min_duration = min_duration
        self.max_duration = max_duration
        self.covariance_type = covariance_type
        self.min_covar = min_covar
        self.n_iter = n_iter
        self.tol = tol
        self.random_state = random_state
        self.n_jobs = n_jobs
        self._cache = None

    # ---------------------------------------------------------------- set-up

    def duration_bounds(self):
        """The per-state (min_duration, max_duration) int arrays, hyperparameters validated."""
        return durations.check_hyperparameters(self)

    @property
    def length_range(self) -> tuple[int, int]:
        """(shortest, longest) number of frames a complete movement may have."""
        low, high = self.duration_bounds()
        return int(low.sum()), int(high.sum())

    @property
    def n_dims(self) -> int:
        """Dimension of a frame."""
        self._check_fitted()
        return self.means_.shape[1]

    @classmethod
    def from_parameters(
        cls,
        means,
        covars,
        duration_probs,
        *,
        log_likelihood_history=(),
        converged=False,
        **hyperparameters,
    ) -> LeftRightHMM:
        """A fitted model from known parameters (validated).

        Parameters
        ----------
        means : array of shape (n_states, n_dims)
        covars : array, shape depends on ``covariance_type``
        duration_probs : array of shape (n_states, n_durations)
            Rows sum to one (within 1e-8) and are used as given (with zero
            columns added up to ``max(max_duration)``).
        log_likelihood_history : sequence of float
        converged : bool
            The training record (``log_likelihood_history_``, ``converged_``),
            e.g. of a model restored from a file; by default none.
        **hyperparameters
            Any other constructor argument (``covariance_type``, ``min_covar``,
            ``n_iter``, ...). ``n_states`` is read from ``means``. Without
            ``min_duration`` (``max_duration``) the bound of state i is the
            shortest (longest) duration with positive probability; given
            ones must contain that support.

        Raises
        ------
        ValueError
            If a parameter has the wrong shape or values, or the duration
            probabilities lie outside the given bounds.
        TypeError
            If a keyword is not a constructor argument.
        """
        means, probs = durations.check_parameters(means, duration_probs, hyperparameters)
        n_states, n_dims = means.shape
        model = cls(**hyperparameters)
        probs = durations.fit_to_bounds(probs, *model.duration_bounds())
        model.means_ = means
        model.covars_ = gaussian.check_covariances(covars, model.covariance_type, n_states, n_dims)
        model.duration_probs_ = probs
        model.log_likelihood_history_ = [float(value) for value in log_likelihood_history]
        model.converged_ = bool(converged)
        return model

    def with_observation_noise(self, sigma: float) -> LeftRightHMM:
        """This model observed through i.i.d. Gaussian noise on every coordinate.

        ``sigma**2`` (``sigma``: standard deviation, data units) is added to
        every state variance, which makes the likelihood the exact one of
        noisy observations. Returns a new model sharing the means and
        durations; ``self`` when ``sigma`` is 0.

        Parameters
        ----------
        sigma : float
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
        if not hasattr(self, "means_"):
            raise NotFittedError(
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
        """``log N(x_t | state i)`` of every frame, array of shape (n_frames, n_states).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        """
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

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        """
        factors, log_durations = self._inference_args()
        X = check_frames(X, n_dims=self.n_dims)
        frames = kernels.occupied_frames(log_durations, len(X), False)
        log_b = gaussian.log_densities(X, factors, frames)
        return kernels.prefix_log_likelihood(log_b, log_durations)

    def score_gradient(self, X, *, complete: bool = True) -> ScoreGradient:
        """The log-likelihood and its exact gradients, from one forward-backward pass.

        The formulas (Fisher's identity) are in :mod:`parametric_hmm.hmm.gradient`.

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
            durations.raise_infeasible(self, X, complete=complete)
        return gradient

    def score_many(self, sequences, *, n_jobs: int | None = None) -> np.ndarray:
        """Log-likelihoods of many complete movements in one call, array of shape (K,).

        Threads score chunks of the sequences at once; the kernels release
        the GIL, and the values are identical.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims)
        n_jobs : int, optional
            Threads for this call (``-1``: every core); overrides the
            constructor's ``n_jobs``.
        """
        factors, log_durations = self._inference_args()
        sequences = check_sequences(sequences, self.n_dims)
        n_jobs = self._jobs(n_jobs)
        if n_jobs not in (None, 1):
            scores = map_chunks(_score_chunk, sequences, shared=self, n_jobs=n_jobs)
            return np.array(scores, dtype=float)
        offsets = np.cumsum([0] + [len(X) for X in sequences])
        log_b = gaussian.log_densities(np.concatenate(sequences), factors)
        return kernels.score_batch(log_b, offsets, log_durations)

    def posteriors(self, X) -> np.ndarray:
        """State posteriors ``P(state at frame t = i | X)``, array of shape (n_frames, n_states).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)

        Raises
        ------
        ValueError
            If X has a length the model cannot produce.
        """
        X = check_frames(X, n_dims=self.n_dims)
        factors, log_durations = self._inference_args()
        result = kernels.forward_backward(gaussian.log_densities(X, factors), log_durations)
        if result.log_likelihood == -np.inf:
            durations.raise_infeasible(self, X)
        return result.state_posteriors

    def decode(self, X) -> tuple[float, np.ndarray]:
        """Most probable state sequence (Viterbi).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)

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
            durations.raise_infeasible(self, X)
        return result.log_probability, result.states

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
        """Estimate the parameters by Baum-Welch, from every sequence cut into n_states parts.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims)
            Complete movements; every length must lie in :attr:`length_range`.
        y : None
            Ignored (scikit-learn's ``fit(X, y)`` convention).
        init : LeftRightHMM, optional
            Start from this model's parameters instead: ``n_iter`` steps of
            :meth:`fit_from` (which this is an alias of, with the warning below).
        fixed : iterable of {"means", "covars", "durations"}
            With ``init``: parameters kept at its values.
        n_jobs : int, optional
            Threads for the E-step's passes over the sequences in this call
            (``-1``: every core), overriding the constructor's ``n_jobs``; the
            fitted parameters are identical to the serial ones.

        Returns
        -------
        self

        Warns
        -----
        ConvergenceWarning
            If ``n_iter`` iterations end before the gain falls below ``tol``.
        """
        if init is not None:
            self.fit_from(sequences, init=init, fixed=fixed, n_jobs=n_jobs)
        else:
            training.fit_from_segments(self, sequences, fixed, self._jobs(n_jobs))
        if not self.converged_:
            warnings.warn(
                f"Baum-Welch did not converge in n_iter={self.n_iter} iterations "
                f"(last gain per frame above tol={self.tol}); increase n_iter.",
                ConvergenceWarning,
                stacklevel=2,
            )
        return self

    def fit_from(
        self,
        sequences,
        *,
        init: LeftRightHMM,
        fixed=(),
        n_iter: int | None = None,
        shrinkage: tuple | None = None,
        n_jobs: int | None = None,
    ) -> LeftRightHMM:
        """Baum-Welch iterations from the parameters of ``init``, some held fixed.

        Unlike :meth:`fit` it does not warn when ``n_iter`` ends before
        convergence (a few steps from a good start are its use): read ``converged_``.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims)
            Complete movements; every length must lie in :attr:`length_range`.
        init : LeftRightHMM
            A fitted model with the same states and covariance type whose
            durations lie within this model's bounds (``self`` continues
            from its own parameters).
        fixed : iterable of {"means", "covars", "durations"}
            Parameters kept at ``init``'s values.
        n_iter : int, optional
            Maximum number of iterations; by default the ``n_iter`` hyperparameter.
        shrinkage : (array, float), optional
            ``(target_covars, alpha)`` with ``alpha`` in [0, 1]: every M-step
            covariance is replaced by ``(1 - alpha) * Sigma + alpha * target``
            (``target`` shaped like ``covars_``), a regulariser for few
            sequences; EM is then no longer guaranteed monotone.
        n_jobs : int, optional
            Threads for the E-step in this call, overriding the constructor's ``n_jobs``.

        Returns
        -------
        self
        """
        if not isinstance(init, LeftRightHMM):
            raise TypeError(f"init must be a fitted LeftRightHMM, got {type(init).__name__}.")
        n_iter = self.n_iter if n_iter is None else n_iter
        training.fit_from_model(self, sequences, init, fixed, n_iter, shrinkage, self._jobs(n_jobs))
        return self

    def _jobs(self, n_jobs):
        """``n_jobs`` of a call, or the constructor's."""
        return self.n_jobs if n_jobs is None else n_jobs

    def mean_trajectory(self, n_frames: int | None = None, *, return_std: bool = False):
        """The curve through the state means placed at their expected-duration times.

        A monotone cubic through the state means, each at the centre of its
        expected duration, held flat before the first and after the last
        (:func:`parametric_hmm.hmm.synthesis.mean_trajectory` gives the construction).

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
        return synthesis.mean_trajectory(self, n_frames, return_std)

    def sample(self, n_sequences: int = 1, random_state=None) -> list:
        """Draw complete movements from the model.

        Parameters
        ----------
        n_sequences : int, default 1
        random_state : int or numpy.random.Generator, optional
            Seed of the draws; default: the model's ``random_state``.

        Returns
        -------
        list of arrays of shape (n_frames_k, n_dims)
            Lengths vary with the sampled state durations.
        """
        sequences, _ = self.sample_with_states(n_sequences, random_state)
        return sequences

    def sample_with_states(self, n_sequences=1, random_state=None):
        """Like :meth:`sample`, also returning each sequence's state labels.

        Parameters
        ----------
        n_sequences, random_state
            As for :meth:`sample`.
        """
        self._check_fitted()
        rng = np.random.default_rng(self.random_state if random_state is None else random_state)
        return synthesis.sample_with_states(self, n_sequences, rng)


def _score_chunk(model, sequences):
    """:meth:`LeftRightHMM.score_many` of one chunk, serially (a worker's task)."""
    return model.score_many(sequences, n_jobs=1)
