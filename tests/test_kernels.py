"""Kernels against enumeration of every segmentation, and compiled vs NumPy parity."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import logsumexp

from parametric_hmm._core import jit, kernels

LOOPS = kernels.IMPLEMENTATIONS["loops"]
NUMPY = kernels.IMPLEMENTATIONS["numpy"]


def random_problem(rng, n_states, n_frames, max_duration, min_duration=1):
    log_b = rng.normal(scale=2.0, size=(n_frames, n_states))
    probs = rng.random((n_states, max_duration)) + 0.05
    probs[:, : min_duration - 1] = 0.0
    probs /= probs.sum(axis=1, keepdims=True)
    with np.errstate(divide="ignore"):
        return log_b, np.log(probs)


def segmentations(n_states, n_frames, max_duration):
    """Every tuple of state durations (d_0..d_{N-1}) summing to n_frames."""
    for durations in itertools.product(range(1, max_duration + 1), repeat=n_states):
        if sum(durations) == n_frames:
            yield durations


def enumerate_paths(log_b, log_d):
    """Log joint of every complete segmentation, with its frame-by-frame states."""
    n_frames, n_states = log_b.shape
    joints, paths = [], []
    for durations in segmentations(n_states, n_frames, log_d.shape[1]):
        states = np.repeat(np.arange(n_states), durations)
        joint = sum(log_d[i, d - 1] for i, d in enumerate(durations))
        joints.append(joint + log_b[np.arange(n_frames), states].sum())
        paths.append((durations, states))
    return np.array(joints), paths


def enumerate_prefix_paths(log_b, log_d):
    """Every unfinished segmentation: its log joint, durations and frame-by-frame states."""
    n_frames, n_states = log_b.shape
    max_duration = log_d.shape[1]
    probs = np.exp(log_d)
    terms, paths = [], []
    for last in range(n_states):
        for durations in itertools.product(range(1, max_duration + 1), repeat=last + 1):
            if sum(durations) != n_frames:
                continue
            # Completed states use P(d); the last one survives at least d frames.
            completed = sum(log_d[i, d - 1] for i, d in enumerate(durations[:-1]))
            survival = probs[last, durations[-1] - 1 :].sum()
            if survival == 0:
                continue
            states = np.repeat(np.arange(last + 1), durations)
            terms.append(completed + np.log(survival) + log_b[np.arange(n_frames), states].sum())
            paths.append((durations, states))
    return np.array(terms), paths


def enumerate_prefixes(log_b, log_d):
    """log p(x is the start of a movement) by enumerating unfinished segmentations."""
    terms, _ = enumerate_prefix_paths(log_b, log_d)
    return logsumexp(terms) if terms.size else -np.inf


CASES = [
    (n, t, dmax, dmin)
    for n in (1, 2, 3, 4)
    for t in (1, 4, 7, 10)
    for dmax, dmin in ((3, 1), (4, 2))
]


@pytest.mark.parametrize(("n_states", "n_frames", "max_duration", "min_duration"), CASES)
@pytest.mark.parametrize("implementation", [LOOPS, NUMPY], ids=["loops", "numpy"])
def test_kernels_equal_enumeration_of_all_segmentations(
    implementation, n_states, n_frames, max_duration, min_duration
):
    rng = np.random.default_rng(n_states * 100 + n_frames * 10 + max_duration)
    log_b, log_d = random_problem(rng, n_states, n_frames, max_duration, min_duration)
    joints, paths = enumerate_paths(log_b, log_d)
    feasible = np.isfinite(joints).any() if joints.size else False

    alpha = implementation["forward"](log_b, log_d)
    log_likelihood = alpha[-1, -1]
    expected = logsumexp(joints) if feasible else -np.inf
    assert (
        log_likelihood == pytest.approx(expected, abs=1e-10)
        if feasible
        else log_likelihood == -np.inf
    )

    log_prob, states = implementation["viterbi"](log_b, log_d)
    if feasible:
        assert log_prob == pytest.approx(joints.max(), abs=1e-10)
        np.testing.assert_array_equal(states, paths[int(np.argmax(joints))][1])
    else:
        assert log_prob == -np.inf
        assert np.all(states == -1)

    prefix = implementation["prefix"](log_b, kernels.log_survival(log_d), alpha)
    expected_prefix = enumerate_prefixes(log_b, log_d)
    if np.isfinite(expected_prefix):
        assert prefix == pytest.approx(expected_prefix, abs=1e-10)
    else:
        assert prefix == -np.inf

    if not feasible:
        return
    beta = implementation["backward"](log_b, log_d, *kernels.complete_ending(log_d))
    posteriors, durations, last = implementation["segment_posteriors"](
        log_b, log_d, log_d, alpha, beta, log_likelihood
    )
    durations = durations + last
    weights = np.exp(joints - logsumexp(joints))
    expected_posteriors = np.zeros_like(log_b)
    expected_durations = np.zeros_like(log_d)
    for weight, (segment_lengths, path) in zip(weights, paths, strict=False):
        expected_posteriors[np.arange(n_frames), path] += weight
        for i, d in enumerate(segment_lengths):
            expected_durations[i, d - 1] += weight
    np.testing.assert_allclose(posteriors, expected_posteriors, atol=1e-10)
    np.testing.assert_allclose(durations, expected_durations, atol=1e-10)


@pytest.mark.parametrize(("n_states", "n_frames", "max_duration", "min_duration"), CASES)
@pytest.mark.parametrize("backend", ["loops", "numpy"])
def test_prefix_posteriors_equal_enumeration_of_unfinished_segmentations(
    monkeypatch, backend, n_states, n_frames, max_duration, min_duration
):
    monkeypatch.setattr(kernels, "_ACTIVE", kernels.IMPLEMENTATIONS[backend])
    rng = np.random.default_rng(n_states * 100 + n_frames * 10 + max_duration + 1)
    log_b, log_d = random_problem(rng, n_states, n_frames, max_duration, min_duration)
    terms, paths = enumerate_prefix_paths(log_b, log_d)
    result = kernels.forward_backward(log_b, log_d, complete=False)
    if not terms.size:
        assert result.log_likelihood == -np.inf
        return
    assert result.log_likelihood == pytest.approx(logsumexp(terms), abs=1e-10)
    weights = np.exp(terms - logsumexp(terms))
    posteriors = np.zeros_like(log_b)
    finished = np.zeros_like(log_d)
    unfinished = np.zeros_like(log_d)
    for weight, (segment_lengths, path) in zip(weights, paths, strict=True):
        posteriors[np.arange(n_frames), path] += weight
        for i, d in enumerate(segment_lengths[:-1]):
            finished[i, d - 1] += weight
        unfinished[len(segment_lengths) - 1, segment_lengths[-1] - 1] += weight
    np.testing.assert_allclose(result.state_posteriors, posteriors, atol=1e-10)
    np.testing.assert_allclose(result.duration_posteriors, finished, atol=1e-10)
    np.testing.assert_allclose(result.open_posteriors, unfinished, atol=1e-10)


def test_forward_backward_reports_infeasible_length_without_nan():
    rng = np.random.default_rng(1)
    log_b, log_d = random_problem(rng, n_states=3, n_frames=2, max_duration=3)
    result = kernels.forward_backward(log_b, log_d)
    assert result.log_likelihood == -np.inf
    assert np.all(result.state_posteriors == 0)


@pytest.mark.skipif(not jit.HAVE_NUMBA, reason="numba is not installed: only one backend")
@pytest.mark.parametrize("name", ["forward", "backward", "viterbi"])
def test_compiled_and_numpy_kernels_agree_on_larger_problems(name):
    rng = np.random.default_rng(7)
    log_b, log_d = random_problem(rng, n_states=12, n_frames=150, max_duration=9, min_duration=3)
    extra = kernels.complete_ending(log_d) if name == "backward" else ()
    compiled, fallback = LOOPS[name](log_b, log_d, *extra), NUMPY[name](log_b, log_d, *extra)
    if name == "viterbi":
        assert compiled[0] == pytest.approx(fallback[0], abs=1e-9)
        np.testing.assert_array_equal(compiled[1], fallback[1])
    else:
        np.testing.assert_array_equal(np.isinf(compiled), np.isinf(fallback))
        finite = np.isfinite(compiled)
        np.testing.assert_allclose(compiled[finite], fallback[finite], rtol=1e-12, atol=1e-9)


@pytest.mark.skipif(not jit.HAVE_NUMBA, reason="numba is not installed: only one backend")
def test_compiled_and_numpy_posteriors_and_batch_agree():
    rng = np.random.default_rng(8)
    log_b, log_d = random_problem(rng, n_states=10, n_frames=70, max_duration=8, min_duration=4)
    alpha = LOOPS["forward"](log_b, log_d)
    survival = kernels.log_survival(log_d)
    for ending in (kernels.complete_ending(log_d), kernels.prefix_ending(log_d)):
        beta = LOOPS["backward"](log_b, log_d, *ending)
        np.testing.assert_allclose(beta, NUMPY["backward"](log_b, log_d, *ending), atol=1e-9)
        complete = ending[1][0] == -np.inf
        log_likelihood = alpha[-1, -1] if complete else LOOPS["prefix"](log_b, survival, alpha)
        for compiled, fallback in zip(
            LOOPS["segment_posteriors"](log_b, log_d, ending[0], alpha, beta, log_likelihood),
            NUMPY["segment_posteriors"](log_b, log_d, ending[0], alpha, beta, log_likelihood),
            strict=True,
        ):
            np.testing.assert_allclose(compiled, fallback, atol=1e-12)
    assert LOOPS["prefix"](log_b, survival, alpha) == pytest.approx(
        NUMPY["prefix"](log_b, survival, alpha), abs=1e-9
    )
    offsets = np.array([0, 30, 70])
    np.testing.assert_allclose(
        LOOPS["score_batch"](log_b, offsets, log_d),
        NUMPY["score_batch"](log_b, offsets, log_d),
        atol=1e-9,
    )


def test_long_sequence_with_many_states_stays_finite():
    rng = np.random.default_rng(3)
    n_states, n_frames = 100, 10_000
    probs = np.zeros((n_states, 150))
    probs[:, 49:] = 1.0 / 101  # durations 50..150
    log_d = np.log(np.where(probs > 0, probs, 1.0)) + np.where(probs > 0, 0.0, -np.inf)
    # Emissions of a badly fitting model: large negative values of varying size.
    log_b = -50.0 - 20.0 * rng.random((n_frames, n_states))
    result = kernels.forward_backward(log_b, log_d)
    assert np.isfinite(result.log_likelihood)
    assert result.log_likelihood < -500_000
    assert np.all(np.isfinite(result.state_posteriors))
    np.testing.assert_allclose(result.state_posteriors.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(result.duration_posteriors.sum(axis=1), 1.0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    n_states=st.integers(1, 5),
    extra=st.integers(0, 12),
    max_duration=st.integers(1, 5),
    shift=st.floats(-1e3, 1e3),
    seed=st.integers(0, 2**31 - 1),
)
def test_posteriors_are_distributions_and_invariant_to_an_emission_offset(
    n_states, extra, max_duration, shift, seed
):
    rng = np.random.default_rng(seed)
    n_frames = min(n_states + extra, n_states * max_duration)
    log_b, log_d = random_problem(rng, n_states, n_frames, max_duration)
    result = kernels.forward_backward(log_b, log_d)
    shifted = kernels.forward_backward(log_b + shift, log_d)
    assert np.isfinite(result.log_likelihood)
    # Adding a constant c to every log-emission multiplies every path by exp(T c).
    assert shifted.log_likelihood == pytest.approx(
        result.log_likelihood + n_frames * shift, rel=1e-12, abs=1e-8
    )
    np.testing.assert_allclose(shifted.state_posteriors, result.state_posteriors, atol=1e-9)
    posteriors = result.state_posteriors
    assert np.all(posteriors > -1e-12) and np.all(posteriors < 1 + 1e-12)
    np.testing.assert_allclose(posteriors.sum(axis=1), 1.0, atol=1e-10)
    # Each state is visited exactly once per sequence.
    np.testing.assert_allclose(result.duration_posteriors.sum(axis=1), 1.0, atol=1e-10)
    np.testing.assert_allclose(
        posteriors.sum(axis=0),
        result.duration_posteriors @ np.arange(1, max_duration + 1),
        atol=1e-9,
    )
