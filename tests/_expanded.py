"""A LeftRightHMM expanded into an equivalent hmmlearn ``GaussianHMM`` (the peer oracle).

Used by ``tests/test_hmm_hmmlearn.py`` and ``benchmarks/bench_hmm.py``.

The expansion (docs/design.md §1.1)
------------------------------
State ``i`` of ``N`` becomes ``Dmax`` pseudo-states ``(i, j)``, ``j = 1..Dmax``
("has been in state i for j frames"), all sharing state i's Gaussian, at
hmmlearn index ``i * Dmax + j - 1``. With the survival ``S_i(j) = P(d_i >= j)``,
pseudo-state ``(i, j)`` advances to ``(i, j+1)`` with probability
``S_i(j+1) / S_i(j)`` and exits to ``(i+1, 1)`` with ``P(d_i = j) / S_i(j)``, so
a visit of state i lasts exactly d frames with probability
``prod_{j<d} S(j+1)/S(j) * P(d)/S(d) = P(d_i = d)``. Pseudo-states with
``S_i(j) = 0`` are unreachable; their rows exit with probability one only to
keep ``transmat_`` stochastic. Every path starts in ``(0, 1)``.

The sentinel
------------
The last state's exit goes to one extra absorbing pseudo-state (index
``N * Dmax``, self-transition 1) whose Gaussian sits at a far-away *sentinel
frame* ``s`` with covariance ``sigma^2 I``, where ``sigma^2`` bounds every state
covariance's largest eigenvalue and ``|s - c| = spread + distance * sigma``
(``c`` the centre of the means, ``spread`` their largest distance from it,
``distance = 1e7`` by default). Split the expanded model's paths into *clean*
ones, where the sentinel emits no real frame and no real state emits ``s``,
and *contaminated* ones (at least one such *cross* emission). Then

* ``hmm.score(X)`` over the clean paths is exactly our ``score_prefix(X)``
  (paths ending anywhere in state i after j frames there carry ``S_i(j)``);
* ``hmm.score(X + [s])`` over the clean paths is exactly our
  ``score(X) + log N(s | s, sigma^2 I)``: the sentinel frame is emitted by the
  sentinel state, entered right after the last state *ended* at the last real
  frame.

Every cross emission has a log-density of about ``-0.5 * distance**2``
(``-5e13``): a real state sees ``s`` at least ``distance`` of its standard
deviations away, the sentinel sees a real frame within ``spread + r`` of ``c``
at least ``distance - r / sigma`` of its own. hmmlearn's log-domain recursion
combines clean and contaminated terms only inside a log-sum-exp (or a max,
for Viterbi) where a clean term is present, and ``exp(v - max)`` is exactly
``0.0`` in float64 once ``v - max < -745.2``; so the contaminated terms add
exactly nothing, and the sentinel's posterior of every real frame is exactly
zero. :func:`sentinel_margin` turns this into a checked certificate for given
frames: a lower bound on ``log P(best clean path)`` minus an upper bound on
``log P(all contaminated paths)``. A margin above ~40 nats already puts the
contamination below half an ulp of the result; the tests require more.
"""

from __future__ import annotations

import numpy as np
from hmmlearn.hmm import GaussianHMM
from hmmlearn.stats import log_multivariate_normal_density

from parametric_hmm._core import gaussian

__all__ = ["Expanded", "expand", "sentinel_margin", "state_posteriors"]


class Expanded:
    """An expanded model and what is needed to emulate our semantics with it.

    Attributes
    ----------
    hmm : hmmlearn.hmm.GaussianHMM
        ``n_states * max_duration + 1`` components, log implementation,
        ``init_params=""``, ``params=""``.
    sentinel : array of shape (1, n_dims)
        The sentinel frame ``s``, to append to a sequence for the forced end.
    log_sentinel : float
        ``log N(s | sentinel state)``, to subtract after appending ``s``.
    n_states, max_duration : int
    """

    def __init__(self, hmm, sentinel, log_sentinel, n_states, max_duration):
        self.hmm = hmm
        self.sentinel = sentinel
        self.log_sentinel = log_sentinel
        self.n_states = n_states
        self.max_duration = max_duration

    def with_sentinel(self, X):
        """``X`` with the sentinel frame appended, array of shape (n_frames + 1, n_dims)."""
        return np.concatenate([X, self.sentinel])

    def forced_score(self, X):
        """Our ``score(X)`` computed by hmmlearn: ``score(X + [s]) - log N(s)``."""
        return self.hmm.score(self.with_sentinel(X)) - self.log_sentinel


def _transitions(duration_probs):
    """Start vector and transition matrix of the pseudo-state chain plus sentinel."""
    n_states, max_duration = duration_probs.shape
    n_components = n_states * max_duration + 1
    sentinel = n_components - 1
    # survival[i, j-1] = P(d_i >= j); column max_duration is S(Dmax + 1) = 0.
    survival = np.zeros((n_states, max_duration + 1))
    survival[:, :max_duration] = np.cumsum(duration_probs[:, ::-1], axis=1)[:, ::-1]
    transmat = np.zeros((n_components, n_components))
    for i in range(n_states):
        target = (i + 1) * max_duration if i + 1 < n_states else sentinel
        for j in range(max_duration):
            row = i * max_duration + j
            if survival[i, j] == 0.0:
                transmat[row, target] = 1.0  # unreachable
                continue
            transmat[row, target] = duration_probs[i, j] / survival[i, j]
            if j + 1 < max_duration:
                transmat[row, row + 1] = survival[i, j + 1] / survival[i, j]
    transmat[sentinel, sentinel] = 1.0
    startprob = np.zeros(n_components)
    startprob[0] = 1.0
    return startprob, transmat


def expand(model, *, distance=1e7):
    """The hmmlearn pseudo-state model equivalent to ``model``, with a sentinel state.

    Parameters
    ----------
    model : parametric_hmm.LeftRightHMM
        A fitted model; ``"full"`` covariances stay full, ``"diag"`` and
        ``"spherical"`` become hmmlearn ``"diag"``.
    distance : float
        Distance of the sentinel frame beyond the spread of the means, in
        units of the largest state standard deviation ``sigma``.

    Returns
    -------
    Expanded
    """
    means = np.asarray(model.means_, dtype=float)
    n_states, n_dims = means.shape
    probs = np.asarray(model.duration_probs_, dtype=float)
    max_duration = probs.shape[1]
    full = gaussian.as_full(model.covars_, model.covariance_type, n_dims)
    variance = float(np.linalg.eigvalsh(full).max())
    centre = means.mean(axis=0)
    spread = float(np.linalg.norm(means - centre, axis=1).max())
    direction = np.ones(n_dims) / np.sqrt(n_dims)
    sentinel = (centre + (spread + distance * np.sqrt(variance)) * direction)[None, :]

    covariance_type = "full" if model.covariance_type == "full" else "diag"
    if covariance_type == "full":
        covars = np.concatenate(
            [np.repeat(full, max_duration, axis=0), variance * np.eye(n_dims)[None]]
        )
    else:
        diagonal = np.diagonal(full, axis1=1, axis2=2)
        covars = np.concatenate(
            [np.repeat(diagonal, max_duration, axis=0), np.full((1, n_dims), variance)]
        )
    startprob, transmat = _transitions(probs)
    hmm = GaussianHMM(
        n_components=transmat.shape[0],
        covariance_type=covariance_type,
        init_params="",
        params="",
        implementation="log",
    )
    hmm.n_features = n_dims
    hmm.startprob_ = startprob
    hmm.transmat_ = transmat
    hmm.means_ = np.concatenate([np.repeat(means, max_duration, axis=0), sentinel])
    hmm.covars_ = covars
    # N(s | s, sigma^2 I): the quadratic form is exactly zero.
    log_sentinel = -0.5 * n_dims * np.log(2.0 * np.pi * variance)
    return Expanded(hmm, sentinel, log_sentinel, n_states, max_duration)


def state_posteriors(expanded, pseudo_posteriors):
    """Sum pseudo-state posteriors over each state's pseudo-states.

    Parameters
    ----------
    pseudo_posteriors : array of shape (n_frames, n_states * max_duration + 1)

    Returns
    -------
    array of shape (n_frames, n_states)
    """
    n_frames = pseudo_posteriors.shape[0]
    real = pseudo_posteriors[:, :-1].reshape(n_frames, expanded.n_states, expanded.max_duration)
    return real.sum(axis=2)


def sentinel_margin(expanded, frames, *, forced):
    """Certificate that the contaminated paths do not change hmmlearn's numbers.

    Parameters
    ----------
    frames : array of shape (n_frames, n_dims)
        Real frames only; with ``forced=True`` the sentinel frame is appended
        here, as :meth:`Expanded.with_sentinel` does.
    forced : bool
        Whether the forced end is emulated.

    Returns
    -------
    float
        ``lower - upper`` in nats, where ``lower`` bounds ``log P`` of one clean
        path from below (the smallest real log-density of every frame plus
        the smallest non-zero transition at every step) and ``upper`` bounds
        the log of the summed probability of all contaminated paths from
        above (the largest cross log-density, every other emission at most
        ``max(0, largest log-density)``, transitions at most one, at most
        ``n_components ** n_frames`` paths). A clean path exists whenever our
        model gives the frames a finite (prefix) log-likelihood.
    """
    hmm = expanded.hmm
    all_frames = expanded.with_sentinel(frames) if forced else np.asarray(frames, dtype=float)
    log_b = log_multivariate_normal_density(all_frames, hmm.means_, hmm.covars_, "full")
    n_real = len(frames)
    real_states = log_b[:n_real, :-1]
    cross = log_b[:n_real, -1].max()
    others = [real_states.max()]
    lower = real_states.min(axis=1).sum()
    if forced:
        cross = max(cross, log_b[n_real, :-1].max())
        others.append(log_b[n_real, -1])
        lower += log_b[n_real, -1]
    n_frames = len(all_frames)
    log_a_min = np.log(hmm.transmat_[hmm.transmat_ > 0].min())
    lower += (n_frames - 1) * log_a_min
    upper = cross + (n_frames - 1) * max(0.0, *others) + n_frames * np.log(hmm.n_components)
    return float(lower - upper)
