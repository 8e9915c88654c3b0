"""OpenPose ``--write_json`` output: one JSON file per video frame, 2-D keypoints in pixels.

OpenPose writes ``<video>_<frame, 12 digits>_keypoints.json`` per frame::

    {"version": 1.3,
     "people": [{"person_id": [-1],
                 "pose_keypoints_2d": [x0, y0, c0, x1, y1, c1, ...],
                 "hand_left_keypoints_2d": [...], "hand_right_keypoints_2d": [...],
                 "face_keypoints_2d": [...], ...}]}

``pose_keypoints_2d`` holds the 25 BODY_25 keypoints
(:data:`~parametric_hmm.datasets.OPENPOSE_BODY_25`), each hand array the 21
hand keypoints (:data:`~parametric_hmm.datasets.HAND_21`); ``c`` is the
detection confidence in [0, 1], and a keypoint not found is written as
(0, 0, 0). The files carry no frame rate.

Each video in the folder is one trial. A keypoint below ``min_confidence``,
a frame without the person and a frame number missing from the sequence
are gaps, filled by :func:`~parametric_hmm.preprocessing.fill_gaps`.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ..._aliases import renamed_keyword
from ...preprocessing.gaps import fill_gaps
from .._archive import DamagedTrial, TrialLog
from .._loader_options import TrialOptions, shared_options
from ..keypoints import HAND_21, OPENPOSE_BODY_25
from ..movement_set import MovementSet
from ._common import check_rate, trial_set

__all__ = ["OPENPOSE_PARTS", "load_openpose"]

OPENPOSE_PARTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "body": ("pose_keypoints_2d", OPENPOSE_BODY_25),
    "left_hand": ("hand_left_keypoints_2d", tuple(f"left_{name}" for name in HAND_21)),
    "right_hand": ("hand_right_keypoints_2d", tuple(f"right_{name}" for name in HAND_21)),
}
"""Keypoint groups ``load_openpose`` reads: part -> (JSON key, point names)."""

_FILE = re.compile(r"^(?P<video>.*)_(?P<frame>\d{12})_keypoints\.json$")
_MIN_FRAMES = 2


@renamed_keyword("parameter", "setting")
@shared_options("min_confidence", "max_gap", "label", "setting", "subject", "errors")
def load_openpose(
    directory,
    *,
    rate: float,
    parts=("body",),
    person: int = 0,
    min_confidence: float = 0.1,
    max_gap: float = 0.2,
    label: str = "unlabelled",
    setting=None,
    subject: str = "",
    errors: str = "drop",
) -> MovementSet:
    """Load OpenPose's per-frame JSON files, one trial per video.

    Parameters
    ----------
    directory : str or path-like
        The folder ``--write_json`` wrote, holding
        ``<video>_<000000000000>_keypoints.json`` files (other files are ignored).
    rate : float
        Frame rate of the videos, Hz (the JSON files do not state it).
    parts : sequence of {"body", "left_hand", "right_hand"}, default ("body",)
        Keypoint groups to keep, in this order (:data:`OPENPOSE_PARTS`):
        the 25 BODY_25 keypoints under OpenPose's names, the hands' 21 under
        ``left_<name>`` / ``right_<name>`` (run OpenPose with ``--hand``).
    person : int, default 0
        Which entry of each frame's ``people`` list to read (OpenPose lists
        people in no fixed order across frames unless run with tracking; a
        video of one person has one entry).
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence per video, shape (n_frames, 2 * n_keypoints), pixels
        (``units="px"``, ``point_dim=2``), at ``rate``, from the first to
        the last frame number found. ``metadata``: ``source``, ``format``,
        ``videos`` (the video name of each sequence), ``frames`` (its first
        and last frame number) and ``dropped``.

    Raises
    ------
    ValueError
        If the folder holds no OpenPose file, a part is unknown, the
        options are malformed, or no video is left; with ``errors="raise"``,
        a damaged file (not JSON, a keypoint array of the wrong length, a
        gap longer than ``max_gap``), named with its place.

    Warns
    -----
    DroppedTrialsWarning
        Once, counting the dropped videos, when any were dropped.
    """
    rate = check_rate(rate)
    options = TrialOptions(label, setting, max_gap, zero_is_gap=False, subject=subject)
    chosen = _parts(parts)
    if isinstance(min_confidence, bool) or not 0 <= min_confidence <= 1:
        raise ValueError(f"min_confidence must lie in [0, 1] (got {min_confidence!r})")
    if isinstance(person, bool) or not isinstance(person, int) or person < 0:
        raise ValueError(f"person must be an index >= 0 into each frame's people (got {person!r})")
    folder = Path(directory)
    videos = _videos(folder)
    names = [name for part in chosen for name in OPENPOSE_PARTS[part][1]]
    log = TrialLog(errors)
    sequences, kept, spans = [], [], []
    for video, frames in videos.items():
        read = (frames, chosen, names, person, min_confidence, rate, options)
        X = log.attempt({"video": video}, _read_video, *read)
        if X is not None:
            sequences.append(X)
            kept.append(video)
            spans.append([min(frames), max(frames)])
    log.warn(len(sequences))
    if not sequences:
        raise ValueError(f"no usable video in {folder} ({len(videos)} found, all damaged)")
    return trial_set(
        sequences,
        rate=rate,
        names=names,
        path=folder,
        options=options,
        file_format="OpenPose JSON",
        point_dim=2,
        units="px",
        videos=kept,
        frames=spans,
        dropped=log.dropped,
    )


def _parts(parts) -> list[str]:
    chosen = [parts] if isinstance(parts, str) else list(parts)
    unknown = [part for part in chosen if part not in OPENPOSE_PARTS]
    if unknown or not chosen or len(set(chosen)) != len(chosen):
        raise ValueError(
            f"parts must be distinct names among {', '.join(OPENPOSE_PARTS)} (got {parts!r})"
        )
    return chosen


def _videos(folder: Path) -> dict[str, dict[int, Path]]:
    """{video name: {frame number: file}} of the OpenPose files in ``folder``."""
    if not folder.is_dir():
        raise ValueError(f"{folder} is not a folder; pass the folder OpenPose --write_json wrote")
    videos: dict[str, dict[int, Path]] = {}
    for path in sorted(folder.iterdir()):
        match = _FILE.match(path.name)
        if match and path.is_file():
            videos.setdefault(match["video"], {})[int(match["frame"])] = path
    if not videos:
        raise ValueError(
            f"{folder} holds no OpenPose file (<video>_<12-digit frame>_keypoints.json)"
        )
    return videos


def _read_video(frames, parts, names, person, min_confidence, rate, options) -> np.ndarray:
    """One video's frames as (n_frames, 2 * n_keypoints) pixels, gaps filled."""
    first, last = min(frames), max(frames)
    if last - first + 1 < _MIN_FRAMES:
        path = frames[first]
        raise DamagedTrial(path, "too few frames", f"1 frame, fewer than {_MIN_FRAMES}")
    X = np.full((last - first + 1, 2 * len(names)), np.nan)
    for number, path in frames.items():
        X[number - first] = _read_frame(path, parts, person, min_confidence)
    try:
        return fill_gaps(
            X,
            rate=rate,
            max_gap=options.max_gap,
            point_names=names,
            source=f"{frames[first].name} to {frames[last].name}",
        )
    except ValueError as error:
        raise DamagedTrial(frames[first], "unfillable gap", str(error)) from None


def _read_frame(path: Path, parts, person: int, min_confidence: float) -> np.ndarray:
    """x, y of the chosen keypoints of one frame, NaN where not detected confidently."""
    try:
        content = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        line = getattr(error, "lineno", None)
        column = getattr(error, "colno", None)
        reason = "empty file" if not path.read_bytes().strip() else "not JSON"
        message = f"not OpenPose JSON ({error})"
        raise DamagedTrial(path, reason, message, line=line, column=column) from None
    people = content.get("people") if isinstance(content, dict) else None
    if not isinstance(people, list):
        raise DamagedTrial(path, "not JSON", 'not OpenPose JSON: no "people" list')
    values = []
    for part in parts:
        key, names = OPENPOSE_PARTS[part]
        flat = people[person].get(key, []) if person < len(people) else []
        if flat in ([], None):
            values.append(np.full((len(names), 2), np.nan))
            continue
        keypoints = _keypoints(flat, len(names), key, path)
        xy = keypoints[:, :2].copy()
        xy[~(keypoints[:, 2] >= min_confidence) | (keypoints[:, 2] == 0)] = np.nan
        values.append(xy)
    return np.concatenate(values).reshape(-1)


def _keypoints(flat, n_keypoints: int, key: str, path: Path) -> np.ndarray:
    try:
        keypoints = np.asarray(flat, dtype=float)
    except (TypeError, ValueError):
        message = f'"{key}" holds a value that is not a number'
        raise DamagedTrial(path, "not a number", message) from None
    if keypoints.shape != (3 * n_keypoints,) or not np.all(np.isfinite(keypoints)):
        raise DamagedTrial(
            path,
            "wrong keypoint count",
            f'"{key}" must hold {3 * n_keypoints} finite numbers, x, y, c per keypoint '
            f"(got {keypoints.size})",
        )
    return keypoints.reshape(n_keypoints, 3)
