"""Synthesis of pointing for new people: PHMMs over the target grid against recorded trials.

For a fold (training and test participants), two PHMMs are trained on the
training participants' trials: ``3x3x3`` over all 27 targets and ``2x2x2``
over the 8 corner targets only. Each synthesizes the pointing at every
target it is scored on (all 27 for ``3x3x3``; the 19 targets that are not
corners, i.e. interpolated, for ``2x2x2``); the result is compared with the
average movement (:func:`~parametric_hmm.evaluation.average_movement`) of
every test participant's trials at that target by the paper's eq. 3 error
(:func:`~parametric_hmm.evaluation.synthesis_error`, metres, all 7 points).

Movements are modelled in a body-centred frame (:func:`to_body`): the
origin between the shoulders in the person's first calibration posture (arm
down), lengths divided by the person's height relative to 1.75 m; the
synthesis is mapped back into the test person's world frame with their own
calibration and height (a deployed system has both), so errors are in the
capture's frame.

Baselines from the same training trials, in the same frame: the trilinear
blend of the exemplars' time-normalised mean movements (``blend``), and the
mean movement of the exemplar nearest to the target (``nearest``).
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from parametric_hmm import ConvergenceWarning, ParametricHMM
from parametric_hmm.datasets import MovementSet, VRPointingParticipant, resample
from parametric_hmm.evaluation import average_movement, synthesis_error
from parametric_hmm.layouts.grid import RectilinearGrid

from .protocols import PointingData

__all__ = [
    "BODY_HEIGHT",
    "MEAN_SAMPLES",
    "SynthesisFold",
    "corner_targets",
    "from_body",
    "run_synthesis_fold",
    "to_body",
]

BODY_HEIGHT = 1.75
"""Height (m) of the body-centred frame's reference person."""

MEAN_SAMPLES = 100
"""Frames of the time-normalised trials averaged into an exemplar's mean movement."""


class SynthesisFold(NamedTuple):
    """Eq. 3 errors (metres) of one fold: model -> method -> (n_test_people, n_targets)."""

    targets: dict
    """model -> (n_targets, 3) targets scored."""
    errors: dict
    """model -> {"phmm", "blend", "nearest"} -> array (n_people, n_targets), metres."""
    examples: dict
    """model -> {"target", "participant", "phmm", "blend", "recorded"}: one held-out target's
    synthesis and the test person's trials (world frame), for a figure."""


# ------------------------------------------------------------------- frames


def _frame(person: VRPointingParticipant) -> tuple[np.ndarray, float]:
    columns = person.calibration[0].reshape(-1, 3)
    origin = 0.5 * (columns[4] + columns[6])  # right and left shoulder, arm down
    return origin, person.measurements["height"] / BODY_HEIGHT


def to_body(X: np.ndarray, person: VRPointingParticipant) -> np.ndarray:
    """World positions (T, 21) -> the person's body-centred, height-scaled frame."""
    origin, scale = _frame(person)
    return (np.asarray(X, dtype=float) - np.tile(origin, 7)) / scale


def from_body(Y: np.ndarray, person: VRPointingParticipant) -> np.ndarray:
    """Inverse of :func:`to_body`: body frame (T, 21) -> the person's world positions."""
    origin, scale = _frame(person)
    return np.asarray(Y, dtype=float) * scale + np.tile(origin, 7)


def corner_targets(targets: np.ndarray) -> np.ndarray:
    """Boolean mask of the targets at the corners of their bounding box, shape (n,)."""
    low, high = targets.min(axis=0), targets.max(axis=0)
    return np.all((targets == low) | (targets == high), axis=1)


# -------------------------------------------------------------------- a fold


def run_synthesis_fold(
    train: np.ndarray,
    test: np.ndarray,
    data: PointingData,
    *,
    phmm_options=None,
    n_states_reference: int = 40,
) -> SynthesisFold:
    """Train the 3x3x3 and 2x2x2 models on ``train``, score them on ``test``'s people.

    Parameters
    ----------
    train, test : array of int
        Indices into ``data.movements``; the test people's trials are only
        used as references.
    data : PointingData
    phmm_options : mapping, optional
        Options of both :class:`ParametricHMM` (default: the library's).
    n_states_reference : int
        States of the reference average movement. The paper's 80 states
        span 160 resampled frames; the trials here have about 80 frames at
        50 Hz, so 40 states keep the paper's two frames per state.

    Returns
    -------
    SynthesisFold
    """
    movements = data.movements
    body = _in_body_frame(movements[np.asarray(train)], data)
    targets = data.targets
    corners = corner_targets(targets)
    test_people = sorted(set(data.subjects[np.asarray(test)]), key=str)
    references = _references(movements[np.asarray(test)], targets, n_states_reference)
    models = {"3x3x3": (targets, targets), "2x2x2": (targets[corners], targets[~corners])}
    targets_scored, errors, examples = {}, {}, {}
    for name, (exemplars, scored) in models.items():
        keep = np.isin(_target_index(body.settings, targets), _target_index(exemplars, targets))
        subset = body[keep]
        with warnings.catch_warnings():
            # EM of the defaults may stop at n_iter (counted in methods.*.not_converged for
            # the recognition run); the synthesis is scored either way
            warnings.simplefilter("ignore", ConvergenceWarning)
            model = ParametricHMM(**dict(phmm_options or {})).fit(subset)
        means = _exemplar_means(subset, exemplars)
        grid = RectilinearGrid(exemplars, extrapolation=0.0)
        table = {
            key: np.full((len(test_people), len(scored)), np.nan)
            for key in ("phmm", "blend", "nearest")
        }
        for j, p in enumerate(scored):
            body_movements = {
                "phmm": model.synthesize(p, rate=movements.rate),
                "blend": _blend(means, grid.interpolate(p)),
                "nearest": _nearest(means, exemplars, p),
            }
            k = int(_target_index(p[None], targets)[0])
            for i, pid in enumerate(test_people):
                reference = references.get((pid, k))
                if reference is None:
                    continue
                for key, Y in body_movements.items():
                    world = from_body(Y, data.people[pid])
                    table[key][i, j] = synthesis_error(world, reference).rms
        targets_scored[name] = scored
        errors[name] = table
        examples[name] = _example(
            movements[np.asarray(test)], scored, model, means, grid, data, test_people[0]
        )
    return SynthesisFold(targets_scored, errors, examples)


def _in_body_frame(movements: MovementSet, data: PointingData) -> MovementSet:
    subjects = movements.subjects
    return MovementSet(
        [to_body(X, data.people[pid]) for X, pid in zip(movements, subjects, strict=True)],
        movements.labels,
        movements.settings,
        movements.rates,
        point_names=movements.point_names,
        subjects=subjects,
    )


def _target_index(positions: np.ndarray, targets: np.ndarray) -> np.ndarray:
    distances = np.linalg.norm(positions[:, None, :] - targets[None, :, :], axis=2)
    return np.argmin(distances, axis=1)


def _references(test: MovementSet, targets: np.ndarray, n_states: int) -> dict:
    """(participant, target index) -> average movement of their trials there (world frame)."""
    index = _target_index(test.settings, targets)
    subjects = np.array(test.subjects)
    references = {}
    for pid in sorted(set(subjects)):
        for k in range(len(targets)):
            rows = np.flatnonzero((subjects == pid) & (index == k))
            if len(rows) >= 2:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ConvergenceWarning)
                    references[(pid, k)] = average_movement(
                        [test[int(r)] for r in rows], n_states=n_states
                    )
    return references


def _exemplar_means(movements: MovementSet, exemplars: np.ndarray) -> list[tuple]:
    """(mean movement (MEAN_SAMPLES, D), mean length in frames) per exemplar."""
    index = _target_index(movements.settings, exemplars)
    means = []
    for k in range(len(exemplars)):
        rows = np.flatnonzero(index == k)
        stack = np.stack([resample(movements[int(r)], MEAN_SAMPLES) for r in rows])
        means.append((stack.mean(axis=0), float(np.mean(movements.lengths[rows]))))
    return means


def _blend(means: list[tuple], interpolation) -> np.ndarray:
    shape = sum(
        w * means[i][0] for i, w in zip(interpolation.indices, interpolation.weights, strict=True)
    )
    length = sum(
        w * means[i][1] for i, w in zip(interpolation.indices, interpolation.weights, strict=True)
    )
    return resample(shape, max(2, round(length)))


def _nearest(means: list[tuple], exemplars: np.ndarray, p: np.ndarray) -> np.ndarray:
    shape, length = means[int(np.argmin(np.linalg.norm(exemplars - p, axis=1)))]
    return resample(shape, max(2, round(length)))


def _example(test, scored, model, means, grid, data, pid) -> dict:
    """The scored target nearest the grid's centre, synthesized for one test person."""
    centre = scored.mean(axis=0)
    p = scored[int(np.argmin(np.linalg.norm(scored - centre, axis=1)))]
    person = data.people[pid]
    rows = [
        int(r)
        for r in np.flatnonzero(np.all(np.isclose(test.settings, p), axis=1))
        if test.subjects[int(r)] == pid
    ]
    return {
        "target": p,
        "participant": pid,
        "phmm": from_body(model.synthesize(p, rate=test.rate), person),
        "blend": from_body(_blend(means, grid.interpolate(p)), person),
        "recorded": [test[r] for r in rows],
    }
