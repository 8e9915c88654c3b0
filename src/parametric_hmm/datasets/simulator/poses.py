"""Key poses of a movement: rest, the via point at mid-reach, the pose at the target."""

from __future__ import annotations

import numpy as np

from .body import (
    _ELBOW_ACROSS,
    _ELBOW_BELOW_SHOULDER,
    _ELBOW_EFFORT,
    _FAR_LEAN,
    _FLEX,
    _GRASP_PITCH,
    _INDEX_BASE,
    _MAX_EXTENSION,
    _MAX_LEAN,
    _POINT_MEAN_STOP,
    _POINT_MIN_STOP,
    _POINT_ROLL,
    _REST_ANGLES,
    _SWIVEL_GRID,
    _THUMB,
    _TURN_PER_METRE,
    _VIA_BACK,
    _VIA_FLEXION,
    OBJECT_HEIGHT,
    TABLE_REGION,
    HumanVariability,
    _Body,
    _State,
)
from .kinematics import (
    _cross,
    _elbow,
    _hand_frame,
    _index_tip,
    _roll,
    _rotation,
    _trunk,
    _trunk_rotation,
    _unit,
)

# ------------------------------------------------------------------ key poses


def _rest_state(body: _Body, rng, var: HumanVariability) -> _State:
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


def _grip(key: str, body: _Body, rng, var: HumanVariability) -> tuple[np.ndarray, np.ndarray]:
    """Index joint angles (radians) and thumb tip (hand frame, metres) of a key grip."""
    flex = np.deg2rad(_FLEX[key]) + rng.normal(0.0, var.fingers, 3)
    thumb = np.array(_THUMB[key]) * body.scale + rng.normal(0.0, var.thumb, 3)
    return flex, thumb


def _point_target(body: _Body, target: np.ndarray, rng, var: HumanVariability):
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


def _grasp_target(body: _Body, target: np.ndarray, rng, var: HumanVariability):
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


def _end_state(kind: str, body: _Body, target_xy: np.ndarray, rng, var: HumanVariability) -> _State:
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


def _via_point(
    body: _Body, rest: _State, rng, var: HumanVariability
) -> tuple[np.ndarray, np.ndarray]:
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
