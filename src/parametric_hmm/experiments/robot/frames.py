"""Frames and constants of the robot demo: the person's table frame and the robot's.

A trajectory of the robot demo is an array of shape (n_frames, 8): the seven
arm joint angles (radians) and the commanded opening between the fingers
(metres).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RATE = 60.0
"""Frame rate of every robot trajectory, Hz (the capture rate of the paper)."""

KINDS = ("grasp", "point")
"""The robot's movement types."""

GRASP_HEIGHT = 0.02
"""Height of the grasp point above the table when grasping a cube (its centre), metres."""

LIFT_HEIGHT = 0.15
"""How far a grasped cube is lifted, metres."""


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
        positions = as_positions(human_positions, "human_positions")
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


def as_positions(positions, name: str) -> np.ndarray:
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 2 or len(positions) == 0:
        raise ValueError(f"{name} must have shape (n, 2) (x, y in metres), got {positions.shape}")
    if not np.all(np.isfinite(positions)):
        raise ValueError(f"{name} must be finite")
    return positions


def check_kind(kind: str) -> None:
    """Raise a ValueError unless ``kind`` is one of :data:`KINDS`."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {sorted(KINDS)}, got {kind!r}")
