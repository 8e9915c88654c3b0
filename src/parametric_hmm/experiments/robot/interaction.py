"""The interaction loop: a person points at objects, the robot clears them away."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from parametric_hmm._validation import check_count
from parametric_hmm.experiments.robot.execution import execute
from parametric_hmm.experiments.robot.frames import RATE, TableTransform, as_positions
from parametric_hmm.experiments.robot.paths import repeated
from parametric_hmm.experiments.robot.policies import transport_trajectory
from parametric_hmm.experiments.robot.world import PandaWorld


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
class SessionReport:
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
    check_count(n_objects, "n_objects")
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
    return np.vstack([repeated(movement[0], n_rest), movement, repeated(movement[-1], n_rest)])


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
) -> SessionReport:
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
        ``grasp(p, start)``: from a table position (robot frame, shape (2,))
        and the arm's current joint angles (7,) to a grasp trajectory
        (n_frames, 8) at ``rate`` that starts there, e.g.
        :meth:`PHMMPolicy.trajectory`.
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
    SessionReport
    """
    from parametric_hmm.datasets import simulate_table_top

    objects = as_positions(objects, "objects")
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
        recognized = np.asarray(pointing[0].setting, dtype=float)
        remaining = [i for i in range(len(objects)) if i not in cleared]
        positions = np.array([world.object_position(cubes[i])[:2] for i in remaining])
        distances = np.linalg.norm(positions - transform.to_robot(recognized), axis=1)
        chosen = remaining[int(np.argmin(distances))]
        cube = cubes[chosen]
        reach = execute(
            world,
            grasp(world.object_position(cube)[:2], world.joint_positions()),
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
    return SessionReport(objects.copy(), picks, float(noise))


def _phase_hook(on_frame, phase: str):
    """An ``execute`` frame callback that reports ``phase`` to ``on_frame``."""
    return None if on_frame is None else (lambda _frame: on_frame(phase, None))


def _person_in_robot_frame(transform: TableTransform, frame: np.ndarray) -> np.ndarray:
    """The person's tracked points (21,), moved into the robot frame (21,)."""
    points = np.reshape(frame, (-1, 3))
    moved = np.column_stack([transform.to_robot(points[:, :2]), points[:, 2]])
    return moved.ravel()
