"""The robot demo's camera: a viewpoint of the robot frame and its software-rendered image."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "render_image"]


@dataclass(frozen=True)
class Camera:
    """A pinhole camera looking at a point of the robot frame.

    Attributes
    ----------
    target : tuple of float
        Point looked at, metres.
    distance : float
        Distance from the target, metres.
    yaw, pitch : float
        Viewing direction, degrees (pybullet's ``computeViewMatrixFromYawPitchRoll``).
    width, height : int
        Image size, pixels.
    fov : float
        Vertical field of view, degrees.
    """

    target: tuple[float, float, float] = (0.5, 0.05, 0.15)
    distance: float = 1.35
    yaw: float = 60.0
    pitch: float = -28.0
    width: int = 320
    height: int = 240
    fov: float = 50.0


def render_image(client, camera: Camera | None = None) -> np.ndarray:
    """A camera frame of a pybullet simulation from its software renderer (TinyRenderer).

    Parameters
    ----------
    client : pybullet_utils.bullet_client.BulletClient
        The simulation to look at.
    camera : Camera, optional
        Viewpoint and image size; the default overview when omitted.

    Returns
    -------
    ndarray of shape (height, width, 3), uint8
        RGB image.
    """
    camera = Camera() if camera is None else camera
    view = client.computeViewMatrixFromYawPitchRoll(
        list(camera.target), camera.distance, camera.yaw, camera.pitch, 0.0, 2
    )
    projection = client.computeProjectionMatrixFOV(
        camera.fov, camera.width / camera.height, 0.05, 5.0
    )
    _, _, rgba, _, _ = client.getCameraImage(
        camera.width, camera.height, view, projection, renderer=client.ER_TINY_RENDERER
    )
    image = np.reshape(np.asarray(rgba, dtype=np.uint8), (camera.height, camera.width, 4))
    return image[:, :, :3].copy()
