"""Vicon Nexus CSV export: sections (``Devices``, ``Trajectories``, ...) with five header rows.

A Nexus export (File > Export > CSV) holds one section per kind of data,
separated by a blank line. Each starts with five rows::

    Trajectories                       <- section name
    100                                <- its frame rate, Hz
    ,,Anna:RFIN,,,Anna:RWRA,,,         <- subject:marker over its X/Y/Z triple
    Frame,Sub Frame,X,Y,Z,X,Y,Z        <- component of each column
    ,,mm,mm,mm,mm,mm,mm                <- unit of each column
    1,0,-391.9,-618.0,1734.4,...       <- one row per frame

A marker the cameras lost has empty cells. Only the ``Trajectories`` section
(marker positions) is read; columns other than X, Y, Z under a marker (the
velocities ``X'`` Nexus can add) are skipped.
"""

from __future__ import annotations

import csv
from pathlib import Path

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from ..movement_set import MovementSet
from ._common import (
    FormatError,
    PointChoice,
    file_units,
    frame_table,
    parse_rate,
    read_text_lines,
    select_points,
    single_trial,
)

__all__ = ["is_vicon_csv", "load_vicon_csv"]

SECTION = "Trajectories"


@renamed_keyword("parameter", "setting")
@shared_options("point_names", "label", "setting", "max_gap", "zero_is_gap", "subject")
def load_vicon_csv(
    path,
    *,
    units: str | None = None,
    point_names: PointChoice = None,
    label: str = "unlabelled",
    setting=None,
    max_gap: float = 0.2,
    zero_is_gap: bool = True,
    subject: str = "",
) -> MovementSet:
    """Load the marker trajectories of a Vicon Nexus CSV export as one trial.

    Parameters
    ----------
    path : str or path-like
    units : {"m", "cm", "mm"}, optional
        Units of the coordinates. Default: the section's units row.
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence of shape (n_frames, 3 * n_markers), metres, at the
        section's rate.

    Raises
    ------
    FormatError
        (a ``ValueError``) naming the file, line and column of a malformed
        header or cell, a ragged row or a frame number out of sequence.
    ValueError
        For a missing marker, unknown or implausible units, or a gap
        longer than ``max_gap``.
    """
    path = Path(path)
    rows = list(csv.reader(read_text_lines(path)))
    top = _find_section(rows, path)
    rate = parse_rate(_cell(rows, top + 1, 0), path, top + 2, f"the {SECTION} rate", column=1)
    labels, columns = _markers(rows, top, path)
    names, chosen = select_points(labels, point_names, path)
    units = _units(rows[top + 4], [columns[k] for k in chosen], units, path, top + 5)
    wanted = [c for k in chosen for c in columns[k]]
    body = _body(rows, top + 5)
    if not body:
        raise FormatError(path, f"the {SECTION} section has no frames", line=top + 6)
    first_frame = _frame(body[0], path)
    for row_index, (line, row) in enumerate(body):
        expected = str(first_frame + row_index)
        if row[0].strip() != expected:
            raise FormatError(
                path,
                f"frame {row[0]!r} where frame {expected} was expected; export the trial "
                "without skipped frames",
                line=line,
                column=1,
            )
    raw = frame_table(body, wanted, len(_trimmed(rows[top + 3])), path)
    return single_trial(
        raw,
        rate=rate,
        names=names,
        units=units,
        path=path,
        options=TrialOptions(label, setting, max_gap, zero_is_gap, subject),
        file_format="Vicon Nexus CSV",
    )


def is_vicon_csv(lines: list[str]) -> bool:
    """Whether the first lines look like a Nexus export (a section name, then its rate)."""
    rows = list(csv.reader(lines[:2]))
    if len(rows) < 2 or not rows[0] or not rows[1]:
        return False
    name, rest = rows[0][0].strip(), rows[0][1:]
    try:
        float(rows[1][0])
    except ValueError:
        return False
    return bool(name) and not any(cell.strip() for cell in rest)


def _cell(rows: list[list[str]], index: int, column: int) -> str:
    if index >= len(rows) or column >= len(rows[index]):
        return ""
    return rows[index][column]


def _find_section(rows: list[list[str]], path: Path) -> int:
    """Row index of the Trajectories section's name."""
    sections = []
    for k, row in enumerate(rows):
        starts_section = k == 0 or not any(cell.strip() for cell in rows[k - 1])
        if starts_section and row and row[0].strip() and not any(c.strip() for c in row[1:]):
            if row[0].strip() == SECTION:
                if len(rows) < k + 6:
                    raise FormatError(
                        path,
                        f"the {SECTION} section ends before its five header rows and a frame",
                        line=k + 1,
                    )
                return k
            sections.append(row[0].strip())
    found = f"; its sections are {', '.join(sections)}" if sections else ""
    raise FormatError(
        path,
        f"no {SECTION} section (a row {SECTION!r} followed by the rate){found}; export "
        "trajectories from Nexus",
    )


def _markers(rows: list[list[str]], top: int, path: Path) -> tuple[list[str], list[list[int]]]:
    """Marker labels and the X, Y, Z columns of each."""
    names, parts = rows[top + 2], rows[top + 3]
    line = top + 4
    if [cell.strip() for cell in parts[:2]] != ["Frame", "Sub Frame"]:
        raise FormatError(
            path,
            f"expected the columns 'Frame, Sub Frame, X, Y, Z, ...' (got {parts[:2]})",
            line=line,
        )
    starts = [c for c in range(2, len(names)) if names[c].strip()]
    if not starts:
        raise FormatError(
            path, "no marker names (subject:marker above each X column)", line=line - 1
        )
    labels, columns = [], []
    for k, start in enumerate(starts):
        stop = starts[k + 1] if k + 1 < len(starts) else len(parts)
        block = {parts[c].strip(): c for c in range(start, min(stop, len(parts)))}
        missing = [axis for axis in "XYZ" if axis not in block]
        if missing:
            raise FormatError(
                path,
                f"marker {names[start].strip()!r} has no {', '.join(missing)} column",
                line=line,
                column=start + 1,
            )
        labels.append(names[start].strip())
        columns.append([block[axis] for axis in "XYZ"])
    if len(set(labels)) < len(labels):
        twice = sorted({name for name in labels if labels.count(name) > 1})
        raise FormatError(path, f"marker(s) {', '.join(twice)} appear twice", line=line - 1)
    return labels, columns


def _units(row: list[str], columns: list[list[int]], units, path: Path, line: int) -> str:
    if units is not None:
        return units
    stated = {row[c].strip() if c < len(row) else "" for block in columns for c in block}
    if len(stated) != 1:
        raise FormatError(
            path,
            f"the chosen markers have different units {sorted(stated)}; pass units=",
            line=line,
        )
    return file_units(stated.pop(), None, path, f"line {line}")


def _body(rows: list[list[str]], first: int) -> list[tuple[int, list[str]]]:
    """(line number, row) of each frame row, up to the blank row that ends the section."""
    body = []
    for k in range(first, len(rows)):
        if not any(cell.strip() for cell in rows[k]):
            break
        body.append((k + 1, rows[k]))
    return body


def _trimmed(row: list[str]) -> list[str]:
    """The row without its trailing empty fields."""
    while row and not row[-1].strip():
        row = row[:-1]
    return row


def _frame(entry: tuple[int, list[str]], path: Path) -> int:
    line, row = entry
    text = row[0].strip() if row else ""
    if not text.isdigit():
        raise FormatError(path, f"frame number {text!r} is not a whole number", line=line, column=1)
    return int(text)
