"""C3D, the binary exchange format of motion capture (Vicon, Qualisys, Motion Analysis, ...).

Read and written through ``ezc3d`` (optional extra ``c3d``), the C3D library
of the biomechanics community (C++ core, checked against the C3D reference
files). A file holds points (``POINT:LABELS``, ``POINT:RATE``,
``POINT:UNITS``), per-point residuals (negative = not seen) and, in a Vicon
session, events (``EVENT:LABELS``, ``CONTEXTS``, ``TIMES``) that cut it into
trials.

Event times are seconds on the capture clock on which the absolute frame
``f`` (1-based, counted from the start of the capture) lies at
``(f - 1) / rate``; the file's data start at the frame given by
``TRIAL:ACTUAL_START_FIELD`` (or the header's first frame), so an event at
time ``t`` falls on data row ``round(t * rate) - (first - 1)``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from ..movement_set import MovementSet
from ._common import (
    UNITS,
    PointChoice,
    check_rate,
    file_units,
    finish_trial,
    select_points,
    trial_set,
)

__all__ = ["load_c3d", "save_c3d"]

_HINT = 'pip install "parametric-hmm[c3d]"'
_CONTEXTS = ("Left", "Right", "General")


def _ezc3d():
    try:
        import ezc3d
    except ImportError:
        raise ImportError(f"reading and writing C3D needs the ezc3d package: {_HINT}") from None
    return ezc3d


# ----------------------------------------------------------------------- read


@renamed_keyword("parameter", "setting")
@shared_options("point_names", "label", "setting", "max_gap", "zero_is_gap", "subject")
def load_c3d(
    path,
    *,
    events: str | Sequence[str] | None = None,
    context: str | None = None,
    units: str | None = None,
    point_names: PointChoice = None,
    label: str | Sequence[str] = "unlabelled",
    setting=None,
    max_gap: float = 0.2,
    zero_is_gap: bool = True,
    subject: str = "",
) -> MovementSet:
    """Load a C3D file: the whole file as one trial, or one trial per pair of events.

    Parameters
    ----------
    path : str or path-like
    events : str or (str, str), optional
        Cut the file into trials at its events: ``("Start", "End")`` gives one
        trial from each ``Start`` to the next ``End`` (both frames included);
        one label (``"Foot Strike"``) gives one trial from each occurrence to
        the next (gait cycles). Events pair only with events of the same
        context. Default: the whole file is one trial.
    context : {"Left", "Right", "General"}, optional
        Use only the events of this context (side). Default: every context,
        each paired within itself; trials are ordered by their start.
    units : {"m", "cm", "mm"}, optional
        Units of the file's coordinates. Default: the file's ``POINT:UNITS``.
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence of shape (n_frames, 3 * n_markers) per trial, metres,
        at the file's ``POINT:RATE``; ``metadata["trial_frames"]`` holds the
        first and last data row of each trial when cut by events.

    Raises
    ------
    ImportError
        If ``ezc3d`` is not installed.
    ValueError
        For a missing marker label, unknown or implausible units, a gap
        longer than ``max_gap`` (within a trial), a file without a rate or
        units, no matching events, events that do not pair, or an event
        outside the recorded frames.
    """
    options = TrialOptions(label, setting, max_gap, zero_is_gap, subject)
    ezc3d = _ezc3d()
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such C3D file: {path}")
    check_structure(path)
    try:
        content = ezc3d.c3d(str(path))
    except (RuntimeError, OSError, IndexError) as error:
        raise ValueError(f"{path} is not a readable C3D file ({error})") from None
    parameters = content["parameters"]
    point = parameters["POINT"]
    labels = [str(name).strip() for name in _values(point, "LABELS")]
    rate = float(_required(point, "RATE", path))
    if not rate > 0:
        raise ValueError(f"{path} states POINT:RATE = {rate}; pass a file with a frame rate")
    stated = "" if units is not None else str(_required(point, "UNITS", path))
    units = file_units(stated, units, path, "POINT:UNITS")
    names, rows = select_points(labels, point_names, path)
    data = np.asarray(content["data"]["points"], dtype=float)  # (4, n_markers, n_frames)
    if data.ndim != 3 or data.shape[1] < len(labels) or data.shape[2] == 0:
        raise ValueError(
            f"{path} holds {data.shape[1] if data.ndim == 3 else 0} points in "
            f"{data.shape[-1]} frames for its {len(labels)} labels; the file is corrupt or empty"
        )
    coordinates = np.moveaxis(data[:3, rows], 0, 2)  # (n_markers, n_frames, 3)
    residuals = np.asarray(content["data"]["meta_points"]["residuals"])[0, rows]
    coordinates[residuals < 0] = np.nan
    raw = coordinates.transpose(1, 0, 2).reshape(coordinates.shape[1], -1)
    if events is None:
        spans = [(0, len(raw) - 1)]
    else:
        spans = _event_spans(content, events, context, rate, len(raw), path)
    sequences = [
        finish_trial(
            raw[first : last + 1],
            rate=rate,
            names=names,
            units=units,
            path=path if events is None else f"{path} (trial {k + 1}, frames {first}-{last})",
            options=options,
        )
        for k, (first, last) in enumerate(spans)
    ]
    extra = {} if events is None else {"trial_frames": [list(span) for span in spans]}
    return trial_set(
        sequences,
        rate=rate,
        names=names,
        path=path,
        options=options,
        file_format="C3D",
        **extra,
    )


def check_structure(path: Path) -> None:
    """Refuse a C3D file whose parameter records do not fit together, before ezc3d reads it.

    ezc3d trusts the record sizes it reads (a corrupted dimension count made
    it read past its buffer and crash the interpreter), so every record of
    the parameter section is walked here first: its name, data, dimensions
    and description must end before the next record, inside the section.

    Raises
    ------
    ValueError
        Naming the byte offset of the first record that does not fit.
    """
    data = path.read_bytes()
    if len(data) < 512 or data[1] != 0x50 or data[0] < 2:
        raise ValueError(f"{path} is not a C3D file: no C3D header (byte 2 must be 0x50)")
    start = 512 * (data[0] - 1)
    if start + 4 > len(data) or data[start + 3] not in (84, 85, 86):
        raise ValueError(f"{path} is not a C3D file: no parameter section at byte {start}")
    order = ">" if data[start + 3] == 86 else "<"  # MIPS processors wrote big-endian words
    end = min(len(data), start + 512 * max(data[start + 2], 1))
    at = start + 4
    while at + 2 <= end and data[at] != 0:
        name_end = at + 2 + abs(_int8(data[at]))
        if name_end + 2 > end:
            raise ValueError(f"{path}: the C3D parameter record at byte {at} runs past its section")
        step = int.from_bytes(
            data[name_end : name_end + 2], "big" if order == ">" else "little", signed=True
        )
        following = name_end + step if step else end
        if step < 0 or following > end or _record_end(data, at, name_end) > following:
            raise ValueError(
                f"{path}: the C3D parameter record at byte {at} does not fit before the next "
                "one; the file is corrupt"
            )
        if not step:
            break
        at = following


def _record_end(data: bytes, at: int, name_end: int) -> int:
    """Byte after a parameter record's own content (past the end of data if it is cut)."""
    if _int8(data[at + 1]) < 0:  # a group: description length, description
        return name_end + 3 + (data[name_end + 2] if name_end + 2 < len(data) else 255)
    if name_end + 4 > len(data):
        return len(data) + 1
    size, n_dims = abs(_int8(data[name_end + 2])), data[name_end + 3]
    dims_end = name_end + 4 + n_dims
    if size not in (1, 2, 4) or dims_end > len(data):
        return len(data) + 1
    values_end = dims_end + size * int(np.prod(list(data[name_end + 4 : dims_end]), dtype=np.int64))
    if values_end >= len(data):
        return len(data) + 1
    return values_end + 1 + data[values_end]


def _int8(byte: int) -> int:
    return byte - 256 if byte > 127 else byte


def _values(group, key: str) -> list:
    return list(group.get(key, {}).get("value", []))


def _required(group, key: str, path: Path):
    values = _values(group, key)
    if not values:
        hint = "; pass units='mm' or 'm'" if key == "UNITS" else ""
        raise ValueError(f"{path} does not state POINT:{key}{hint}")
    return values[0]


def _first_frame(content) -> int:
    """The absolute (1-based) capture frame of the file's first data row."""
    start = _values(content["parameters"].get("TRIAL", {}), "ACTUAL_START_FIELD")
    if len(start) >= 2:  # two 16-bit words, low then high, for captures past 65535 frames
        return int(start[0]) + (int(start[1]) << 16)
    return int(content["header"]["points"]["first_frame"]) + 1  # ezc3d counts from 0


def _event_spans(content, events, context, rate: float, n_frames: int, path: Path):
    """(first, last) data row of every trial cut by the events."""
    if isinstance(events, str):
        start_label = end_label = events
    else:
        pair = list(events)
        if len(pair) != 2 or not all(isinstance(name, str) for name in pair):
            raise TypeError("events must be one event label or a pair (start label, end label)")
        start_label, end_label = pair
    if context is not None and context not in _CONTEXTS:
        raise ValueError(f"context must be one of {', '.join(_CONTEXTS)} (got {context!r})")
    group = content["parameters"].get("EVENT", {})
    labels = [str(name).strip() for name in _values(group, "LABELS")]
    contexts = [str(name).strip() for name in _values(group, "CONTEXTS")]
    times = np.asarray(group.get("TIMES", {}).get("value", np.zeros((2, 0))), dtype=float)
    used = _values(group, "USED")
    n_events = int(used[0]) if used else len(labels)
    if times.ndim != 2 or times.shape[0] != 2 or times.shape[1] < n_events:
        raise ValueError(f"{path}: EVENT:TIMES is not a (2, {n_events}) array of minutes, seconds")
    contexts += [""] * (n_events - len(contexts))
    seconds = 60.0 * times[0, :n_events] + times[1, :n_events]
    first = _first_frame(content)
    found = [
        (seconds[k], labels[k], contexts[k])
        for k in range(min(n_events, len(labels)))
        if labels[k] in (start_label, end_label) and context in (None, contexts[k])
    ]
    if not found:
        present = sorted({f"{c} {name}".strip() for name, c in zip(labels, contexts, strict=False)})
        wanted = " / ".join(dict.fromkeys((start_label, end_label)))
        where = f" in context {context!r}" if context else ""
        raise ValueError(
            f"{path} has no {wanted} events{where}; its events are "
            f"{', '.join(present) if present else 'none'}"
        )
    spans = []
    for side in dict.fromkeys(c for _, _, c in found):
        marks = sorted((t, name) for t, name, c in found if c == side)
        for start, end in _pair(marks, start_label, end_label, side, path):
            rows = [round(t * rate) - (first - 1) for t in (start, end)]
            for t, row in zip((start, end), rows, strict=True):
                if not 0 <= row < n_frames:
                    raise ValueError(
                        f"{path}: the event at {t:.3f} s falls on frame {row} of the data, "
                        f"outside its {n_frames} frames (first capture frame {first})"
                    )
            if rows[1] - rows[0] < 1:
                raise ValueError(
                    f"{path}: the trial from {start:.3f} s to {end:.3f} s spans no frame"
                )
            spans.append(tuple(rows))
    return sorted(spans)


def _pair(marks, start_label: str, end_label: str, side: str, path: Path):
    """(start time, end time) of every trial from the time-sorted events of one context."""
    where = f" ({side})" if side else ""
    if start_label == end_label:
        if len(marks) < 2:
            raise ValueError(
                f"{path}: one {start_label!r} event{where} bounds no trial; a trial runs from "
                "one occurrence to the next"
            )
        return [(a, b) for (a, _), (b, _) in itertools.pairwise(marks)]
    pairs, opened = [], None
    for t, name in marks:
        if name == start_label:
            if opened is not None:
                raise ValueError(
                    f"{path}: {start_label!r}{where} at {opened:.3f} s and again at {t:.3f} s "
                    f"without an {end_label!r} between"
                )
            opened = t
        elif opened is None:
            raise ValueError(
                f"{path}: {end_label!r}{where} at {t:.3f} s has no {start_label!r} before it"
            )
        else:
            pairs.append((opened, t))
            opened = None
    if opened is not None:
        raise ValueError(
            f"{path}: {start_label!r}{where} at {opened:.3f} s is never ended by {end_label!r}"
        )
    return pairs


# ---------------------------------------------------------------------- write


def save_c3d(
    path,
    X,
    point_names: Sequence[str],
    rate: float,
    *,
    units: str = "mm",
    events: Sequence[tuple[str, str, float]] = (),
) -> Path:
    """Write points to a C3D file that Mokka, Nexus or Visual3D open.

    Parameters
    ----------
    path : str or path-like
        File to write, used as given.
    X : array-like of shape (n_frames, 3 * n_points)
        Point coordinates, metres; NaN marks a missing point (written with a
        negative residual, the C3D way).
    point_names : sequence of str
        One label per point (``POINT:LABELS``).
    rate : float
        Frame rate, Hz (``POINT:RATE``).
    units : {"mm", "m"}, default "mm"
        Units written to ``POINT:UNITS``; millimetres are what C3D readers expect.
    events : sequence of (context, label, seconds), optional
        Events to store (e.g. ``("General", "Start", 0.5)``), times from the first frame.

    Returns
    -------
    Path
    """
    ezc3d = _ezc3d()
    X = np.asarray(X, dtype=float)
    names = [str(name) for name in point_names]
    if X.ndim != 2 or X.shape[1] != 3 * len(names) or len(X) == 0:
        raise ValueError(
            f"X must have shape (n_frames, 3 * n_points) = (n, {3 * len(names)}) for "
            f"{len(names)} points (got {X.shape})"
        )
    if units not in ("mm", "m"):
        raise ValueError(f"units must be 'mm' or 'm' (got {units!r})")
    if np.any(np.isinf(X)):
        raise ValueError("X has infinite coordinates; mark missing points with NaN")
    rate = check_rate(rate)
    points = X.reshape(len(X), len(names), 3).transpose(2, 1, 0) / UNITS[units]
    missing = np.any(np.isnan(points), axis=0)  # (n_points, n_frames)
    content = ezc3d.c3d()
    content["parameters"]["POINT"]["RATE"]["value"] = [rate]
    content["parameters"]["POINT"]["LABELS"]["value"] = tuple(names)
    content["parameters"]["POINT"]["UNITS"]["value"] = [units]
    data = np.ones((4, len(names), len(X)))
    data[:3] = np.where(missing, 0.0, points)
    content["data"]["points"] = data
    content["data"]["meta_points"] = {
        "residuals": np.where(missing, -1.0, 0.0)[None],
        "camera_masks": np.zeros((7, len(names), len(X)), dtype=bool),
    }
    for side, name, seconds in events:
        minutes, rest = divmod(float(seconds), 60.0)
        content.add_event([minutes, rest], context=side, label=name)
    path = Path(path)
    content.write(str(path))
    return path
