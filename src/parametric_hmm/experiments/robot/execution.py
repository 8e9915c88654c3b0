"""Running trajectories on the simulated robot, and what is measured of them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from parametric_hmm.experiments.robot.frames import GRASP_HEIGHT, RATE, as_positions, check_kind
from parametric_hmm.experiments.robot.world import PandaWorld


@dataclass(frozen=True)
class Execution:
    """What the simulated robot did while following a trajectory.

    Attributes
    ----------
    positions : ndarray of shape (n_frames, 3)
        Grasp point at each trajectory frame, robot frame, metres.
    axes : ndarray of shape (n_frames, 3)
        Unit approach axis of the gripper at each frame.
    lifted : bool
        Whether the cube (if one was given) was held at least 5 cm above the
        table at the end.
    """

    positions: np.ndarray
    axes: np.ndarray
    lifted: bool


def execute(
    world: PandaWorld,
    trajectory,
    *,
    rate: float = RATE,
    cube: int | None = None,
    settle: float = 0.5,
    on_frame: Callable[[int], None] | None = None,
    reset: bool = True,
) -> Execution:
    """Run a joint trajectory on the simulated robot under position control.

    The arm starts (kinematically) at the trajectory's first frame, or where
    it is; between frames the targets are interpolated linearly at the
    physics rate; after the last frame the targets are held for ``settle``
    seconds.

    Parameters
    ----------
    world : PandaWorld
        The physics world.
    trajectory : array-like of shape (n_frames, 8)
        Joint angles (radians) and finger opening (metres).
    rate : float, default RATE
        Frame rate of the trajectory, Hz.
    cube : int, optional
        Body id of the cube to check for a lift at the end.
    settle : float, default 0.5
        Seconds to hold the final targets.
    on_frame : callable, optional
        Called with the frame index after each frame (and once per frame of
        the settling time), e.g. to render pictures.
    reset : bool, default True
        Place the arm at the first frame before starting; False continues
        from the arm's current state (the first frame should be close to it),
        e.g. while it holds an object.

    Returns
    -------
    Execution
    """
    trajectory = _check_trajectory(trajectory)
    steps = max(1, round(1.0 / (rate * world.time_step)))
    if reset:
        world.reset(trajectory[0, :7], gripper=trajectory[0, 7])
    positions, axes = [], []

    def record(k: int) -> None:
        position, orientation = world.end_effector_pose()
        positions.append(position)
        axes.append(Rotation.from_quat(orientation).apply([0.0, 0.0, 1.0]))
        if on_frame is not None:
            on_frame(k)

    record(0)
    for k in range(1, len(trajectory)):
        for s in range(1, steps + 1):
            target = trajectory[k - 1] + (s / steps) * (trajectory[k] - trajectory[k - 1])
            world.command(target[:7], target[7])
            world.step()
        record(k)
    for k in range(round(settle * rate)):
        world.step(steps)
        if on_frame is not None:
            on_frame(len(trajectory) + k)
    lifted = cube is not None and world.is_lifted(cube)
    return Execution(np.array(positions), np.array(axes), lifted)


def _check_trajectory(trajectory) -> np.ndarray:
    trajectory = np.asarray(trajectory, dtype=float)
    if trajectory.ndim != 2 or trajectory.shape[1] != 8 or len(trajectory) < 2:
        raise ValueError(
            "a robot trajectory must have shape (n_frames >= 2, 8): seven joint angles and the "
            f"finger opening, got {trajectory.shape}"
        )
    if not np.all(np.isfinite(trajectory)):
        raise ValueError("a robot trajectory must be finite")
    return trajectory


# ------------------------------------------------------------------- metrics


def key_frame(kind: str, trajectory, execution: Execution) -> int:
    """The frame at which a movement is judged.

    For a grasp, the frame at which the commanded finger opening falls below
    half its maximum after that maximum (the fingers start to close); for
    pointing, the frame at which the hand is farthest from where it started.
    """
    check_kind(kind)
    if kind == "grasp":
        gripper = np.asarray(trajectory)[:, 7]
        peak = int(np.argmax(gripper))
        closing = np.flatnonzero(gripper[peak:] < 0.5 * gripper[peak])
        return peak + int(closing[0]) if len(closing) else len(gripper) - 1
    return int(np.argmax(np.linalg.norm(execution.positions - execution.positions[0], axis=1)))


def reach_error(kind: str, trajectory, execution: Execution, target_xy) -> float:
    """How far the executed movement missed its table target, metres.

    For a grasp, the distance of the grasp point from the cube's centre at
    the key frame; for pointing, the distance of the cube's centre from the
    ray along the gripper's approach axis at the key frame.
    """
    k = key_frame(kind, trajectory, execution)
    target = np.array([target_xy[0], target_xy[1], GRASP_HEIGHT])
    offset = target - execution.positions[k]
    if kind == "grasp":
        return float(np.linalg.norm(offset))
    along = max(float(offset @ execution.axes[k]), 0.0)
    return float(np.linalg.norm(offset - along * execution.axes[k]))


def peak_jerk(trajectory, rate: float = RATE) -> float:
    """Largest absolute third time derivative of the arm joint angles, rad/s^3.

    Third finite differences of the commanded trajectory at its frame rate.
    """
    joints = _check_trajectory(trajectory)[:, :7]
    if len(joints) < 4:
        raise ValueError(f"peak_jerk needs at least 4 frames, got {len(joints)}")
    return float(np.max(np.abs(np.diff(joints, n=3, axis=0))) * rate**3)


def limit_violation(world: PandaWorld, trajectory) -> float:
    """Largest excess of a commanded arm joint angle beyond its limit, radians (0 if none)."""
    joints = _check_trajectory(trajectory)[:, :7]
    below = world.lower_limits - joints
    above = joints - world.upper_limits
    return float(max(np.max(below), np.max(above), 0.0))


@dataclass(frozen=True)
class ReachTrial:
    """One executed movement at one test position.

    Attributes
    ----------
    method, kind : str
        How the trajectory was made, and the movement type.
    target : tuple of float
        Table position, robot frame, metres.
    reach_error : float
        Metres (see :func:`reach_error`).
    lifted : bool
        Grasp success: the cube was lifted (always False for pointing).
    limit_violation : float
        Radians beyond the joint limits (0 when they are respected).
    peak_jerk : float
        rad/s^3.
    """

    method: str
    kind: str
    target: tuple[float, float]
    reach_error: float
    lifted: bool
    limit_violation: float
    peak_jerk: float


def evaluate_methods(
    world: PandaWorld,
    methods: dict[str, Callable[[np.ndarray], np.ndarray]],
    kind: str,
    targets,
    *,
    rate: float = RATE,
    progress: bool = False,
) -> list[ReachTrial]:
    """Execute every method's trajectory at every target with a cube there, and measure.

    Parameters
    ----------
    world : PandaWorld
        The physics world; its cubes are replaced.
    methods : dict of str to callable
        Maps a method name to a function from a table position (2,) to a
        trajectory (n_frames, 8) at ``rate``.
    kind : {"grasp", "point"}
        Movement type (decides what is measured).
    targets : array-like of shape (n, 2)
        Table positions, robot frame, metres.
    rate : float, default RATE
        Hz.
    progress : bool, default False
        Show a progress bar.

    Returns
    -------
    list of ReachTrial
    """
    from tqdm.auto import tqdm

    check_kind(kind)
    targets = as_positions(targets, "targets")
    trials = []
    jobs = [(name, t) for name in methods for t in targets]
    for name, target in tqdm(jobs, desc=f"executing {kind}", disable=not progress, leave=False):
        trajectory = methods[name](target)
        world.remove_objects()
        cube = world.add_cube(target)
        execution = execute(world, trajectory, rate=rate, cube=cube)
        trials.append(
            ReachTrial(
                method=name,
                kind=kind,
                target=(float(target[0]), float(target[1])),
                reach_error=reach_error(kind, trajectory, execution, target),
                lifted=bool(execution.lifted and kind == "grasp"),
                limit_violation=limit_violation(world, trajectory),
                peak_jerk=peak_jerk(trajectory, rate),
            )
        )
    world.remove_objects()
    return trials


def summarize_trials(trials: list[ReachTrial]) -> dict[str, dict[str, dict[str, float]]]:
    """Per movement type and method: reach error (cm), grasp success, limits, jerk.

    Returns
    -------
    dict
        ``summary[kind][method]`` holds ``reach_error_cm_mean``,
        ``reach_error_cm_median``, ``reach_error_cm_max``, ``grasp_success``
        (fraction lifted; grasping only), ``within_limits`` (fraction of
        trajectories inside the joint limits), ``peak_jerk_median`` (rad/s^3)
        and ``n``.
    """
    summary: dict[str, dict[str, dict[str, float]]] = {}
    for kind, method in dict.fromkeys((t.kind, t.method) for t in trials):
        group = [t for t in trials if t.kind == kind and t.method == method]
        errors = 100.0 * np.array([t.reach_error for t in group])
        entry = {
            "reach_error_cm_mean": float(errors.mean()),
            "reach_error_cm_median": float(np.median(errors)),
            "reach_error_cm_max": float(errors.max()),
            "within_limits": float(np.mean([t.limit_violation == 0.0 for t in group])),
            "peak_jerk_median": float(np.median([t.peak_jerk for t in group])),
            "n": len(group),
        }
        if kind == "grasp":
            entry["grasp_success"] = float(np.mean([t.lifted for t in group]))
        summary.setdefault(kind, {})[method] = entry
    return summary
