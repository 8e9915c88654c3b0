"""Forward and inverse kinematics of the simulated trunk, arm and hand."""

from __future__ import annotations

import numpy as np

from .body import (
    _ELBOW_FLEXION_LIMIT,
    _INDEX_BASE,
    _KNUCKLE,
    _PHALANGES,
    _SWIVEL_REFERENCE,
    _Body,
    _State,
)

# ---------------------------------------------------------------- kinematics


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
    # Imported here: scipy.spatial is slow to import and only the simulator's slerp needs it.
    from scipy.spatial.transform import Rotation

    step = Rotation.from_matrix(start.T @ end).as_rotvec()
    return start @ _rotation(np.outer(progress, step))


def _roll(frame: np.ndarray, angle: float) -> np.ndarray:
    """Turn a hand frame about its own distal axis."""
    return frame @ _rotation([angle, 0.0, 0.0])
