"""Ray geometry of pointing: re-anchored eye-fingertip rays and a person's calibration map.

:func:`reanchored_rays` follows each eye-fingertip ray for a distance and
returns its direction seen from a reference eye (the feature of
:mod:`.features`); :func:`ray_rotation` and :func:`ray_map` fit the rotation
or linear map that turns a person's pointing directions onto the directions
of the targets (their calibration); :func:`unsupervised_map` fits either
without knowing the targets.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ray_map", "ray_rotation", "reanchored_rays", "unsupervised_map"]


def unit_vectors(vectors, name):
    """``vectors`` (shape (..., 3)) divided by their lengths; a ValueError naming a zero one."""
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    if np.any(norms == 0):
        raise ValueError(f"{name} has zero length in some frame: the two points coincide.")
    return vectors / norms


def reanchored_rays(eye, finger, reference_eye, distance, correction=None):
    """Directions of the eye-fingertip rays seen from a reference eye.

    Each ray from ``eye`` through ``finger`` (its unit direction mapped by
    ``correction`` and normalised again first, if given) is followed for
    ``distance`` metres; the result is the unit direction from
    ``reference_eye`` to that point.

    Parameters
    ----------
    eye, finger : arrays of shape (n_frames, 3), metres
    reference_eye : array of shape (3,), metres
    distance : float, metres (> 0)
    correction : array of shape (3, 3) or None
        A linear map applied to the eye-fingertip direction (a person's
        calibration, :func:`ray_map` or :func:`ray_rotation`).

    Returns
    -------
    array of shape (n_frames, 3)
        Unit vectors.
    """
    eye = np.asarray(eye, dtype=float)
    finger = np.asarray(finger, dtype=float)
    if eye.shape != finger.shape or eye.shape[-1] != 3:
        raise ValueError(
            f"eye and finger must both have shape (n_frames, 3), got {eye.shape} and "
            f"{finger.shape}."
        )
    if not distance > 0:
        raise ValueError(f"distance must be a positive length in metres, got {distance!r}.")
    direction = unit_vectors(finger - eye, "the eye-fingertip ray")
    if correction is not None:
        direction = unit_vectors(
            direction @ np.asarray(correction, dtype=float).T, "the corrected eye-fingertip ray"
        )
    ahead = eye + distance * direction
    return unit_vectors(ahead - np.asarray(reference_eye, dtype=float), "the re-anchored ray")


def _check_direction_pairs(directions, target_directions):
    d = np.asarray(directions, dtype=float)
    t = np.asarray(target_directions, dtype=float)
    if d.shape != t.shape or d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(
            "directions and target_directions must both have shape (n, 3), got "
            f"{d.shape} and {t.shape}."
        )
    return unit_vectors(d, "a pointing direction"), unit_vectors(t, "a target direction")


def _trimmed_fit(solve, directions, target_directions, trim):
    """``solve(d, t)``, refitted once without the pairs beyond ``trim`` median angles."""
    d, t = _check_direction_pairs(directions, target_directions)
    fitted = solve(d, t)
    turned = d @ fitted.T
    cosines = np.sum(turned * t, axis=1) / np.linalg.norm(turned, axis=1)
    angles = np.arccos(np.clip(cosines, -1.0, 1.0))
    keep = angles <= trim * np.median(angles)
    if keep.sum() < len(d):
        try:
            return solve(d[keep], t[keep])
        except ValueError:  # too few pairs left for the refit: keep the first fit
            return fitted
    return fitted


def ray_rotation(directions, target_directions, *, trim=3.0):
    """The rotation that best turns pointing directions onto target directions.

    Solves Wahba's problem: the rotation Q minimising
    ``sum_i |Q d_i - t_i|^2`` is ``U diag(1, 1, det(U V^T)) V^T`` from the
    singular value decomposition ``U S V^T`` of ``sum_i t_i d_i^T`` (the
    determinant keeps it a proper rotation, never a reflection). For
    robustness against trials where the person pointed elsewhere, it is
    refitted once without the pairs whose angle after the first fit exceeds
    ``trim`` times the median angle.

    Parameters
    ----------
    directions, target_directions : arrays of shape (n, 3)
        Unit vectors: where a person pointed (eye to fingertip) and where
        the targets were (eye to target), n >= 2.
    trim : float
        Outlier threshold, in multiples of the median residual angle.

    Returns
    -------
    array of shape (3, 3)
    """

    def solve(d, t):
        if len(d) < 2:
            raise ValueError(f"a ray rotation needs at least two pointing trials, got {len(d)}.")
        u, singular, vt = np.linalg.svd(t.T @ d)
        # A rotation needs two independent directions: the second singular
        # value is ~0 when every direction is the same.
        if singular[1] < 1e-6 * max(singular[0], 1e-300):
            raise ValueError(
                "a ray rotation needs pointing at two or more targets in different "
                "directions; these all lie along one line."
            )
        flip = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
        return u @ flip @ vt

    return _trimmed_fit(solve, directions, target_directions, trim)


def ray_map(directions, target_directions, *, trim=3.0):
    """The linear map that best takes pointing directions to target directions.

    The least-squares M minimising ``sum_i |M d_i - t_i|^2`` (an SVD-based
    solve, no normal equations), refitted once without outliers as in
    :func:`ray_rotation`. Unlike a rotation it also captures a gain: a
    person who over-rotates toward both sides (points 10 degrees too far
    left on the left and 8 too far right on the right). Least squares on
    unit vectors also fits their lengths, so a strong gain is recovered
    slightly blurred (a 15 % gain: directions off by up to 1.6 degrees on
    synthetic rays, against a few degrees of personal bias). Nine unknowns: it
    needs three or more pointing directions not in one plane; with barely
    more trials than that, :func:`ray_rotation` (three unknowns) is safer.

    Parameters
    ----------
    directions, target_directions, trim
        As for :func:`ray_rotation`, with n >= 3.

    Returns
    -------
    array of shape (3, 3)
    """

    def solve(d, t):
        if len(d) < 3:
            raise ValueError(f"a ray map needs at least three pointing trials, got {len(d)}.")
        solution, _, rank, _ = np.linalg.lstsq(d, t, rcond=1e-6)
        if rank < 3:
            raise ValueError(
                "a ray map needs pointing directions that are not all in one plane; use "
                "calibration='rotation' for these trials."
            )
        return solution.T

    return _trimmed_fit(solve, directions, target_directions, trim)


def unsupervised_map(
    eyes, directions, targets, *, form="rotation", centre=None, prior=1.0, posterior=None, n_iter=10
):
    """A person's ray map fitted without labels, by EM over the unknown targets.

    Model: the person's pointing direction ``d_i``, mapped by M, points at
    one of the candidate targets, with a von Mises-Fisher spread around
    the direction ``t_im`` from their eye to target m. E step: each
    movement's posterior ``w_im`` over the targets (``posterior(M)``, by
    default all weight on the target nearest in angle to ``M d_i``). M
    step: the map minimising ``sum_im w_im |M d_i - t_im|^2`` plus
    ``prior`` pseudo-movements along each axis that point where ``centre``
    sends that axis (a Gaussian prior centred on ``centre``), so that a
    handful of movements cannot move it far:

    * ``form="rotation"``: a weighted Wahba problem, the rotation from the
      SVD of ``sum_im w_im t_im d_i^T + prior * centre``;
    * ``form="linear"``: a general linear map (also a gain, as in MLLR),
      ``(sum_im w_im t_im d_i^T + prior * centre) (sum_i d_i d_i^T + prior * I)^-1``.

    Starts at ``centre``; stops when the posteriors repeat.

    Parameters
    ----------
    eyes, directions : arrays of shape (n, 3)
        The eye (metres) and the unit pointing direction of each movement.
    targets : array of shape (m, 3), metres
        The candidate targets.
    form : {"rotation", "linear"}
    centre : array of shape (3, 3) or None
        Where the prior is centred and EM starts (e.g. the map of the
        average training person, :func:`ray_map`); ``None``: the identity.
    prior : float (>= 0)
        Weight of the prior, in movements (> 0 for ``"linear"`` with fewer
        than three movements).
    posterior : callable or None
        ``posterior(M) -> array of shape (n, m)``, each row summing to 1:
        the E step of a richer model (e.g. a PHMM's likelihoods).
    n_iter : int
        Most EM iterations.

    Returns
    -------
    array of shape (3, 3)
        The map; ``centre`` when ``directions`` is empty.
    """
    if form not in ("rotation", "linear"):
        raise ValueError(f"form must be 'rotation' or 'linear', got {form!r}.")
    eyes = np.asarray(eyes, dtype=float).reshape(-1, 3)
    d = unit_vectors(np.asarray(directions, dtype=float).reshape(-1, 3), "a pointing direction")
    to_targets = unit_vectors(
        np.asarray(targets, dtype=float)[None] - eyes[:, None], "a target direction"
    )
    centre = np.eye(3) if centre is None else np.asarray(centre, dtype=float)
    mapping = centre.copy()
    last = None
    for _ in range(n_iter):
        if posterior is None:
            cosines = np.einsum("nmk,nk->nm", to_targets, d @ mapping.T)
            weights = np.zeros_like(cosines)
            weights[np.arange(len(d)), np.argmax(cosines, axis=1)] = 1.0
        else:
            weights = np.asarray(posterior(mapping), dtype=float)
        if last is not None and np.allclose(weights, last, atol=1e-6):
            break
        last = weights
        expected = np.einsum("nm,nmk->nk", weights, to_targets)
        moments = expected.T @ d + prior * centre
        if form == "linear":
            mapping = np.linalg.solve((d.T @ d + prior * np.eye(3)).T, moments.T).T
        else:
            u, _, vt = np.linalg.svd(moments)
            mapping = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    return mapping
