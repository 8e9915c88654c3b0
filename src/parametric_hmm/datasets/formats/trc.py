"""OpenSim / Motion Analysis ``.trc`` (track row column): marker trajectories as tab-separated text.

The layout OpenSim's ``TRCFileAdapter`` reads and writes::

    PathFileType  4  (X/Y/Z)  trial.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  ...
    100  100  250  2  mm  100  ...
    Frame#  Time  RFIN        RWRA
                  X1  Y1  Z1  X2  Y2  Z2
                                                 <- an optional blank line
    1  0.000  12.1  503.2  871.0  ...

(all separated by tabs; files resaved from a spreadsheet use commas, which
are read too). A marker that was not seen has empty cells (or NaN).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from ..movement_set import MovementSet
from ._common import (
    UNITS,
    FormatError,
    PointChoice,
    check_rate,
    file_units,
    frame_rows,
    frame_table,
    parse_count,
    parse_rate,
    read_text_lines,
    select_points,
    single_trial,
)

__all__ = ["is_trc", "load_trc", "save_trc"]

_KEYS = ("DataRate", "NumFrames", "NumMarkers", "Units")
_WRITTEN_KEYS = (
    "DataRate",
    "CameraRate",
    "NumFrames",
    "NumMarkers",
    "Units",
    "OrigDataRate",
    "OrigDataStartFrame",
    "OrigNumFrames",
)


@renamed_keyword("parameter", "setting")
@shared_options("point_names", "label", "setting", "max_gap", "subject")
def load_trc(
    path,
    *,
    units: str | None = None,
    zero_is_gap: bool = False,
    point_names: PointChoice = None,
    label: str = "unlabelled",
    setting=None,
    max_gap: float = 0.2,
    subject: str = "",
) -> MovementSet:
    """Load an OpenSim / Motion Analysis ``.trc`` file as one trial.

    Parameters
    ----------
    path : str or path-like
    units : {"m", "cm", "mm"}, optional
        Units of the coordinates. Default: the header's ``Units``.
    zero_is_gap : bool, default False
        Treat markers at exactly (0, 0, 0) as missing (TRC marks missing
        markers with empty cells, so zeros are kept by default).
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence of shape (n_frames, 3 * n_markers), metres, at ``DataRate``.

    Raises
    ------
    FormatError
        (a ``ValueError``) naming the file, line and column of a malformed
        header, a ragged row, a non-numeric cell, or a frame count that
        disagrees with ``NumFrames``.
    ValueError
        For a missing marker, unknown or implausible units, or a gap longer
        than ``max_gap``.
    """
    path = Path(path)
    lines = read_text_lines(path)
    if not is_trc(lines):
        raise FormatError(path, "a TRC file starts with 'PathFileType'", line=1)
    if len(lines) < 5:
        raise FormatError(
            path, "the five header lines of a TRC file are incomplete", line=len(lines)
        )
    separator = "\t" if "\t" in lines[1] else ","
    header = _header(lines, separator, path)
    rate = parse_rate(header["DataRate"], path, 3, "DataRate")
    n_frames = parse_count(header["NumFrames"], path, 3, "NumFrames")
    n_markers = parse_count(header["NumMarkers"], path, 3, "NumMarkers")
    units = file_units(header["Units"], units, path, "line 3")
    labels = _fields(lines[3], separator)
    if labels[:2] != ["Frame#", "Time"] or len(labels) != n_markers + 2:
        raise FormatError(
            path,
            f"expected 'Frame#', 'Time' and {n_markers} marker names (NumMarkers); got "
            f"{len(labels)} names",
            line=4,
        )
    components = _fields(lines[4], separator)
    if len(components) != 3 * n_markers:
        raise FormatError(
            path,
            f"{len(components)} component labels (X1, Y1, Z1, ...) for {n_markers} markers",
            line=5,
        )
    names, chosen = select_points(labels[2:], point_names, path)
    columns = [2 + 3 * k + axis for k in chosen for axis in range(3)]
    body = frame_rows(lines, 5, n_frames, "NumFrames", path, separator)
    raw = frame_table(body, columns, 2 + 3 * n_markers, path)
    return single_trial(
        raw,
        rate=rate,
        names=names,
        units=units,
        path=path,
        options=TrialOptions(label, setting, max_gap, zero_is_gap, subject),
        file_format="TRC",
    )


def is_trc(lines: list[str]) -> bool:
    """Whether the file starts like a TRC file."""
    return bool(lines) and lines[0].replace(",", "\t").split()[:1] == ["PathFileType"]


def _fields(line: str, separator: str) -> list[str]:
    return [cell.strip() for cell in line.split(separator) if cell.strip()]


def _header(lines: list[str], separator: str, path: Path) -> dict[str, str]:
    keys, values = _fields(lines[1], separator), _fields(lines[2], separator)
    if len(keys) != len(values):
        raise FormatError(
            path, f"{len(values)} values for the {len(keys)} header keys of line 2", line=3
        )
    header = dict(zip(keys, values, strict=True))
    lacking = [key for key in _KEYS if key not in header]
    if lacking:
        raise FormatError(
            path,
            f"the header keys lack {', '.join(lacking)} (expected DataRate, CameraRate, "
            "NumFrames, NumMarkers, Units, ...)",
            line=2,
        )
    return header


def save_trc(path, X, point_names: Sequence[str], rate: float, *, units: str = "mm") -> Path:
    """Write points to a ``.trc`` file in the layout OpenSim writes.

    Parameters
    ----------
    path : str or path-like
        File to write, used as given.
    X : array-like of shape (n_frames, 3 * n_points)
        Point coordinates, metres; NaN marks a missing point (empty cells).
    point_names : sequence of str
        One name per point, without tabs.
    rate : float
        Frame rate, Hz.
    units : {"mm", "cm", "m"}, default "mm"
        Units to write the coordinates in.

    Returns
    -------
    Path
    """
    X = np.asarray(X, dtype=float)
    names = [str(name) for name in point_names]
    if X.ndim != 2 or X.shape[1] != 3 * len(names) or len(X) == 0:
        raise ValueError(
            f"X must have shape (n_frames, 3 * n_points) = (n, {3 * len(names)}) for "
            f"{len(names)} points (got {X.shape})"
        )
    if any(not name.strip() or any(c in name for c in "\t\r\n") for name in names):
        raise ValueError(f"point names must be non-empty and free of tabs and newlines ({names})")
    if units not in UNITS:
        raise ValueError(f"unknown units {units!r}; expected one of {', '.join(UNITS)}")
    if np.any(np.isinf(X)):
        raise ValueError("X has infinite coordinates; mark missing points with NaN")
    rate = check_rate(rate)
    path = Path(path)
    n_frames = len(X)
    values = (f"{rate!r}", f"{rate!r}", str(n_frames), str(len(names)), units, f"{rate!r}", "1")
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "\t".join(_WRITTEN_KEYS),
        "\t".join((*values, str(n_frames))),
        "Frame#\tTime\t" + "".join(f"{name}\t\t\t" for name in names),
        "\t\t" + "\t".join(f"{axis}{k + 1}" for k in range(len(names)) for axis in "XYZ"),
        "",
    ]
    scaled = X / UNITS[units]
    for frame, row in enumerate(scaled):
        cells = ["" if np.isnan(value) else repr(float(value)) for value in row]
        lines.append("\t".join([str(frame + 1), repr(frame / rate), *cells]))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
