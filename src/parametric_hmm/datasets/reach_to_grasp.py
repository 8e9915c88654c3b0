"""Reach-to-grasp movements towards cubes of three sizes, seen by one RGB camera (OpenPose).

The data set of Dagioglou, Soulounias and Giannakopoulos, "Object Size
Prediction from Hand Movement Using a Single RGB Sensor" (HCI International
2022; repository ``nsoul97/object_size_prediction``, folder ``dataset``):
participants reach for, grasp and move a cube with a 2.5, 5.5 or 7.5 cm
edge, 30 times each. This module reads the files from wherever the user
keeps them and bundles nothing.

Layout (``dataset/``)::

    RtG_onset_end.csv          Movement, RtG onset, RtG end: per file, the reach-to-grasp
                               part's first and last time, seconds
    data/P<i>/P<i>_<S|M|L>_<nn>.csv
                               one row per frame: Time (s from the first frame, about
                               60 Hz, irregular), then <joint>.x, <joint>.y (pixels) and
                               <joint>.prob (OpenPose's confidence; all 0 when not found)
                               for 50 joints (8 of the upper body, 21 of each hand)

A frame whose ``Time`` repeats the previous frame's (the recordings end
with one) is left out; a time that goes back is damage. Each trial is cut
to its reach (``window="reach"``: frames with onset <= Time <= end) or kept
whole, low-confidence joints become gaps filled by
:func:`~parametric_hmm.preprocessing.fill_gaps`, and the frames are
interpolated linearly onto a uniform ``rate``.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..preprocessing.gaps import fill_gaps
from ._archive import DamagedTrial, TrialLog, check_time, read_trial_table
from ._loader_options import shared_options
from .movement_set import MovementSet

__all__ = ["REACH_TO_GRASP_EDGES", "load_reach_to_grasp"]

REACH_TO_GRASP_EDGES: dict[str, float] = {"S": 0.025, "M": 0.055, "L": 0.075}
"""Edge length of each cube, metres, by the size letter of the file names."""

_FILE = re.compile(r"^(?P<participant>P\d+)_(?P<size>[SML])_(?P<number>\d+)\.csv$")
_TIMES = "RtG_onset_end.csv"
_MIN_FRAMES = 3
_SOURCE = (
    "Dagioglou, Soulounias & Giannakopoulos 2022, 'Object Size Prediction from Hand Movement "
    "Using a Single RGB Sensor' (nsoul97/object_size_prediction), dataset/"
)


@shared_options("min_confidence", "max_gap", "errors")
def load_reach_to_grasp(
    root,
    *,
    participants: Iterable | None = None,
    window: str = "reach",
    rate: float = 60.0,
    joints: Iterable[str] | None = None,
    min_confidence: float = 0.1,
    max_gap: float = 0.2,
    errors: str = "drop",
) -> MovementSet:
    """Load the reach-to-grasp trials, one sequence per file, the cube's edge as setting.

    Parameters
    ----------
    root : str or path-like
        The folder holding ``dataset/``, or ``dataset/`` itself (with
        ``data/`` and ``RtG_onset_end.csv``).
    participants : iterable of int or str, optional
        Participants to load (``1`` or ``"P1"``), in this order. Default:
        every ``P<i>`` folder found, in numeric order.
    window : {"reach", "full"}, default "reach"
        ``"reach"`` keeps the frames from the reach onset to its end as
        ``RtG_onset_end.csv`` gives them; ``"full"`` the whole recording.
    rate : float, default 60.0
        Frame rate of the result, Hz: each trial is interpolated linearly
        from its ``Time`` column onto frames ``1 / rate`` apart from its
        first frame.
    joints : iterable of str, optional
        Joints to keep (names as in the files, e.g. ``"RWrist"``), in file
        order; a trial lacking one is damaged. Default: all 50. Gaps of the
        joints left out do not drop a trial.
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence per kept trial, shape (T_k, 2 * n_joints): the joints
        (all 50 by default) in file order, x and y in pixels (``point_dim=2``, ``units="px"``).
        ``labels``: ``"grasp"``. ``parameters``: the cube's edge, metres,
        shape (K, 1). ``subjects``: ``"P1"``, ... ``metadata``: ``source``,
        ``path``, ``participants``, ``window``, ``files`` (the file of each
        sequence, in order), ``dropped``.

    Raises
    ------
    ValueError
        If ``root`` is not this layout, a participant is missing, an option
        is malformed, ``RtG_onset_end.csv`` is damaged, or no trial is left;
        with ``errors="raise"``, a damaged trial file.

    Warns
    -----
    DroppedTrialsWarning
        Once, counting the dropped trials, when any were dropped.
    """
    if window not in ("reach", "full"):
        raise ValueError(f'window must be "reach" or "full" (got {window!r})')
    for name, value in (("rate", rate), ("max_gap", max_gap)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            raise ValueError(f"{name} must be a number >= 0 (got {value!r})")
    if not rate > 0:
        raise ValueError(f"rate must be a positive frame rate in Hz (got {rate!r})")
    if isinstance(min_confidence, bool) or not 0 <= min_confidence <= 1:
        raise ValueError(f"min_confidence must lie in [0, 1] (got {min_confidence!r})")
    wanted = None if joints is None else [str(joint) for joint in joints]
    if wanted is not None and not wanted:
        raise ValueError("joints must name at least one joint (got none)")
    log = TrialLog(errors)
    dataset = _dataset(root)
    ids = _participants(dataset / "data", participants)
    spans = _onset_end(dataset / _TIMES)
    sequences, sizes, subjects, files = [], [], [], []
    names: list[str] = []
    for pid in ids:
        for path in _trial_files(dataset / "data" / pid, spans):
            span = spans.get(path.name) if window == "reach" else None
            read = (path, window, span, rate, min_confidence, max_gap, names, wanted)
            X = log.attempt({"participant": pid}, _read_trial, *read)
            if X is None:
                continue
            sequences.append(X)
            sizes.append(REACH_TO_GRASP_EDGES[_FILE.match(path.name)["size"]])
            subjects.append(pid)
            files.append(path.name)
    log.warn(len(sequences))
    if not sequences:
        raise ValueError(f"no usable trial in {dataset} for participants {', '.join(ids)}")
    return MovementSet(
        sequences,
        ["grasp"] * len(sequences),
        np.array(sizes).reshape(-1, 1),
        float(rate),
        point_names=names,
        point_dim=2,
        units="px",
        subjects=subjects,
        metadata={
            "source": _SOURCE,
            "path": str(dataset),
            "setting": "cube edge length, m",
            "participants": ids,
            "window": window,
            "files": files,
            "dropped": log.dropped,
        },
    )


# ------------------------------------------------------------------ the layout


def _dataset(root) -> Path:
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"{root} is not a folder; pass the folder holding dataset/")
    for candidate in (root / "dataset", root):
        if (candidate / _TIMES).is_file() and (candidate / "data").is_dir():
            return candidate
    raise ValueError(
        f"{root} does not hold the reach-to-grasp layout: expected dataset/ with {_TIMES} and "
        "data/P1/, data/P2/, ... holding P<i>_<S|M|L>_<nn>.csv"
    )


def _participants(data: Path, participants) -> list[str]:
    found = sorted(
        (
            child.name
            for child in data.iterdir()
            if child.is_dir() and re.fullmatch(r"P\d+", child.name)
        ),
        key=lambda name: int(name[1:]),
    )
    if participants is None:
        if not found:
            raise ValueError(f"{data} has no participant folder (P1/, P2/, ...)")
        return found
    if isinstance(participants, (str, int)):
        participants = [participants]
    ids = []
    for pid in participants:
        text = str(pid).strip().upper().removeprefix("P")
        if not text.isdigit():
            raise ValueError(f"participants are numbers or names like 3 or 'P3' (got {pid!r})")
        name = f"P{int(text)}"
        if name not in found:
            raise ValueError(f"participant {name} is not in {data}; found {', '.join(found)}")
        if name not in ids:
            ids.append(name)
    if not ids:
        raise ValueError("participants must name at least one participant (got none)")
    return ids


def _onset_end(path: Path) -> dict[str, tuple[float, float]]:
    """{file name: (onset, end) in seconds} from ``RtG_onset_end.csv``."""
    columns = ("RtG onset", "RtG end")
    values, lines = read_trial_table(path, columns)
    names = _first_column(path, "Movement")
    if len(names) != len(values):
        raise ValueError(f"{path}: the Movement column has {len(names)} rows for {len(values)}")
    spans = {}
    for name, (onset, end), line in zip(names, values, lines, strict=True):
        if not (np.isfinite(onset) and np.isfinite(end) and onset < end):
            raise ValueError(f"{path}, line {line}: onset {onset} s is not before end {end} s")
        spans[name] = (float(onset), float(end))
    return spans


def _first_column(path: Path, column: str) -> list[str]:
    with path.open(newline="", encoding="utf-8-sig") as stream:
        rows = [row for row in csv.reader(stream) if row]
    index = [name.strip() for name in rows[0]].index(column)
    return [row[index].strip() for row in rows[1:]]


def _trial_files(folder: Path, spans: dict) -> list[Path]:
    """The participant's trial files, with those the times list but the folder lacks."""
    present = {p.name for p in folder.iterdir() if _FILE.match(p.name)}
    listed = {name for name in spans if name.startswith(f"{folder.name}_") and _FILE.match(name)}
    return [folder / name for name in sorted(present | listed)]


def _joints(path: Path) -> list[str]:
    """The joints of a trial file (its ``<joint>.x`` columns), in file order."""
    with path.open(encoding="utf-8-sig", errors="replace") as stream:
        header = [name.strip() for name in stream.readline().rstrip("\r\n").split(",")]
    return [name[: -len(".x")] for name in header if name.endswith(".x")]


# ---------------------------------------------------------------- the trials


def _read_trial(
    path: Path, window, span, rate, min_confidence, max_gap, names, wanted=None
) -> np.ndarray:
    """One trial file cut, gap-filled and resampled: (T, 2 * n_joints) pixels.

    ``names`` holds the joints of the trials read so far (empty before the
    first); this trial's must match them, and set them for the first.
    """
    if not path.is_file():
        raise DamagedTrial(path, "missing file", "the trial file is missing")
    if not path.read_bytes().strip():
        raise DamagedTrial(path, "empty file", "the file is empty; expected a header row")
    joints = _joints(path)
    if not joints:
        raise DamagedTrial(path, "missing column", "no <joint>.x column", line=1)
    if wanted is not None:
        absent = [joint for joint in wanted if joint not in joints]
        if absent:
            raise DamagedTrial(path, "missing column", f"no joint {absent}", line=1)
        joints = [joint for joint in joints if joint in wanted]
    if names and joints != names:
        raise DamagedTrial(path, "other joints", f"joints {joints} differ from {names}", line=1)
    columns = ["Time", *(f"{joint}.{c}" for joint in joints for c in ("x", "y", "prob"))]
    values, lines = read_trial_table(path, columns)
    kept = np.concatenate([[True], np.diff(values[:, 0]) != 0])  # not the camera's repeats
    values, lines = values[kept], [lines[k] for k in np.flatnonzero(kept)]
    time = values[:, 0]
    check_time(time, lines, path, _MIN_FRAMES, "Time")
    if window == "reach":
        if span is None:
            raise DamagedTrial(path, "no reach times", f"{_TIMES} has no row for {path.name}")
        inside = (time >= span[0]) & (time <= span[1])
        if inside.sum() < _MIN_FRAMES:
            message = f"{int(inside.sum())} frames in the reach, fewer than {_MIN_FRAMES}"
            raise DamagedTrial(path, "too few frames", message)
        time, values = time[inside], values[inside]
    triples = values[:, 1:].reshape(len(time), -1, 3)
    xy = triples[:, :, :2].copy()
    xy[~(triples[:, :, 2] >= min_confidence) | (triples[:, :, 2] == 0)] = np.nan
    recorded_rate = (len(time) - 1) / (time[-1] - time[0])
    try:
        X = fill_gaps(
            xy.reshape(len(time), -1),
            rate=recorded_rate,
            max_gap=max_gap,
            point_names=joints,
            source=str(path),
        )
    except ValueError as error:
        raise DamagedTrial(path, "unfillable gap", str(error)) from None
    if not names:
        names.extend(joints)
    grid = time[0] + np.arange(int(np.floor((time[-1] - time[0]) * rate + 1e-9)) + 1) / rate
    return np.column_stack([np.interp(grid, time, column) for column in X.T])
