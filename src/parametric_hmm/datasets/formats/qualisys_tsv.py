"""Qualisys Track Manager (QTM) 3D TSV export: ``KEY<tab>value`` header lines, then frames.

An export (File > Export > To TSV) starts with header keys, one per line::

    NO_OF_FRAMES      2000
    NO_OF_CAMERAS     8
    NO_OF_MARKERS     9
    FREQUENCY         100
    NO_OF_ANALOG      0
    ANALOG_FREQUENCY  0
    DESCRIPTION       --
    TIME_STAMP        2019-06-28, 12:39:23.351682
    DATA_INCLUDED     3D
    EVENT             Start  120  1.190      <- optional, name, frame, time
    MARKER_NAMES      HeadF  Chest  ...
    TRAJECTORY_TYPES  Measured  Measured ...
    Frame  Time  HeadF X  HeadF Y  HeadF Z  Chest X ...
    1      0.00000  ...

(all separated by tabs). Older exports lack the ``Frame  Time ...`` column
row and the two leading columns. QTM writes millimetres; a marker it lost is
0.000 (or an empty cell / ``null``) in every coordinate.
"""

from __future__ import annotations

from pathlib import Path

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from ..movement_set import MovementSet
from ._common import (
    FormatError,
    PointChoice,
    frame_rows,
    frame_table,
    parse_count,
    parse_number,
    parse_rate,
    read_text_lines,
    select_points,
    single_trial,
)

__all__ = ["is_qualisys_tsv", "load_qualisys_tsv"]


@renamed_keyword("parameter", "setting")
@shared_options("point_names", "label", "setting", "max_gap", "zero_is_gap", "subject")
def load_qualisys_tsv(
    path,
    *,
    units: str = "mm",
    point_names: PointChoice = None,
    label: str = "unlabelled",
    setting=None,
    max_gap: float = 0.2,
    zero_is_gap: bool = True,
    subject: str = "",
) -> MovementSet:
    """Load a Qualisys (QTM) 3D TSV export as one trial.

    Parameters
    ----------
    path : str or path-like
    units : {"m", "cm", "mm"}, default "mm"
        Units of the coordinates (QTM exports millimetres and does not say so).
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence, metres, at ``FREQUENCY``; the file's events are in
        ``metadata["events"]`` as (name, frame, seconds).

    Raises
    ------
    FormatError
        (a ``ValueError``) naming the file, line and column of a missing or
        malformed header key, a ragged row, a non-numeric cell or a frame
        count that disagrees with ``NO_OF_FRAMES``.
    ValueError
        For a missing marker, implausible units or a gap longer than ``max_gap``.
    """
    path = Path(path)
    lines = read_text_lines(path)
    header, events, first = _header(lines, path)
    rate = parse_rate(header["FREQUENCY"][1], path, header["FREQUENCY"][0], "FREQUENCY")
    n_markers = _count(header, "NO_OF_MARKERS", path)
    n_frames = _count(header, "NO_OF_FRAMES", path)
    marker_line, markers = header["MARKER_NAMES"]
    labels = [name.strip() for name in markers.split("\t")]
    while labels and not labels[-1]:
        labels.pop()
    if len(labels) != n_markers:
        raise FormatError(
            path,
            f"{len(labels)} marker names but NO_OF_MARKERS says {n_markers}",
            line=marker_line,
        )
    names, chosen = select_points(labels, point_names, path)
    lead = 0
    if first < len(lines) and lines[first].split("\t")[0].strip() == "Frame":
        lead = _check_columns(lines[first], labels, path, first + 1)
        first += 1
    columns = [lead + 3 * k + axis for k in chosen for axis in range(3)]
    body = frame_rows(lines, first, n_frames, "NO_OF_FRAMES", path)
    raw = frame_table(body, columns, lead + 3 * n_markers, path)
    return single_trial(
        raw,
        rate=rate,
        names=names,
        units=units,
        path=path,
        options=TrialOptions(label, setting, max_gap, zero_is_gap, subject),
        file_format="Qualisys TSV",
        events=events,
    )


def is_qualisys_tsv(lines: list[str]) -> bool:
    """Whether the file starts with QTM's first header key."""
    return bool(lines) and lines[0].split("\t")[0].strip() == "NO_OF_FRAMES"


_REQUIRED = ("NO_OF_FRAMES", "NO_OF_MARKERS", "FREQUENCY", "MARKER_NAMES")


def _header(lines: list[str], path: Path):
    """{key: (line, value text)}, the events, and the index of the first line after the keys."""
    header: dict[str, tuple[int, str]] = {}
    events = []
    k = 0
    while k < len(lines):
        key, _, value = lines[k].partition("\t")
        key = key.strip()
        if not key or key == "Frame" or _is_number(key):
            break
        if not key.replace("_", "").isalpha() or not key.isupper():
            raise FormatError(
                path, f"{key!r} is not a header key (KEY<tab>value) or a frame row", line=k + 1
            )
        if key == "EVENT":
            events.append(_event(value, path, k + 1))
        else:
            header[key] = (k + 1, value)
        k += 1
    lacking = [key for key in _REQUIRED if key not in header]
    if lacking:
        raise FormatError(
            path,
            f"the header lacks {', '.join(lacking)}; is this a QTM 3D TSV export?",
            line=k + 1,
        )
    included = header.get("DATA_INCLUDED", (0, "3D"))
    if included[1].strip() not in ("3D", ""):
        raise FormatError(
            path,
            f"DATA_INCLUDED is {included[1].strip()!r}; only 3D marker exports are read",
            line=included[0],
        )
    return header, events, k


def _count(header: dict[str, tuple[int, str]], key: str, path: Path) -> int:
    line, value = header[key]
    return parse_count(value, path, line, key)


def _event(value: str, path: Path, line: int) -> list:
    cells = value.split("\t")
    if len(cells) < 3:
        raise FormatError(path, "an EVENT line needs a name, a frame and a time", line=line)
    frame = parse_count(cells[1], path, line, "the event frame", column=3)
    return [cells[0].strip(), frame, parse_number(cells[2], path, line, 4)]


def _check_columns(text: str, labels: list[str], path: Path, line: int) -> int:
    """Number of leading columns (Frame, Time) of the column row, checked against the names."""
    cells = [cell.strip() for cell in text.split("\t")]
    lead = 2 if len(cells) > 1 and cells[1] == "Time" else 1
    for k, name in enumerate(labels):
        for axis, letter in enumerate("XYZ"):
            column = lead + 3 * k + axis
            expected = f"{name} {letter}"
            got = cells[column] if column < len(cells) else ""
            if got != expected:
                raise FormatError(
                    path, f"expected {expected!r} (got {got!r})", line=line, column=column + 1
                )
    return lead


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
