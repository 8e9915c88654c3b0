"""Real people pointing at 27 targets in VR: the layout of ``modelling-human-pointing``.

The capture published with the 2020 thesis "Modelling natural human pointing
for target prediction in VR" (University of Copenhagen, repository
``TorSalve/modelling-human-pointing``, folder ``data/raw_data``): people stand
on a marked spot and point at targets on a 3 x 3 x 3 grid, five times each,
seven tracked rigid bodies on the right arm and upper body. **The authors
state no licence**: this module reads the files from wherever the user keeps
them and bundles nothing.

Layout (``raw_data/``)::

    participants.csv             one row per participant: id, handedness, gender,
                                 age, body measurements in metres
    <pid>/collections.csv        one row per trial: id, trueTarget.X/.Y/.Z
    <pid>/collection_<id>.csv    one row per frame: time (s), then X, Y, Z of the
                                 seven bodies, then an orientation triplet each
    <pid>/calibration.csv        3 frames at three calibration postures, same columns

Only positions are read; the orientation triplets (documented as Euler
angles, yet all within +-1) are ignored. The world frame is kept: metres,
y up, the person near x = 0, z = -0.25, facing +z.

Broken trials are dropped, not repaired (the reasons are kept in
``metadata["dropped"]`` and one :class:`DroppedTrialsWarning` counts them),
or with ``errors="raise"`` raise a ``FormatError`` naming file, line and
column:

* the trial file is missing, empty, lacks a column, has a ragged or
  truncated line or a cell that is not a number;
* a frame has a non-finite value;
* the time column does not strictly increase;
* fewer than :data:`MIN_FRAMES` frames or shorter than ``min_duration``
  (0.5 s by default: an early button press; the median trial is 1.6 s);
* longer than ``max_duration`` (10 s by default: the person waited; 99 % of
  trials are under 6.1 s).

A damaged ``participants.csv``, ``collections.csv`` or ``calibration.csv``
is an error: it means the folder is not this data set.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._archive import DamagedTrial, DroppedTrialsWarning, TrialLog, check_time, read_trial_table
from ._loader_options import shared_options
from .movement_set import MovementSet

__all__ = [
    "MIN_FRAMES",
    "VR_POINTING_BODIES",
    "VR_POINTING_POINTS",
    "DroppedTrialsWarning",
    "VRPointingParticipant",
    "load_vr_pointing",
    "load_vr_pointing_participants",
    "vr_pointing_targets",
]

VR_POINTING_BODIES: tuple[str, ...] = (
    "indexfinger",
    "hand",
    "forearm",
    "upperarm",
    "rightShoulder",
    "hmd",
    "leftShoulder",
)
"""The tracked rigid bodies as the files name them, in column order."""

VR_POINTING_POINTS: tuple[str, ...] = (
    "index_finger",
    "hand",
    "forearm",
    "upper_arm",
    "right_shoulder",
    "headset",
    "left_shoulder",
)
"""The point names of the loaded sets, one per body of :data:`VR_POINTING_BODIES`."""

MIN_FRAMES = 10
"""A trial with fewer recorded frames is dropped."""

_POSITION_COLUMNS = tuple(f"{body}.{axis}" for body in VR_POINTING_BODIES for axis in "XYZ")
_TARGET_COLUMNS = ("trueTarget.X", "trueTarget.Y", "trueTarget.Z")
_MEASUREMENTS = {  # participants.csv column -> key in VRPointingParticipant.measurements
    "age": "age",
    "height": "height",
    "forearmLength": "forearm_length",
    "forearmMarkerDist": "forearm_marker_distance",
    "fingerLength": "finger_length",
    "upperarmLength": "upper_arm_length",
    "upperarmMarkerDist": "upper_arm_marker_distance",
    "rightShoulderMarkerDist.X": "right_shoulder_marker_x",
    "rightShoulderMarkerDist.Y": "right_shoulder_marker_y",
}
_SOURCE = (
    "modelling-human-pointing (TorSalve, 2020 thesis 'Modelling natural human pointing for "
    "target prediction in VR', University of Copenhagen), data/raw_data; no licence stated"
)


@dataclass(frozen=True)
class VRPointingParticipant:
    """What a deployed system would know of a person before any labelled trial.

    Parameters
    ----------
    id : str
        The participant id (the folder name).
    handedness, gender : str
        As recorded (``"Right"``, ``"Female"``, ...).
    measurements : dict of str to float
        ``age`` (years), ``height``, ``forearm_length``,
        ``forearm_marker_distance``, ``finger_length``, ``upper_arm_length``,
        ``upper_arm_marker_distance``, ``right_shoulder_marker_x``,
        ``right_shoulder_marker_y`` (metres).
    calibration : ndarray of shape (3, 21), read-only
        The three calibration frames (postures taken at the start of the
        session), positions in metres, columns as the loaded sets'
        (:data:`VR_POINTING_POINTS`, x, y, z each).
    """

    id: str
    handedness: str
    gender: str
    measurements: dict
    calibration: np.ndarray


# ---------------------------------------------------------------- public API


@shared_options("errors")
def load_vr_pointing(
    root,
    *,
    participants: Iterable | None = None,
    rate: float = 50.0,
    min_duration: float = 0.5,
    max_duration: float = 10.0,
    errors: str = "drop",
) -> MovementSet:
    """Load the pointing trials of the ``modelling-human-pointing`` capture.

    Parameters
    ----------
    root : str or path-like
        The folder holding ``raw_data/``, or ``raw_data/`` itself.
    participants : iterable of int or str, optional
        Participant ids to load, in this order. Default: every participant
        folder found, in numeric order.
    rate : float, default 50.0
        Frame rate of the result, Hz. The recordings are irregular (about
        45 Hz); each trial is linearly interpolated from its ``time`` column
        onto frames ``1 / rate`` apart, anchored at the last recorded frame
        (the button press), so the final posture is kept exactly and the
        first frame lies within ``1 / rate`` of the recorded start.
    min_duration, max_duration : float, default 0.5 and 10.0
        Trials shorter or longer than this (seconds, first to last frame)
        are dropped as broken.
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence per kept trial, shape (T_k, 21): seven points
        (:data:`VR_POINTING_POINTS`) x (x, y, z), metres, the world frame of
        the capture. ``labels``: ``"point"``. ``parameters``: the target of
        each trial, shape (K, 3), metres. ``subjects``: the participant ids
        as strings. ``units``: ``"m"``. ``metadata``: ``source``, ``frame``,
        ``participants`` (ids loaded), ``trials`` (one ``[participant,
        trial id]`` pair per sequence, in order: the dataset's trial id of
        each sequence, valid for the set as loaded, not for subsets) and
        ``dropped`` (one ``{participant, trial, reason, detail}`` per
        dropped trial, with ``file`` and, where known, ``line`` and
        ``column``; ``reason`` one of ``"missing file"``, ``"empty file"``,
        ``"missing column"``, ``"truncated line"``, ``"ragged line"``,
        ``"not a number"``, ``"too few frames"``, ``"too short"``, ``"too
        long"``, ``"non-finite values"``, ``"time not increasing"``).

    Raises
    ------
    ValueError
        If ``root`` is not this layout, a participant is missing, a
        participant's ``collections.csv`` is malformed (the message names the
        file, line and column), the settings are not positive, or no trial
        is left; with ``errors="raise"``, a damaged trial file.

    Warns
    -----
    DroppedTrialsWarning
        Once, counting the dropped trials, when any were dropped.
    """
    rate = _positive(rate, "rate", "Hz")
    min_duration = _positive(min_duration, "min_duration", "s")
    max_duration = _positive(max_duration, "max_duration", "s")
    if max_duration <= min_duration:
        raise ValueError(
            f"max_duration must exceed min_duration (got {max_duration} <= {min_duration} s)"
        )
    log = TrialLog(errors)
    raw = _raw_data(root)
    ids = _participant_ids(raw, participants)
    sequences: list[np.ndarray] = []
    targets: list[np.ndarray] = []
    subjects: list[str] = []
    trials: list[list] = []
    for pid in ids:
        for trial, target in _collections(raw / pid):
            path = raw / pid / f"collection_{trial}.csv"
            entry = {"participant": pid, "trial": trial}
            X = log.attempt(entry, _read_trial, path, rate, min_duration, max_duration)
            if X is None:
                continue
            sequences.append(X)
            targets.append(target)
            subjects.append(pid)
            trials.append([pid, trial])
    log.warn(len(sequences))
    if not sequences:
        raise ValueError(f"no usable trial in {raw} for participants {', '.join(ids)}")
    return MovementSet(
        sequences,
        ["point"] * len(sequences),
        np.array(targets),
        rate,
        point_names=VR_POINTING_POINTS,
        units="m",
        subjects=subjects,
        metadata={
            "source": _SOURCE,
            "path": str(raw),
            "frame": "capture world frame: y up, person near x=0, z=-0.25 facing +z",
            "setting": "target position (x, y, z), m",
            "participants": ids,
            "trials": trials,
            "dropped": log.dropped,
            "limits": {
                "min_frames": MIN_FRAMES,
                "min_duration_s": min_duration,
                "max_duration_s": max_duration,
            },
        },
    )


def load_vr_pointing_participants(
    root, participants: Iterable | None = None
) -> dict[str, VRPointingParticipant]:
    """Body measurements and calibration frames of the capture's participants.

    Parameters
    ----------
    root : str or path-like
        The folder holding ``raw_data/``, or ``raw_data/`` itself.
    participants : iterable of int or str, optional
        Participant ids. Default: every participant folder found.

    Returns
    -------
    dict of str to VRPointingParticipant
        Keyed by participant id, in the order asked for (numeric by default).

    Raises
    ------
    ValueError
        If ``root`` is not this layout, a participant has no folder or no
        row in ``participants.csv``, or a file is malformed.
    """
    raw = _raw_data(root)
    ids = _participant_ids(raw, participants)
    path = raw / "participants.csv"
    header, body = _read_table(path, ("id", "handedness", "gender", *_MEASUREMENTS))
    rows = {row[header.index("id")].strip(): (line, row) for line, row in body}
    result = {}
    for pid in ids:
        if pid not in rows:
            raise ValueError(f"{path} has no row for participant {pid}; it lists {', '.join(rows)}")
        line, row = rows[pid]
        measurements = {
            key: _number(row[header.index(column)], path, line, column)
            for column, key in _MEASUREMENTS.items()
        }
        calibration = _read_frames(raw / pid / "calibration.csv")[1]
        if calibration.shape[0] != 3:
            raise ValueError(
                f"{raw / pid / 'calibration.csv'} has {calibration.shape[0]} frames; "
                "expected the 3 calibration postures"
            )
        calibration.setflags(write=False)
        result[pid] = VRPointingParticipant(
            id=pid,
            handedness=row[header.index("handedness")].strip(),
            gender=row[header.index("gender")].strip(),
            measurements=measurements,
            calibration=calibration,
        )
    return result


def vr_pointing_targets() -> np.ndarray:
    """The 27 targets of the study: array of shape (27, 3), metres, x fastest.

    ``x`` in {-1, 0, 1} (left-right), ``y`` in {0.49, 1.49, 2.49} (height),
    ``z`` in {1.5, 2.5, 3.5} (distance ahead).
    """
    z, y, x = np.meshgrid([1.5, 2.5, 3.5], [0.49, 1.49, 2.49], [-1.0, 0.0, 1.0], indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


# ------------------------------------------------------------------ the layout


def _raw_data(root) -> Path:
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"{root} is not a folder; pass the folder holding raw_data/")
    for candidate in (root / "raw_data", root):
        if (candidate / "participants.csv").is_file() or _participant_folders(candidate):
            return candidate
    raise ValueError(
        f"{root} does not hold the modelling-human-pointing layout: expected raw_data/ with "
        "participants.csv and one folder per participant (1/, 2/, ...) holding collections.csv"
    )


def _participant_folders(raw: Path) -> list[str]:
    if not raw.is_dir():
        return []
    found = [
        child.name
        for child in raw.iterdir()
        if child.is_dir() and child.name.isdigit() and (child / "collections.csv").is_file()
    ]
    return sorted(found, key=int)


def _participant_ids(raw: Path, participants) -> list[str]:
    found = _participant_folders(raw)
    if participants is None:
        if not found:
            raise ValueError(f"{raw} has no participant folder (1/, 2/, ... with collections.csv)")
        return found
    if isinstance(participants, (str, int)):
        participants = [participants]
    ids = []
    for pid in participants:
        text = str(pid).strip()
        if not text.isdigit():
            raise ValueError(f"participant ids are whole numbers like 3 or '3' (got {pid!r})")
        text = str(int(text))
        if text not in found:
            raise ValueError(
                f"participant {text} is not in {raw}; found participants {', '.join(found)}"
            )
        if text not in ids:
            ids.append(text)
    if not ids:
        raise ValueError("participants must name at least one participant (got none)")
    return ids


def _collections(folder: Path) -> list[tuple[int, np.ndarray]]:
    """(trial id, target (3,)) per row of ``collections.csv``."""
    path = folder / "collections.csv"
    header, body = _read_table(path, ("id", *_TARGET_COLUMNS))
    column = header.index("id")
    trials = []
    for line, row in body:
        text = row[column].strip()
        if not text.isdigit():
            raise ValueError(f"{path}, line {line}, column 'id': {text!r} is not a trial id")
        target = np.array(
            [_number(row[header.index(name)], path, line, name) for name in _TARGET_COLUMNS]
        )
        trials.append((int(text), target))
    return trials


def _read_frames(path: Path) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """(time (T,), positions (T, 21), line of each frame) of a trial or calibration file."""
    values, lines = read_trial_table(path, ("time", *_POSITION_COLUMNS))
    return values[:, 0], values[:, 1:], lines


def _read_table(path: Path, required: tuple[str, ...]) -> tuple[list[str], list]:
    """Header and (line number, row) pairs of a CSV file with the required columns."""
    if not path.is_file():
        raise ValueError(f"{path} is missing; the modelling-human-pointing layout needs it")
    with path.open(newline="") as stream:
        rows = list(csv.reader(stream))
    if not rows:
        raise ValueError(f"{path} is empty; expected a header row")
    header = [name.strip() for name in rows[0]]
    lacking = [name for name in required if name not in header]
    if lacking:
        raise ValueError(f"{path}, line 1: the header has no column {', '.join(lacking)}")
    body = []
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise ValueError(
                f"{path}, line {line}: {len(row)} fields but the header has {len(header)}"
            )
        body.append((line, row))
    return header, body


def _number(cell: str, path: Path, line: int, column: str) -> float:
    try:
        return float(cell)
    except ValueError:
        message = f"{path}, line {line}, column {column!r}: {cell!r} is not a number"
        raise ValueError(message) from None


# ---------------------------------------------------------------- the trials


def _read_trial(path: Path, rate: float, min_duration: float, max_duration: float) -> np.ndarray:
    """One trial file resampled to ``rate``, shape (T, 21); :class:`DamagedTrial` if broken."""
    time, positions, lines = _read_frames(path)
    check_time(time, lines, path, MIN_FRAMES, "time")
    lost = np.flatnonzero(~np.all(np.isfinite(positions), axis=1))
    if lost.size:
        line = lines[int(lost[0])]
        raise DamagedTrial(path, "non-finite values", "a frame lacks a position", line=line)
    duration = float(time[-1] - time[0])
    if duration < min_duration:
        message = f"{duration:.3g} s, shorter than {min_duration:g} s"
        raise DamagedTrial(path, "too short", message)
    if duration > max_duration:
        message = f"{duration:.3g} s, longer than {max_duration:g} s"
        raise DamagedTrial(path, "too long", message)
    return _resample_to_rate(time, positions, rate)


def _resample_to_rate(time: np.ndarray, positions: np.ndarray, rate: float) -> np.ndarray:
    """Linear interpolation onto frames 1/rate apart, ending at the last recorded frame."""
    n_frames = int(np.floor((time[-1] - time[0]) * rate + 1e-9)) + 1
    grid = time[-1] - np.arange(n_frames)[::-1] / rate
    return np.column_stack([np.interp(grid, time, column) for column in positions.T])


def _positive(value, name: str, unit: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number in {unit} (got {value!r})") from None
    if not np.isfinite(number) or number <= 0:
        raise ValueError(f"{name} must be positive and finite, in {unit} (got {value!r})")
    return number
