"""CSV with one named column per coordinate: ``<point>_x, <point>_y, <point>_z`` (and ``time``).

The format ``phmm synthesize`` writes and the simplest any tool exports: one
header row, then one row per frame; empty cells and ``nan`` are gaps.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from ..movement_set import MovementSet
from ._common import (
    FormatError,
    check_rate,
    parse_number,
    read_text_lines,
    single_trial,
)

__all__ = ["load_csv"]


@renamed_keyword("parameter", "setting")
@shared_options("label", "setting", "units", "max_gap", "zero_is_gap", "subject")
def load_csv(
    path,
    *,
    rate: float | None = None,
    point_names: Sequence[str] | None = None,
    label: str = "unlabelled",
    setting=None,
    units: str = "m",
    max_gap: float = 0.2,
    zero_is_gap: bool = True,
    subject: str = "",
) -> MovementSet:
    """Load one trial from a CSV file with columns ``<point>_x, <point>_y, <point>_z``.

    Parameters
    ----------
    path : str or path-like
        Comma-separated, one header row, then one row per frame. A column
        ``time`` (seconds) is optional; other columns are coordinates named
        ``<point>_<axis>``, axis x, y, z (or only x, y for planar data), any case.
    rate : float, optional
        Frame rate, Hz. Needed without a ``time`` column; with one it must agree.
    point_names : sequence of str, optional
        Points to keep, in this order. Default: all, in header order.
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence, metres, ``point_dim`` 3 (or 2 for x, y columns only).

    Raises
    ------
    ValueError
        For a ragged row (a line with another number of fields than the
        header), a malformed header or cell, an uneven or missing frame
        rate, unknown or implausible units, or a gap longer than ``max_gap``.
    """
    path = Path(path)
    rows = list(csv.reader(read_text_lines(path)))
    if not rows:
        raise FormatError(path, "the file is empty; expected a header row and one row per frame")
    header = [name.strip() for name in rows[0]]
    body = rows[1:]
    if not body:
        raise FormatError(path, "a header but no frames", line=1)
    for line, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise FormatError(
                path,
                f"{len(row)} fields but the header has {len(header)}; every row needs one "
                "value per column (leave a cell empty for a gap)",
                line=line,
            )
    values = np.array(
        [
            [parse_number(cell, path, line, repr(header[k])) for k, cell in enumerate(row)]
            for line, row in enumerate(body, start=2)
        ]
    )
    lower = [name.lower() for name in header]
    time = values[:, lower.index("time")] if "time" in lower else None
    names, columns, point_dim = _coordinate_columns(header, point_names, path)
    rate = _csv_rate(time, rate, path)
    return single_trial(
        values[:, columns],
        rate=rate,
        names=names,
        units=units,
        path=path,
        options=TrialOptions(label, setting, max_gap, zero_is_gap, subject),
        file_format="CSV",
        point_dim=point_dim,
    )


def _coordinate_columns(header: list[str], points, path: Path) -> tuple[list[str], list[int], int]:
    """Point names, their columns (x, y[, z] each) and the coordinates per point."""
    found: dict[str, dict[str, int]] = {}
    for k, name in enumerate(header):
        if name.lower() in ("time", "frame"):
            continue
        point, _, axis = name.rpartition("_")
        if not point or axis.lower() not in ("x", "y", "z"):
            raise FormatError(
                path,
                f"column {name!r} is not <point>_x, <point>_y or <point>_z (or time, frame)",
                line=1,
                column=k + 1,
            )
        if axis.lower() in found.get(point, {}):
            raise FormatError(path, f"column {name!r} appears twice", line=1, column=k + 1)
        found.setdefault(point, {})[axis.lower()] = k
    if not found:
        raise FormatError(path, "no coordinate columns (<point>_x, <point>_y, <point>_z)", line=1)
    axes = "xyz" if any("z" in a for a in found.values()) else "xy"
    for point, have in found.items():
        lacking = [a for a in axes if a not in have]
        if lacking:
            columns = ", ".join(f"{point}_{a}" for a in lacking)
            raise FormatError(path, f"point {point!r} has no column {columns}", line=1)
    if isinstance(points, str):
        raise TypeError("point_names must be a list of point names (got one str)")
    names = list(found) if points is None else list(points)
    for name in names:
        if name not in found:
            raise ValueError(f"{path} has no point {name!r}; its points are {', '.join(found)}")
    return names, [found[name][a] for name in names for a in axes], len(axes)


def _csv_rate(time, rate, path: Path) -> float:
    if rate is not None:
        rate = check_rate(rate)
    if time is None:
        if rate is None:
            raise ValueError(f"{path} has no time column; pass rate= (frames per second)")
        return rate
    steps = np.diff(time)
    if len(steps) == 0 or not np.all(np.isfinite(steps)) or np.any(steps <= 0):
        raise ValueError(f"{path}: the time column must increase from frame to frame")
    step = float(np.median(steps))
    if np.max(np.abs(steps - step)) > 0.01 * step:
        raise ValueError(
            f"{path}: frames are not evenly spaced in time (steps {steps.min():.4g} to "
            f"{steps.max():.4g} s); resample the recording to a constant rate first"
        )
    if rate is not None and abs(rate * step - 1.0) > 0.01:
        raise ValueError(
            f"{path}: rate={rate} Hz disagrees with its time column ({1 / step:.4g} Hz)"
        )
    return 1.0 / step
