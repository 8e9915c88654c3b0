"""Target predictors for the pointing benchmark: the interface and the baselines.

A method is fitted on training trials (a :class:`MovementSet` of the VR
pointing layout) plus what is known of every participant before any labelled
trial (their calibration frames and body measurements), and predicts one 3-D
position per trial; the predicted class is the nearest target. Methods with
``predicts_early = True`` also predict from an unfinished movement
(``complete=False``, the first frames of a trial).

Baselines here: :class:`HeadFingerRay` (no learning), :class:`NearestPosture`
(1-NN on the final 21-D posture), :class:`FinalFrameSVM` (an RBF support
vector machine on the final frame, as the thesis did), :class:`DefaultPHMM`
(the library's defaults on raw positions: what a new user gets).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import numpy as np

from parametric_hmm import ParametricHMM
from parametric_hmm.datasets import MovementSet, VRPointingParticipant
from parametric_hmm.experiments.pointing.pipeline import PointingRecognizer

__all__ = [
    "DefaultPHMM",
    "FinalFrameSVM",
    "HeadFingerRay",
    "NearestPosture",
    "PersonalPointingPipeline",
    "PointingMethod",
    "PointingPipeline",
    "distinct_targets",
    "nearest_target",
    "nearest_target_to_ray",
]


class PointingMethod:
    """Interface of a target predictor (subclass it, or duck-type it).

    Attributes
    ----------
    predicts_early : bool
        Whether :meth:`predict` accepts an unfinished movement
        (``complete=False``).
    adapts : bool
        Whether the method has ``adapt(sequences, person)``: a copy adapted
        to one person from their unlabelled complete movements.
    """

    predicts_early: bool = False
    adapts: bool = False

    def fit(
        self, train: MovementSet, people: Mapping[str, VRPointingParticipant]
    ) -> PointingMethod:
        """Learn from the training trials; ``people`` holds every participant, test ones too.

        Parameters
        ----------
        train : MovementSet
            Training trials, (T_k, 21) positions in metres, ``parameters`` the
            targets (K, 3), ``subjects`` the participant ids.
        people : mapping of str to VRPointingParticipant
            Calibration frames and body measurements of every participant.
        """
        raise NotImplementedError

    def predict(
        self, X: np.ndarray, person: VRPointingParticipant, *, complete: bool = True
    ) -> np.ndarray:
        """The predicted target position of one trial, array of shape (3,), metres.

        Parameters
        ----------
        X : array of shape (n_frames, 21)
            The trial (or its first frames, with ``complete=False``).
        person : VRPointingParticipant
            Who performed it (calibration and measurements only).
        complete : bool
            Whether X is the whole movement.
        """
        raise NotImplementedError


# ------------------------------------------------------------------- helpers


def distinct_targets(parameters: np.ndarray) -> np.ndarray:
    """The distinct rows of (K, 3) targets, array of shape (n, 3)."""
    return np.unique(np.asarray(parameters, dtype=float), axis=0)


def nearest_target(positions: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Index of the target nearest to each position: (n, 3), (m, 3) -> int (n,)."""
    positions = np.atleast_2d(positions)
    distances = np.linalg.norm(positions[:, None, :] - targets[None, :, :], axis=2)
    return np.argmin(distances, axis=1)


def nearest_target_to_ray(origin: np.ndarray, through: np.ndarray, targets: np.ndarray) -> int:
    """Index of the target nearest to the ray from ``origin`` through ``through``.

    Distance to a ray: to its closest point, or to ``origin`` for targets
    behind it. All (3,) / (m, 3), metres.
    """
    direction = through - origin
    length = np.linalg.norm(direction)
    if length == 0:
        raise ValueError("the ray's two points coincide; it has no direction")
    direction = direction / length
    offsets = targets - origin
    along = np.maximum(offsets @ direction, 0.0)
    distances = np.linalg.norm(offsets - along[:, None] * direction, axis=1)
    return int(np.argmin(distances))


# ---------------------------------------------------------------- baselines


class HeadFingerRay(PointingMethod):
    """The ray from the headset through the index finger, at the last frame seen.

    No learning: only the training targets are read (the candidate set).
    """

    predicts_early = True

    def fit(self, train, people):
        self.targets_ = distinct_targets(train.settings)
        self.head_ = train.point_columns("headset")
        self.finger_ = train.point_columns("index_finger")
        return self

    def predict(self, X, person, *, complete=True):
        last = np.asarray(X)[-1]
        return self.targets_[
            nearest_target_to_ray(last[self.head_], last[self.finger_], self.targets_)
        ]


class NearestPosture(PointingMethod):
    """1-nearest-neighbour on the final posture (all 21 coordinates, world frame)."""

    predicts_early = True

    def fit(self, train, people):
        self.postures_ = np.array([X[-1] for X in train])
        self.targets_ = np.array(train.settings)
        return self

    def predict(self, X, person, *, complete=True):
        distances = np.linalg.norm(self.postures_ - np.asarray(X)[-1], axis=1)
        return self.targets_[int(np.argmin(distances))]


class FinalFrameSVM(PointingMethod):
    """An RBF support vector classifier on the final frame's 21 coordinates.

    Standardised features, one class per target (scikit-learn, ``bench``
    extra). The predicted position is the predicted class's target.

    Parameters
    ----------
    C : float
        Regularisation of the SVC.
    gamma : float or "scale"
        RBF width of the SVC.
    """

    predicts_early = True

    def __init__(self, *, C: float = 10.0, gamma="scale"):
        self.C = C
        self.gamma = gamma

    def fit(self, train, people):
        try:
            from sklearn.pipeline import make_pipeline
            from sklearn.preprocessing import StandardScaler
            from sklearn.svm import SVC
        except ImportError:
            raise ImportError(
                'the SVM baseline needs scikit-learn: pip install "parametric-hmm[bench]"'
            ) from None
        self.targets_ = distinct_targets(train.settings)
        classes = nearest_target(train.settings, self.targets_)
        features = np.array([X[-1] for X in train])
        self.classifier_ = make_pipeline(StandardScaler(), SVC(C=self.C, gamma=self.gamma))
        self.classifier_.fit(features, classes)
        return self

    def predict(self, X, person, *, complete=True):
        label = self.classifier_.predict(np.asarray(X)[-1:])[0]
        return self.targets_[int(label)]


class DefaultPHMM(PointingMethod):
    """The library's :class:`ParametricHMM` with its defaults on raw world positions.

    What a new user gets without any pointing-specific preprocessing; the
    estimate of the setting is the predicted position. Options are passed to
    :class:`ParametricHMM`. Early prediction is ``estimate(X, complete=False)``
    (the prefix likelihood of an unfinished movement).
    """

    predicts_early = True

    def __init__(self, **options):
        self.options = options

    def fit(self, train, people):
        self.model_ = ParametricHMM(**self.options).fit(train)
        return self

    def predict(self, X, person, *, complete=True):
        estimate = self.model_.estimate(X, complete=complete)
        return np.asarray(estimate.setting, dtype=float)


class PointingPipeline(PointingMethod):
    """The pointing pipeline: :class:`.pipeline.PointingRecognizer` as a benchmark method.

    A PHMM over the target grid on features that carry across people (see
    :mod:`parametric_hmm.experiments.pointing.features`); options are passed to the recognizer.
    """

    predicts_early = True
    adapts = True

    def __init__(self, **options):
        self.options = options

    def fit(self, train, people):
        self.recognizer_ = PointingRecognizer(**self.options).fit(train)
        return self

    def predict(self, X, person, *, complete=True):
        return np.asarray(self.recognizer_.predict(X, complete=complete), dtype=float)

    def adapt(self, sequences, person):
        """A copy adapted to one person's unlabelled movements (``PointingRecognizer.adapt``)."""
        adapted = copy.copy(self)
        adapted.recognizer_ = self.recognizer_.adapt(sequences)
        return adapted


class PersonalPointingPipeline(PointingPipeline):
    """The pointing pipeline with each person's own calibration.

    Tells the recognizer who performs each test trial: a person who has
    labelled trials in the training set (the people-mixed protocol) gets
    the ray correction learnt from them (``PointingRecognizer.predict(...,
    subject=...)``); a new person (leave-one-participant-out) gets exactly
    the plain pipeline's estimate.
    """

    def predict(self, X, person, *, complete=True):
        estimate = self.recognizer_.predict(X, complete=complete, subject=person.id)
        return np.asarray(estimate, dtype=float)
