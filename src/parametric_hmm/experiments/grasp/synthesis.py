"""Synthesis of an unseen size: trained on S and L, the M reach compared with real M reaches.

In a body frame: the wrist and the thumb, index and middle tips relative to
the right shoulder, in shoulder widths (the trial's median shoulder width),
so people of every size and place in the image share one frame. Per fold, a
ParametricHMM over the edge is fitted on the training people's S and L
trials and synthesizes M (0.055 m); it is scored by eq. 3
(:func:`~parametric_hmm.evaluation.synthesis_error`, shoulder widths)
against the average (:func:`~parametric_hmm.evaluation.average_movement`)
of each held-out person's real M trials, beside two baselines: the
time-normalised average of the S and L trials, and the nearest exemplar
(L: 0.075 m is nearer 0.055 m than 0.025 m).
"""

from __future__ import annotations

import warnings

import numpy as np

from parametric_hmm.datasets import MovementSet
from parametric_hmm.evaluation import average_movement, synthesis_error
from parametric_hmm.exceptions import ConvergenceWarning
from parametric_hmm.features import BodyScale, FeaturePipeline, Positions, Relative
from parametric_hmm.parametric.model import ParametricHMM
from parametric_hmm.preprocessing import resample

from .methods import INDEX, MIDDLE, THUMB

__all__ = ["BODY_POINTS", "run_synthesis"]

BODY_POINTS = ("RWrist", THUMB, INDEX, MIDDLE)
"""The points synthesized."""

_FRAMES = 30
_OPTIONS = dict(n_states=8, min_duration=1, max_duration=10, n_samples=_FRAMES, n_iter=30)


def _body(data) -> list:
    steps = [Relative("RShoulder"), BodyScale("RShoulder", "LShoulder"), Positions(BODY_POINTS)]
    pipeline = FeaturePipeline(steps).fit(data.movements)
    return [pipeline.transform(X) for X in data.movements.sequences]


def _mean(sequences) -> np.ndarray:
    return np.mean([resample(X, _FRAMES) for X in sequences], axis=0)


def run_synthesis(data, folds) -> dict:
    """The ``synthesis`` entry of ``results.json``: eq. 3 errors per held-out person and mean."""
    body = _body(data)
    per_participant = {}
    for fold in folds:
        train = [k for k in fold.train if data.sizes[k] in ("S", "L")]
        sizes = data.movements.settings[train]
        subset = MovementSet(
            [body[k] for k in train], ["grasp"] * len(train), sizes, data.movements.rate,
            point_names=list(BODY_POINTS), point_dim=2,
        )  # fmt: skip
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            model = ParametricHMM(**_OPTIONS).fit(subset)
        small = _mean([body[k] for k in train if data.sizes[k] == "S"])
        large = _mean([body[k] for k in train if data.sizes[k] == "L"])
        candidates = {
            "phmm": model.synthesize(np.array([0.055]), rate=data.movements.rate),
            "average_s_l": (small + large) / 2,
            "nearest_exemplar": large,
        }
        for person in dict.fromkeys(data.participants[fold.test]):
            real = [body[k] for k in fold.test
                    if data.participants[k] == person and data.sizes[k] == "M"]  # fmt: skip
            if len(real) < 2:
                continue
            reference = average_movement(real, n_states=_FRAMES // 2)
            per_participant[str(person)] = {
                name: round(float(synthesis_error(Y, reference, point_dim=2).rms), 4)
                for name, Y in candidates.items()
            }
    mean = {
        name: round(float(np.mean([e[name] for e in per_participant.values()])), 4)
        for name in ("phmm", "average_s_l", "nearest_exemplar")
    } if per_participant else {}  # fmt: skip
    return {
        "frame": "wrist, thumb, index and middle tips relative to the right shoulder, in "
        "shoulder widths; trained on S and L, synthesized and scored at M (eq. 3, RMS)",
        "units": "shoulder widths",
        "per_participant": per_participant,
        "mean": mean,
    }
