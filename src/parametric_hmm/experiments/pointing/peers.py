"""Peer methods for early prediction and adaptation: direction predictors and templates.

A :class:`DirectionMethod` predicts the direction from the eye to the target
at the last frame it is given and names the target nearest to that ray. It
adapts to a new person without labels (:meth:`DirectionMethod.adapt`): one
rotation of its directions fitted by EM over the unknown targets of that
person's movements (:func:`.rays.unsupervised_map`). Three of them:

* :class:`AdaptedRay`: the plain head-fingertip ray;
* :class:`PostureRegressor`: Extra Trees from the posture at that moment
  (fingertip, hand, forearm and upper arm relative to the headset, the
  fingertip's velocity, the headset's displacement since the first frame)
  to the unit direction from the eye to the target;
* :class:`KinematicTemplates`: kinematic template matching (Pasqual &
  Wobbrock, CHI 2014) on the angular speed of the head-fingertip ray, and
  with ``head_coupled=True`` matching the head's speed profile as well
  (after Henrikson et al., CHI 2020).
"""

from __future__ import annotations

import copy

import numpy as np

from .clock import movement_clock
from .methods import PointingMethod, distinct_targets, nearest_target_to_ray
from .rays import unit_vectors, unsupervised_map

__all__ = ["AdaptedRay", "DirectionMethod", "KinematicTemplates", "PostureRegressor"]


class DirectionMethod(PointingMethod):
    """A method that predicts the eye-to-target direction (subclasses give :meth:`direction`).

    Parameters
    ----------
    prior : float
        Weight, in movements, of the prior of no rotation in :meth:`adapt`.
        0 by default: the peer as the issue measured it (plain EM); on
        leave-one-participant-out over participants 1-8 a prior of 1 or 3
        cost the ray 2 and 6 points after 10 movements.

    Attributes
    ----------
    rotation_ : array of shape (3, 3)
        Applied to every predicted direction; the identity until :meth:`adapt`.
    """

    predicts_early = True
    adapts = True

    def __init__(self, *, prior: float = 0.0):
        self.prior = prior

    def fit(self, train, people):
        self.targets_ = distinct_targets(train.settings)
        self.eye_ = train.point_columns("headset")
        self.finger_ = train.point_columns("index_finger")
        self.rate_ = float(train.rate)
        self.rotation_ = np.eye(3)
        self._fit(train)
        return self

    def _fit(self, train):
        """Learn what :meth:`direction` needs (nothing by default)."""

    def direction(self, X, complete=True):
        """Unit direction from the eye to the target at X's last frame, array of shape (3,).

        ``complete``: whether X is the whole movement.
        """
        raise NotImplementedError

    def predict(self, X, person, *, complete=True):
        eye = np.asarray(X, dtype=float)[-1, self.eye_]
        turned = self.rotation_ @ self.direction(X, complete)
        return self.targets_[nearest_target_to_ray(eye, eye + turned, self.targets_)]

    def adapt(self, sequences, person):
        """A copy with the rotation fitted to a person's unlabelled complete movements.

        An empty list gives an unchanged copy (nothing to adapt to).
        """
        sequences = list(sequences)
        adapted = copy.copy(self)
        if not sequences:
            adapted.rotation_ = np.eye(3)
            return adapted
        eyes = np.array([np.asarray(X, dtype=float)[-1, self.eye_] for X in sequences])
        directions = np.array([self.direction(X) for X in sequences])
        adapted.rotation_ = unsupervised_map(eyes, directions, self.targets_, prior=self.prior)
        return adapted


class AdaptedRay(DirectionMethod):
    """The head-fingertip ray at the last frame; adapts by an unsupervised rotation."""

    def direction(self, X, complete=True):
        last = np.asarray(X, dtype=float)[-1]
        return unit_vectors(last[self.finger_] - last[self.eye_], "the eye-fingertip ray")


def posture_features(X, columns, eye, finger, rate, directions=()):
    """Posture features of every frame of X, array of shape (n_frames, n_features).

    The given points relative to the eye, the fingertip's velocity (m/s,
    over two frames), the eye's displacement since the first frame, then
    the unit direction of each (from, to) column pair in ``directions``.
    """
    X = np.asarray(X, dtype=float)
    eyes = X[:, eye]
    relative = [X[:, c] - eyes for c in columns]
    fingers = X[:, finger]
    previous = np.concatenate([fingers[:1], fingers[:1], fingers[:-2]])[: len(X)]
    velocity = (fingers - previous) * rate / 2.0
    units = [unit_vectors(X[:, b] - X[:, a], "a limb direction") for a, b in directions]
    return np.hstack([*relative, velocity, eyes - eyes[0], *units])


class PostureRegressor(DirectionMethod):
    """Extra Trees from the posture at a moment to the direction of the target from the eye.

    Trained on every ``stride``-th frame of each training trial from its
    movement onset on (:func:`.clock.movement_clock`), the target direction
    seen from that frame's eye (scikit-learn).

    Parameters
    ----------
    directions : sequence of (str, str)
        Point pairs (from, to) whose unit direction is added to the
        features (none by default: the posture of the issue's regressor).
    n_estimators, min_samples_leaf : int
        Of the ``ExtraTreesRegressor``.
    stride : int
        Training frames taken per trial: every stride-th.
    prior : float
        As for :class:`DirectionMethod`.
    seed : int
    """

    POINTS = ("index_finger", "hand", "forearm", "upper_arm")

    def __init__(
        self,
        *,
        directions=(),
        n_estimators=100,
        min_samples_leaf=3,
        stride=2,
        prior=0.0,
        seed=0,
    ):
        super().__init__(prior=prior)
        self.directions = tuple(tuple(pair) for pair in directions)
        self.n_estimators = n_estimators
        self.min_samples_leaf = min_samples_leaf
        self.stride = stride
        self.seed = seed

    def _fit(self, train):
        from sklearn.ensemble import ExtraTreesRegressor

        self.columns_ = [train.point_columns(name) for name in self.POINTS]
        self.pairs_ = [
            tuple(train.point_columns(name) for name in pair) for pair in self.directions
        ]
        features, directions = [], []
        for X, target in zip(train.sequences, np.asarray(train.settings), strict=True):
            onset, _ = movement_clock(X, self.finger_)
            rows = np.arange(onset, len(X), self.stride)
            features.append(self._features(X)[rows])
            directions.append(unit_vectors(target - X[rows][:, self.eye_], "a target direction"))
        self.model_ = ExtraTreesRegressor(
            n_estimators=self.n_estimators,
            min_samples_leaf=self.min_samples_leaf,
            random_state=self.seed,
            n_jobs=1,
        ).fit(np.concatenate(features), np.concatenate(directions))

    def _features(self, X):
        return posture_features(X, self.columns_, self.eye_, self.finger_, self.rate_, self.pairs_)

    def direction(self, X, complete=True):
        predicted = self.model_.predict(self._features(X)[-1:])[0]
        return unit_vectors(predicted, "the predicted direction")


def _ray_angles(X, eye, finger):
    """Unit eye-fingertip rays (n, 3) and the angle (degrees) each frame turned from the last."""
    rays = unit_vectors(X[:, finger] - X[:, eye], "the eye-fingertip ray")
    steps = np.degrees(np.arccos(np.clip(np.sum(rays[1:] * rays[:-1], axis=1), -1.0, 1.0)))
    return rays, np.concatenate([[0.0], steps])


class KinematicTemplates(DirectionMethod):
    """Kinematic template matching on the angular speed of the head-fingertip ray.

    Pasqual & Wobbrock (CHI 2014): each training movement is a template, its
    speed profile from the movement's start. An unfinished movement's
    profile so far is compared with the same stretch of every template (the
    mean squared difference; a template shorter than the observation counts
    as standing still after its end); the best template's total travel is
    the predicted travel, and the endpoint lies that far from the start
    along the path's direction. Here the path is the ray's direction, so
    the travel is an angle and the endpoint the start ray turned by it,
    along the great circle through the ray now. The start is the first
    frame where the ray has turned ``start_angle`` degrees from the first
    frame's; a movement that has already travelled further than the
    template predicts keeps the ray now.

    With ``head_coupled=True`` the match also compares the head's speed
    profile, in the spirit of Henrikson et al. (CHI 2020), who couple the
    head's rotation to the controller's. This capture's headset
    orientations cannot be read reliably, so the head's profile is the
    headset's translational speed (m/s, scaled by ``head_weight``).

    Parameters
    ----------
    head_coupled : bool
    head_weight : float
        Degrees per frame that one m/s of head speed counts as in the match.
    start_angle : float
        Degrees.
    prior : float
        As for :class:`DirectionMethod`.
    """

    def __init__(self, *, head_coupled=False, head_weight=20.0, start_angle=3.0, prior=0.0):
        super().__init__(prior=prior)
        self.head_coupled = head_coupled
        self.head_weight = head_weight
        self.start_angle = start_angle

    def _start(self, rays):
        turned = np.degrees(np.arccos(np.clip(rays @ rays[0], -1.0, 1.0)))
        moved = np.flatnonzero(turned >= self.start_angle)
        return int(moved[0]) if len(moved) else len(rays) - 1

    def _profile(self, X):
        X = np.asarray(X, dtype=float)
        rays, speed = _ray_angles(X, self.eye_, self.finger_)
        start = self._start(rays)
        profile = speed[start:, None]
        if self.head_coupled:
            eyes = X[:, self.eye_]
            head = np.concatenate([[0.0], np.linalg.norm(np.diff(eyes, axis=0), axis=1)])
            profile = np.hstack([profile, self.head_weight * head[start:, None] * self.rate_])
        return rays, start, profile

    def _fit(self, train):
        self.templates_, self.travel_ = [], []
        for X in train.sequences:
            _, end = movement_clock(X, self.finger_)
            rays, start, profile = self._profile(X[: end + 1])
            self.templates_.append(profile)
            self.travel_.append(_angle(rays[start], rays[-1]))
        self.travel_ = np.array(self.travel_)
        self._padded = _pad(self.templates_)

    def direction(self, X, complete=True):
        rays, start, profile = self._profile(X)
        if complete:  # the movement is over: the ray now is its endpoint
            return rays[-1]
        observed = profile[: self._padded.shape[1]]  # every template stands still beyond
        stretch = self._padded[:, : len(observed)]
        cost = np.mean(np.sum((stretch - observed[None]) ** 2, axis=2), axis=1)
        travel = self.travel_[int(np.argmin(cost))]
        return _turn_toward(rays[start], rays[-1], travel)


def _pad(profiles):
    """Profiles (n_k, c) stacked into (n, max n_k, c), zeros after each one's end."""
    width = max(len(p) for p in profiles)
    padded = np.zeros((len(profiles), width, profiles[0].shape[1]))
    for k, p in enumerate(profiles):
        padded[k, : len(p)] = p
    return padded


def _angle(a, b):
    """Angle between two unit vectors, degrees."""
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


def _turn_toward(start, now, angle):
    """``start`` turned by ``angle`` degrees along the great circle through ``now``.

    Keeps ``now`` when it is already further (or the two coincide).
    """
    between = _angle(start, now)
    if between >= angle or between < 1e-6:
        return now
    axis = now - (start @ now) * start
    axis = axis / np.linalg.norm(axis)
    radians = np.radians(angle)
    return np.cos(radians) * start + np.sin(radians) * axis
