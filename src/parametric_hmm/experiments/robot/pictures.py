"""Pictures of the robot demo: camera frames, a strip, an animation, joint plots."""

from __future__ import annotations

import numpy as np

from parametric_hmm.experiments.robot.frames import RATE
from parametric_hmm.experiments.robot.world import PandaWorld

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


def plot_joint_trajectories(trajectories: dict, *, rate: float = RATE, title: str = "", fig=None):
    """The seven joint angles and the finger opening of several trajectories over time.

    Parameters
    ----------
    trajectories : dict of str to ndarray of shape (n_frames, 8)
        Label and trajectory.
    rate : float, default RATE
        Hz.
    title : str
    fig : matplotlib.figure.Figure, optional
        Draw into this (empty) figure; default: a new 13 x 5.5 inch figure
        that belongs to no pyplot window (save it with ``fig.savefig``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, with 2 x 4 axes (one per channel).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 5.5)) if fig is None else fig
    axes = fig.subplots(2, 4, sharex=True)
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
    return fig
