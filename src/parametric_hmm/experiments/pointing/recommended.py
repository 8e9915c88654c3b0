"""The recommended pointing predictor: posture regression mid-movement, the PHMM at the end.

:class:`PointingPredictor` answers an unfinished movement with a
:class:`~.peers.PostureRegressor` (the direction of the target from the eye
from the posture at that moment) and a complete one with the PHMM pipeline
(:class:`~.pipeline.PointingRecognizer`); :meth:`PointingPredictor.adapt`
adapts both to a new person from unlabelled movements (the recognizer's
ray correction fitted by EM, also applied to the regressor's directions).
"""

from __future__ import annotations

import copy

import numpy as np

from .methods import PointingMethod, PointingPipeline, nearest_target_to_ray
from .peers import PostureRegressor

__all__ = ["EARLY_DIRECTIONS", "PointingPredictor"]

EARLY_DIRECTIONS = (
    ("headset", "index_finger"),
    ("forearm", "index_finger"),
    ("upper_arm", "forearm"),
)
"""Limb directions the regressor front end adds to the posture."""


class PointingPredictor(PointingMethod):
    """Posture regression for unfinished movements, the PHMM pipeline for complete ones.

    Parameters
    ----------
    early : mapping, optional
        Options of the :class:`~.peers.PostureRegressor` front end
        (default: the limb directions :data:`EARLY_DIRECTIONS`).
    **options
        Options of the :class:`~.pipeline.PointingRecognizer`.
    """

    predicts_early = True
    adapts = True

    def __init__(self, *, early=None, **options):
        self.early = {"directions": EARLY_DIRECTIONS, **dict(early or {})}
        self.options = options

    def fit(self, train, people):
        self.pipeline_ = PointingPipeline(**self.options).fit(train, people)
        self.regressor_ = PostureRegressor(**self.early).fit(train, people)
        return self

    def predict(self, X, person, *, complete=True):
        if complete:
            return self.pipeline_.predict(X, person)
        regressor = self.regressor_
        eye = np.asarray(X, dtype=float)[-1, regressor.eye_]
        direction = regressor.direction(X, complete)
        adaptation = self.pipeline_.recognizer_.adaptation_
        if adaptation is not None:
            direction = adaptation @ direction
        targets = regressor.targets_
        return targets[nearest_target_to_ray(eye, eye + direction, targets)]

    def adapt(self, sequences, person):
        """A copy adapted to one person's unlabelled complete movements.

        The recognizer's ray correction (``PointingRecognizer.adapt``, a
        3x3 map) also maps the regressor's predicted directions.
        """
        adapted = copy.copy(self)
        adapted.pipeline_ = self.pipeline_.adapt(sequences, person)
        return adapted
