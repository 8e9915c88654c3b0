"""The simulated person: tracked points, table, body geometry and human variability.

Constants and the per-subject anthropometry (:class:`_Body`) of the
simulator; the geometry and its sources are described in the package
docstring (:mod:`parametric_hmm.datasets.simulator`).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

POINT_NAMES: tuple[str, ...] = (
    "sternum",
    "shoulder",
    "elbow",
    "wrist",
    "index_tip",
    "index_knuckle",
    "thumb_tip",
)
"""The seven tracked points of the paper, in column order (3 columns each)."""

KINDS: tuple[str, ...] = ("point", "grasp")
"""Movement types the simulator produces."""

TABLE_REGION: tuple[float, float, float, float] = (-0.25, 0.55, 0.10, 0.40)
"""The table region (x_min, x_max, y_min, y_max), 80 cm x 30 cm, metres."""

OBJECT_HEIGHT = 0.03
"""Height of the grasped object (a 3 cm cube); the grasp centre is at half of it, metres."""


_REFERENCE_HEIGHT = 1.75  # body height the hand and seat geometry are given for, metres
_SEAT_BELOW_TABLE = 0.28  # seat surface below the table top, metres
_HIP_ABOVE_SEAT = 0.09 / _REFERENCE_HEIGHT  # hip joint above the seat, fraction of H
_HIP_BEHIND_EDGE = 0.34 / _REFERENCE_HEIGHT  # hip joint behind the table's edge, fraction of H

# Trunk points relative to the hip pivot, fractions of H (Winter fig. 4.1; see module doc).
_SHOULDER = np.array([0.100, 0.0, 0.288])
_STERNUM = np.array([0.0, 0.057, 0.190])
_EYE = np.array([0.018, 0.050, 0.406])
_UPPER_ARM, _FOREARM = 0.186, 0.146

# Hand frame geometry at H = 1.75 m, metres, axes (distal, palmar, radial).
_KNUCKLE = np.array([0.095, -0.012, 0.020])  # marker on the back of the MCP II joint
_INDEX_BASE = np.array([0.095, 0.0, 0.020])  # MCP II joint centre
_PHALANGES = np.array([0.045, 0.026, 0.020])
# Index joint angles (MCP, PIP, DIP) in degrees and thumb tip positions (hand frame).
_FLEX = {"rest": (20, 30, 20), "point": (40, 5, 5), "open": (25, 35, 20), "closed": (35, 40, 25)}
_THUMB = {
    "rest": (0.115, 0.035, 0.060),
    "point": (0.120, 0.045, 0.005),  # tucked against the middle finger
    "open": (0.105, 0.030, 0.100),
    "closed": (0.130, 0.065, 0.055),  # opposing the flexed index tip
}

# Rest posture of the hanging arm, degrees: abduction, shoulder flexion, elbow flexion.
_REST_ANGLES = (8.0, 3.0, 15.0)
_SWIVEL_REFERENCE = np.array([0.0, -0.3, -1.0]) / np.linalg.norm([0.0, -0.3, -1.0])
_SWIVEL_GRID = np.deg2rad(np.arange(-180.0, 180.0, 1.0))  # candidate elbow swivels
_ELBOW_BELOW_SHOULDER = 0.02  # the elbow stays this far below the shoulder, metres
_ELBOW_ACROSS = 0.25  # and at most this far left of the shoulder, metres
_ELBOW_EFFORT = 5.0  # discomfort (rad^2 of wrist bend) per metre the elbow is raised

_MAX_EXTENSION = 0.985  # the wrist stays within this fraction of upper arm + forearm
_ELBOW_FLEXION_LIMIT = np.deg2rad(145.0)  # the elbow's range of motion ends here
_MAX_LEAN = np.deg2rad(45.0)  # trunk lean beyond which a target is out of reach
_FAR_LEAN = np.deg2rad(6.0)  # extra lean per 30 cm of horizontal distance beyond 30 cm
_TURN_PER_METRE = 0.25  # trunk yaw (rad) per metre of target offset left of the shoulder
_GRASP_PITCH = np.deg2rad(40.0)  # hand pitched down when grasping from above-behind
_POINT_ROLL = np.deg2rad(50.0)  # pointing hand turned from palm-down toward thumb-up
_POINT_MIN_STOP = 0.10  # the pointing fingertip stays at least this far from the target
_POINT_MEAN_STOP = 0.15  # mean distance by which the fingertip stops short, metres
_HOLD_TIME = 0.3  # mean hold at the target, seconds
_REST_TIME = 0.1  # mean rest before and after the movement, seconds
_FITTS_INTERCEPT, _FITTS_SLOPE, _FITTS_WIDTH = 0.25, 0.11, 0.03  # s, s/bit, m

# Phases of the reach, as fractions of its duration: (start, end) of each component.
_MOVE, _LEAN, _TURN = (0.0, 1.0), (0.1, 1.0), (0.2, 1.0)
_APPROACH = 0.05  # the hand comes down onto the target from this high, metres
_VIA_BACK = np.deg2rad(35.0)  # upper arm swung back at mid-reach, radians
_VIA_FLEXION = np.deg2rad(120.0)  # elbow flexed at least this much at mid-reach
_POINT_FINGERS = ((0.1, 0.7),)
_GRASP_FINGERS = ((0.05, 0.65), (0.65, 1.0))  # open, then close


@dataclass(frozen=True)
class HumanVariability:
    """Per-repetition human variability of the simulator (standard deviations).

    The defaults are typical of repeated, unhurried reaching by one adult;
    ``HumanVariability.none()`` turns every one off (nominal movements).

    Parameters
    ----------
    duration : float, default 0.08
        Coefficient of variation of reach and return times (log-normal):
        repeated natural reaches vary by 5-10 %.
    hold : float, default 0.3
        Coefficient of variation of the hold time (mean 0.3 s); holds are
        self-paced and vary more than movement times.
    rest : float, default 0.06
        Half-width (seconds) of the uniform spread of the rest before and
        after the movement (mean 0.1 s): where a recording starts is arbitrary.
    grasp_scatter : float, default 0.004
        End-point scatter of the grasp per horizontal axis, metres (radial
        RMS 6 mm): the object confines where the fingers close.
    point_scatter : float, default 0.007
        Scatter of the pointing fingertip across the eye-target line per
        axis, metres (radial RMS 1 cm, the usual pointing precision).
    point_stop : float, default 0.6
        Log-normal spread of how far the fingertip stops short beyond the
        10 cm minimum (mean 15 cm in all): people extend the arm differently.
    curvature : float, default 0.08
        Standard deviation of each angle of the via posture (back swing,
        sideways swing of the upper arm, elbow flexion), radians (4.6°): the
        hand takes a somewhat different path each time.
    swivel : float, default 0.1
        Standard deviation of the elbow swivel angle at the target, radians
        (about 6°): the redundant elbow is placed differently each time.
    lean : float, default 0.035
        Standard deviation of the trunk lean toward the target, radians (2°).
    hand_roll : float, default 0.14
        Standard deviation of the hand's roll about its axis at the target,
        radians (8°).
    fingers : float, default 0.09
        Standard deviation of each index joint angle of a key grip, radians (5°).
    thumb : float, default 0.004
        Standard deviation of the thumb tip of a key grip per axis, metres.
    rest_pose : float, default 0.0025
        Scale of the resting posture's variation, metres: each rest angle
        (shoulder abduction and flexion, elbow flexion) varies by this much of
        hand displacement, independently at the start and at the end, and the
        person sits half of it (per horizontal axis) elsewhere each time. The
        fingertip's rest position then varies by about 4 mm RMS: the arm
        hangs nearly, not exactly, the same way each time.
    """

    duration: float = 0.08
    hold: float = 0.3
    rest: float = 0.06
    grasp_scatter: float = 0.004
    point_scatter: float = 0.007
    point_stop: float = 0.6
    curvature: float = 0.08
    swivel: float = 0.1
    lean: float = 0.035
    hand_roll: float = 0.14
    fingers: float = 0.09
    thumb: float = 0.004
    rest_pose: float = 0.0025

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if not isinstance(value, numbers.Real) or not np.isfinite(value) or value < 0:
                raise ValueError(
                    f"HumanVariability.{field.name} must be a finite number >= 0 (got {value!r})"
                )
        if self.rest > _REST_TIME:
            raise ValueError(
                f"HumanVariability.rest must be at most the mean rest time {_REST_TIME} s "
                f"(got {self.rest})"
            )

    @classmethod
    def none(cls) -> HumanVariability:
        """No variability: every repetition is the nominal movement."""
        return cls(**{field.name: 0.0 for field in fields(cls)})


class _Body(NamedTuple):
    """Anthropometry of one subject, metres."""

    height: float
    hip: np.ndarray  # (3,) trunk pivot
    shoulder: np.ndarray  # (3,) at rest
    sternum: np.ndarray
    eye: np.ndarray
    upper_arm: float
    forearm: float
    scale: float  # H / 1.75, for the hand geometry


class _State(NamedTuple):
    """Pose of the arm at one instant, in task terms (what is interpolated)."""

    wrist: np.ndarray  # (3,)
    hand: np.ndarray  # (3, 3) hand frame; columns distal, palmar, radial
    flex: np.ndarray  # (3,) index joint angles, radians
    thumb: np.ndarray  # (3,) thumb tip in the hand frame, metres
    lean: np.ndarray  # (3,) trunk lean, a rotation (vector, radians) about a horizontal axis
    yaw: float  # trunk turn to the left, radians
    elbow: np.ndarray  # (3,) where the elbow is


def _body(height: float) -> _Body:
    hip = np.array([0.0, -_HIP_BEHIND_EDGE * height, -_SEAT_BELOW_TABLE + _HIP_ABOVE_SEAT * height])
    return _Body(
        height=height,
        hip=hip,
        shoulder=hip + _SHOULDER * height,
        sternum=hip + _STERNUM * height,
        eye=hip + _EYE * height,
        upper_arm=_UPPER_ARM * height,
        forearm=_FOREARM * height,
        scale=height / _REFERENCE_HEIGHT,
    )


def _shifted(body: _Body, shift: np.ndarray) -> _Body:
    """The same body sitting elsewhere on the chair (a horizontal translation)."""
    offset = np.append(shift, 0.0)
    return body._replace(
        hip=body.hip + offset,
        shoulder=body.shoulder + offset,
        sternum=body.sternum + offset,
        eye=body.eye + offset,
    )
