"""The robot demo: learned movements drive a simulated Franka Panda (issue 8).

Two demonstrations from the paper's last section (DESIGN.md §1.6), brought to
a physics simulator:

1. **Synthesis for a robot.** Reach-and-grasp and pointing movements are
   demonstrated to the robot at the 3×3 training raster of the table region
   as joint-angle trajectories (made by the simulator's inverse kinematics
   along a smooth, slightly curved minimum-jerk hand path, varied from
   repetition to repetition), a :class:`~parametric_hmm.ParametricHMM` is
   trained on them in joint space, and its synthesized movements are executed
   under position control at the 5×7 test raster. They are measured against
   two baselines in the same run: bilinear blending of the exemplars' mean
   joint trajectories, and direct inverse kinematics along straight segments
   (which knows the answer: the ceiling).
2. **Interaction.** A simulated person (the table-top simulator, with tracker
   noise) points at objects on the table; a streaming recognizer reports the
   movement type and the pointed-at position as each movement ends; the robot
   grasps the object nearest that position and puts it into a box.

Frames
------
The person's table frame is the one of :mod:`parametric_hmm.datasets`
(x to the person's right, y forward across the table, z up). The robot's frame
is described in :mod:`parametric_hmm.experiments.robot_sim`. The person sits
across the table facing the robot; :class:`TableTransform` maps one frame into
the other, so the robot's rasters are the person's rasters, moved rigidly.

A trajectory here is an array of shape (n_frames, 8): the seven arm joint
angles (radians) and the commanded opening between the fingers (metres).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from parametric_hmm.datasets import resample
from parametric_hmm.experiments.robot_sim import (
    GRIPPER_OPEN,
    HOME_POSE,
    TOP_DOWN,
    PandaWorld,
)

__all__ = [
    "GRASP_HEIGHT",
    "KINDS",
    "LIFT_HEIGHT",
    "METHODS",
    "RATE",
    "Demonstrations",
    "Execution",
    "ExemplarBlend",
    "FrameRecorder",
    "PHMMPolicy",
    "PickReport",
    "ReachTrial",
    "Session",
    "TableTransform",
    "Variability",
    "evaluate_methods",
    "execute",
    "format_report",
    "ik_trajectory",
    "key_frame",
    "limit_violation",
    "minimum_jerk",
    "peak_jerk",
    "place_objects",
    "plot_joint_trajectories",
    "pointing_pose",
    "reach_error",
    "record_demonstrations",
    "run_robot_demo",
    "run_session",
    "save_gif",
    "save_strip",
    "summarize_trials",
    "train_human_recognizer",
    "transport_trajectory",
]

RATE = 60.0
"""Frame rate of every robot trajectory, Hz (the capture rate of the paper)."""

KINDS = ("grasp", "point")
"""The robot's movement types."""

GRASP_HEIGHT = 0.02
"""Height of the grasp point above the table when grasping a cube (its centre), metres."""

LIFT_HEIGHT = 0.15
"""How far a grasped cube is lifted, metres."""

_POINT_SHORT = 0.08  # horizontal distance by which the pointing hand stops short, metres
_POINT_HEIGHT = 0.30  # height of the pointing hand above the table, metres
_CLOSED = 0.0  # commanded finger opening of a closed gripper, metres


# --------------------------------------------------------------------- frames


@dataclass(frozen=True)
class TableTransform:
    """Rigid map from the person's table frame to the robot's frame.

    The person sits across the table facing the robot: the person's forward
    direction (+y) is the robot's -x and the person's right (+x) is the
    robot's +y, a rotation by +90° about the vertical; the centre of the
    person's table region lands on ``robot_centre``.

    Parameters
    ----------
    human_centre : tuple of float
        Centre of the table region in the person's frame, metres.
    robot_centre : tuple of float, default (0.5, 0.0)
        Where that centre lies in the robot's frame, metres. With the default
        the 80 cm x 30 cm region spans x = 0.35 to 0.65 m and y = -0.4 to
        0.4 m in front of the robot, inside the Panda's reach with the
        gripper pointing down.
    """

    human_centre: tuple[float, float]
    robot_centre: tuple[float, float] = (0.5, 0.0)

    @classmethod
    def from_raster(cls, human_positions, robot_centre=(0.5, 0.0)) -> TableTransform:
        """The transform that centres a raster of the person's table positions on the robot.

        Parameters
        ----------
        human_positions : array-like of shape (n, 2)
            Table positions in the person's frame, metres; the centre of their
            bounding box becomes ``robot_centre``.
        robot_centre : tuple of float, default (0.5, 0.0)
            Metres, robot frame.
        """
        positions = _as_positions(human_positions, "human_positions")
        centre = (positions.min(axis=0) + positions.max(axis=0)) / 2
        return cls((float(centre[0]), float(centre[1])), tuple(map(float, robot_centre)))

    def to_robot(self, xy) -> np.ndarray:
        """Person's table positions, shape (..., 2), to the robot frame (metres)."""
        d = np.asarray(xy, dtype=float) - np.asarray(self.human_centre)
        return np.asarray(self.robot_centre) + np.stack([-d[..., 1], d[..., 0]], axis=-1)

    def to_human(self, xy) -> np.ndarray:
        """Robot-frame table positions, shape (..., 2), to the person's frame (metres)."""
        d = np.asarray(xy, dtype=float) - np.asarray(self.robot_centre)
        return np.asarray(self.human_centre) + np.stack([d[..., 1], -d[..., 0]], axis=-1)


def _as_positions(positions, name: str) -> np.ndarray:
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 2 or len(positions) == 0:
        raise ValueError(f"{name} must have shape (n, 2) (x, y in metres), got {positions.shape}")
    if not np.all(np.isfinite(positions)):
        raise ValueError(f"{name} must be finite")
    return positions


# -------------------------------------------------------------- hand paths


def minimum_jerk(tau) -> np.ndarray:
    """The minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5.

    Parameters
    ----------
    tau : array-like
        Normalised time, clipped to [0, 1].

    Returns
    -------
    ndarray
        Normalised path position in [0, 1], same shape as ``tau``.
    """
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def _bezier(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cubic Bézier curve through control points (4, 3) at parameters s (n,) -> (n, 3)."""
    s = s[:, None]
    return (
        (1 - s) ** 3 * points[0]
        + 3 * (1 - s) ** 2 * s * points[1]
        + 3 * (1 - s) * s**2 * points[2]
        + s**3 * points[3]
    )


def _tau(duration: float, rate: float) -> np.ndarray:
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
class Variability:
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


def _constant(value, n: int) -> np.ndarray:
    return np.repeat(np.asarray(value, dtype=float)[None], n, axis=0)


def _grasp_plan(start, target_xy, rate, rng, variability, straight) -> _HandPlan:
    """Reach over a cube, come down on it, close the fingers, lift it."""
    jitter = _jitter(rng, variability)
    grasp = np.array([target_xy[0], target_xy[1], GRASP_HEIGHT])
    above = grasp + np.array([0.0, 0.0, 0.12 + jitter("approach")])
    down = np.tile(TOP_DOWN, (1, 1))
    if straight:
        tau1, tau2 = _tau(1.1 * jitter("duration"), rate), _tau(0.5 * jitter("duration"), rate)
        reach = np.concatenate(
            [
                start + minimum_jerk(tau1)[:, None] * (above - start),
                above + minimum_jerk(tau2)[:, None] * (grasp - above),
            ]
        )
        opening = np.concatenate(
            [
                0.5 * GRIPPER_OPEN + 0.5 * GRIPPER_OPEN * minimum_jerk(tau1 / 0.6),
                _constant(GRIPPER_OPEN, len(tau2)),
            ]
        )
    else:
        tau = _tau(1.6 * jitter("duration"), rate)
        bulge = jitter("bulge") * _sideways(start, grasp) + [0.0, 0.0, 0.5 * jitter("bulge")]
        control = np.array([start, start + (above - start) / 3 + bulge, above, grasp])
        reach = _bezier(control, minimum_jerk(tau))
        opening = 0.5 * GRIPPER_OPEN + 0.5 * GRIPPER_OPEN * minimum_jerk(tau / 0.6)
    n_close = len(_tau(0.5 * jitter("duration"), rate))
    tau_lift = _tau(1.0 * jitter("duration"), rate)
    lift = grasp + minimum_jerk(tau_lift)[:, None] * [0.0, 0.0, LIFT_HEIGHT]
    n_hold = len(_tau(0.25, rate))
    closing = GRIPPER_OPEN * (1 - minimum_jerk(np.arange(1, n_close + 1) / n_close))
    phases = [
        (start[None], down, [0.5 * GRIPPER_OPEN]),
        (reach, _constant(TOP_DOWN, len(reach)), opening),
        (_constant(grasp, n_close), _constant(TOP_DOWN, n_close), closing),
        (lift, _constant(TOP_DOWN, len(lift)), _constant(_CLOSED, len(lift))),
        (_constant(lift[-1], n_hold), _constant(TOP_DOWN, n_hold), _constant(_CLOSED, n_hold)),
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
        s = minimum_jerk(_tau(duration * jitter("duration"), rate))
        if straight:
            path = a + s[:, None] * (b - a)
        else:
            bulge = jitter("bulge") * _sideways(a, b)
            control = np.array([a, a + (b - a) / 3 + bulge, a + 2 * (b - a) / 3 + bulge, b])
            path = _bezier(control, s)
        return path, s

    out, s_out = leg(start, apex, 1.3)
    back, s_back = leg(apex, start, 1.3)
    n_hold = len(_tau(0.5 * jitter("duration"), rate))
    phases = [
        (start[None], np.asarray(TOP_DOWN, float)[None], [_CLOSED]),
        (out, slerp(s_out).as_quat(), _constant(_CLOSED, len(out))),
        (_constant(apex, n_hold), _constant(aim, n_hold), _constant(_CLOSED, n_hold)),
        (back, slerp(1 - s_back).as_quat(), _constant(_CLOSED, len(back))),
    ]
    return _join(
        [(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float)) for a, b, c in phases]
    )


def _jitter(rng, variability: Variability | None) -> Callable[[str], float]:
    """Draw one repetition's perturbations; with no variability the nominal values."""
    nominal = {"duration": 1.0, "approach": 0.0, "bulge": Variability().bulge}

    def draw(name: str) -> float:
        if variability is None:
            return 0.0 if name == "bulge" else nominal[name]
        if name == "duration":
            return float(np.exp(rng.normal(0.0, variability.duration)))
        if name == "approach":
            return float(rng.normal(0.0, variability.approach))
        return float(rng.normal(variability.bulge, variability.bulge_scatter))

    return draw


_PLANS = {"grasp": _grasp_plan, "point": _point_plan}


def _check_kind(kind: str) -> None:
    if kind not in _PLANS:
        raise ValueError(f"kind must be one of {sorted(_PLANS)}, got {kind!r}")


def _solve_plan(kinematics: PandaWorld, plan: _HandPlan) -> np.ndarray:
    """Joint trajectory (n, 8) following a hand plan, each frame's IK seeded by the last."""
    q = HOME_POSE
    joints = np.empty((len(plan.positions), 7))
    for k, (position, orientation) in enumerate(
        zip(plan.positions, plan.orientations, strict=True)
    ):
        q = kinematics.solve_ik(position, orientation, seed=q)
        joints[k] = q
    return np.column_stack([joints, plan.gripper])


def _home_position(kinematics: PandaWorld) -> np.ndarray:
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
    _check_kind(kind)
    target = _as_positions(np.reshape(target_xy, (1, 2)), "target_xy")[0]
    plan = _PLANS[kind](_home_position(kinematics), target, rate, None, None, straight=True)
    return _solve_plan(kinematics, plan)


# ------------------------------------------------------------ demonstrations


@dataclass(frozen=True)
class Demonstrations:
    """Joint-space demonstrations of one movement type at a raster of table positions.

    Attributes
    ----------
    kind : str
        Movement type, ``"grasp"`` or ``"point"``.
    sequences : list of ndarray of shape (n_frames_k, 8)
        Joint angles (radians) and finger opening (metres) per repetition.
    parameters : ndarray of shape (n_sequences, 2)
        The table position each repetition actually went to (nominal target
        plus the demonstrator's scatter), robot frame, metres.
    exemplar : ndarray of shape (n_sequences,), int
        Index into ``raster`` of each repetition's nominal target.
    raster : ndarray of shape (n_positions, 2)
        The nominal targets, robot frame, metres.
    rate : float
        Frame rate, Hz.
    """

    kind: str
    sequences: list
    parameters: np.ndarray
    exemplar: np.ndarray
    raster: np.ndarray
    rate: float


def record_demonstrations(
    kinematics: PandaWorld,
    kind: str,
    raster,
    *,
    repetitions: int = 10,
    seed: int = 0,
    rate: float = RATE,
    variability: Variability | None = None,
    progress: bool = False,
) -> Demonstrations:
    """Demonstrate a movement to the robot at every position of a raster.

    Each repetition follows a slightly curved minimum-jerk hand path with its
    own timing, curvature and end-point scatter (:class:`Variability`); the
    joint trajectory is the simulator's inverse kinematics along it.

    Parameters
    ----------
    kinematics : PandaWorld
        A world used only for inverse kinematics.
    kind : {"grasp", "point"}
        Movement type.
    raster : array-like of shape (n_positions, 2)
        Nominal table positions, robot frame, metres.
    repetitions : int, default 10
        Repetitions per position (the paper's protocol has 10).
    seed : int, default 0
        Seed of the variability.
    rate : float, default RATE
        Frame rate, Hz.
    variability : Variability, optional
        Defaults to ``Variability()``.
    progress : bool, default False
        Show a progress bar.

    Returns
    -------
    Demonstrations
    """
    from tqdm.auto import tqdm

    _check_kind(kind)
    raster = _as_positions(raster, "raster")
    if not isinstance(repetitions, int | np.integer) or repetitions < 1:
        raise ValueError(f"repetitions must be a positive integer, got {repetitions!r}")
    variability = Variability() if variability is None else variability
    rng = np.random.default_rng(seed)
    start = _home_position(kinematics)
    sequences, parameters, exemplar = [], [], []
    jobs = [(i, r) for i in range(len(raster)) for r in range(repetitions)]
    for i, _ in tqdm(jobs, desc=f"demonstrating {kind}", disable=not progress, leave=False):
        target = raster[i] + rng.normal(0.0, variability.endpoint, size=2)
        plan = _PLANS[kind](start, target, rate, rng, variability, straight=False)
        sequences.append(_solve_plan(kinematics, plan))
        parameters.append(target)
        exemplar.append(i)
    return Demonstrations(
        kind, sequences, np.array(parameters), np.array(exemplar), raster.copy(), float(rate)
    )


# ------------------------------------------------------------------ baseline


class ExemplarBlend:
    """Baseline: bilinear blending of the exemplars' mean joint trajectories.

    Each exemplar's repetitions are time-normalised to ``n_samples`` frames
    (:func:`~parametric_hmm.resample`, a cubic spline) and averaged; for a
    new table position the four exemplars of the raster cell around it are
    blended with bilinear weights (linear extrapolation outside the raster),
    and so is their duration.

    Parameters
    ----------
    demonstrations : Demonstrations
        Recorded at a rectilinear raster (nominal targets).
    n_samples : int, default 100
        Frames of the time-normalised exemplar means.
    """

    def __init__(self, demonstrations: Demonstrations, *, n_samples: int = 100):
        raster = demonstrations.raster
        self.xs_ = np.unique(raster[:, 0])
        self.ys_ = np.unique(raster[:, 1])
        if len(self.xs_) < 2 or len(self.ys_) < 2 or len(self.xs_) * len(self.ys_) != len(raster):
            raise ValueError(
                "ExemplarBlend needs the demonstrations on a full rectilinear raster of at least "
                f"2x2 positions, got {len(raster)} positions with {len(self.xs_)} distinct x "
                f"and {len(self.ys_)} distinct y"
            )
        self.rate = demonstrations.rate
        n_dims = demonstrations.sequences[0].shape[1]
        self.means_ = np.zeros((len(self.xs_), len(self.ys_), n_samples, n_dims))
        self.durations_ = np.zeros((len(self.xs_), len(self.ys_)))
        for e, (x, y) in enumerate(raster):
            members = [
                s
                for s, k in zip(demonstrations.sequences, demonstrations.exemplar, strict=True)
                if k == e
            ]
            i, j = np.searchsorted(self.xs_, x), np.searchsorted(self.ys_, y)
            self.means_[i, j] = np.mean([resample(s, n_samples) for s in members], axis=0)
            self.durations_[i, j] = np.mean([(len(s) - 1) / self.rate for s in members])

    def synthesize(self, p) -> np.ndarray:
        """Blended trajectory at table position ``p`` (robot frame, metres), shape (n, 8)."""
        p = _as_positions(np.reshape(p, (1, 2)), "p")[0]
        i = int(np.clip(np.searchsorted(self.xs_, p[0]) - 1, 0, len(self.xs_) - 2))
        j = int(np.clip(np.searchsorted(self.ys_, p[1]) - 1, 0, len(self.ys_) - 2))
        u = (p[0] - self.xs_[i]) / (self.xs_[i + 1] - self.xs_[i])
        v = (p[1] - self.ys_[j]) / (self.ys_[j + 1] - self.ys_[j])
        weights = {
            (0, 0): (1 - u) * (1 - v),
            (1, 0): u * (1 - v),
            (0, 1): (1 - u) * v,
            (1, 1): u * v,
        }
        mean = sum(w * self.means_[i + a, j + b] for (a, b), w in weights.items())
        duration = sum(w * self.durations_[i + a, j + b] for (a, b), w in weights.items())
        return resample(mean, round(duration * self.rate) + 1)


# ----------------------------------------------------------------- execution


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
    _check_kind(kind)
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

    _check_kind(kind)
    targets = _as_positions(targets, "targets")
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


# ------------------------------------------------------------------ policies


_PHMM_DEFAULTS = {
    "n_states": 20,
    "min_duration": 4,
    "max_duration": 6,
    "n_samples": 100,
    "covariance_type": "full",
}


class PHMMPolicy:
    """Robot trajectories synthesized by a ParametricHMM trained on demonstrations.

    Parameters
    ----------
    kinematics : PandaWorld
        A world used only for kinematics.
    demonstrations : Demonstrations
        Joint-space demonstrations at a raster; the model's settings are the
        table positions actually reached (robot frame, metres) and its
        exemplars the raster positions.
    hand_space : bool, default False
        False: the model is trained on the joint angles and the finger
        opening only (8 channels) and its synthesis is executed as it is.
        True: the grasp point's position and approach axis (6 more channels,
        from forward kinematics) are learned too, and at synthesis every
        synthesized arm configuration is moved onto the synthesized hand
        pose by three least-squares IK steps. Joint angles are a nonlinear
        function of the table position, so blending them between exemplars
        misses the target by centimetres; the hand pose blends almost
        linearly, and the projection keeps the learned posture and timing.
    progress : bool, default False
        Show progress bars while training.
    **options
        Hyperparameters of :class:`~parametric_hmm.ParametricHMM`; the
        defaults are the paper's (20 states, durations 4 to 6, 100 samples,
        full covariances).

    Attributes
    ----------
    model_ : ParametricHMM
    """

    def __init__(
        self,
        kinematics: PandaWorld,
        demonstrations: Demonstrations,
        *,
        hand_space: bool = False,
        progress: bool = False,
        **options,
    ):
        from parametric_hmm.parametric import ParametricHMM

        self.kinematics = kinematics
        self.hand_space = bool(hand_space)
        sequences = demonstrations.sequences
        if self.hand_space:
            sequences = [
                np.column_stack([s, *kinematics.forward_kinematics(s[:, :7])]) for s in sequences
            ]
        self.model_ = ParametricHMM(**{**_PHMM_DEFAULTS, **options}).fit(
            sequences,
            demonstrations.parameters,
            groups=demonstrations.exemplar,
            rate=demonstrations.rate,
            progress=progress,
        )

    def trajectory(self, p) -> np.ndarray:
        """The synthesized movement at table position ``p`` (robot frame, metres).

        Returns
        -------
        ndarray of shape (n_frames, 8)
            Joint angles (radians) and finger opening (metres) at the
            training frame rate.
        """
        synthesized = self.model_.synthesize(np.asarray(p, dtype=float))
        if not self.hand_space:
            return synthesized
        return _project_onto_hand(self.kinematics, synthesized)


def _project_onto_hand(kinematics: PandaWorld, synthesized: np.ndarray) -> np.ndarray:
    """Move each synthesized arm configuration onto the synthesized hand pose.

    ``synthesized`` has columns: 7 joint angles, finger opening, grasp point
    (3), approach axis (3). The target orientation is the configuration's
    own, turned (minimally) so that its approach axis becomes the
    synthesized one.
    """
    joints = synthesized[:, :7]
    out = np.empty_like(joints)
    for k, (q, position, axis) in enumerate(
        zip(joints, synthesized[:, 8:11], synthesized[:, 11:14], strict=True)
    ):
        kinematics.reset(q)
        own = Rotation.from_quat(kinematics.end_effector_pose()[1])
        turn, _ = Rotation.align_vectors(
            [axis / np.linalg.norm(axis)], [own.apply([0.0, 0.0, 1.0])]
        )
        out[k] = kinematics.solve_ik(position, (turn * own).as_quat(), seed=q, iterations=3)
    return np.column_stack([out, synthesized[:, 7]])


def transport_trajectory(kinematics: PandaWorld, start_joints, box_xy, *, rate: float = RATE):
    """Carry a held object from where the arm is into the box, release it, go home.

    Straight minimum-jerk hand paths solved by inverse kinematics: up and
    over to 0.25 m above the box's centre (1.5 s), open the fingers
    (0.4 s), back to the home pose's hand position (1.5 s).

    Parameters
    ----------
    kinematics : PandaWorld
        A world used only for kinematics.
    start_joints : array-like of shape (7,)
        The arm's current joint angles, radians.
    box_xy : array-like of shape (2,)
        The box's centre, robot frame, metres.
    rate : float, default RATE
        Hz.

    Returns
    -------
    ndarray of shape (n_frames, 8)
    """
    start_joints = np.asarray(start_joints, dtype=float)
    kinematics.reset(start_joints)
    start = kinematics.end_effector_pose()[0]
    home = _home_position(kinematics)
    over = np.array([box_xy[0], box_xy[1], 0.25])
    tau_carry, tau_back = _tau(1.5, rate), _tau(1.5, rate)
    n_open = len(_tau(0.4, rate))
    positions = np.concatenate(
        [
            start[None],
            start + minimum_jerk(tau_carry)[:, None] * (over - start),
            _constant(over, n_open),
            over + minimum_jerk(tau_back)[:, None] * (home - over),
        ]
    )
    gripper = np.concatenate(
        [
            np.zeros(1 + len(tau_carry)),
            GRIPPER_OPEN * minimum_jerk(np.arange(1, n_open + 1) / n_open),
            _constant(GRIPPER_OPEN, len(tau_back)),
        ]
    )
    joints = np.empty((len(positions), 7))
    q = start_joints
    for k, position in enumerate(positions):
        q = kinematics.solve_ik(position, TOP_DOWN, seed=q, iterations=20 if k == 0 else 5)
        joints[k] = q
    return np.column_stack([joints, gripper])


# --------------------------------------------------------------- interaction


@dataclass(frozen=True)
class PickReport:
    """What happened to one object of a session.

    Attributes
    ----------
    target : int
        Index of the object the person pointed at.
    label : str or None
        Movement type the recognizer reported (None: no movement detected).
    recognized : tuple of float or None
        Recognized pointed-at position, the person's table frame, metres.
    position_error : float
        Distance of the recognized from the true position, metres (NaN when
        nothing was recognized).
    chosen : int or None
        Index of the object the robot picked (None: it did not act).
    lifted : bool
        The robot lifted the chosen object.
    in_box : bool
        The chosen object ended in the box.
    """

    target: int
    label: str | None
    recognized: tuple[float, float] | None
    position_error: float
    chosen: int | None
    lifted: bool
    in_box: bool

    @property
    def correct(self) -> bool:
        """The robot picked the object the person pointed at."""
        return self.chosen == self.target

    @property
    def success(self) -> bool:
        """End to end: the right object ended in the box."""
        return self.correct and self.in_box


@dataclass(frozen=True)
class Session:
    """A session of the interaction loop.

    Attributes
    ----------
    objects : ndarray of shape (n_objects, 2)
        Object positions, the person's table frame, metres.
    picks : list of PickReport
        One per object, in the order the person pointed at them.
    noise : float
        Tracker noise (standard deviation per coordinate), metres.
    """

    objects: np.ndarray
    picks: list
    noise: float

    @property
    def success_rate(self) -> float:
        """Fraction of objects that the robot put into the box when pointed at."""
        return float(np.mean([p.success for p in self.picks]))


def place_objects(
    n_objects: int, region, *, seed: int = 0, separation: float = 0.18, margin: float = 0.03
) -> np.ndarray:
    """Random object positions inside a table region, at least ``separation`` apart.

    Parameters
    ----------
    n_objects : int
        How many objects.
    region : tuple of 4 float
        ``(x_min, x_max, y_min, y_max)`` of the table region, metres.
    seed : int, default 0
    separation : float, default 0.18
        Minimum distance between objects, metres (a pick is right when the
        recognized position lies nearer the pointed-at object than any
        other, so this is twice the position error the loop tolerates).
    margin : float, default 0.03
        Distance kept from the region's border, metres.

    Returns
    -------
    ndarray of shape (n_objects, 2)

    Raises
    ------
    ValueError
        If the objects do not fit (after 10,000 draws).
    """
    if not isinstance(n_objects, int | np.integer) or n_objects < 1:
        raise ValueError(f"n_objects must be a positive integer, got {n_objects!r}")
    x0, x1, y0, y1 = region
    rng = np.random.default_rng(seed)
    objects: list[np.ndarray] = []
    for _ in range(10_000):
        candidate = rng.uniform([x0 + margin, y0 + margin], [x1 - margin, y1 - margin])
        if all(np.linalg.norm(candidate - o) >= separation for o in objects):
            objects.append(candidate)
            if len(objects) == n_objects:
                return np.array(objects)
    raise ValueError(
        f"{n_objects} objects {separation} m apart do not fit into the region {region}; "
        "use fewer objects or a smaller separation"
    )


_OBJECT_COLOURS = (
    (0.85, 0.2, 0.15, 1.0),
    (0.2, 0.65, 0.25, 1.0),
    (0.95, 0.75, 0.1, 1.0),
    (0.55, 0.3, 0.75, 1.0),
    (0.1, 0.65, 0.75, 1.0),
    (0.95, 0.5, 0.1, 1.0),
)


_DROP_SLOTS = np.array([[-0.05, -0.06], [0.05, 0.06], [-0.05, 0.06], [0.05, -0.06]])
"""Where in the box (offsets from its centre, metres) successive objects are dropped."""
_MAX_WAIT = 3.0  # seconds of extra rest the person waits for the recognizer's report


def _pointing_stream(movement: np.ndarray, rate: float, rest: float) -> np.ndarray:
    """A movement with ``rest`` seconds of its first and last frame around it."""
    n_rest = round(rest * rate)
    return np.vstack([_constant(movement[0], n_rest), movement, _constant(movement[-1], n_rest)])


def run_session(
    world: PandaWorld,
    kinematics: PandaWorld,
    streaming,
    grasp: Callable[[np.ndarray], np.ndarray],
    transform: TableTransform,
    objects,
    *,
    noise: float = 0.03,
    seed: int = 0,
    rate: float = RATE,
    on_frame: Callable[[str, np.ndarray | None], None] | None = None,
) -> Session:
    """The interaction loop: a person points at objects, the robot clears them away.

    For every object, in a random order, the simulated person (the table-top
    simulator) points at it; every coordinate of the tracked points gets
    i.i.d. Gaussian tracker noise; the frames are fed one by one to the
    streaming recognizer, with a second of rest before and after (and up to
    three more seconds of rest while no movement has been reported). When it
    reports a pointing movement, the robot grasps the object on the table
    nearest the recognized position (with ``grasp``), carries it into the
    box and returns home. Other movement types, or none, leave the object.

    Parameters
    ----------
    world : PandaWorld
        The physics world with a box; its cubes are replaced.
    kinematics : PandaWorld
        A world used only for kinematics.
    streaming : object
        Has ``update(frame) -> list of events``, each event with ``label``
        and ``parameter`` (table position, the person's frame), e.g. a
        :class:`~parametric_hmm.StreamingRecognizer` at ``rate``.
    grasp : callable
        From a table position (robot frame, shape (2,)) to a grasp
        trajectory (n_frames, 8) at ``rate``, e.g. :meth:`PHMMPolicy.trajectory`.
    transform : TableTransform
        From the person's table frame to the robot's.
    objects : array-like of shape (n_objects, 2)
        Object positions, the person's frame, metres.
    noise : float, default 0.03
        Tracker noise, standard deviation per coordinate, metres.
    seed : int, default 0
        Seeds the order, the person's movements and the noise.
    rate : float, default RATE
        Frame rate of the tracker and the robot, Hz.
    on_frame : callable, optional
        Called as ``on_frame(phase, person)`` for every frame of the person's
        stream (phase ``"person"``, person's points (21,) in the robot frame)
        and of the robot's movements (phases ``"reach"``, ``"carry"``, with
        ``None``), e.g. to render pictures.

    Returns
    -------
    Session
    """
    from parametric_hmm.datasets import simulate_table_top

    objects = _as_positions(objects, "objects")
    if not np.isfinite(noise) or noise < 0:
        raise ValueError(f"noise must be a standard deviation >= 0 in metres, got {noise!r}")
    if world.box_position is None:
        raise ValueError("run_session needs a world with a box: PandaWorld(box_position=(x, y))")
    rng = np.random.default_rng(seed)
    world.remove_objects()
    robot_xy = transform.to_robot(objects)
    cubes = [
        world.add_cube(xy, _OBJECT_COLOURS[i % len(_OBJECT_COLOURS)])
        for i, xy in enumerate(robot_xy)
    ]
    world.reset()
    world.step(round(0.2 / world.time_step))
    cleared: set[int] = set()
    picks = []
    for k, target in enumerate(rng.permutation(len(objects))):
        movement = simulate_table_top(
            "point", objects[target][None], seed=seed * 1000 + k, rate=rate, marker_noise=0.0
        ).sequences[0]
        stream = _pointing_stream(movement, rate, rest=1.0)
        stream = stream + rng.normal(0.0, noise, stream.shape)
        events = []
        for frame in stream:
            events.extend(streaming.update(frame))
            if on_frame is not None:
                on_frame("person", _person_in_robot_frame(transform, frame))
        for _ in range(round(_MAX_WAIT * rate)):  # the person rests until the robot responds
            if events:
                break
            rest = movement[-1] + rng.normal(0.0, noise, movement.shape[1])
            events.extend(streaming.update(rest))
        pointing = [e for e in events if e.label == "point"]
        label = events[0].label if events else None
        if not pointing:
            picks.append(PickReport(int(target), label, None, float("nan"), None, False, False))
            continue
        recognized = np.asarray(pointing[0].parameter, dtype=float)
        remaining = [i for i in range(len(objects)) if i not in cleared]
        positions = np.array([world.object_position(cubes[i])[:2] for i in remaining])
        distances = np.linalg.norm(positions - transform.to_robot(recognized), axis=1)
        chosen = remaining[int(np.argmin(distances))]
        cube = cubes[chosen]
        reach = execute(
            world,
            grasp(world.object_position(cube)[:2]),
            rate=rate,
            cube=cube,
            settle=0.3,
            on_frame=_phase_hook(on_frame, "reach"),
        )
        lifted = reach.lifted
        in_box = False
        if lifted:
            drop = world.box_position + _DROP_SLOTS[len(cleared) % len(_DROP_SLOTS)]
            carry = transport_trajectory(kinematics, world.joint_positions(), drop, rate=rate)
            execute(
                world,
                carry,
                rate=rate,
                settle=0.5,
                reset=False,
                on_frame=_phase_hook(on_frame, "carry"),
            )
            in_box = world.in_box(cube)
        if in_box:
            cleared.add(chosen)
        world.reset()
        picks.append(
            PickReport(
                int(target),
                "point",
                (float(recognized[0]), float(recognized[1])),
                float(np.linalg.norm(recognized - objects[target])),
                int(chosen),
                bool(lifted),
                bool(in_box),
            )
        )
    return Session(objects.copy(), picks, float(noise))


def _phase_hook(on_frame, phase: str):
    """An ``execute`` frame callback that reports ``phase`` to ``on_frame``."""
    return None if on_frame is None else (lambda _frame: on_frame(phase, None))


def _person_in_robot_frame(transform: TableTransform, frame: np.ndarray) -> np.ndarray:
    """The person's tracked points (21,), moved into the robot frame (21,)."""
    points = np.reshape(frame, (-1, 3))
    moved = np.column_stack([transform.to_robot(points[:, :2]), points[:, 2]])
    return moved.ravel()


# ------------------------------------------------------------------ pictures

_SKELETON = ((0, 1), (1, 2), (2, 3), (3, 5), (5, 4), (3, 6))  # sternum-shoulder-...-index, thumb


def _stick_figure(points: np.ndarray, per_segment: int = 6) -> np.ndarray:
    """Points along the segments between tracked points (21,) -> (m, 3), for drawing."""
    joints = np.reshape(points, (-1, 3))
    s = np.linspace(0.0, 1.0, per_segment, endpoint=False)[:, None]
    along = [joints[a] + s * (joints[b] - joints[a]) for a, b in _SKELETON]
    return np.vstack([*along, joints[4][None]])


class FrameRecorder:
    """Renders camera frames during a session, for an animation and a picture strip.

    Use as the ``on_frame`` callback of :func:`run_session`. Every
    ``every``-th frame of the first ``n_picks`` objects is rendered (the
    person's tracked points drawn as small spheres); the phase of each frame
    is kept so that key moments can be picked afterwards.

    Parameters
    ----------
    world : PandaWorld
    every : int, default 6
        Render every this many frames (10 per second at 60 Hz).
    n_picks : int, default 1
        Record this many objects of the session.
    camera : Camera, optional
    """

    def __init__(self, world: PandaWorld, *, every: int = 6, n_picks: int = 1, camera=None):
        self.world = world
        self.every = int(every)
        self.n_picks = int(n_picks)
        self.camera = camera
        self.frames: list[np.ndarray] = []
        self.phases: list[str] = []
        self._count = 0
        self._pick = 0
        self._last = None

    def __call__(self, phase: str, person) -> None:
        if phase == "person" and self._last not in (None, "person"):
            self._pick += 1
        self._last = phase
        if person is not None:
            self.world.show_points(_stick_figure(person))
        if self._pick < self.n_picks and self._count % self.every == 0:
            self.frames.append(self.world.render(self.camera))
            self.phases.append(phase)
        self._count += 1

    def key_frames(self) -> list[tuple[str, np.ndarray]]:
        """Six captioned moments of the first object: pointing, reach, grasp, lift, carry, drop."""
        picks = [
            ("the person points", "person", 0.6),
            ("the robot reaches", "reach", 0.35),
            ("grasps", "reach", 0.62),
            ("lifts", "reach", 1.0),
            ("carries", "carry", 0.35),
            ("drops it in the box", "carry", 0.6),
        ]
        out = []
        for caption, phase, where in picks:
            index = [i for i, p in enumerate(self.phases) if p == phase]
            if index:
                out.append(
                    (caption, self.frames[index[min(len(index) - 1, int(where * len(index)))]])
                )
        return out


def save_strip(frames: list[tuple[str, np.ndarray]], path) -> None:
    """Captioned frames side by side in one PNG.

    Parameters
    ----------
    frames : list of (str, ndarray of shape (h, w, 3))
        Caption and RGB image, all of one size.
    path : str or Path
    """
    from PIL import Image, ImageDraw

    if not frames:
        raise ValueError("save_strip needs at least one frame")
    height, width = frames[0][1].shape[:2]
    strip = Image.new("RGB", (width * len(frames), height + 22), "white")
    draw = ImageDraw.Draw(strip)
    for i, (caption, image) in enumerate(frames):
        strip.paste(Image.fromarray(image), (i * width, 22))
        draw.text((i * width + 6, 5), f"{i + 1}. {caption}", fill="black")
    strip.save(path)


def save_gif(frames: list[np.ndarray], path, *, fps: float = 10.0) -> None:
    """An animated GIF of RGB frames (h, w, 3), looping."""
    from PIL import Image

    if not frames:
        raise ValueError("save_gif needs at least one frame")
    images = [
        Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in frames
    ]
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=round(1000 / fps),
        loop=0,
        optimize=True,
    )


def plot_joint_trajectories(
    trajectories: dict, path, *, rate: float = RATE, title: str = ""
) -> None:
    """The seven joint angles and the finger opening of several trajectories over time.

    Parameters
    ----------
    trajectories : dict of str to ndarray of shape (n_frames, 8)
        Label and trajectory.
    path : str or Path
        PNG file.
    rate : float, default RATE
        Hz.
    title : str
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), sharex=True)
    names = [f"joint {j + 1} (rad)" for j in range(7)] + ["finger opening (cm)"]
    for label, trajectory in trajectories.items():
        t = np.arange(len(trajectory)) / rate
        for c, ax in enumerate(axes.flat):
            scale = 100.0 if c == 7 else 1.0
            ax.plot(t, scale * trajectory[:, c], label=label, lw=1.4)
    for ax, name in zip(axes.flat, names, strict=True):
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------- the full run

METHODS = {
    "phmm": "PHMM, joint space",
    "phmm_hand": "PHMM, joint + hand space, IK-projected",
    "blend": "bilinear blend of exemplar means",
    "ik": "direct IK, straight path (ceiling)",
}
"""Names of the compared methods, as they appear in the results."""


def train_human_recognizer(train, *, noise: float, rate: float = RATE, progress: bool = False):
    """Pointing and grasping PHMMs on the person's training set, as a streaming recognizer.

    Parameters
    ----------
    train : MovementSet
        The person's training movements (e.g. ``paper_protocol()["train"]``).
    noise : float
        Tracker noise assumed by the recognizer, metres per coordinate.
    rate : float, default RATE
        Hz.
    progress : bool, default False

    Returns
    -------
    StreamingRecognizer
    """
    from parametric_hmm.parametric import ParametricHMM
    from parametric_hmm.recognition import MovementRecognizer
    from parametric_hmm.streaming import StreamingRecognizer

    models = {
        kind: ParametricHMM(**_PHMM_DEFAULTS).fit(train.select(label=kind), progress=progress)
        for kind in ("point", "grasp")
    }
    return StreamingRecognizer(MovementRecognizer(models, observation_noise=noise), rate)


def run_robot_demo(
    out,
    *,
    n_objects: int = 5,
    noise: float = 0.03,
    seed: int = 0,
    repetitions: int = 10,
    progress: bool = True,
) -> dict:
    """The whole robot demo: learn, execute at the test raster, interact, draw.

    1. Demonstrate grasping and pointing to the robot at the 3×3 training
       raster (``repetitions`` each), train the PHMMs and the blending
       baseline.
    2. Execute every method at the 5×7 test raster and measure reach error,
       grasp success, joint limits and peak jerk (:func:`summarize_trials`).
    3. Train the person's pointing and grasping PHMMs on the simulated paper
       protocol, and run an interaction session with ``n_objects`` objects
       and tracker noise ``noise``.
    4. Write ``results.json``, ``report.md``, ``robot_strip.png``,
       ``robot_session.gif`` and ``robot_joints.png`` into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created).
    n_objects : int, default 5
    noise : float, default 0.03
        Tracker noise, metres per coordinate.
    seed : int, default 0
    repetitions : int, default 10
        Demonstrations per raster position and movement type.
    progress : bool, default True
        Progress bars.

    Returns
    -------
    dict
        What ``results.json`` holds: ``summary``, ``trials``, ``session``,
        ``timings`` (seconds), ``settings``, ``versions``.
    """
    import json
    import time
    from pathlib import Path

    import parametric_hmm
    from parametric_hmm.datasets import TABLE_REGION, paper_protocol, table_raster
    from parametric_hmm.experiments.robot_sim import require_pybullet

    pybullet = require_pybullet()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    transform = TableTransform.from_raster(table_raster(3, 3))
    train_raster = transform.to_robot(table_raster(3, 3))
    test_raster = transform.to_robot(table_raster(5, 7))
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[name] = round(now - clock, 2)
        clock = now

    with PandaWorld(box_position=None) as kinematics, PandaWorld() as world:
        trials, policies, plotted = [], {}, {}
        for i, kind in enumerate(KINDS):
            demos = record_demonstrations(
                kinematics,
                kind,
                train_raster,
                repetitions=repetitions,
                seed=seed + i,
                progress=progress,
            )
            lap(f"demonstrate_{kind}")
            policies[kind] = {
                "phmm": PHMMPolicy(kinematics, demos).trajectory,
                "phmm_hand": PHMMPolicy(kinematics, demos, hand_space=True).trajectory,
                "blend": ExemplarBlend(demos).synthesize,
                "ik": lambda p, kind=kind: ik_trajectory(kinematics, kind, p),
            }
            lap(f"train_{kind}")
            trials += evaluate_methods(world, policies[kind], kind, test_raster, progress=progress)
            lap(f"execute_{kind}")
        between = test_raster[
            np.argmin(np.linalg.norm(test_raster - (train_raster[0] + train_raster[4]) / 2, axis=1))
        ]
        plotted = {METHODS[name]: policies["grasp"][name](between) for name in METHODS}

        protocol = paper_protocol(seed)
        streaming = train_human_recognizer(protocol["train"], noise=noise, progress=progress)
        lap("train_person_models")
        objects = place_objects(n_objects, TABLE_REGION, seed=seed)
        recorder = FrameRecorder(world)
        session = run_session(
            world,
            kinematics,
            streaming,
            policies["grasp"]["phmm_hand"],
            transform,
            objects,
            noise=noise,
            seed=seed,
            on_frame=recorder,
        )
        final = world.render()
        lap("session")

    ending = "all objects cleared" if session.success_rate == 1.0 else "end of the session"
    strip = [*recorder.key_frames(), (ending, final)]
    save_strip(strip, out / "robot_strip.png")
    save_gif(recorder.frames, out / "robot_session.gif")
    plot_joint_trajectories(
        plotted,
        out / "robot_joints.png",
        title=f"grasp at ({between[0]:.3f}, {between[1]:.3f}) m, between four exemplars",
    )
    lap("pictures")

    results = {
        "summary": summarize_trials(trials),
        "methods": METHODS,
        "trials": [t.__dict__ for t in trials],
        "session": {
            "success_rate": session.success_rate,
            "noise": session.noise,
            "objects": session.objects.tolist(),
            "picks": [
                {**p.__dict__, "correct": p.correct, "success": p.success} for p in session.picks
            ],
        },
        "timings": timings,
        "settings": {
            "seed": seed,
            "n_objects": n_objects,
            "noise": noise,
            "repetitions": repetitions,
            "rate": RATE,
            "transform": transform.__dict__,
        },
        "versions": {
            "parametric_hmm": parametric_hmm.__version__,
            "pybullet": str(pybullet.getAPIVersion()),
            "numpy": np.__version__,
        },
    }
    (out / "results.json").write_text(json.dumps(results, indent=2, allow_nan=True))
    (out / "report.md").write_text(format_report(results))
    return results


def format_report(results: dict) -> str:
    """The robot demo's results as Markdown tables (what ``phmm robot-demo`` prints)."""
    lines = [
        "| movement | method | reach error, mean / max (cm) | grasp success "
        "| within joint limits | peak jerk, median (rad/s³) |",
        "|---|---|---|---|---|---|",
    ]
    for kind, methods in results["summary"].items():
        for name, entry in methods.items():
            success = f"{entry['grasp_success']:.0%}" if "grasp_success" in entry else "-"
            lines.append(
                f"| {kind} | {results['methods'][name]} | "
                f"{entry['reach_error_cm_mean']:.2f} / {entry['reach_error_cm_max']:.2f} | "
                f"{success} | {entry['within_limits']:.0%} | {entry['peak_jerk_median']:.0f} |"
            )
    session = results["session"]
    lines += [
        "",
        f"Interaction session: {len(session['picks'])} objects, tracker noise "
        f"{100 * session['noise']:.0f} cm per coordinate.",
        "",
        "| object | recognized as | position error (cm) | picked | lifted | in box |",
        "|---|---|---|---|---|---|",
    ]
    for pick in session["picks"]:
        error = pick["position_error"]
        lines.append(
            f"| {pick['target']} | {pick['label']} | "
            f"{'-' if error != error else f'{100 * error:.1f}'} | "
            f"{_chosen(pick)} | "
            f"{'yes' if pick['lifted'] else 'no'} | {'yes' if pick['in_box'] else 'no'} |"
        )
    lines += ["", f"End-to-end success rate: {session['success_rate']:.0%}", ""]
    return "\n".join(lines)


def _chosen(pick: dict) -> str:
    if pick["chosen"] is None:
        return "-"
    return f"{pick['chosen']} ({'right' if pick['correct'] else 'wrong'})"
