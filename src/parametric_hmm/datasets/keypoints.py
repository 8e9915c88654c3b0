"""Named keypoint sets of video pose estimators (OpenPose, MediaPipe) and MediaPipe arrays.

The names are the estimators' own, in their output order, so column k of
a loaded set is keypoint k of the estimator. :func:`from_mediapipe` turns an
array of landmarks, as MediaPipe's solutions return them frame by frame,
into a :class:`MovementSet` in one call.
"""

from __future__ import annotations

import numbers

import numpy as np

from .._aliases import renamed_keyword
from ..preprocessing.gaps import fill_gaps
from .movement_set import MovementSet

__all__ = [
    "HAND_21",
    "MEDIAPIPE_LANDMARKS",
    "MEDIAPIPE_POSE_33",
    "OPENPOSE_BODY_25",
    "from_mediapipe",
]

OPENPOSE_BODY_25: tuple[str, ...] = (
    "Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist",
    "MidHip", "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye",
    "REar", "LEar", "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel",
)  # fmt: skip
"""OpenPose's BODY_25 keypoints, in ``pose_keypoints_2d`` order."""

HAND_21: tuple[str, ...] = (
    "wrist",
    *(f"thumb_{joint}" for joint in ("cmc", "mcp", "ip", "tip")),
    *(
        f"{finger}_{joint}"
        for finger in ("index_finger", "middle_finger", "ring_finger", "pinky")
        for joint in ("mcp", "pip", "dip", "tip")
    ),
)
"""The 21 hand keypoints of OpenPose's hand model and MediaPipe Hands (the same layout):
the wrist, then each finger from its base to its tip, thumb first."""

MEDIAPIPE_POSE_33: tuple[str, ...] = (
    "nose",
    "left_eye_inner", "left_eye", "left_eye_outer",
    "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear", "mouth_left", "mouth_right",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_pinky", "right_pinky",
    "left_index", "right_index", "left_thumb", "right_thumb",
    "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "left_heel", "right_heel", "left_foot_index", "right_foot_index",
)  # fmt: skip
"""MediaPipe Pose's 33 landmarks, in ``PoseLandmark`` order."""

MEDIAPIPE_LANDMARKS: dict[str, tuple[str, ...]] = {"pose": MEDIAPIPE_POSE_33, "hand": HAND_21}
"""The landmark sets :func:`from_mediapipe` knows, by name."""


@renamed_keyword("parameter", "setting")
def from_mediapipe(
    array,
    *,
    landmarks: str = "pose",
    rate: float,
    visibility=None,
    min_confidence: float = 0.5,
    max_gap: float = 0.2,
    units: str = "normalised",
    label: str = "unlabelled",
    setting=None,
    subject: str = "",
) -> MovementSet:
    """One MediaPipe recording, landmarks per frame, as a one-sequence :class:`MovementSet`.

    Parameters
    ----------
    array : array-like of shape (n_frames, n_landmarks, 2 or 3)
        The x, y (and z) of each landmark per frame, as MediaPipe returns
        them (``[[p.x, p.y, p.z] for p in result.pose_landmarks.landmark]``);
        NaN where a frame found no person. ``n_landmarks`` is 33 for
        ``landmarks="pose"``, 21 for ``landmarks="hand"``.
    landmarks : {"pose", "hand"}, default "pose"
        The landmark set (:data:`MEDIAPIPE_LANDMARKS`), which names the points.
    rate : float
        Frame rate of the video, Hz.
    visibility : array-like of shape (n_frames, n_landmarks), optional
        MediaPipe's per-landmark visibility (0 to 1); landmarks below
        ``min_confidence`` become gaps. Default: every landmark is trusted.
    min_confidence : float, default 0.5
        Lowest visibility kept.
    max_gap : float, default 0.2
        Longest gap filled, seconds (see ``fill_gaps``); a longer one is an error.
    units : str, default "normalised"
        Units of the coordinates: MediaPipe's image coordinates are
        normalised to [0, 1] by the image width and height; pass ``"px"``
        after scaling them, or ``"m"`` for world landmarks.
    label : str, default "unlabelled"
        Movement type of the sequence.
    setting : array-like of shape (d,), optional
        Setting of the sequence. Default: none (d = 0).
    subject : str, default ""
        Who performed it.

    Returns
    -------
    MovementSet
        One sequence of shape (n_frames, n_landmarks * point_dim), the
        landmark names as points, ``point_dim`` 2 or 3 as given.

    Raises
    ------
    ValueError
        For an unknown ``landmarks`` set, an array of the wrong shape, a visibility
        array that does not match it, or a gap longer than ``max_gap``.
    """
    if landmarks not in MEDIAPIPE_LANDMARKS:
        raise ValueError(
            f"landmarks must be one of {', '.join(MEDIAPIPE_LANDMARKS)} (got {landmarks!r})"
        )
    names = MEDIAPIPE_LANDMARKS[landmarks]
    points = np.array(array, dtype=float)
    if points.ndim != 3 or points.shape[1] != len(names) or points.shape[2] not in (2, 3):
        raise ValueError(
            f"the array must have shape (n_frames, {len(names)}, 2 or 3) for "
            f"landmarks={landmarks!r} (got {np.shape(array)})"
        )
    if visibility is not None:
        seen = np.asarray(visibility, dtype=float)
        if seen.shape != points.shape[:2]:
            raise ValueError(
                f"visibility must have shape {points.shape[:2]} like the landmarks' first two "
                f"axes (got {seen.shape})"
            )
        if isinstance(min_confidence, bool) or not isinstance(min_confidence, numbers.Real):
            raise TypeError(f"min_confidence must be a number (got {min_confidence!r})")
        points[~(seen >= min_confidence)] = np.nan
    n_frames, _, point_dim = points.shape
    X = fill_gaps(
        points.reshape(n_frames, -1),
        rate=rate,
        max_gap=max_gap,
        point_names=names,
        source=f"the MediaPipe {landmarks} landmarks",
    )
    return MovementSet(
        [X],
        [label],
        np.zeros((1, 0)) if setting is None else np.reshape(setting, (1, -1)),
        rate,
        point_names=names,
        point_dim=point_dim,
        units=units,
        subjects=[subject],
        metadata={"source": "MediaPipe", "landmarks": landmarks},
    )
