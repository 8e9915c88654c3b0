"""An upper bound on a parametric HMM's log-likelihood over its whole grid.

:class:`~parametric_hmm.MovementRecognizer` uses it to skip the setting
search of a movement type that provably cannot win (docs/design.md §2.4).
For every setting g the grid allows (its cells, extended by the
extrapolation), the likelihood sums over the chain's paths, whose
probabilities add up to at most one, so

``log P(X | model_at(g)) <= max_path sum_t max_g log b_s(t)(x_t; g)``

with ``s(t)`` the path's state at frame t: the best segmentation (durations
any exemplar allows, a Viterbi pass without duration terms) of per-frame
bounds on the emission densities. Each state's emission bound holds over
the whole grid:

- Within a cell box the blend is multilinear in g, so the blended mean and
  covariance are convex combinations of their values at the box's
  vertices (extrapolated vertices included).
- The covariance then lies between ``lambda_lo * S`` and ``lambda_hi * S``
  in the Loewner order, ``S`` the state's covariance at the grid's centre
  and ``lambda_lo``/``lambda_hi`` the extreme generalised eigenvalues of the
  vertex covariances (``lambda_min`` is concave, ``lambda_max`` convex).
  With the tracker noise ``sigma^2 I`` added, ``log det`` is at least that
  of ``lambda_lo S + sigma^2 I`` and the Mahalanobis distance at least the
  one in the metric ``M = lambda_hi S + sigma^2 I``.
- The blended mean lies in the affine span of the vertex means, so the
  Mahalanobis distance is at least the distance, in M's whitened space, to
  the nearest cell's span.

The covariance guard of :func:`~parametric_hmm.parametric.blending.blend_covariances`
changes a blend only where its smallest eigenvalue reaches the covariance
floor; for a state whose vertex covariances come that close, the
Mahalanobis term is bounded by 0 and ``log det`` by the smallest vertex
eigenvalue, and a state whose vertex covariances are not all positive
definite makes the bound infinite (no finite bound exists: the density of
a nearly singular blend is unbounded).
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from .._core.gaussian import _FAST
from .._core.jit import compile_kernel
from .._core.kernels import NEG_INF, occupied_frames

__all__ = ["BoundTerms", "bound_terms", "log_likelihood_bound"]


class BoundTerms(NamedTuple):
    """The per-state quantities of the bound for one model and tracker noise.

    Per state, with ``W`` its whitening (the inverse Cholesky factor of the
    metric M; zero where the Mahalanobis term is bounded by 0), ``b_c`` the
    first whitened vertex mean of cell c and ``Q_c`` an orthonormal basis of
    the cell's whitened mean span, the distance of frame x to the span is
    ``|Wx|^2 - 2 b_c.Wx + |b_c|^2 - |Q_c^T Wx - Q_c^T b_c|^2``.
    """

    rows: np.ndarray
    """(n_states * (D + n_cells + n_cells * k), D): per state the rows of ``W``, of
    ``b_c^T W`` and of ``Q_c^T W``; their products with a frame give every term."""
    offset_squares: np.ndarray
    """(n_states, n_cells) ``|b_c|^2``."""
    projected_offsets: np.ndarray
    """(n_states, n_cells * k) ``Q_c^T b_c``."""
    constants: np.ndarray
    """(n_states,) ``-0.5 (D log 2 pi + lower bound of log det)``."""
    log_durations: np.ndarray
    """(n_states, max_duration): 0 where some exemplar allows the duration, -inf elsewhere."""


def bound_terms(
    means, covars, duration_support, grid, covariance_type, floor, noise_variance
) -> BoundTerms | None:
    """The bound's terms for exemplar stacks on a grid, or None where none is finite.

    Parameters
    ----------
    means : array of shape (n_exemplars, n_states, D)
    covars : array of shape (n_exemplars, n_states, D, D), or (..., D) diagonal
    duration_support : bool array of shape (n_exemplars, n_states, max_duration)
        Which durations each exemplar allows.
    grid : RectilinearGrid
    covariance_type : {"full", "diag"}
    floor : float
        The covariance floor of :func:`~parametric_hmm.parametric.blending.blend_covariances`.
    noise_variance : float
        Tracker noise variance added to every covariance (data units squared).
    """
    n_exemplars, n_states, n_dims = means.shape
    if covariance_type != "full":  # diagonal: the same algebra on diagonal matrices
        covars = covars[..., None] * np.eye(n_dims)
    vertex_weights = _vertex_weights(grid, n_exemplars)  # (n_cells, 2^d, n_exemplars)
    vertex_means = np.einsum("cve,esd->scvd", vertex_weights, means)
    vertex_covars = np.einsum("ve,esij->svij", vertex_weights.reshape(-1, n_exemplars), covars)
    centre = grid.at_grid((np.array(grid.shape, dtype=float) - 1) / 2)
    # The grid centre's blend: weights >= 0, so no covariance guard acts on it.
    reference = np.tensordot(centre.weights, covars[centre.indices], axes=1)
    identity = np.eye(n_dims)
    whitening = np.zeros((n_states, n_dims, n_dims))
    log_dets = np.empty(n_states)
    for s in range(n_states):
        smallest = np.linalg.eigvalsh(vertex_covars[s])[:, 0].min()
        if not smallest > 0:
            return None
        if smallest <= floor:  # the guard may act: drop the Mahalanobis term
            log_dets[s] = n_dims * np.log(smallest + noise_variance)
            continue
        inverse_root = np.linalg.inv(np.linalg.cholesky(reference[s]))
        relative = np.linalg.eigvalsh(inverse_root @ vertex_covars[s] @ inverse_root.T)
        low, high = relative[:, 0].min(), relative[:, -1].max()
        log_dets[s] = np.linalg.slogdet(low * reference[s] + noise_variance * identity)[1]
        metric = high * reference[s] + noise_variance * identity
        whitening[s] = np.linalg.inv(np.linalg.cholesky(metric))
    whitened = np.einsum("sij,scvj->scvi", whitening, vertex_means)
    offsets = whitened[:, :, 0]  # (n_states, n_cells, D)
    # Orthonormal bases of the spans of each cell's vertex means about its first one.
    differences = np.swapaxes(whitened[:, :, 1:] - offsets[:, :, None], -1, -2)
    bases = np.swapaxes(np.linalg.qr(differences)[0], -1, -2)  # (n_states, n_cells, k, D)
    rows = np.concatenate(
        [
            whitening,
            offsets @ whitening,
            bases.reshape(n_states, -1, n_dims) @ whitening,
        ],
        axis=1,
    ).reshape(-1, n_dims)
    projected_offsets = np.einsum("sckd,scd->sck", bases, offsets).reshape(n_states, -1)
    constants = -0.5 * (n_dims * np.log(2 * np.pi) + log_dets)
    allowed = np.any(duration_support, axis=0)
    log_durations = np.where(allowed, 0.0, NEG_INF)
    return BoundTerms(rows, np.sum(offsets**2, axis=2), projected_offsets, constants, log_durations)


def _vertex_weights(grid, n_exemplars):
    """(n_cells, 2^d, n_exemplars) blend weights at the corners of every cell's box."""
    rows = []
    for cell in itertools.product(*(range(n - 1) for n in grid.shape)):
        cell = np.array(cell)
        lower, upper = grid.cell_box(cell)
        corners = []
        for offset in itertools.product((0, 1), repeat=grid.n_dims):
            interp = grid.at_grid(np.where(np.array(offset) == 1, upper, lower), cell)
            dense = np.zeros(n_exemplars)
            dense[interp.indices] = interp.weights
            corners.append(dense)
        rows.append(corners)
    return np.array(rows)


def log_likelihood_bound(terms: BoundTerms | None, X: np.ndarray, complete: bool) -> float:
    """Upper bound on ``max_g log P(X | model_at(g))`` over the grid (see the module docstring).

    Parameters
    ----------
    terms : BoundTerms or None
        From :func:`bound_terms`; ``None`` gives ``inf``.
    X : array of shape (n_frames, D)
        Time-normalised, as the search sees it.
    complete : bool
        ``False``: the prefix likelihood (any state at the last frame).
    """
    if terms is None:
        return np.inf
    first, last = occupied_frames(terms.log_durations, len(X), complete)
    emission_bounds = _emission_bounds(
        np.ascontiguousarray(X, dtype=float),
        terms.rows,
        terms.offset_squares,
        terms.projected_offsets,
        terms.constants,
        first,
        last,
    )
    return float(_best_path(emission_bounds, terms.log_durations, complete, first, last))


@compile_kernel(fastmath=_FAST)  # reassociated sums: SIMD dot products
def _emission_bounds(X, rows, offset_squares, projected_offsets, constants, first, last):
    """(n_frames, n_states) bounds on the log emission densities (see :class:`BoundTerms`).

    Only on the frames each state can occupy (``first``..``last``, a few
    per state), -inf elsewhere; so the rows' products with the frames are
    formed here rather than by one BLAS product over every frame.
    """
    n_states, n_cells = offset_squares.shape
    n_directions = projected_offsets.shape[1] // n_cells
    n_rows = rows.shape[0] // n_states
    n_dims = X.shape[1]
    products = np.empty(n_rows)
    bounds = np.full((X.shape[0], n_states), NEG_INF)
    for s in range(n_states):
        base = s * n_rows
        for t in range(first[s], last[s] + 1):
            for r in range(n_rows):
                total = 0.0
                for k in range(n_dims):
                    total += rows[base + r, k] * X[t, k]
                products[r] = total
            squared = 0.0
            for k in range(n_dims):
                squared += products[k] ** 2
            nearest = np.inf
            for c in range(n_cells):
                residual = squared - 2.0 * products[n_dims + c] + offset_squares[s, c]
                for j in range(n_directions):
                    along = products[n_dims + n_cells + c * n_directions + j]
                    along -= projected_offsets[s, c * n_directions + j]
                    residual -= along * along
                nearest = min(nearest, residual)
            bounds[t, s] = constants[s] - 0.5 * max(nearest, 0.0)  # rounding may dip below 0
    return bounds


@compile_kernel
def _best_path(values, log_durations, complete, first, last):
    """max over paths of the summed per-frame values (n_frames, n_states).

    The chain's paths: state 0 entered at frame 0, every state in turn for a
    duration ``log_durations`` allows, ending with the last state at the
    last frame (complete) or in any state, for any number of frames up to
    its longest duration, at the last frame (prefix). ``first``..``last``
    are the frames each state can occupy (:func:`occupied_frames`).
    """
    n_frames, n_states = values.shape
    max_duration = log_durations.shape[1]
    ends = np.full((n_frames, n_states), NEG_INF)  # best with state i ending at frame t
    best = NEG_INF
    for i in range(n_states):
        longest = 0
        for d in range(1, max_duration + 1):
            if log_durations[i, d - 1] == 0.0:
                longest = d
        for t in range(first[i], last[i] + 1):
            segment = 0.0
            for d in range(1, min(max_duration, t + 1) + 1):
                start = t - d + 1
                segment += values[start, i]
                if segment == NEG_INF:
                    break  # the segment left the state's frames
                if start == 0:
                    previous = 0.0 if i == 0 else NEG_INF
                else:
                    previous = ends[start - 1, i - 1] if i > 0 else NEG_INF
                if previous == NEG_INF:
                    continue
                if log_durations[i, d - 1] == 0.0 and previous + segment > ends[t, i]:
                    ends[t, i] = previous + segment
                if not complete and t == n_frames - 1 and d <= longest:
                    best = max(best, previous + segment)  # still under way at the end
    if complete:
        return ends[n_frames - 1, n_states - 1]
    return best
