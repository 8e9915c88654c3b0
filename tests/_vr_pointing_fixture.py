"""Write a small capture in the ``modelling-human-pointing`` layout (no real data).

Simulated people stand near x = 0, z = -0.25 and move the arm from rest to a
posture with the index finger on the ray from the headset to the target, at
about arm's length, over irregular time stamps (18-26 ms apart), like the
real capture. Used by the loader and the benchmark tests.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

BODIES = ("indexfinger", "hand", "forearm", "upperarm", "rightShoulder", "hmd", "leftShoulder")
HEADER = (
    ["time"]
    + [f"{b}.{a}" for b in BODIES for a in "XYZ"]
    + [f"{b}O.{a}" for b in BODIES for a in "XYZ"]
)
TARGETS = np.array(
    [[x, y, z] for z in (1.5, 2.5, 3.5) for y in (0.49, 1.49, 2.49) for x in (-1.0, 0.0, 1.0)]
)
PARTICIPANT_HEADER = [
    "id",
    "handedness",
    "gender",
    "age",
    "forearmLength",
    "forearmMarkerDist",
    "fingerLength",
    "upperarmLength",
    "upperarmMarkerDist",
    "height",
    "rightShoulderMarkerDist.X",
    "rightShoulderMarkerDist.Y",
]


def body_at_rest(height: float) -> np.ndarray:
    """(7, 3) positions of the seven bodies, arm down, for a person of this height (m)."""
    eye = height - 0.1
    shoulder = height - 0.3
    return np.array(
        [
            [0.25, 0.45 * height, -0.25],  # index finger
            [0.25, 0.50 * height, -0.25],  # hand
            [0.24, 0.60 * height, -0.26],  # forearm
            [0.22, shoulder - 0.15, -0.27],  # upper arm
            [0.18, shoulder, -0.27],  # right shoulder
            [0.0, eye, -0.22],  # headset
            [-0.18, shoulder, -0.27],  # left shoulder
        ]
    )


def pointing_posture(height: float, target: np.ndarray, rng, noise: float = 0.01) -> np.ndarray:
    """(7, 3): the finger on the headset-target ray (plus ``noise``, m), the arm along it."""
    rest = body_at_rest(height)
    eye, shoulder = rest[5], rest[4]
    direction = (target - eye) / np.linalg.norm(target - eye)
    finger = eye + 0.55 * direction + rng.normal(0.0, noise, 3)
    arm = (finger - shoulder) / np.linalg.norm(finger - shoulder)
    reach = np.linalg.norm(finger - shoulder)
    posture = rest.copy()
    posture[0] = finger
    posture[1] = shoulder + 0.85 * reach * arm
    posture[2] = shoulder + 0.6 * reach * arm
    posture[3] = shoulder + 0.25 * reach * arm
    return posture


def trial_frames(height: float, target, rng, duration: float | None = None, noise: float = 0.01):
    """(time (T,), positions (T, 21)) of one pointing movement with irregular time stamps."""
    duration = rng.uniform(1.2, 1.8) if duration is None else duration
    steps = rng.uniform(0.018, 0.026, int(duration / 0.018) + 2)
    time = np.concatenate([[0.0], np.cumsum(steps)])
    time = time[time <= duration]
    tau = time / time[-1]
    profile = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # minimum jerk, rest to rest
    start, end = body_at_rest(height), pointing_posture(height, np.asarray(target), rng, noise)
    positions = start.reshape(1, -1) + profile[:, None] * (end - start).reshape(1, -1)
    return time, positions


def write_trial(path: Path, time, positions, rng) -> None:
    orientations = rng.uniform(-1.0, 1.0, (len(time), 21))
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(HEADER)
        for t, row, o in zip(time, positions, orientations, strict=True):
            writer.writerow([f"{t:.4f}", *(f"{v:.7g}" for v in row), *(f"{v:.7g}" for v in o)])


def write_capture(
    root,
    participants=(1, 2),
    *,
    targets=TARGETS,
    repetitions: int = 1,
    broken: bool = False,
    seed: int = 0,
    finger_noise: float = 0.01,
) -> Path:
    """Write ``root/raw_data`` with one folder per participant; returns ``raw_data``.

    ``broken=True`` adds to the first participant four broken trials: a
    missing file, 5 frames, 12 s long, and a repeated time stamp.
    ``finger_noise``: standard deviation (m) of the final finger position
    around the headset-target ray.
    """
    rng = np.random.default_rng(seed)
    raw = Path(root) / "raw_data"
    raw.mkdir(parents=True)
    heights = {}
    for n, pid in enumerate(participants):
        height = 1.6 + 0.1 * (n % 4)
        heights[pid] = height
        folder = raw / str(pid)
        folder.mkdir()
        order = [target for target in np.asarray(targets) for _ in range(repetitions)]
        order = [order[i] for i in rng.permutation(len(order))]
        rows = []
        for cid, target in enumerate(order):
            rows.append([cid, *target])
            frames = trial_frames(height, target, rng, noise=finger_noise)
            write_trial(folder / f"collection_{cid}.csv", *frames, rng)
        if broken and n == 0:
            cid = len(rows)
            target = np.asarray(targets)[0]
            rows += [[cid + k, *target] for k in range(4)]
            time, positions = trial_frames(height, target, rng)
            write_trial(folder / f"collection_{cid + 1}.csv", time[:5], positions[:5], rng)
            write_trial(
                folder / f"collection_{cid + 2}.csv",
                *trial_frames(height, target, rng, duration=12.0),
                rng,
            )
            time = time.copy()
            time[10] = time[9]
            write_trial(folder / f"collection_{cid + 3}.csv", time, positions, rng)
        with (folder / "collections.csv").open("w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(["id", "trueTarget.X", "trueTarget.Y", "trueTarget.Z"])
            writer.writerows([[row[0], *(f"{v:g}" for v in row[1:])] for row in rows])
        calibration = np.stack(
            [
                body_at_rest(height),
                pointing_posture(height, np.array([3.0, 1.5, -0.25]), rng),
                pointing_posture(height, np.array([0.0, 1.5, 3.0]), rng),
            ]
        ).reshape(3, -1)
        write_trial(folder / "calibration.csv", np.array([0.0, 6.5, 11.8]), calibration, rng)
    with (raw / "participants.csv").open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(PARTICIPANT_HEADER)
        for pid, height in heights.items():
            writer.writerow(
                [pid, "Right", "Female", 25, 0.26, 0.1, 0.08, 0.27, 0.12, height, 0.04, 0.1]
            )
    return raw
