"""Inference kernels for left-right chains with bounded state durations.

Every kernel works on plain arrays and knows nothing of Gaussians, settings
or model objects:

``log_emissions``
    array of shape (n_frames, n_states): ``log p(x_t | state i)``.
``log_durations``
    array of shape (n_states, max_duration): ``log P(state i lasts d frames)``
    at column ``d - 1``; ``-inf`` where a duration is impossible.

The chain is the explicit-duration (segment) form of docs/design.md §1.1: a
sequence starts in state 0, visits every state in order for ``d_i`` frames
and ends exactly when state ``n_states - 1`` ends. This is equivalent to the
pseudo-state chain (each state expanded to ``max_duration`` pseudo-states
sharing one Gaussian) but costs ``n_frames * n_states * max_duration``
operations instead of a dense transition matrix.

Numerics: all recursions run in the log domain (log-sum-exp with the
running maximum), so a badly fitting model gives an exact, very negative
log-likelihood instead of an underflow or a normaliser taken over
unreachable states. Segment log-emission sums are accumulated frame by frame
backwards from the segment end (not as differences of a cumulative sum),
which keeps them exact to rounding even on 10,000-frame sequences.

Each kernel exists as a loop form (compiled with numba when available) and a
vectorised NumPy form; the public names pick one according to
:data:`parametric_hmm._core.jit.BACKEND`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import BACKEND, compile_kernel

__all__ = [
    "ForwardBackward",
    "Viterbi",
    "complete_ending",
    "forward",
    "forward_backward",
    "log_survival",
    "occupied_frames",
    "prefix_ending",
    "prefix_log_likelihood",
    "score_batch",
    "viterbi",
]

NEG_INF = -np.inf


class ForwardBackward(NamedTuple):
    """Result of a forward-backward pass over one sequence."""

    log_likelihood: float
    """``log p(x_0..x_{T-1})``: the chain ends exactly at the last frame (complete) or
    the frames are the start of a movement (prefix)."""
    state_posteriors: np.ndarray
    """(n_frames, n_states): ``P(state at t = i | x)``; rows sum to one."""
    duration_posteriors: np.ndarray
    """(n_states, max_duration): expected number of finished visits of state i lasting d
    frames (in a complete pass every visit, the last state's included)."""
    open_posteriors: np.ndarray
    """(n_states, max_duration): prefix pass only (zeros otherwise): probability that the
    movement is in state i at the last frame, having been there for e frames (column e-1)."""


class Viterbi(NamedTuple):
    """Most probable segmentation of one sequence."""

    log_probability: float
    states: np.ndarray
    """(n_frames,) int: the state of every frame; ``-1`` everywhere if infeasible."""


def log_survival(log_durations):
    """Log survival table: ``log P(state i lasts at least e frames)`` at column ``e - 1``.

    Parameters
    ----------
    log_durations : array of shape (n_states, max_duration)

    Returns
    -------
    array of shape (n_states, max_duration)
    """
    probabilities = np.exp(log_durations)
    survival = np.cumsum(probabilities[:, ::-1], axis=1)[:, ::-1]
    with np.errstate(divide="ignore"):
        return np.log(survival)


@compile_kernel
def _duration_range(log_durations):
    """Shortest and longest possible duration of every state (int arrays of shape (n_states,));
    a state with none gets ``max_duration + 1`` and 0, so no frame can hold it."""
    n_states, max_duration = log_durations.shape
    shortest = np.full(n_states, max_duration + 1, dtype=np.int64)
    longest = np.zeros(n_states, dtype=np.int64)
    for i in range(n_states):
        for d in range(max_duration, 0, -1):
            if log_durations[i, d - 1] != NEG_INF:
                shortest[i] = d
        for d in range(1, max_duration + 1):
            if log_durations[i, d - 1] != NEG_INF:
                longest[i] = d
    return shortest, longest


@compile_kernel
def occupied_frames(log_durations, n_frames, complete):
    """The frames each state can occupy, from the duration bounds alone.

    With durations between ``lo_k`` and ``hi_k`` frames (the first and last
    possible ones), state i is entered no earlier than ``sum_{k<i} lo_k`` and,
    for a complete movement, no earlier than the remaining states' longest
    durations allow (``T - sum_{k>=i} hi_k``); it ends no later than
    ``sum_{k<=i} hi_k - 1`` and, complete, early enough for the remaining
    states' shortest durations. Every path of positive probability stays
    inside these windows, so emissions outside them are never used.

    Parameters
    ----------
    log_durations : array of shape (n_states, max_duration)
    n_frames : int
    complete : bool

    Returns
    -------
    first, last : int arrays of shape (n_states,)
        ``first[i] > last[i]`` where a state cannot be reached at all.
    """
    n_states = log_durations.shape[0]
    shortest, longest = _duration_range(log_durations)
    first = np.empty(n_states, dtype=np.int64)
    last = np.empty(n_states, dtype=np.int64)
    before_short, before_long = 0, 0
    after_short, after_long = 0, 0
    for i in range(n_states):
        after_short += shortest[i]
        after_long += longest[i]
    for i in range(n_states):
        after_short -= shortest[i]  # now the sums over k > i
        after_long -= longest[i]
        first[i] = before_short
        last[i] = min(before_long + longest[i], n_frames) - 1
        if complete:
            first[i] = max(first[i], n_frames - after_long - longest[i])
            last[i] = min(last[i], n_frames - 1 - after_short)
        before_short += shortest[i]
        before_long += longest[i]
    return first, last


# --------------------------------------------------------------------------
# Loop forms (compiled with numba when available)
# --------------------------------------------------------------------------


@compile_kernel
def _logsumexp_buffer(values, n):
    """log(sum(exp(values[:n]))) for a small buffer, -inf if all are -inf."""
    peak = NEG_INF
    for k in range(n):
        if values[k] > peak:
            peak = values[k]
    if peak == NEG_INF:
        return NEG_INF
    total = 0.0
    for k in range(n):
        total += np.exp(values[k] - peak)
    return peak + np.log(total)


@compile_kernel
def _entry(table, i, start):
    """log p(frames before `start`, state i is entered at frame `start`).

    The chain enters state 0 at frame 0 only; state i > 0 is entered at
    `start` when state i - 1 ended at `start - 1` (``table`` is the forward
    or Viterbi table of state ends).
    """
    if i == 0:
        return 0.0 if start == 0 else NEG_INF
    return table[start - 1, i - 1] if start > 0 else NEG_INF


@compile_kernel
def _forward_loops(log_emissions, log_durations):
    """alpha[t, i] = log p(x_0..x_t, state i ends at frame t)."""
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    alpha = np.full((n_frames, n_states), NEG_INF)
    candidates = np.empty(max_duration)
    shortest, longest = _duration_range(log_durations)
    earliest, latest = -1, -1  # state i ends within the sums of the durations so far
    for i in range(n_states):
        earliest += shortest[i]
        latest += longest[i]
        for t in range(max(earliest, 0), min(latest, n_frames - 1) + 1):
            segment = 0.0
            n = 0
            for d in range(1, min(max_duration, t + 1) + 1):
                start = t - d + 1
                segment += log_emissions[start, i]
                log_p = log_durations[i, d - 1]
                if log_p == NEG_INF:
                    continue
                previous = _entry(alpha, i, start)
                if previous == NEG_INF:
                    continue
                candidates[n] = previous + log_p + segment
                n += 1
            alpha[t, i] = _logsumexp_buffer(candidates, n)
    return alpha


@compile_kernel
def _backward_loops(log_emissions, log_durations, log_last, log_terminal):
    """beta[t, i] = log p(x_{t+1}..x_{T-1} | state i ends at frame t).

    A segment that ends at the last frame takes its duration term from
    ``log_last`` (``log_durations`` for a complete movement, the log survival
    for a prefix), and ``beta[T-1, i] = log_terminal[i]`` says where the
    chain may stop (only the last state for a complete movement, any state
    for a prefix).
    """
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    beta = np.full((n_frames, n_states), NEG_INF)
    for i in range(n_states):
        beta[n_frames - 1, i] = log_terminal[i]
    candidates = np.empty(max_duration)
    # Only ends from which the later states can fill the remaining frames and
    # stop where allowed: at most the sum of their longest durations remain, and
    # at least the shortest way to a state where the chain may stop (its last
    # segment measured by log_last: for a prefix, any length up to the longest).
    shortest, longest = _duration_range(log_durations)
    shortest_last, longest_last = _duration_range(log_last)
    after_longest = 0
    for i in range(n_states - 2, -1, -1):
        nxt = i + 1
        after_longest += max(longest[nxt], longest_last[nxt])
        fewest = n_frames + 1
        total = 0
        for j in range(nxt, n_states):
            if log_terminal[j] != NEG_INF:
                fewest = min(fewest, total + shortest_last[j])
            total += shortest[j]
        if fewest > n_frames:
            continue  # the chain cannot stop after state i
        latest = min(n_frames - 2, n_frames - 1 - fewest)
        earliest = max(n_frames - 1 - after_longest, 0)
        for t in range(latest, earliest - 1, -1):
            segment = 0.0
            n = 0
            for d in range(1, min(max_duration, n_frames - 1 - t) + 1):
                end = t + d
                segment += log_emissions[end, nxt]
                log_p = log_last[nxt, d - 1] if end == n_frames - 1 else log_durations[nxt, d - 1]
                following = beta[end, nxt]
                if log_p == NEG_INF or following == NEG_INF:
                    continue
                candidates[n] = log_p + segment + following
                n += 1
            beta[t, i] = _logsumexp_buffer(candidates, n)
    return beta


@compile_kernel
def _segment_posteriors_loops(log_emissions, log_durations, log_last, alpha, beta, log_likelihood):
    """State and duration posteriors from the forward and backward tables.

    A segment (state i from frame s to frame e) has posterior
    ``exp(alpha[s-1, i-1] + log P_i(e-s+1) + sum log b + beta[e, i] - log L)``
    (``log_last`` in place of ``log P`` for a segment ending at the last
    frame). Its weight is added to the duration counts (``open`` for the
    segments ending at the last frame) and, through a difference array, to
    every frame it covers.
    """
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    durations = np.zeros((n_states, max_duration))
    last = np.zeros((n_states, max_duration))
    difference = np.zeros((n_frames + 1, n_states))
    for i in range(n_states):
        for t in range(n_frames):
            following = beta[t, i]
            if following == NEG_INF:
                continue
            table = log_last if t == n_frames - 1 else log_durations
            counts = last if t == n_frames - 1 else durations
            segment = 0.0
            for d in range(1, min(max_duration, t + 1) + 1):
                start = t - d + 1
                segment += log_emissions[start, i]
                log_p = table[i, d - 1]
                if log_p == NEG_INF:
                    continue
                previous = _entry(alpha, i, start)
                if previous == NEG_INF:
                    continue
                weight = np.exp(previous + log_p + segment + following - log_likelihood)
                counts[i, d - 1] += weight
                difference[start, i] += weight
                difference[t + 1, i] -= weight
    posteriors = np.empty((n_frames, n_states))
    for i in range(n_states):
        running = 0.0
        for t in range(n_frames):
            running += difference[t, i]
            posteriors[t, i] = running
    return posteriors, durations, last


@compile_kernel
def _viterbi_loops(log_emissions, log_durations):
    """Max-product forward pass with duration back-pointers, then backtracking."""
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    delta = np.full((n_frames, n_states), NEG_INF)
    best_duration = np.zeros((n_frames, n_states), dtype=np.int64)
    for i in range(n_states):
        for t in range(n_frames):
            segment = 0.0
            for d in range(1, min(max_duration, t + 1) + 1):
                start = t - d + 1
                segment += log_emissions[start, i]
                log_p = log_durations[i, d - 1]
                if log_p == NEG_INF:
                    continue
                previous = _entry(delta, i, start)
                if previous == NEG_INF:
                    continue
                value = previous + log_p + segment
                if value > delta[t, i]:
                    delta[t, i] = value
                    best_duration[t, i] = d
    states = np.full(n_frames, -1, dtype=np.int64)
    log_probability = delta[n_frames - 1, n_states - 1]
    if log_probability == NEG_INF:
        return log_probability, states
    t = n_frames - 1
    for i in range(n_states - 1, -1, -1):
        d = best_duration[t, i]
        states[t - d + 1 : t + 1] = i
        t -= d
    return log_probability, states


@compile_kernel
def _prefix_loops(log_emissions, log_survival_table, alpha):
    """log p(x_0..x_{T-1} is the start of a movement): any state, still in progress."""
    n_frames, n_states = log_emissions.shape
    max_duration = log_survival_table.shape[1]
    candidates = np.empty(n_states * max_duration)
    n = 0
    for i in range(n_states):
        segment = 0.0
        for elapsed in range(1, min(max_duration, n_frames) + 1):
            start = n_frames - elapsed
            segment += log_emissions[start, i]
            log_s = log_survival_table[i, elapsed - 1]
            if log_s == NEG_INF:
                continue
            previous = _entry(alpha, i, start)
            if previous == NEG_INF:
                continue
            candidates[n] = previous + log_s + segment
            n += 1
    return _logsumexp_buffer(candidates, n)


@compile_kernel
def _score_batch_loops(log_emissions, offsets, log_durations):
    """Log-likelihood of each sequence stored back to back in ``log_emissions``."""
    n_sequences = offsets.shape[0] - 1
    scores = np.empty(n_sequences)
    for k in range(n_sequences):
        block = log_emissions[offsets[k] : offsets[k + 1]]
        scores[k] = _forward_loops(block, log_durations)[block.shape[0] - 1, -1]
    return scores


# --------------------------------------------------------------------------
# Vectorised NumPy forms (fallback without numba)
# --------------------------------------------------------------------------


def _segment_sums(column, max_duration):
    """sums[d-1, t] = column[t-d+1] + ... + column[t]; -inf where t-d+1 < 0."""
    n_frames = column.shape[0]
    sums = np.full((max_duration, n_frames), NEG_INF)
    running = np.zeros(n_frames)
    for d in range(1, min(max_duration, n_frames) + 1):
        running[d - 1 :] += column[: n_frames - d + 1]
        sums[d - 1, d - 1 :] = running[d - 1 :]
    return sums


def _entries(alpha, i, max_duration):
    """entries[d-1, t] = log p(state i is entered at frame t-d+1, x before it)."""
    n_frames = alpha.shape[0]
    entries = np.full((max_duration, n_frames), NEG_INF)
    for d in range(1, max_duration + 1):
        if i == 0:
            if d - 1 < n_frames:
                entries[d - 1, d - 1] = 0.0
        elif d < n_frames:
            entries[d - 1, d:] = alpha[: n_frames - d, i - 1]
    return entries


def _logsumexp(values, axis):
    peak = np.max(values, axis=axis, keepdims=True)
    safe = np.where(np.isfinite(peak), peak, 0.0)
    with np.errstate(divide="ignore"):
        total = np.log(np.sum(np.exp(values - safe), axis=axis, keepdims=True)) + safe
    return np.squeeze(total, axis=axis)


def _forward_numpy(log_emissions, log_durations):
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    alpha = np.full((n_frames, n_states), NEG_INF)
    for i in range(n_states):
        terms = (
            _entries(alpha, i, max_duration)
            + log_durations[i][:, None]
            + _segment_sums(log_emissions[:, i], max_duration)
        )
        alpha[:, i] = _logsumexp(terms, axis=0)
    return alpha


def _backward_numpy(log_emissions, log_durations, log_last, log_terminal):
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    beta = np.full((n_frames, n_states), NEG_INF)
    beta[n_frames - 1] = log_terminal
    for i in range(n_states - 2, -1, -1):
        nxt = i + 1
        # Reverse time so the next state's segments become backward-looking sums.
        sums = _segment_sums(log_emissions[::-1, nxt], max_duration)[:, ::-1]
        terms = np.full((max_duration, n_frames), NEG_INF)
        for d in range(1, min(max_duration, n_frames - 1) + 1):
            # segment of state nxt over frames t+1 .. t+d, then beta at its end.
            terms[d - 1, : n_frames - d] = (
                log_durations[nxt, d - 1] + sums[d - 1, 1 : n_frames - d + 1] + beta[d:, nxt]
            )
            # the one that ends at the last frame (t = T-1-d) takes log_last.
            terms[d - 1, n_frames - 1 - d] = (
                log_last[nxt, d - 1] + sums[d - 1, n_frames - d] + beta[n_frames - 1, nxt]
            )
        beta[: n_frames - 1, i] = _logsumexp(terms, axis=0)[: n_frames - 1]
    return beta


def _segment_posteriors_numpy(log_emissions, log_durations, log_last, alpha, beta, log_likelihood):
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    durations = np.zeros((n_states, max_duration))
    last = np.zeros((n_states, max_duration))
    difference = np.zeros((n_frames + 1, n_states))
    for i in range(n_states):
        table = np.repeat(log_durations[i][:, None], n_frames, axis=1)
        table[:, -1] = log_last[i]
        log_weights = (
            _entries(alpha, i, max_duration)
            + table
            + _segment_sums(log_emissions[:, i], max_duration)
            + beta[:, i][None, :]
            - log_likelihood
        )
        weights = np.exp(log_weights)  # (max_duration, n_frames), indexed by segment end
        durations[i] = weights[:, :-1].sum(axis=1)
        last[i] = weights[:, -1]
        for d in range(1, min(max_duration, n_frames) + 1):
            # segments of length d ending at t = d-1 .. T-1 start at 0 .. T-d.
            difference[: n_frames - d + 1, i] += weights[d - 1, d - 1 :]
        difference[1:, i] -= weights.sum(axis=0)
    return np.cumsum(difference[:n_frames], axis=0), durations, last


def _viterbi_numpy(log_emissions, log_durations):
    n_frames, n_states = log_emissions.shape
    max_duration = log_durations.shape[1]
    delta = np.full((n_frames, n_states), NEG_INF)
    best_duration = np.zeros((n_frames, n_states), dtype=np.int64)
    for i in range(n_states):
        terms = (
            _entries(delta, i, max_duration)
            + log_durations[i][:, None]
            + _segment_sums(log_emissions[:, i], max_duration)
        )
        best_duration[:, i] = np.argmax(terms, axis=0) + 1
        delta[:, i] = np.max(terms, axis=0)
    states = np.full(n_frames, -1, dtype=np.int64)
    log_probability = delta[-1, -1]
    if log_probability == NEG_INF:
        return log_probability, states
    t = n_frames - 1
    for i in range(n_states - 1, -1, -1):
        d = best_duration[t, i]
        states[t - d + 1 : t + 1] = i
        t -= d
    return log_probability, states


def _prefix_numpy(log_emissions, log_survival_table, alpha):
    n_frames, n_states = log_emissions.shape
    max_duration = log_survival_table.shape[1]
    reach = min(max_duration, n_frames)
    terms = np.full((n_states, max_duration), NEG_INF)
    for i in range(n_states):
        # elapsed e frames in state i: entered at frame T - e.
        tail = np.cumsum(log_emissions[::-1, i][:reach])
        entry = _entries(alpha, i, max_duration)[:, n_frames - 1]
        terms[i, :reach] = entry[:reach] + log_survival_table[i, :reach] + tail
    return float(_logsumexp(terms.ravel(), axis=0))


def _score_batch_numpy(log_emissions, offsets, log_durations):
    return np.array(
        [
            _forward_numpy(log_emissions[offsets[k] : offsets[k + 1]], log_durations)[-1, -1]
            for k in range(len(offsets) - 1)
        ]
    )


# --------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------

_LOOPS = {
    "forward": _forward_loops,
    "backward": _backward_loops,
    "segment_posteriors": _segment_posteriors_loops,
    "viterbi": _viterbi_loops,
    "prefix": _prefix_loops,
    "score_batch": _score_batch_loops,
}
_NUMPY = {
    "forward": _forward_numpy,
    "backward": _backward_numpy,
    "segment_posteriors": _segment_posteriors_numpy,
    "viterbi": _viterbi_numpy,
    "prefix": _prefix_numpy,
    "score_batch": _score_batch_numpy,
}
IMPLEMENTATIONS = {"loops": _LOOPS, "numpy": _NUMPY}
"""Both forms of every kernel, for parity tests."""

_ACTIVE = _LOOPS if BACKEND == "numba" else _NUMPY


def forward(log_emissions, log_durations):
    """Forward table: ``alpha[t, i] = log p(x_0..x_t, state i ends at frame t)``.

    Returns
    -------
    array of shape (n_frames, n_states)
        ``alpha[-1, -1]`` is the log-likelihood of the whole sequence.
    """
    return _ACTIVE["forward"](log_emissions, log_durations)


def complete_ending(log_durations):
    """``(log_last, log_terminal)`` of a complete movement: the last state ends last."""
    terminal = np.full(log_durations.shape[0], NEG_INF)
    terminal[-1] = 0.0
    return log_durations, terminal


def prefix_ending(log_durations):
    """``(log_last, log_terminal)`` of a prefix: any state, still under way at the last frame."""
    return log_survival(log_durations), np.zeros(log_durations.shape[0])


def forward_backward(log_emissions, log_durations, *, complete=True):
    """State posteriors and expected duration counts of one sequence.

    Parameters
    ----------
    log_emissions : array of shape (n_frames, n_states)
    log_durations : array of shape (n_states, max_duration)
    complete : bool
        ``True``: the movement ends exactly at the last frame. ``False``: the
        frames are the start of a movement (see :func:`prefix_log_likelihood`).

    Returns
    -------
    ForwardBackward
        With ``log_likelihood = -inf`` and NaN-free zero posteriors when the
        sequence length is infeasible.
    """
    n_frames, n_states = log_emissions.shape
    alpha = _ACTIVE["forward"](log_emissions, log_durations)
    if complete:
        log_last, log_terminal = complete_ending(log_durations)
        log_likelihood = float(alpha[-1, -1])
    else:
        log_last, log_terminal = prefix_ending(log_durations)
        log_likelihood = float(_ACTIVE["prefix"](log_emissions, log_last, alpha))
    if log_likelihood == NEG_INF:
        zeros = np.zeros(log_durations.shape)
        return ForwardBackward(log_likelihood, np.zeros((n_frames, n_states)), zeros, zeros)
    beta = _ACTIVE["backward"](log_emissions, log_durations, log_last, log_terminal)
    posteriors, durations, last = _ACTIVE["segment_posteriors"](
        log_emissions, log_durations, log_last, alpha, beta, log_likelihood
    )
    if complete:
        return ForwardBackward(log_likelihood, posteriors, durations + last, np.zeros_like(last))
    return ForwardBackward(log_likelihood, posteriors, durations, last)


def viterbi(log_emissions, log_durations):
    """Most probable state sequence under the duration constraints."""
    log_probability, states = _ACTIVE["viterbi"](log_emissions, log_durations)
    return Viterbi(float(log_probability), states)


def prefix_log_likelihood(log_emissions, log_durations):
    """``log p(x_0..x_{T-1}, movement still under way or just finished)``.

    The frames so far may end in any state, which has then lasted at least
    as long as it has been occupied (its survival probability); the chain
    need not have reached its last state.
    """
    alpha = _ACTIVE["forward"](log_emissions, log_durations)
    return float(_ACTIVE["prefix"](log_emissions, log_survival(log_durations), alpha))


def score_batch(log_emissions, offsets, log_durations):
    """Log-likelihoods of many sequences stored back to back.

    Parameters
    ----------
    log_emissions : array of shape (total_frames, n_states)
    offsets : int array of shape (n_sequences + 1,)
        Sequence k occupies rows ``offsets[k]:offsets[k+1]``.
    log_durations : array of shape (n_states, max_duration)

    Returns
    -------
    array of shape (n_sequences,)
    """
    return _ACTIVE["score_batch"](log_emissions, offsets, log_durations)
