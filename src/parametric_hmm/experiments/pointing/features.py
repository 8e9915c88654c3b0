"""Pointing features that carry across people: eye-fingertip rays re-anchored at one eye.

Raw world positions of different people pointing at the same target differ by
body size, standing place and pointing style far more than they differ
between neighbouring targets, so a ParametricHMM trained on raw positions of
some people recognises the targets of others poorly. What is the same for
everyone is the *ray* a person sights along: from the eye (the headset)
through the fingertip to the target. Its direction still depends on where
the person's eye is (a 20 cm difference in eye height turns the ray to a
target 1.75 m away by 6 degrees, a third of the angle between neighbouring
depths), so the feature used here re-anchors each frame's ray at one
reference eye:

``u_t = unit(e_t + R * unit(f_t - e_t) - e_ref)``

with ``e_t``, ``f_t`` the eye and fingertip at frame t, ``e_ref`` the mean
eye of the training people and ``R`` a distance from the eye to the targets
(by default that of the nearest target). For a target at distance R from the
eye, u is exactly the direction from ``e_ref`` to the target whoever points
at it and wherever they stand; for a target at distance D it is off by about
``|e - e_ref| * |1/R - 1/D|`` radians against ``|e - e_ref| / D`` without
re-anchoring: smaller for every D below 2R, and largest gain on the near
targets, where one metre of depth turns the ray most. The feature does not
depend on the length of the arm or on where along the ray the finger is
held.

:class:`PointingFeatures` computes these features.
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_frames
from .rays import reanchored_rays, unit_vectors

__all__ = ["PointingFeatures"]


class PointingFeatures:
    """Re-anchored eye-fingertip rays (see the module docstring).

    Parameters
    ----------
    point_names : sequence of str
        Names of the tracked points in column order (point k occupies
        columns ``3k:3k+3``), e.g. a MovementSet's ``point_names``.
    eye, finger : str
        The point that stands for the sighting eye (a headset) and the
        pointing fingertip.
    directions : sequence of (str, str)
        Point pairs (from, to) whose unit direction is appended to the
        features, e.g. ``[("forearm", "index_finger")]``: how the limb
        points, which (unlike the sighting ray) differs with the target's
        depth for a given person. Invariant to where the person stands and
        to the body's size.
    distance : float or None
        R, the distance (metres) at which rays are re-anchored; ``None``
        takes the distance of the nearest training target from the
        reference eye (where a wrong eye position turns the ray most).

    Attributes
    ----------
    reference_eye_ : array of shape (3,)
        Mean eye position over every frame of the training movements.
    distance_ : float
    """

    def __init__(
        self, point_names, *, eye="headset", finger="index_finger", directions=(), distance=None
    ):
        names = list(point_names)
        directions = [tuple(pair) for pair in directions]
        roles = [("eye", eye), ("finger", finger)]
        for pair in directions:
            if len(pair) != 2 or pair[0] == pair[1]:
                raise ValueError(f"a direction is a pair of two different points, got {pair!r}.")
            roles += [("direction", name) for name in pair]
        for role, name in roles:
            if name not in names:
                raise ValueError(f"the {role} point {name!r} is not among the points {names}.")
        self.point_names = names
        self.eye = eye
        self.finger = finger
        self.directions = directions
        self.distance = distance
        self.reference_eye_ = None
        self.distance_ = None

    @property
    def n_dims(self):
        """Dimension of a feature frame."""
        return 3 * (1 + len(self.directions))

    def _columns(self, name):
        k = self.point_names.index(name)
        return slice(3 * k, 3 * k + 3)

    def _check(self, X):
        return check_frames(X, n_dims=3 * len(self.point_names))

    def fit(self, sequences, targets):
        """Learn the reference eye (and R) from training movements.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, 3 * n_points), metres
        targets : array of shape (K, 3), metres

        Returns
        -------
        self
        """
        eyes = np.concatenate([self._check(X)[:, self._columns(self.eye)] for X in sequences])
        self.reference_eye_ = eyes.mean(axis=0)
        if self.distance is None:
            targets = np.asarray(targets, dtype=float)
            self.distance_ = float(np.linalg.norm(targets - self.reference_eye_, axis=1).min())
        else:
            self.distance_ = float(self.distance)
        return self

    def final_rays(self, X):
        """The eye and the unit eye-fingertip direction at the last frame.

        Parameters
        ----------
        X : array of shape (n_frames, 3 * n_points), metres

        Returns
        -------
        eye, direction : arrays of shape (3,)
        """
        last = self._check(X)[-1]
        eye = last[self._columns(self.eye)]
        return eye, unit_vectors(last[self._columns(self.finger)] - eye, "the eye-fingertip ray")

    def transform(self, X, correction=None):
        """Features of one movement.

        Parameters
        ----------
        X : array of shape (n_frames, 3 * n_points), metres
        correction : array of shape (3, 3) or None
            Maps the eye-fingertip direction before re-anchoring (a
            person's calibration); the limb directions are left as they are.

        Returns
        -------
        array of shape (n_frames, n_dims)
            The re-anchored ray, then each of ``directions``, unit vectors.
        """
        if self.reference_eye_ is None:
            raise ValueError("these PointingFeatures are not fitted yet: call fit first.")
        X = self._check(X)
        ray = reanchored_rays(
            X[:, self._columns(self.eye)],
            X[:, self._columns(self.finger)],
            self.reference_eye_,
            self.distance_,
            correction,
        )
        limbs = [
            unit_vectors(X[:, self._columns(end)] - X[:, self._columns(start)], f"{start}->{end}")
            for start, end in self.directions
        ]
        return np.hstack([ray, *limbs])
