"""The methods of the grasp benchmark: each predicts a cube edge (m) from a trial's first frames.

A method is fitted on the training trials (a MovementSet of reach windows
and their size letters) and :meth:`GraspMethod.predict` gets one trial cut
at a fraction of its reach, and nothing else. The published method's peers
(:class:`PerFractionTrees`) are the exception: one model per fraction, told
the fraction, as published (``told_fraction = True``). Methods that adapt to
a person (``adapts = True``) return an adapted copy from :meth:`adapt`.
"""

from __future__ import annotations

import copy

import numpy as np

from parametric_hmm.datasets.reach_to_grasp import REACH_TO_GRASP_EDGES
from parametric_hmm.features import (
    BodyScale,
    Distances,
    FeaturePipeline,
    PersonStandardise,
    Positions,
    Relative,
    Stack,
)
from parametric_hmm.hmm.model import LeftRightHMM
from parametric_hmm.parametric.model import ParametricHMM
from parametric_hmm.preprocessing import resample
from parametric_hmm.recognition import MovementRecognizer

from .data import FRACTIONS, SIZES, cut

__all__ = [
    "APERTURES",
    "HAND_WIDTH",
    "DTWNearest",
    "GraspMethod",
    "GraspPHMM",
    "MiniRocketSize",
    "PerFractionTrees",
    "SizeHMMs",
    "grasp_features",
]

THUMB, INDEX, MIDDLE = "RThumb4FingerTip", "RIndex4FingerTip", "RMiddle4FingerTip"
APERTURES = ((THUMB, INDEX), (THUMB, MIDDLE), (INDEX, MIDDLE))
"""The published method's grip apertures: thumb-index, thumb-middle, index-middle tips."""

TIPS = (THUMB, INDEX, MIDDLE, "RRing4FingerTip", "RPinky4FingerTip")
ALL_APERTURES = tuple((a, b) for k, a in enumerate(TIPS) for b in TIPS[k + 1 :])
"""The distances between every two of the five fingertips (10 pairs)."""

HAND_WIDTH = ("RThumb2Knuckles", "RMiddle1Knuckles")
"""The length across the palm the aperture ratios divide by: thumb MCP to middle-finger MCP."""


def grasp_features(
    *, person: bool = True, wrist: bool = True, apertures=ALL_APERTURES, ratios=APERTURES
) -> FeaturePipeline:
    """The grasp features: apertures (and the wrist) relative to the shoulder, in shoulder widths.

    Shoulder-relative and divided by the trial's median shoulder width (so
    the camera's distance and the person's place in the image cancel), with
    the ``ratios`` apertures also divided by :data:`HAND_WIDTH` in the same
    frame (no units; the foreshortening of the hand in the 2-D view
    cancels), then, with ``person``, standardised over each person's frames.
    """
    branches = [Distances(apertures)] + ([Distances(ratios, per=HAND_WIDTH)] if ratios else [])
    branches += [Positions(["RWrist"])] if wrist else []
    steps = [Relative("RShoulder"), BodyScale("RShoulder", "LShoulder"), Stack(branches)]
    return FeaturePipeline(steps + ([PersonStandardise()] if person else []))


class GraspMethod:
    """The interface of a benchmark method (the base class)."""

    estimates_edge = False
    """Whether :meth:`predict` estimates a continuous edge (else it returns a class's edge)."""
    adapts = False
    told_fraction = False

    def fit(self, movements, sizes) -> GraspMethod:
        """Fit on reach windows (MovementSet) and their size letters; returns ``self``."""
        raise NotImplementedError

    def predict(self, X) -> float:
        """The cube edge (m) of one cut trial, shape (n_frames, n_dims) raw pixels."""
        raise NotImplementedError

    def adapt(self, sequences) -> GraspMethod:
        """A copy adapted on a person's unlabelled trials."""
        raise TypeError(f"{type(self).__name__} does not adapt")


class _Recognizing(GraspMethod):
    @property
    def adapts(self):
        """Whether the features have a per-person state to adapt."""
        return self.person

    def adapt(self, sequences):
        adapted = copy.copy(self)
        adapted.recognizer_ = self.recognizer_.adapt(sequences)
        return adapted


class GraspPHMM(_Recognizing):
    """A ParametricHMM over the cube edge on :func:`grasp_features`; class = nearest size.

    Every cut trial is scored by its prefix likelihood (``complete=False``):
    the method is not told whether the reach is over.
    """

    estimates_edge = True

    def __init__(
        self, *, person=True, wrist=True, apertures=ALL_APERTURES, ratios=APERTURES, n_states=6,
        n_samples=30, n_iter=30,
    ):  # fmt: skip
        self.person, self.wrist, self.apertures, self.ratios = person, wrist, apertures, ratios
        self.options = dict(n_states=n_states, min_duration=1, max_duration=10,
                            n_samples=n_samples, n_iter=n_iter)  # fmt: skip

    def fit(self, movements, sizes):
        model = ParametricHMM(**self.options)
        features = grasp_features(
            person=self.person, wrist=self.wrist, apertures=self.apertures, ratios=self.ratios
        )
        self.recognizer_ = MovementRecognizer({"grasp": model}, features=features)
        self.recognizer_.fit(movements, ["grasp"] * len(movements))
        return self

    def predict(self, X):
        return float(self.recognizer_.recognize(X, complete=False).setting[0])


class SizeHMMs(_Recognizing):
    """One LeftRightHMM per size on :func:`grasp_features`; the likeliest size wins."""

    def __init__(self, *, person=True, wrist=True, n_states=6, n_iter=30):
        self.person, self.wrist = person, wrist
        self.options = dict(n_states=n_states, min_duration=1, max_duration=10, n_iter=n_iter)

    def fit(self, movements, sizes):
        models = {size: LeftRightHMM(**self.options) for size in SIZES}
        features = grasp_features(person=self.person, wrist=self.wrist)
        self.recognizer_ = MovementRecognizer(models, features=features)
        self.recognizer_.fit(movements, list(sizes))
        return self

    def predict(self, X):
        return REACH_TO_GRASP_EDGES[self.recognizer_.recognize(X, complete=False).label]


def _apertures(names, X, *, wrist):
    """The published kinematic features of one cut trial: apertures (and wrist), 10 samples."""
    points = X.reshape(len(X), -1, 2)
    columns = [
        np.linalg.norm(points[:, names.index(a)] - points[:, names.index(b)], axis=1)
        for a, b in APERTURES
    ]
    if wrist:
        columns += [points[:, names.index("RWrist"), 0], points[:, names.index("RWrist"), 1]]
    return resample(np.column_stack(columns), 10).ravel()


class PerFractionTrees(GraspMethod):
    """The published method re-run: Extra Trees on apertures (and wrist), one model per fraction.

    As published, it is trained on the training trials cut at each fraction
    and told the fraction of a test trial (``told_fraction``).
    """

    told_fraction = True

    def __init__(self, *, wrist=False, n_estimators=200, seed=0):
        self.wrist, self.n_estimators, self.seed = wrist, n_estimators, seed

    def fit(self, movements, sizes):
        from sklearn.ensemble import ExtraTreesClassifier

        self.names_ = list(movements.point_names)
        self.models_ = {}
        for fraction in FRACTIONS:
            rows = [_apertures(self.names_, cut(X, fraction), wrist=self.wrist)
                    for X in movements.sequences]  # fmt: skip
            model = ExtraTreesClassifier(n_estimators=self.n_estimators, random_state=self.seed)
            self.models_[fraction] = model.fit(np.array(rows), list(sizes))
        return self

    def predict(self, X, fraction):
        row = _apertures(self.names_, X, wrist=self.wrist)[None]
        return REACH_TO_GRASP_EDGES[str(self.models_[fraction].predict(row)[0])]


class _OnFeatures(GraspMethod):
    """Shared set-up: the sequence-only grasp features, standardised over the training frames."""

    def _fit_features(self, movements):
        self.features_ = grasp_features(person=False).fit(movements)
        frames = np.vstack([self.features_.transform(X) for X in movements.sequences])
        self.mean_, self.std_ = frames.mean(axis=0), frames.std(axis=0)

    def _features(self, X):
        return (self.features_.transform(X) - self.mean_) / self.std_


class MiniRocketSize(_OnFeatures):
    """MiniRocket (aeon) with a ridge classifier on the grasp features, resampled to 32 frames.

    Trained on the training trials cut at every fraction (it is not told
    the fraction of a test trial).
    """

    def __init__(self, *, seed=0):
        self.seed = seed

    def fit(self, movements, sizes):
        from aeon.classification.convolution_based import MiniRocketClassifier

        self._fit_features(movements)
        rows, labels = [], []
        for X, size in zip(movements.sequences, sizes, strict=True):
            for fraction in FRACTIONS:
                rows.append(resample(self._features(cut(X, fraction)), 32).T)
                labels.append(size)
        model = MiniRocketClassifier(random_state=self.seed)
        self.model_ = model.fit(np.array(rows), np.array(labels))
        return self

    def predict(self, X):
        row = resample(self._features(X), 32).T[None]
        return REACH_TO_GRASP_EDGES[str(self.model_.predict(row)[0])]


class DTWNearest(_OnFeatures):
    """1-nearest neighbour by open-ended DTW on the grasp features.

    The cut trial is aligned with the start of every whole training trial,
    its end free (the best prefix of the training trial), distance per frame.
    """

    def fit(self, movements, sizes):
        self._fit_features(movements)
        self.train_ = [self._features(X) for X in movements.sequences]
        self.sizes_ = list(sizes)
        return self

    def predict(self, X):
        query = self._features(X)
        lengths = np.array([len(T) for T in self.train_])
        stacked = np.full((len(self.train_), lengths.max(), query.shape[1]), np.inf)
        for k, T in enumerate(self.train_):
            stacked[k, : len(T)] = T
        cost = np.sqrt(((query[None, :, None] - stacked[:, None]) ** 2).sum(-1))  # (K, n, m)
        D = np.full(cost.shape, np.inf)
        D[:, 0] = np.cumsum(cost[:, 0], axis=1)
        for i in range(1, len(query)):
            D[:, i, 0] = D[:, i - 1, 0] + cost[:, i, 0]
            for j in range(1, cost.shape[2]):
                best = np.minimum(np.minimum(D[:, i - 1, j], D[:, i, j - 1]), D[:, i - 1, j - 1])
                D[:, i, j] = best + cost[:, i, j]
        nearest = int(np.argmin(np.nanmin(D[:, -1], axis=1)))
        return REACH_TO_GRASP_EDGES[self.sizes_[nearest]]
