"""Table-top capture simulator: pointing and grasping by a seated person.

The built-in data set of the library, standing in for the paper's Vicon
sessions (DESIGN.md §1.6): the seven tracked points of a person who sits at
a table and, starting and ending with the right arm hanging down, either
points at a position on the table top or grasps a small object there.

Frame (metres)
--------------
x to the person's right, y forward across the table, z up. The origin is on
the table top (z = 0) at its near edge (y = 0), straight ahead of the
person's midline (x = 0). The person (H = 1.75 m) sits with the hip joints
34 cm behind the edge (scaled with H), the sternum 24 cm from it, the right
shoulder 31 cm above the table top. The paper's table region, 80 cm wide and
30 cm deep, lies roughly in front of the right shoulder: ``TABLE_REGION`` =
x in [-0.25, 0.55], y in [0.10, 0.40]. Its far row needs the arm stretched
and the trunk leant forward, where the paper saw its errors grow. A
sequence's ``parameter`` is its target's table-top (x, y).

Kinematic model
---------------
* **Trunk**: a rigid body (sternum, right shoulder joint, right eye) that
  leans toward the target and turns about a pivot at the hips. Geometry from
  Winter's segment fractions of body height H (Winter, *Biomechanics and
  Motor Control of Human Movement*, 4th ed., 2009, fig. 4.1): shoulder
  0.288 H above the hip joint (0.818 H - 0.530 H), chest 0.190 H
  (0.720 H - 0.530 H), eye 0.406 H (0.936 H - 0.530 H), shoulder joint
  0.10 H right of the midline (inside half the shoulder width 0.259 H). The
  seat is 0.28 m below the table top (a 0.45 m chair at a 0.73 m table).
* **Arm**: upper arm 0.186 H and forearm 0.146 H (Winter), rigid. The elbow
  is placed by analytic two-link inverse kinematics from the shoulder and
  the wrist at a *swivel angle* on the circle of possible elbows; at the
  target the swivel is the one of least discomfort (small wrist bend, elbow
  held low, below the shoulder, not across the chest, not under the table).
  The elbow stays within its range of motion (at most 145° of flexion).
* **Hand**: a rigid frame at the wrist (axes distal, palmar, radial) of
  length 0.108 H (Winter). The index knuckle marker is rigid in it; the
  index finger is a planar three-phalanx chain (45 : 26 : 20 mm at
  H = 1.75 m) whose joint angles change, and the thumb tip moves between key
  positions in the hand frame (the thumb has three or more degrees of
  freedom). The rigid segments, constant to numerical precision in every
  frame, are sternum-shoulder, shoulder-elbow, elbow-wrist and
  wrist-knuckle; knuckle-fingertip and wrist-thumb vary with the grip.

Movement
--------
rest (arm hanging, hand relaxed, palm to the thigh) -> reach -> hold ->
return -> rest. The wrist follows a smooth curve (a quadratic Bezier) from
the rest pose through a *via point* to the target pose with minimum-jerk
timing (Flash & Hogan 1985): at mid-reach the upper arm is swung back 35°
and the elbow flexed 120°, so the hand rises beside the body above the table
top before it goes forward over the table edge, and in the last part it
comes down onto the target from 5 cm above. The trunk lean and turn, the
elbow swivel, the wrist joint (the hand relative to the forearm, so the hand
follows the arm in between) and the fingers move with their own
minimum-jerk phases. The return is the time-reversed reach from a freshly
drawn rest posture. Reach and return times follow Fitts' law in the length
of the way from the resting wrist through the via point to the target
(0.25 s + 0.11 s per bit, target width 3 cm), the same for both types, so
point and grasp share their speed profiles. A movement lasts about 1.8 to
2.8 s (2.3 s on average).

* **point**: the index finger extends (it leads) and the thumb tucks in; the
  fingertip stops on the line from the eye to the target, at least 10 cm
  and on average 15 cm short of it; the finger aims at the target; the palm
  faces down and inward (thumb up-left).
* **grasp**: the thumb-index aperture opens to its maximum (about 10 cm) at
  65 % of the reach and closes (to about 3.8 cm) on a small object
  (``OBJECT_HEIGHT``) whose centre is the midpoint of the two fingertips;
  the hand is pitched 40° down toward the object, palm down. On the way
  back the hand opens again (release) and relaxes.

The trunk leans toward the target as far as needed to keep the elbow
slightly bent (arm at most 98.5 % of full extension), plus a little more for
far targets; more than 45° of lean means the target is out of reach
(``ValueError``). Subjects from about 1.55 m (``height``) reach the whole
``TABLE_REGION``.
"""

from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass, fields
from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from .movement_set import MovementSet

__all__ = [
    "KINDS",
    "OBJECT_HEIGHT",
    "POINT_NAMES",
    "TABLE_REGION",
    "Variability",
    "paper_protocol",
    "rest_pose",
    "simulate_table_top",
    "table_raster",
]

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
class Variability:
    """Per-repetition human variability of the simulator (standard deviations).

    The defaults are typical of repeated, unhurried reaching by one adult;
    ``Variability.none()`` turns every one off (nominal movements).

    Attributes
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
                    f"Variability.{field.name} must be a finite number >= 0 (got {value!r})"
                )
        if self.rest > _REST_TIME:
            raise ValueError(
                f"Variability.rest must be at most the mean rest time {_REST_TIME} s "
                f"(got {self.rest})"
            )

    @classmethod
    def none(cls) -> Variability:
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


# ------------------------------------------------------------------ public API


def table_raster(n_depth: int, n_width: int, region=TABLE_REGION) -> np.ndarray:
    """Positions of a regular raster over the table region.

    Parameters
    ----------
    n_depth : int
        Number of rows across the depth (y), at least 2.
    n_width : int
        Number of columns across the width (x), at least 2.
    region : tuple of 4 float, default TABLE_REGION
        (x_min, x_max, y_min, y_max), metres.

    Returns
    -------
    ndarray of shape (n_depth * n_width, 2)
        Table-top (x, y) in metres, rows near to far, x fastest.

    Examples
    --------
    >>> table_raster(5, 7).shape   # the paper's test raster
    (35, 2)
    """
    for name, value in (("n_depth", n_depth), ("n_width", n_width)):
        if not isinstance(value, numbers.Integral) or value < 2:
            raise ValueError(f"{name} must be an integer >= 2 (got {value!r})")
    x_min, x_max, y_min, y_max = (float(v) for v in region)
    xs = np.linspace(x_min, x_max, n_width)
    ys = np.linspace(y_min, y_max, n_depth)
    grid_y, grid_x = np.meshgrid(ys, xs, indexing="ij")
    return np.column_stack([grid_x.ravel(), grid_y.ravel()])


def rest_pose(height: float = 1.75) -> np.ndarray:
    """The nominal resting posture (arm hanging down) of a subject, shape (21,), metres.

    Points in the order of ``POINT_NAMES``, 3 columns each. Simulated
    movements start and end near this pose (see ``Variability.rest_pose``).
    """
    body = _body(_check_height(height))
    return _state_points(body, _rest_state(body, None, Variability.none()))


def simulate_table_top(
    kind: str,
    positions,
    repetitions: int = 1,
    seed: int | np.random.SeedSequence = 0,
    rate: float = 60.0,
    *,
    marker_noise: float = 0.001,
    height: float = 1.75,
    variability: Variability | None = None,
    subject: str = "sim",
) -> MovementSet:
    """Simulate pointing or grasping movements at table-top positions.

    Parameters
    ----------
    kind : {"point", "grasp"}
        Movement type.
    positions : array-like of shape (P, 2)
        Targets' table-top (x, y), metres (see ``TABLE_REGION``).
    repetitions : int, default 1
        Repetitions per position.
    seed : int or numpy.random.SeedSequence, default 0
        Same seed, same data. Each sequence gets its own stream, so a
        sequence does not change when other positions are added after it.
    rate : float, default 60.0
        Frame rate, Hz (the paper's Vicon rate), at least 10.
    marker_noise : float, default 0.001
        Standard deviation of i.i.d. Gaussian measurement noise on every
        coordinate, metres (Vicon's marker jitter is about 1 mm); 0 for
        exact kinematics.
    height : float, default 1.75
        Body height of the subject, metres (1.2 to 2.2); all segment lengths
        scale with it.
    variability : Variability, optional
        Per-repetition variability; default ``Variability()``.
    subject : str, default "sim"
        Recorded as every sequence's subject.

    Returns
    -------
    MovementSet
        ``P * repetitions`` sequences (position-major) of shape (T_k, 21),
        points ``POINT_NAMES``, metres; ``labels`` all ``kind``;
        ``parameters`` the nominal targets, shape (P * repetitions, 2). About
        1.8 to 2.8 s per movement.

    Raises
    ------
    ValueError
        For an unknown kind, malformed or unreachable positions, or invalid
        numbers.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS} (got {kind!r})")
    targets = _check_positions(positions)
    if not isinstance(repetitions, numbers.Integral) or repetitions < 1:
        raise ValueError(f"repetitions must be an integer >= 1 (got {repetitions!r})")
    if not isinstance(rate, numbers.Real) or not np.isfinite(rate) or rate < 10:
        raise ValueError(f"rate must be a frame rate of at least 10 Hz (got {rate!r})")
    if not isinstance(marker_noise, numbers.Real) or not marker_noise >= 0:
        raise ValueError(f"marker_noise must be >= 0 metres (got {marker_noise!r})")
    if not np.isfinite(marker_noise) or marker_noise > 0.1:
        raise ValueError(
            f"marker_noise is a standard deviation in metres, at most 0.1 (got {marker_noise!r})"
        )
    if variability is None:
        variability = Variability()
    elif not isinstance(variability, Variability):
        raise TypeError(f"variability must be a Variability (got {type(variability).__name__})")
    if not isinstance(subject, str):
        raise TypeError(f"subject must be a str (got {type(subject).__name__})")
    body = _body(_check_height(height))
    streams = np.random.SeedSequence(seed) if not isinstance(seed, np.random.SeedSequence) else seed
    children = streams.spawn(len(targets) * repetitions)
    sequences, parameters = [], []
    for p, target in enumerate(targets):
        for r in range(repetitions):
            rng = np.random.default_rng(children[p * repetitions + r])
            X = _simulate_one(kind, target, body, variability, float(rate), rng)
            if marker_noise > 0:
                X = X + rng.normal(0.0, marker_noise, X.shape)
            sequences.append(X)
            parameters.append(target)
    metadata = {
        "source": "simulate_table_top",
        "units": "m",
        "height": float(height),
        "marker_noise": float(marker_noise),
        "variability": asdict(variability),
    }
    if not isinstance(seed, np.random.SeedSequence):
        metadata["seed"] = int(seed)
    return MovementSet(
        sequences,
        [kind] * len(sequences),
        np.array(parameters),
        float(rate),
        point_names=POINT_NAMES,
        subjects=[subject] * len(sequences),
        metadata=metadata,
    )


def paper_protocol(
    seed: int = 0,
    *,
    rate: float = 60.0,
    marker_noise: float = 0.001,
    height: float = 1.75,
    variability: Variability | None = None,
) -> dict[str, MovementSet]:
    """The paper's recording design on simulated data (DESIGN.md §1.6).

    Training: a 3x3 raster over the table region, 10 repetitions per
    position and type. Testing: a 5x7 raster (5 rows across the 30 cm depth,
    7 across the 80 cm width) on the same extent, 4 repetitions. Both types,
    pointing then grasping: 180 training and 280 test movements.

    Parameters
    ----------
    seed : int, default 0
        The four parts (train/test x point/grasp) draw from independent
        streams derived from it.
    rate, marker_noise, height, variability
        As in :func:`simulate_table_top`.

    Returns
    -------
    dict
        ``{"train": MovementSet, "test": MovementSet}``.
    """
    if not isinstance(seed, numbers.Integral):
        raise TypeError(f"seed must be an int (got {type(seed).__name__})")
    design = {"train": (table_raster(3, 3), 10), "test": (table_raster(5, 7), 4)}
    streams = iter(np.random.SeedSequence(int(seed)).spawn(2 * len(KINDS)))
    protocol = {}
    for split, (positions, repetitions) in design.items():
        parts = [
            simulate_table_top(
                kind,
                positions,
                repetitions,
                next(streams),
                rate,
                marker_noise=marker_noise,
                height=height,
                variability=variability,
            )
            for kind in KINDS
        ]
        combined = MovementSet.concat(parts)
        metadata = combined.metadata | {"protocol": f"paper/{split}", "seed": int(seed)}
        protocol[split] = MovementSet(
            combined.sequences,
            combined.labels,
            combined.parameters,
            combined.rate,
            point_names=combined.point_names,
            subjects=combined.subjects,
            metadata=metadata,
        )
    return protocol


# ----------------------------------------------------------------- validation


def _check_positions(positions) -> np.ndarray:
    array = np.array(positions, dtype=float)
    if array.ndim == 1 and array.shape == (2,):
        raise ValueError(
            "positions must have shape (P, 2); for one position pass [[x, y]] (got shape (2,))"
        )
    if array.ndim != 2 or array.shape[1] != 2 or len(array) == 0:
        raise ValueError(
            f"positions must be table-top (x, y) pairs, shape (P, 2) (got {np.shape(positions)})"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError("positions must be finite")
    return array


def _check_height(height) -> float:
    if not isinstance(height, numbers.Real) or not 1.2 <= height <= 2.2:
        raise ValueError(f"height must be a body height in metres, 1.2 to 2.2 (got {height!r})")
    return float(height)


# ---------------------------------------------------------------- kinematics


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


def _minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """Minimum-jerk progress 10 s^3 - 15 s^4 + 6 s^5, 0 before and 1 after [0, 1]."""
    s = np.clip(tau, 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def _phase(tau: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    """Minimum-jerk progress of a component that moves during ``window`` of the reach."""
    start, end = window
    return _minimum_jerk((tau - start) / (end - start))


def _trunk_rotation(lean: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Trunk rotations, shape (T, 3, 3): lean (T, 3) about the hips, then turn by yaw (T,)."""
    cos, sin, zero, one = np.cos(yaw), np.sin(yaw), np.zeros_like(yaw), np.ones_like(yaw)
    turn = np.stack([cos, -sin, zero, sin, cos, zero, zero, zero, one], axis=-1)
    return turn.reshape(-1, 3, 3) @ _rotation(lean)


def _trunk(body: _Body, lean, yaw) -> tuple[np.ndarray, np.ndarray]:
    """Sternum and shoulder, each (T, 3), for trunk leans (T, 3) and turns (T,)."""
    trunk = _trunk_rotation(np.atleast_2d(lean), np.atleast_1d(yaw))
    return (
        body.hip + trunk @ (body.sternum - body.hip),
        body.hip + trunk @ (body.shoulder - body.hip),
    )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (as ``np.cross``, without its overhead on small arrays)."""
    a, b = np.broadcast_arrays(a, b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _unit(v: np.ndarray) -> np.ndarray:
    """Vectors scaled to unit length over the last axis."""
    return v / np.sqrt(np.sum(v * v, axis=-1, keepdims=True))


def _elbow_circle(shoulder: np.ndarray, wrist: np.ndarray, upper: float, fore: float):
    """Centre, radius and in-plane axes of the circle of possible elbows, for (T, 3) inputs."""
    axis = wrist - shoulder
    distance = np.sqrt(np.sum(axis * axis, axis=-1, keepdims=True))
    n = axis / distance
    along = (upper**2 - fore**2 + distance**2) / (2.0 * distance)
    radius = np.sqrt(np.maximum(upper**2 - along**2, 0.0))
    e1 = _SWIVEL_REFERENCE - np.sum(_SWIVEL_REFERENCE * n, axis=-1, keepdims=True) * n
    e1 = _unit(e1)
    return shoulder + along * n, radius, e1, _cross(n, e1)


def _elbow(shoulder, wrist, upper: float, fore: float, swivel) -> np.ndarray:
    """Analytic two-link inverse kinematics: the elbow at a swivel angle, shape (T, 3)."""
    centre, radius, e1, e2 = _elbow_circle(shoulder, wrist, upper, fore)
    swivel = np.asarray(swivel, dtype=float)[..., None]
    return centre + radius * (np.cos(swivel) * e1 + np.sin(swivel) * e2)


def _swivel_of(shoulder, wrist, elbow, upper: float, fore: float) -> np.ndarray:
    """Swivel angles (T,) of elbow positions (T, 3) on their circles."""
    centre, _, e1, e2 = _elbow_circle(shoulder, wrist, upper, fore)
    offset = elbow - centre
    return np.arctan2(np.sum(offset * e2, axis=-1), np.sum(offset * e1, axis=-1))


def _folded(body: _Body) -> float:
    """Shoulder-wrist distance with the elbow fully flexed, metres."""
    upper, fore = body.upper_arm, body.forearm
    return float(np.sqrt(upper**2 + fore**2 + 2 * upper * fore * np.cos(_ELBOW_FLEXION_LIMIT)))


def _elbow_limits(body: _Body, shoulder, wrist) -> np.ndarray:
    """The wrist moved along the shoulder-wrist line into the elbow's range of motion.

    The distance is kept between the fully flexed elbow (145°) and 99.7 %
    of full extension by smooth (softplus) limits 2 cm and 3 mm wide, which
    leave distances well inside the range unchanged.
    """
    low, high = _folded(body), 0.997 * (body.upper_arm + body.forearm)
    offset = wrist - shoulder
    r = np.sqrt(np.sum(offset * offset, axis=-1, keepdims=True))
    soft_low, soft_high = 0.02 * body.scale, 0.003 * body.scale
    limited = low + soft_low * np.logaddexp(0.0, (r - low) / soft_low)
    limited = high - soft_high * np.logaddexp(0.0, (high - limited) / soft_high)
    return shoulder + offset * (limited / r)


def _forearm_frame(shoulder, elbow, wrist) -> np.ndarray:
    """Forearm frame: along the forearm, toward the upper arm across it, and their normal."""
    along = _unit(wrist - elbow)
    back = elbow - shoulder
    back = _unit(back - np.sum(back * along, axis=-1, keepdims=True) * along)
    return np.stack([along, back, _cross(along, back)], axis=-1)


def _arm(body: _Body, wrist, lean, yaw, swivel):
    """Sternum, shoulder, elbow, wrist (each (T, 3)) and the forearm frame for T instants."""
    sternum, shoulder = _trunk(body, lean, yaw)
    wrist = _elbow_limits(body, shoulder, np.atleast_2d(wrist))
    elbow = _elbow(shoulder, wrist, body.upper_arm, body.forearm, np.atleast_1d(swivel))
    return sternum, shoulder, elbow, wrist, _forearm_frame(shoulder, elbow, wrist)


def _key(body: _Body, state: _State) -> tuple[float, np.ndarray]:
    """Elbow swivel angle and wrist joint rotation (the hand relative to the forearm) of a state."""
    _, shoulder = _trunk(body, state.lean, state.yaw)
    wrist = _elbow_limits(body, shoulder, state.wrist[None])
    swivel = _swivel_of(shoulder, wrist, state.elbow[None], body.upper_arm, body.forearm)
    elbow = _elbow(shoulder, wrist, body.upper_arm, body.forearm, swivel)
    return float(swivel[0]), _forearm_frame(shoulder, elbow, wrist)[0].T @ state.hand


def _index_tip(flex: np.ndarray, scale: float) -> np.ndarray:
    """Index fingertip in the hand frame for joint angles (..., 3), metres."""
    cumulative = np.cumsum(flex, axis=-1)
    lengths = _PHALANGES * scale
    distal = np.sum(lengths * np.cos(cumulative), axis=-1)
    palmar = np.sum(lengths * np.sin(cumulative), axis=-1)
    return _INDEX_BASE * scale + np.stack([distal, palmar, np.zeros_like(distal)], axis=-1)


def _points(body: _Body, wrist, joint, flex, thumb, lean, yaw, swivel) -> np.ndarray:
    """All seven points for T instants, shape (T, 21).

    The hand's orientation is the forearm's times the wrist joint rotation
    ``joint``, so between the planned poses the hand follows the arm.
    """
    sternum, shoulder, elbow, wrist, forearm = _arm(body, wrist, lean, yaw, swivel)
    hand = forearm @ joint
    knuckle = wrist + hand @ (_KNUCKLE * body.scale)
    index_tip = wrist + np.einsum("tij,tj->ti", hand, _index_tip(flex, body.scale))
    thumb_tip = wrist + np.einsum("tij,tj->ti", hand, thumb)
    return np.hstack([sternum, shoulder, elbow, wrist, index_tip, knuckle, thumb_tip])


def _state_points(body: _Body, state: _State) -> np.ndarray:
    """The seven points of one state, shape (21,)."""
    swivel, joint = _key(body, state)
    return _points(
        body,
        state.wrist,
        joint[None],
        state.flex[None],
        state.thumb[None],
        state.lean,
        state.yaw,
        swivel,
    )[0]


def _hand_frame(distal: np.ndarray, palmar_hint: np.ndarray) -> np.ndarray:
    """Hand rotation with this distal axis and the palm as close to the hint as possible."""
    distal = distal / np.linalg.norm(distal)
    palmar = palmar_hint - (palmar_hint @ distal) * distal
    palmar /= np.linalg.norm(palmar)
    return np.column_stack([distal, palmar, _cross(distal, palmar)])


def _rotation(rotvec) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) (Rodrigues' formula)."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.sqrt(np.sum(rotvec * rotvec, axis=-1))
    axis = rotvec / np.where(angle > 0, angle, 1.0)[..., None]
    cos, sin = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    zero = np.zeros_like(x)
    skew = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(*x.shape, 3, 3)
    outer = axis[..., :, None] * axis[..., None, :]
    return cos * np.eye(3) + sin * skew + (1.0 - cos) * outer


def _slerp(start: np.ndarray, end: np.ndarray, progress: np.ndarray) -> np.ndarray:
    """Rotations (T, 3, 3) along the shortest arc from ``start`` to ``end`` (each (3, 3))."""
    step = Rotation.from_matrix(start.T @ end).as_rotvec()
    return start @ _rotation(np.outer(progress, step))


def _roll(frame: np.ndarray, angle: float) -> np.ndarray:
    """Turn a hand frame about its own distal axis."""
    return frame @ _rotation([angle, 0.0, 0.0])


# ------------------------------------------------------------------ key poses


def _rest_state(body: _Body, rng, var: Variability) -> _State:
    """The hanging arm from joint angles (forward kinematics), slightly varied."""
    angles = np.deg2rad(_REST_ANGLES)
    if rng is not None:
        arm_length = body.upper_arm + body.forearm + 0.1 * body.scale
        angles = angles + rng.normal(0.0, var.rest_pose / arm_length, 3)
    abduction, flexion, elbow_flexion = angles
    upper = np.array([np.tan(abduction), np.tan(flexion), -1.0])
    upper /= np.linalg.norm(upper)
    fore = _bend_forward(upper, elbow_flexion)
    elbow = body.shoulder + body.upper_arm * upper
    wrist = elbow + body.forearm * fore
    return _State(
        wrist=wrist,
        hand=_hand_frame(fore, np.array([-1.0, 0.0, 0.0])),  # palm to the thigh
        flex=np.deg2rad(_FLEX["rest"]),
        thumb=np.array(_THUMB["rest"]) * body.scale,
        lean=np.zeros(3),
        yaw=0.0,
        elbow=elbow,
    )


def _bend_forward(upper: np.ndarray, flexion: float) -> np.ndarray:
    """Direction of the forearm for an upper-arm direction and elbow flexion (forward bend)."""
    forward = np.array([0.0, 1.0, 0.0]) - upper[1] * upper
    forward /= np.linalg.norm(forward)
    return np.cos(flexion) * upper + np.sin(flexion) * forward


def _grip(key: str, body: _Body, rng, var: Variability) -> tuple[np.ndarray, np.ndarray]:
    """Index joint angles (radians) and thumb tip (hand frame, metres) of a key grip."""
    flex = np.deg2rad(_FLEX[key]) + rng.normal(0.0, var.fingers, 3)
    thumb = np.array(_THUMB[key]) * body.scale + rng.normal(0.0, var.thumb, 3)
    return flex, thumb


def _point_target(body: _Body, target: np.ndarray, rng, var: Variability):
    """Where the pointing hand ends: fingertip on the eye-target line, short of the target."""
    spread = var.point_stop
    stop = _POINT_MIN_STOP + (_POINT_MEAN_STOP - _POINT_MIN_STOP) * np.exp(
        spread * rng.normal() - spread**2 / 2
    )
    sight = (body.eye - target) / np.linalg.norm(body.eye - target)
    across = np.linalg.svd(sight[None])[2][1:]  # two unit axes normal to the line
    fingertip = target + stop * sight + rng.normal(0.0, var.point_scatter, 2) @ across
    flex, thumb = _grip("point", body, rng, var)
    tip = _index_tip(flex, body.scale)
    finger = tip - _INDEX_BASE * body.scale  # in the hand frame, bent toward the palm
    aiming = _roll(
        _hand_frame(target - fingertip, np.array([0.0, 0.0, -1.0])),
        _POINT_ROLL + rng.normal(0.0, var.hand_roll),
    )
    hand = aiming @ _rotation([0.0, 0.0, -np.arctan2(finger[1], finger[0])])
    return fingertip - hand @ tip, hand, flex, thumb


def _grasp_target(body: _Body, target: np.ndarray, rng, var: Variability):
    """Where the grasping hand ends: the fingertips' midpoint on the object's centre."""
    centre = target + np.append(rng.normal(0.0, var.grasp_scatter, 2), OBJECT_HEIGHT / 2)
    approach = centre[:2] - body.shoulder[:2]
    approach /= np.linalg.norm(approach)
    distal = np.append(np.cos(_GRASP_PITCH) * approach, -np.sin(_GRASP_PITCH))
    hand = _roll(_hand_frame(distal, np.array([0.0, 0.0, -1.0])), rng.normal(0.0, var.hand_roll))
    flex, thumb = _grip("closed", body, rng, var)
    grasp_point = (_index_tip(flex, body.scale) + thumb) / 2
    return centre - hand @ grasp_point, hand, flex, thumb


def _lean_to_reach(body: _Body, wrist: np.ndarray, yaw: float, axis, reach: float) -> float:
    """Smallest lean (radians) about ``axis`` bringing ``wrist`` within ``reach`` of the shoulder.

    With S(p) = hip + Rz(yaw) R_axis(p) v and q = Rz(yaw)^T (wrist - hip),
    Rodrigues' formula makes the squared distance
    |q|^2 + |v|^2 - 2 (a + b cos p + c sin p): solved in closed form.
    ``inf`` if no lean reaches.
    """
    v = body.shoulder - body.hip
    q = _trunk_rotation(np.zeros((1, 3)), np.array([yaw]))[0].T @ (wrist - body.hip)
    a = (axis @ v) * (axis @ q)
    b = q @ v - a
    c = q @ _cross(axis, v)
    needed = (q @ q + v @ v - reach**2) / 2.0
    if a + b >= needed:
        return 0.0
    amplitude, phase = np.hypot(b, c), np.arctan2(c, b)
    if (needed - a) / amplitude > 1 or phase <= 0:
        return np.inf
    return float(phase - np.arccos((needed - a) / amplitude))


def _natural_swivel(body: _Body, shoulder, wrist, hand: np.ndarray) -> float:
    """The elbow swivel of least discomfort for a hand pose.

    Discomfort is the squared wrist bend (angle between forearm and hand, in
    radians), plus the effort of holding the elbow up (``_ELBOW_EFFORT`` per
    metre of height relative to the shoulder), plus 1 per centimetre by which
    the elbow rises above 2 cm below the shoulder, crosses more than 25 cm
    left of it, or dips under the table top: a steep penalty that keeps the
    elbow in natural places.
    """
    n = len(_SWIVEL_GRID)
    elbows = _elbow(
        np.repeat(shoulder[None], n, 0),
        np.repeat(wrist[None], n, 0),
        body.upper_arm,
        body.forearm,
        _SWIVEL_GRID,
    )
    forearm = (wrist - elbows) / body.forearm
    bend = np.arccos(np.clip(forearm @ hand[:, 0], -1.0, 1.0))
    raised = np.maximum(0.0, elbows[:, 2] - shoulder[2] + _ELBOW_BELOW_SHOULDER)
    across = np.maximum(0.0, shoulder[0] - _ELBOW_ACROSS - elbows[:, 0])
    under_table = np.maximum(0.0, -elbows[:, 2]) * (elbows[:, 1] > 0)
    height = elbows[:, 2] - shoulder[2]  # holding the elbow up is work
    cost = bend**2 + _ELBOW_EFFORT * height + 100.0 * (raised + across + under_table)
    return float(_SWIVEL_GRID[np.argmin(cost)])


def _end_state(kind: str, body: _Body, target_xy: np.ndarray, rng, var: Variability) -> _State:
    """The pose held at the target."""
    target = np.append(target_xy, 0.0)
    pose = _point_target if kind == "point" else _grasp_target
    wrist, hand, flex, thumb = pose(body, target, rng, var)
    yaw = _TURN_PER_METRE * (body.shoulder[0] - target[0])
    horizontal = np.linalg.norm(target[:2] - body.shoulder[:2])
    toward = np.append(target[:2] - body.hip[:2], 0.0)
    axis = _unit(_cross([0.0, 0.0, 1.0], toward))  # leaning toward the target
    planned = _FAR_LEAN * max(0.0, (horizontal - 0.3) / 0.3) + rng.normal(0.0, var.lean)
    reach = _MAX_EXTENSION * (body.upper_arm + body.forearm)
    angle = max(planned, _lean_to_reach(body, wrist, yaw, axis, reach))
    if angle > _MAX_LEAN:
        raise ValueError(
            f"position ({target[0]:.3f}, {target[1]:.3f}) m is out of reach for a "
            f"{body.height:.2f} m subject; keep targets near TABLE_REGION {TABLE_REGION}"
        )
    _, shoulder = _trunk(body, angle * axis, yaw)
    swivel = _natural_swivel(body, shoulder[0], wrist, hand) + rng.normal(0.0, var.swivel)
    elbow = _elbow(shoulder, wrist[None], body.upper_arm, body.forearm, [swivel])[0]
    return _State(wrist, hand, flex, thumb, angle * axis, yaw, elbow)


def _via_point(body: _Body, rest: _State, rng, var: Variability) -> tuple[np.ndarray, np.ndarray]:
    """Where the wrist and the elbow pass at mid-reach: up beside the body, behind the table edge.

    The resting upper arm swung back by ``_VIA_BACK`` with the elbow flexed
    by ``_VIA_FLEXION`` (each varied by ``var.curvature`` radians), which
    lifts the hand above the table top before it goes forward, as people
    do when they reach from a hanging arm over a table edge.
    """
    back = _VIA_BACK + var.curvature * rng.normal()
    flexion = _VIA_FLEXION + var.curvature * rng.normal()
    _, shoulder = _trunk(body, rest.lean, rest.yaw)
    upper = (rest.wrist - shoulder[0]) / np.linalg.norm(rest.wrist - shoulder[0])
    upper = _rotation([-back, 0.0, var.curvature * rng.normal()]) @ upper
    elbow = shoulder[0] + body.upper_arm * upper
    return elbow + body.forearm * _bend_forward(upper, flexion), elbow


# ------------------------------------------------------------------ movement


def _reach(body: _Body, tau, start: _State, via, end: _State, keys, grips) -> tuple:
    """The arm along a reach from ``start`` through ``via`` to ``end`` at progress ``tau`` (T,).

    The wrist follows the quadratic Bezier curve through its start, ``via``
    (a (wrist, elbow) pair) and end positions, at constant minimum-jerk
    progress along its length, coming down onto the target at the end. The
    elbow swivel follows the Bezier curve through the swivel angles of the
    three elbows, turning around the outside of the arm (the route that keeps
    the elbow low and to the side). The trunk, the wrist joint and the
    fingers change with their own minimum-jerk phases; ``keys`` holds the
    (swivel, wrist joint) of ``start`` and ``end`` (see :func:`_key`).
    ``grips`` lists the intermediate (flex, thumb) key grips; the finger
    windows follow from their number. Returns the arrays :func:`_points` takes.
    """
    move, lean, turn = (_phase(tau, w) for w in (_MOVE, _LEAN, _TURN))
    curve = _arc_length_progress(start.wrist, via[0], end.wrist)(move)
    wrist = _bezier(curve, start.wrist, via[0], end.wrist)
    wrist[:, 2] += _APPROACH * 6.75 * move**2 * (1 - move)  # come down onto the target
    trunk_lean = start.lean + np.outer(lean, end.lean - start.lean)
    trunk_yaw = start.yaw + (end.yaw - start.yaw) * lean
    grip_keys = [(start.flex, start.thumb), *grips, (end.flex, end.thumb)]
    windows = _POINT_FINGERS if len(grip_keys) == 2 else _GRASP_FINGERS
    flex = np.repeat(start.flex[None], len(tau), axis=0)
    thumb = np.repeat(start.thumb[None], len(tau), axis=0)
    for (f0, t0), (f1, t1), window in zip(grip_keys[:-1], grip_keys[1:], windows, strict=True):
        progress = _phase(tau, window)[:, None]
        flex = flex + progress * (f1 - f0)
        thumb = thumb + progress * (t1 - t0)
    return (
        wrist,
        _slerp(keys[0][1], keys[1][1], turn),
        flex,
        thumb,
        trunk_lean,
        trunk_yaw,
        _swivel_path(body, curve, wrist, trunk_lean, trunk_yaw, keys[0][0], via, keys[1][0]),
    )


def _swivel_path(body: _Body, curve, wrist, lean, yaw, first, via, last) -> np.ndarray:
    """Elbow swivel angles (T,) from ``first`` through the via elbow to ``last``.

    ``curve`` is the Bezier parameter of each frame's wrist; the swivel
    follows a Bezier curve in the same parameter, so the elbow passes the
    via elbow with the wrist. Of the two ways round to the end swivel it takes
    the one on which the elbow rises least (and, next, stays most to the side).
    """
    _, shoulder = _trunk(body, lean, yaw)
    wrist = _elbow_limits(body, shoulder, wrist)
    middle = int(np.argmin(np.abs(curve - 0.5)))
    mid = _swivel_of(
        shoulder[middle : middle + 1], via[0][None], via[1][None], body.upper_arm, body.forearm
    )[0]
    mid = first + np.angle(np.exp(1j * (mid - first)))
    closest = mid + np.angle(np.exp(1j * (last - mid)))
    candidates = [closest, closest - np.copysign(2 * np.pi, closest - mid)]  # the two ways round

    every = slice(None, None, 3)  # every third frame is enough to compare the two ways

    def discomfort(final):  # how high the elbow rises above the shoulder on the way
        angles = _bezier(curve[every], first, mid, final)
        elbows = _elbow(shoulder[every], wrist[every], body.upper_arm, body.forearm, angles)
        lift = elbows - shoulder[every]
        return np.max(lift[:, 2]) - 0.2 * np.mean(lift[:, 0])

    final = min(candidates, key=discomfort)
    return _bezier(curve, first, mid, final)


def _arc_length_progress(start, via, end, n: int = 64):
    """Map from arc-length progress in [0, 1] to the Bezier parameter of the curve."""
    s = np.linspace(0.0, 1.0, n)
    points = _bezier(s, start, via, end)
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    return lambda progress: np.interp(progress * length[-1], length, s)


def _bezier(progress: np.ndarray, start, via, end):
    """Points (T, ...) of the quadratic Bezier curve passing ``via`` at progress 1/2."""
    control = 2.0 * np.asarray(via) - (np.asarray(start) + np.asarray(end)) / 2.0
    m = progress.reshape(-1, *([1] * np.ndim(start)))
    return (1 - m) ** 2 * start + 2 * m * (1 - m) * control + m**2 * end


def _fitts(rest: _State, via, target_xy) -> float:
    """Movement time (s) by Fitts' law for the way from the resting wrist via ``via`` to the target.

    The way is measured to the target itself, not to where the hand stops,
    so pointing and grasping at one position take the same time.
    """
    target = np.append(target_xy, OBJECT_HEIGHT / 2)
    distance = np.linalg.norm(via[0] - rest.wrist) + np.linalg.norm(target - via[0])
    return _FITTS_INTERCEPT + _FITTS_SLOPE * np.log2(2.0 * distance / _FITTS_WIDTH)


def _lognormal(rng, spread: float) -> float:
    """A positive factor with mean 1 and coefficient of variation about ``spread``."""
    return float(np.exp(spread * rng.normal() - spread**2 / 2))


def _simulate_one(kind, target_xy, body: _Body, var: Variability, rate: float, rng):
    """One movement without measurement noise, shape (T, 21)."""
    body = _shifted(body, rng.normal(0.0, 0.5 * var.rest_pose, 2))
    before = _rest_state(body, rng, var)
    after = _rest_state(body, rng, var)
    end = _end_state(kind, body, target_xy, rng, var)
    grips = [_grip("open", body, rng, var)] if kind == "grasp" else []
    release = [_grip("open", body, rng, var)] if kind == "grasp" else []

    to_via, from_via = _via_point(body, before, rng, var), _via_point(body, after, rng, var)
    t_reach = _fitts(before, to_via, target_xy) * _lognormal(rng, var.duration)
    t_return = _fitts(after, from_via, target_xy) * _lognormal(rng, var.duration)
    t_hold = _HOLD_TIME * _lognormal(rng, var.hold)
    t_before, t_after = _REST_TIME + rng.uniform(-var.rest, var.rest, 2)

    times = np.arange(int((t_before + t_reach + t_hold + t_return + t_after) * rate) + 1) / rate
    leave = t_before + t_reach + t_hold  # the return starts here
    out = times < leave
    at_end = _key(body, end)
    reach = _reach(
        body,
        (times[out] - t_before) / t_reach,
        before,
        to_via,
        end,
        (_key(body, before), at_end),
        grips,
    )
    back = _reach(
        body,
        1.0 - (times[~out] - leave) / t_return,
        after,
        from_via,
        end,
        (_key(body, after), at_end),
        release,
    )
    return _points(body, *(np.concatenate(pair) for pair in zip(reach, back, strict=True)))
