"""A headless pybullet world: a Franka Panda on a table with small cubes and a box.

Everything here is geometry and physics plumbing for the robot demo
(:mod:`parametric_hmm.experiments.robot`); it knows nothing of movement models.
The world runs in pybullet's ``DIRECT`` mode (no window, no network); the robot
model is the Franka Panda shipped inside the ``pybullet_data`` package.

Frames and units
----------------
The robot frame has its origin at the robot's base on the table top, x pointing
away from the robot across the table, y to the robot's left, z up; metres,
radians, seconds. The table top is the plane z = 0.
"""

from __future__ import annotations

import numpy as np

from parametric_hmm.experiments.robot.camera import Camera, render_image

__all__ = [
    "ARM_JOINTS",
    "BOX_INNER",
    "FINGER_JOINTS",
    "GRIPPER_OPEN",
    "HOME_POSE",
    "TOP_DOWN",
    "PandaWorld",
    "require_pybullet",
]

ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
"""Indices of the Panda's seven revolute arm joints in ``panda.urdf``."""

FINGER_JOINTS = (9, 10)
"""Indices of the two prismatic finger joints (each opens 0 to 0.04 m)."""

_GRASP_LINK = 11  # "panda_grasptarget": between the finger pads, 0.105 m below the hand

GRIPPER_OPEN = 0.08
"""Full opening between the fingers, metres (each finger travels half of it)."""

HOME_POSE = np.array([0.0, -0.45, 0.0, -2.4, 0.0, 1.95, np.pi / 4])
"""Arm joint angles (radians) of the rest pose: hand above the table, fingers down."""

TOP_DOWN = (1.0, 0.0, 0.0, 0.0)
"""Quaternion (x, y, z, w) of the gripper pointing straight down."""

BOX_INNER = (0.22, 0.26)
"""Inner size (x, y) of the box that picked objects go into, metres."""

_BOX_HEIGHT = 0.07  # height of the box walls, metres
_TABLE_EXTENT = ((-0.3, 0.75), (-0.8, 0.8))  # x and y range of the table top, metres
_TABLE_THICKNESS = 0.05
_CUBE_SIZE = 0.04
_CUBE_MASS = 0.05
_FRICTION = 1.5
_ARM_FORCES = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)  # newton metres, panda.urdf efforts
_FINGER_FORCE = 40.0  # newtons
_IK_DAMPING = 1e-3  # damped least squares, metres (radians)
_IK_POSTURE_GAIN = 0.05  # pull of the redundancy towards the home pose per step


def require_pybullet():
    """Import pybullet, or raise an ImportError that names the optional extra.

    Returns
    -------
    module
        The ``pybullet`` module.
    """
    try:
        import pybullet
    except ImportError as error:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "the robot demo needs pybullet, which is an optional extra: "
            'pip install "parametric-hmm[robot]"'
        ) from error
    return pybullet


class PandaWorld:
    """A Franka Panda on a table in a headless pybullet simulation.

    Parameters
    ----------
    time_step : float, default 1/240
        Physics step, seconds.
    box_position : tuple of float or None, default (0.05, 0.6)
        x, y of the centre of the open box that picked objects are put into,
        metres in the robot frame; ``None`` for no box.

    Notes
    -----
    Use as a context manager (or call :meth:`close`) to free the simulation.
    Kinematic helpers (:meth:`solve_ik`, :meth:`reset`) move the arm without
    physics; :meth:`command` and :meth:`step` run it under position control.
    """

    def __init__(self, *, time_step: float = 1.0 / 240.0, box_position=(0.05, 0.6)):
        if not np.isfinite(time_step) or time_step <= 0:
            raise ValueError(f"time_step must be a positive number of seconds, got {time_step!r}")
        pybullet = require_pybullet()
        import pybullet_data
        from pybullet_utils.bullet_client import BulletClient

        self._pb = pybullet
        self.client = BulletClient(connection_mode=pybullet.DIRECT)
        self.time_step = float(time_step)
        self.client.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.client.setGravity(0.0, 0.0, -9.81)
        self.client.setTimeStep(self.time_step)
        self._table = self._add_table()
        self.robot = self.client.loadURDF(
            "franka_panda/panda.urdf", [0.0, 0.0, 0.0], useFixedBase=True
        )
        info = [self.client.getJointInfo(self.robot, j) for j in ARM_JOINTS]
        self.lower_limits = np.array([i[8] for i in info])
        self.upper_limits = np.array([i[9] for i in info])
        for link in (*FINGER_JOINTS, _GRASP_LINK):
            self.client.changeDynamics(self.robot, link, lateralFriction=_FRICTION)
        self.objects: list[int] = []
        self._markers: list[int] = []
        self.box_position = None if box_position is None else np.asarray(box_position, float)
        if box_position is not None:
            self._add_box(self.box_position)
        self.reset()

    # ------------------------------------------------------------------ scene

    def _add_table(self) -> int:
        (x0, x1), (y0, y1) = _TABLE_EXTENT
        half = [(x1 - x0) / 2, (y1 - y0) / 2, _TABLE_THICKNESS / 2]
        centre = [(x0 + x1) / 2, (y0 + y1) / 2, -_TABLE_THICKNESS / 2]
        return self._static_box(half, centre, (0.72, 0.58, 0.42, 1.0))

    def _add_box(self, centre, wall=0.01) -> None:
        colour = (0.25, 0.35, 0.6, 1.0)
        cx, cy = centre
        hx, hy, height = BOX_INNER[0] / 2, BOX_INNER[1] / 2, _BOX_HEIGHT
        self._static_box([hx + wall, hy + wall, wall / 2], [cx, cy, wall / 2], colour)
        for sign in (-1.0, 1.0):
            self._static_box(
                [wall / 2, hy + wall, height / 2],
                [cx + sign * (hx + wall / 2), cy, height / 2],
                colour,
            )
            self._static_box(
                [hx, wall / 2, height / 2], [cx, cy + sign * (hy + wall / 2), height / 2], colour
            )

    def _static_box(self, half_extents, centre, rgba) -> int:
        c = self.client
        shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half_extents)
        visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba)
        return c.createMultiBody(0.0, shape, visual, centre)

    def add_cube(self, xy, rgba=(0.85, 0.2, 0.15, 1.0)) -> int:
        """Put a small cube (side 0.04 m, 0.05 kg) on the table.

        Parameters
        ----------
        xy : array-like of shape (2,)
            Position of the cube's centre on the table, metres.
        rgba : tuple of float
            Colour.

        Returns
        -------
        int
            The cube's body id.
        """
        xy = np.asarray(xy, dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise ValueError(f"xy must be two finite numbers (metres), got {xy!r}")
        c = self.client
        half = [_CUBE_SIZE / 2] * 3
        shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
        visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        body = c.createMultiBody(_CUBE_MASS, shape, visual, [xy[0], xy[1], _CUBE_SIZE / 2])
        c.changeDynamics(body, -1, lateralFriction=_FRICTION, spinningFriction=0.002)
        self.objects.append(body)
        return body

    def remove_objects(self) -> None:
        """Remove every cube added with :meth:`add_cube`."""
        for body in self.objects:
            self.client.removeBody(body)
        self.objects.clear()

    @property
    def cube_size(self) -> float:
        """Side length of the cubes, metres."""
        return _CUBE_SIZE

    def object_position(self, body: int) -> np.ndarray:
        """Position of a body's centre, array of shape (3,), metres."""
        return np.array(self.client.getBasePositionAndOrientation(body)[0])

    def is_lifted(self, body: int, height: float = 0.05) -> bool:
        """Whether a cube is held at least ``height`` metres above its resting height."""
        return bool(self.object_position(body)[2] - _CUBE_SIZE / 2 >= height)

    def in_box(self, body: int) -> bool:
        """Whether a cube rests inside the box: within its walls, at most one cube above them."""
        if self.box_position is None:
            return False
        position = self.object_position(body)
        inside = np.abs(position[:2] - self.box_position) < np.asarray(BOX_INNER) / 2
        return bool(np.all(inside) and position[2] < _BOX_HEIGHT + _CUBE_SIZE)

    # -------------------------------------------------------------- the robot

    def reset(self, joints=None, gripper: float = GRIPPER_OPEN) -> None:
        """Place the arm kinematically (no physics) and hold it there.

        Parameters
        ----------
        joints : array-like of shape (7,), optional
            Arm joint angles, radians; the home pose when omitted.
        gripper : float, default GRIPPER_OPEN
            Opening between the fingers, metres.
        """
        joints = HOME_POSE if joints is None else self._check_joints(joints)
        self._place(joints)
        for j in FINGER_JOINTS:
            self.client.resetJointState(self.robot, j, gripper / 2)
        self.command(joints, gripper)

    def _place(self, joints: np.ndarray) -> None:
        """Set the arm's joint angles kinematically, leaving the motor targets alone."""
        for j, q in zip(ARM_JOINTS, joints, strict=True):
            self.client.resetJointState(self.robot, j, float(q))

    def _check_joints(self, joints) -> np.ndarray:
        joints = np.asarray(joints, dtype=float)
        if joints.shape != (len(ARM_JOINTS),) or not np.all(np.isfinite(joints)):
            raise ValueError(f"expected 7 finite arm joint angles (radians), got {joints!r}")
        return joints

    def command(self, joints, gripper: float) -> None:
        """Set position-control targets for the arm and the gripper.

        Parameters
        ----------
        joints : array-like of shape (7,)
            Target arm joint angles, radians.
        gripper : float
            Target opening between the fingers, metres (clipped to the
            mechanical range 0 to 0.08, as the real gripper's driver does).
        """
        joints = self._check_joints(joints)
        c = self.client
        c.setJointMotorControlArray(
            self.robot,
            ARM_JOINTS,
            c.POSITION_CONTROL,
            targetPositions=list(joints),
            forces=_ARM_FORCES,
        )
        finger = float(np.clip(gripper, 0.0, GRIPPER_OPEN)) / 2
        c.setJointMotorControlArray(
            self.robot,
            FINGER_JOINTS,
            c.POSITION_CONTROL,
            targetPositions=[finger, finger],
            forces=[_FINGER_FORCE, _FINGER_FORCE],
        )

    def step(self, n_steps: int = 1) -> None:
        """Advance the physics by ``n_steps`` time steps."""
        for _ in range(int(n_steps)):
            self.client.stepSimulation()

    def joint_positions(self) -> np.ndarray:
        """Current arm joint angles, array of shape (7,), radians."""
        return np.array([s[0] for s in self.client.getJointStates(self.robot, ARM_JOINTS)])

    def gripper_opening(self) -> float:
        """Current opening between the fingers, metres."""
        return float(sum(s[0] for s in self.client.getJointStates(self.robot, FINGER_JOINTS)))

    def end_effector_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose of the grasp point between the finger pads.

        Returns
        -------
        position : ndarray of shape (3,)
            Metres, robot frame.
        orientation : ndarray of shape (4,)
            Quaternion (x, y, z, w).
        """
        state = self.client.getLinkState(self.robot, _GRASP_LINK, computeForwardKinematics=True)
        return np.array(state[4]), np.array(state[5])

    def within_limits(self, joints, tolerance: float = 0.0) -> np.ndarray:
        """Whether joint angles respect the Panda's limits.

        Parameters
        ----------
        joints : array-like of shape (..., 7)
            Arm joint angles, radians.
        tolerance : float, default 0
            Allowed excess beyond a limit, radians.

        Returns
        -------
        ndarray of bool, shape (...)
            True where all seven joints are inside their limits.
        """
        joints = np.asarray(joints, dtype=float)
        if joints.shape[-1:] != (len(ARM_JOINTS),):
            raise ValueError(f"expected arm joint angles of shape (..., 7), got {joints.shape}")
        above_lower = joints >= self.lower_limits - tolerance
        below_upper = joints <= self.upper_limits + tolerance
        return np.all(above_lower & below_upper, axis=-1)

    def solve_ik(self, position, orientation=TOP_DOWN, seed=None, *, iterations: int = 5):
        """Arm joint angles that put the grasp point at a pose (damped least squares).

        Starting from ``seed``, a fixed number of damped least-squares steps
        (Jacobians from pybullet) move the grasp point towards the target
        pose, while the arm's redundancy is drawn gently towards the home
        pose in the Jacobian's null space. With a fixed number of steps the
        solution is a smooth function of the target and the seed, so a path
        solved frame by frame, each seeded with the previous solution, gives
        a smooth joint trajectory. The arm is left at the solution; do not
        call this while a movement is being simulated.

        Parameters
        ----------
        position : array-like of shape (3,)
            Target of the grasp point, metres.
        orientation : array-like of shape (4,), default TOP_DOWN
            Target quaternion (x, y, z, w).
        seed : array-like of shape (7,), optional
            Starting joint angles (the home pose when omitted).
        iterations : int, default 5
            Least-squares steps; a few suffice for a target within about a
            centimetre of the seed's pose, far targets need more (or a path).

        Returns
        -------
        ndarray of shape (7,)
            Joint angles, radians, clipped to the joint limits.
        """
        from scipy.spatial.transform import Rotation

        target = np.asarray(position, dtype=float)
        goal = Rotation.from_quat(np.asarray(orientation, dtype=float))
        q = HOME_POSE.copy() if seed is None else self._check_joints(seed).copy()
        zeros = [0.0] * (len(ARM_JOINTS) + len(FINGER_JOINTS))
        for _ in range(int(iterations)):
            self._place(q)
            current, quaternion = self.end_effector_pose()
            error = np.concatenate(
                [target - current, (goal * Rotation.from_quat(quaternion).inv()).as_rotvec()]
            )
            fingers = [s[0] for s in self.client.getJointStates(self.robot, FINGER_JOINTS)]
            linear, angular = self.client.calculateJacobian(
                self.robot, _GRASP_LINK, [0.0, 0.0, 0.0], [*q, *fingers], zeros, zeros
            )
            jacobian = np.vstack([np.asarray(linear)[:, :7], np.asarray(angular)[:, :7]])
            gram = jacobian @ jacobian.T + _IK_DAMPING**2 * np.eye(6)
            pseudo_inverse = jacobian.T @ np.linalg.solve(gram, np.eye(6))
            null_space = np.eye(7) - pseudo_inverse @ jacobian
            q = q + pseudo_inverse @ error + _IK_POSTURE_GAIN * null_space @ (HOME_POSE - q)
            q = np.clip(q, self.lower_limits, self.upper_limits)
        self._place(q)
        return q

    def forward_kinematics(self, joints) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-point positions and approach axes for arm configurations.

        The arm is moved kinematically through the configurations and left
        at the last one; do not call this while a movement is being simulated.

        Parameters
        ----------
        joints : array-like of shape (n, 7)
            Arm joint angles, radians.

        Returns
        -------
        positions : ndarray of shape (n, 3)
            Grasp point, metres.
        axes : ndarray of shape (n, 3)
            Unit approach axis of the gripper (from the hand through the fingers).
        """
        from scipy.spatial.transform import Rotation

        joints = np.asarray(joints, dtype=float)
        if joints.ndim != 2 or joints.shape[1] != len(ARM_JOINTS):
            raise ValueError(f"expected arm joint angles of shape (n, 7), got {joints.shape}")
        positions, quaternions = [], []
        for q in joints:
            self._place(q)
            position, quaternion = self.end_effector_pose()
            positions.append(position)
            quaternions.append(quaternion)
        axes = Rotation.from_quat(np.array(quaternions)).apply([0.0, 0.0, 1.0])
        return np.array(positions), axes

    # ---------------------------------------------------------------- picture

    def show_points(self, points, radius: float = 0.016, rgba=(0.95, 0.85, 0.7, 1.0)) -> None:
        """Draw (or move) small visual-only spheres, e.g. a tracked person's points.

        The first call creates one sphere per point; later calls move them
        and must pass the same number of points. Spheres have no collision
        shape and no mass: they only show up in :meth:`render`.

        Parameters
        ----------
        points : array-like of shape (n, 3)
            Sphere centres, metres.
        radius : float, default 0.012
            Metres.
        rgba : tuple of float
            Colour.
        """
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3), got {points.shape}")
        c = self.client
        if not self._markers:
            visual = c.createVisualShape(c.GEOM_SPHERE, radius=radius, rgbaColor=rgba)
            self._markers = [c.createMultiBody(0.0, -1, visual, list(point)) for point in points]
        elif len(points) != len(self._markers):
            raise ValueError(
                f"show_points was first called with {len(self._markers)} points, now with "
                f"{len(points)}"
            )
        for body, point in zip(self._markers, points, strict=True):
            c.resetBasePositionAndOrientation(body, list(point), [0.0, 0.0, 0.0, 1.0])

    def render(self, camera: Camera | None = None) -> np.ndarray:
        """A camera frame of the world (:func:`~.camera.render_image`).

        Parameters
        ----------
        camera : Camera, optional
            Viewpoint and image size; the default overview when omitted.

        Returns
        -------
        ndarray of shape (height, width, 3), uint8
            RGB image.
        """
        return render_image(self.client, camera)

    # -------------------------------------------------------------- lifetime

    def close(self) -> None:
        """Disconnect from the simulation; the world is unusable afterwards."""
        if getattr(self, "client", None) is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> PandaWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
