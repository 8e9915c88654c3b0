"""Robot trajectories from learned models, and the transport into the box."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from parametric_hmm import ParametricHMM
from parametric_hmm.datasets.simulator.motion import minimum_jerk
from parametric_hmm.experiments.robot.demonstrations import Demonstrations
from parametric_hmm.experiments.robot.frames import RATE
from parametric_hmm.experiments.robot.paths import home_position, repeated, tau_steps
from parametric_hmm.experiments.robot.world import GRIPPER_OPEN, TOP_DOWN, PandaWorld
from parametric_hmm.trajectory.distribution import TrajectoryPrior

ROBOT_PRIOR = TrajectoryPrior(smoothing=0.01)
"""Smoothing of the robot's synthesized paths: 0.01 of the duration, not the
library's 0.006. The robot's demonstrations are minimum-jerk IK paths, smoother
than a person's, and the smoother mean brings the joint-space paths' peak jerk
near that of direct IK (the robot demo's table)."""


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
    prior : TrajectoryPrior, default ``ROBOT_PRIOR``
        Smoothness of the synthesized trajectories.
    progress : bool, default False
        Show progress bars while training.
    **options
        Hyperparameters of :class:`~parametric_hmm.ParametricHMM`; default:
        the library's, which are the paper's (20 states, durations 4 to 6,
        100 samples, full covariances).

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
        prior: TrajectoryPrior | None = None,
        progress: bool = False,
        **options,
    ):
        self.kinematics = kinematics
        self.hand_space = bool(hand_space)
        self.prior = ROBOT_PRIOR if prior is None else prior
        sequences = demonstrations.sequences
        if self.hand_space:
            sequences = [
                np.column_stack([s, *kinematics.forward_kinematics(s[:, :7])]) for s in sequences
            ]
        self.model_ = ParametricHMM(**options).fit(
            sequences,
            demonstrations.settings,
            groups=demonstrations.exemplar,
            rate=demonstrations.rate,
            progress=progress,
        )

    def trajectory(self, p, start=None) -> np.ndarray:
        """The synthesized movement at table position ``p`` (robot frame, metres).

        Parameters
        ----------
        p : array-like of shape (2,)
        start : array-like of shape (7,), optional
            The arm's current joint angles (radians): the synthesis is
            conditioned to start exactly there (with the hand pose they give,
            in hand space), the rest of the movement following the model's
            correlations.

        Returns
        -------
        ndarray of shape (n_frames, 8)
            Joint angles (radians) and finger opening (metres) at the
            training frame rate.
        """
        first = None
        if start is not None:
            joints = np.asarray(start, dtype=float).reshape(7)
            first = np.r_[joints, np.nan]
            if self.hand_space:
                position, axis = self.kinematics.forward_kinematics(joints[None])
                first = np.r_[first, position[0], axis[0]]
        synthesized = self.model_.synthesize(
            np.asarray(p, dtype=float), start=first, prior=self.prior
        )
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
    home = home_position(kinematics)
    over = np.array([box_xy[0], box_xy[1], 0.25])
    tau_carry, tau_back = tau_steps(1.5, rate), tau_steps(1.5, rate)
    n_open = len(tau_steps(0.4, rate))
    positions = np.concatenate(
        [
            start[None],
            start + minimum_jerk(tau_carry)[:, None] * (over - start),
            repeated(over, n_open),
            over + minimum_jerk(tau_back)[:, None] * (home - over),
        ]
    )
    gripper = np.concatenate(
        [
            np.zeros(1 + len(tau_carry)),
            GRIPPER_OPEN * minimum_jerk(np.arange(1, n_open + 1) / n_open),
            repeated(GRIPPER_OPEN, len(tau_back)),
        ]
    )
    joints = np.empty((len(positions), 7))
    q = start_joints
    for k, position in enumerate(positions):
        q = kinematics.solve_ik(position, TOP_DOWN, seed=q, iterations=20 if k == 0 else 5)
        joints[k] = q
    return np.column_stack([joints, gripper])
