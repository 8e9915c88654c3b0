"""Hand paths of the robot's demonstrations and their inverse kinematics.

A demonstration follows a slightly curved minimum-jerk hand path (varied from
repetition to repetition by :class:`DemonstrationVariability`); the joint
trajectory is the simulator's inverse kinematics along it. With
``straight=True`` and no variability the same plans give the ceiling method,
:func:`ik_trajectory`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from parametric_hmm.datasets.simulator.motion import minimum_jerk
from parametric_hmm.experiments.robot.frames import (
    GRASP_HEIGHT,
    LIFT_HEIGHT,
    RATE,
    as_positions,
    check_kind,
)
from parametric_hmm.experiments.robot.world import GRIPPER_OPEN, HOME_POSE, TOP_DOWN, PandaWorld

_POINT_SHORT = 0.08  # horizontal distance by which the pointing hand stops short, metres
_POINT_HEIGHT = 0.30  # height of the pointing hand above the table, metres
_CLOSED = 0.0  # commanded finger opening of a closed gripper, metres


def _cubic_bezier(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cubic Bézier curve through control points (4, 3) at parameters s (n,) -> (n, 3)."""
    s = s[:, None]
    return (
        (1 - s) ** 3 * points[0]
        + 3 * (1 - s) ** 2 * s * points[1]
        + 3 * (1 - s) * s**2 * points[2]
        + s**3 * points[3]
    )


def tau_steps(duration: float, rate: float) -> np.ndarray:
    """Normalised times of a phase's frames, excluding its first (the previous phase's last)."""
    n = max(2, round(duration * rate))
    return np.arange(1, n + 1) / n


def _sideways(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Horizontal unit vector to the left of the horizontal direction start -> end."""
    direction = end[:2] - start[:2]
    norm = np.linalg.norm(direction)
    direction = np.array([1.0, 0.0]) if norm < 1e-6 else direction / norm
    return np.array([-direction[1], direction[0], 0.0])


@dataclass(frozen=True)
class DemonstrationVariability:
    """Per-repetition variability of a demonstration (standard deviations).

    Attributes
    ----------
    duration : float, default 0.08
        Relative scatter of each phase's duration; human movement times vary
        by 5-10 % between repetitions of the same reach.
    endpoint : float, default 0.002
        Scatter of the grasp (or pointing) point on the table, metres: a
        careful demonstrator guiding a robot places it within a few mm, well
        inside the 2 cm clearance between a cube and the open fingers.
    bulge : float, default 0.04
        Mean sideways bulge of the hand path, metres: human reaches are
        slightly curved, by a few percent of the path length.
    bulge_scatter : float, default 0.015
        Scatter of that bulge, metres.
    approach : float, default 0.015
        Scatter of the height (about 0.12 m) from which the gripper comes
        down on an object, metres.
    """

    duration: float = 0.08
    endpoint: float = 0.002
    bulge: float = 0.04
    bulge_scatter: float = 0.015
    approach: float = 0.015


@dataclass(frozen=True)
class _HandPlan:
    """A hand path: positions (n, 3), quaternions (n, 4) and finger opening (n,)."""

    positions: np.ndarray
    orientations: np.ndarray
    gripper: np.ndarray


def _join(phases: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> _HandPlan:
    return _HandPlan(*(np.concatenate([phase[i] for phase in phases]) for i in range(3)))


def repeated(value, n: int) -> np.ndarray:
    """``value`` (any shape) repeated ``n`` times along a new first axis."""
    return np.repeat(np.asarray(value, dtype=float)[None], n, axis=0)


def _grasp_plan(start, target_xy, rate, rng, variability, straight) -> _HandPlan:
    """Reach over a cube, come down on it, close the fingers, lift it."""
    jitter = _jitter(rng, variability)
    grasp = np.array([target_xy[0], target_xy[1], GRASP_HEIGHT])
    above = grasp + np.array([0.0, 0.0, 0.12 + jitter("approach")])
    down = np.tile(TOP_DOWN, (1, 1))
    if straight:
        tau1, tau2 = (
            tau_steps(1.1 * jitter("duration"), rate),
            tau_steps(0.5 * jitter("duration"), rate),
        )
        reach = np.concatenate(
            [
                start + minimum_jerk(tau1)[:, None] * (above - start),
                above + minimum_jerk(tau2)[:, None] * (grasp - above),
            ]
        )
        opening = np.concatenate(
            [
                0.5 * GRIPPER_OPEN + 0.5 * GRIPPER_OPEN * minimum_jerk(tau1 / 0.6),
                repeated(GRIPPER_OPEN, len(tau2)),
            ]
        )
    else:
        tau = tau_steps(1.6 * jitter("duration"), rate)
        bulge = jitter("bulge") * _sideways(start, grasp) + [0.0, 0.0, 0.5 * jitter("bulge")]
        control = np.array([start, start + (above - start) / 3 + bulge, above, grasp])
        reach = _cubic_bezier(control, minimum_jerk(tau))
        opening = 0.5 * GRIPPER_OPEN + 0.5 * GRIPPER_OPEN * minimum_jerk(tau / 0.6)
    n_close = len(tau_steps(0.5 * jitter("duration"), rate))
    tau_lift = tau_steps(1.0 * jitter("duration"), rate)
    lift = grasp + minimum_jerk(tau_lift)[:, None] * [0.0, 0.0, LIFT_HEIGHT]
    n_hold = len(tau_steps(0.25, rate))
    closing = GRIPPER_OPEN * (1 - minimum_jerk(np.arange(1, n_close + 1) / n_close))
    phases = [
        (start[None], down, [0.5 * GRIPPER_OPEN]),
        (reach, repeated(TOP_DOWN, len(reach)), opening),
        (repeated(grasp, n_close), repeated(TOP_DOWN, n_close), closing),
        (lift, repeated(TOP_DOWN, len(lift)), repeated(_CLOSED, len(lift))),
        (repeated(lift[-1], n_hold), repeated(TOP_DOWN, n_hold), repeated(_CLOSED, n_hold)),
    ]
    return _join(
        [(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float)) for a, b, c in phases]
    )


def pointing_pose(target_xy) -> tuple[np.ndarray, np.ndarray]:
    """Where the hand stops when pointing at a table position, and its orientation.

    The hand stops 0.08 m short of the target (towards the robot's base) and
    0.30 m above the table, its approach axis aimed at the target's grasp
    point (a cube's centre), 16° off the vertical. (Stopping farther short
    and lower, as a person does, folds the Panda's wrist against its limits
    for targets near its base.)

    Parameters
    ----------
    target_xy : array-like of shape (2,)
        Robot frame, metres.

    Returns
    -------
    position : ndarray of shape (3,)
        Metres.
    orientation : ndarray of shape (4,)
        Quaternion (x, y, z, w).
    """
    target = np.array([target_xy[0], target_xy[1], GRASP_HEIGHT])
    horizontal = target[:2] / max(np.linalg.norm(target[:2]), 1e-9)
    apex = np.array([*(target[:2] - _POINT_SHORT * horizontal), _POINT_HEIGHT])
    axis = (target - apex) / np.linalg.norm(target - apex)
    down = Rotation.from_quat(TOP_DOWN)
    turn, _ = Rotation.align_vectors([axis], [down.apply([0.0, 0.0, 1.0])])
    return apex, (turn * down).as_quat()


def _point_plan(start, target_xy, rate, rng, variability, straight) -> _HandPlan:
    """Raise the hand towards a table position, aim at it, hold, and come back."""
    jitter = _jitter(rng, variability)
    apex, aim = pointing_pose(target_xy)
    slerp = Slerp([0.0, 1.0], Rotation.from_quat([TOP_DOWN, aim]))

    def leg(a, b, duration):
        s = minimum_jerk(tau_steps(duration * jitter("duration"), rate))
        if straight:
            path = a + s[:, None] * (b - a)
        else:
            bulge = jitter("bulge") * _sideways(a, b)
            control = np.array([a, a + (b - a) / 3 + bulge, a + 2 * (b - a) / 3 + bulge, b])
            path = _cubic_bezier(control, s)
        return path, s

    out, s_out = leg(start, apex, 1.3)
    back, s_back = leg(apex, start, 1.3)
    n_hold = len(tau_steps(0.5 * jitter("duration"), rate))
    phases = [
        (start[None], np.asarray(TOP_DOWN, float)[None], [_CLOSED]),
        (out, slerp(s_out).as_quat(), repeated(_CLOSED, len(out))),
        (repeated(apex, n_hold), repeated(aim, n_hold), repeated(_CLOSED, n_hold)),
        (back, slerp(1 - s_back).as_quat(), repeated(_CLOSED, len(back))),
    ]
    return _join(
        [(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float)) for a, b, c in phases]
    )


def _jitter(rng, variability: DemonstrationVariability | None) -> Callable[[str], float]:
    """Draw one repetition's perturbations; with no variability the nominal values."""
    nominal = {"duration": 1.0, "approach": 0.0, "bulge": DemonstrationVariability().bulge}

    def draw(name: str) -> float:
        if variability is None:
            return 0.0 if name == "bulge" else nominal[name]
        if name == "duration":
            return float(np.exp(rng.normal(0.0, variability.duration)))
        if name == "approach":
            return float(rng.normal(0.0, variability.approach))
        return float(rng.normal(variability.bulge, variability.bulge_scatter))

    return draw


PLANS = {"grasp": _grasp_plan, "point": _point_plan}
"""Hand-path planner of each movement type."""


def solve_plan(kinematics: PandaWorld, plan: _HandPlan) -> np.ndarray:
    """Joint trajectory (n, 8) following a hand plan, each frame's IK seeded by the last."""
    q = HOME_POSE
    joints = np.empty((len(plan.positions), 7))
    for k, (position, orientation) in enumerate(
        zip(plan.positions, plan.orientations, strict=True)
    ):
        q = kinematics.solve_ik(position, orientation, seed=q)
        joints[k] = q
    return np.column_stack([joints, plan.gripper])


def home_position(kinematics: PandaWorld) -> np.ndarray:
    """The grasp point of the home pose, robot frame, metres (moves the arm there)."""
    kinematics.reset(HOME_POSE)
    return kinematics.end_effector_pose()[0]


def ik_trajectory(kinematics: PandaWorld, kind: str, target_xy, *, rate: float = RATE):
    """The ceiling: direct inverse kinematics along straight segments to the exact target.

    Parameters
    ----------
    kinematics : PandaWorld
        A world used only for inverse kinematics (its arm is moved kinematically).
    kind : {"grasp", "point"}
        Movement type.
    target_xy : array-like of shape (2,)
        Table position, robot frame, metres.
    rate : float, default RATE
        Frame rate, Hz.

    Returns
    -------
    ndarray of shape (n_frames, 8)
        Joint angles (radians) and finger opening (metres).
    """
    check_kind(kind)
    target = as_positions(np.reshape(target_xy, (1, 2)), "target_xy")[0]
    plan = PLANS[kind](home_position(kinematics), target, rate, None, None, straight=True)
    return solve_plan(kinematics, plan)
