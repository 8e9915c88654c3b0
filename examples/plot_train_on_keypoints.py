"""
Train on 2-D keypoints
======================

Video pose estimators such as MediaPipe give 2-D landmarks per frame. Here the landmark
arrays are generated (a right arm swinging up to a given angle, in MediaPipe's
normalised image coordinates) and read with
:func:`~parametric_hmm.datasets.from_mediapipe`; a model over the arm's angle is trained
on four angles and then synthesizes and recognizes the movement at angles in between.
"""

import matplotlib.pyplot as plt
import numpy as np

import parametric_hmm as ph
from parametric_hmm.datasets import MEDIAPIPE_LANDMARKS, from_mediapipe

NAMES = MEDIAPIPE_LANDMARKS["pose"]
ARM = ["right_shoulder", "right_elbow", "right_wrist", "right_index"]
rng = np.random.default_rng(0)


def raise_arm(angle, n_frames=60):
    """MediaPipe pose landmarks (n_frames, 33, 2) of the right arm rising to `angle` rad."""
    phase = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, n_frames))  # smooth start and stop
    frames = np.full((n_frames, len(NAMES), 2), 0.5)
    shoulder = np.array([0.45, 0.35])
    for t, a in enumerate(-np.pi / 2 + phase * (angle + np.pi / 2)):
        direction = np.array([-np.cos(a), -np.sin(a)])
        for i, length in enumerate([0.0, 0.12, 0.24, 0.28]):
            frames[t, NAMES.index(ARM[i])] = shoulder + length * direction
    return frames + rng.normal(0, 0.002, frames.shape)


def recording(angle, label="raise"):
    frames = raise_arm(angle, n_frames=int(rng.integers(55, 66)))
    movement = from_mediapipe(frames, rate=30.0, label=label, setting=[angle])
    # Keep the arm's landmarks: the others do not move in this recording.
    columns = np.concatenate([np.arange(66)[movement.point_columns(name)] for name in ARM])
    return ph.MovementSet(
        [movement.sequences[0][:, columns]],
        [label],
        [[angle]],
        movement.rate,
        point_names=ARM,
        point_dim=2,
        units=movement.units,
    )


angles = [-0.6, 0.0, 0.6, 1.2]
train = ph.MovementSet.concat([recording(a) for a in angles for _ in range(4)])
model = ph.ParametricHMM(n_states=8, min_duration=2, max_duration=12, n_samples=60).fit(train)

fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4))
for angle in [-0.3, 0.3, 0.9]:
    movement = model.synthesize([angle])
    finger = movement[:, train.point_columns("right_index")]
    left.plot(finger[:, 0], finger[:, 1], label=f"{angle:+.1f} rad")
left.invert_yaxis()  # image coordinates: y grows downwards
left.set_title("synthesized fingertip paths")
left.set_xlabel("x (image width)")
left.set_ylabel("y (image height)")
left.legend(fontsize=8)

truths = np.linspace(-0.5, 1.1, 9)
estimates = [model.estimate(recording(a).sequences[0]).setting[0] for a in truths]
right.plot(truths, estimates, "o")
right.plot(truths, truths, "k:", lw=1)
right.set_xlabel("true angle (rad)")
right.set_ylabel("estimated angle (rad)")
right.set_title("setting estimated from new recordings")
fig.tight_layout()
plt.show()
