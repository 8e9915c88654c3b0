"""Movement between the key poses: minimum-jerk timing, the reach, one whole movement."""

from __future__ import annotations

import numpy as np

from .body import (
    _APPROACH,
    _FITTS_INTERCEPT,
    _FITTS_SLOPE,
    _FITTS_WIDTH,
    _GRASP_FINGERS,
    _HOLD_TIME,
    _LEAN,
    _MOVE,
    _POINT_FINGERS,
    _REST_TIME,
    _TURN,
    OBJECT_HEIGHT,
    HumanVariability,
    _Body,
    _shifted,
    _State,
)
from .kinematics import _elbow, _elbow_limits, _key, _points, _slerp, _swivel_of, _trunk
from .poses import _end_state, _grip, _rest_state, _via_point


def minimum_jerk(tau) -> np.ndarray:
    """Minimum-jerk progress s = 10 tau^3 - 15 tau^4 + 6 tau^5 (Flash & Hogan 1985).

    Parameters
    ----------
    tau : array-like
        Normalised time; clipped to [0, 1], so the progress is 0 before and
        1 after the movement.

    Returns
    -------
    ndarray
        Progress in [0, 1], the shape of ``tau``.
    """
    s = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def _phase(tau: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    """Minimum-jerk progress of a component that moves during ``window`` of the reach."""
    start, end = window
    return minimum_jerk((tau - start) / (end - start))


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


def _simulate_one(kind, target_xy, body: _Body, var: HumanVariability, rate: float, rng):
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
