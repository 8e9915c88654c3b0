"""What every loader shares: errors that name the place, units, point choice, the trial set.

A loader reads its format into raw coordinates (n_frames, 3 * n_points) in the
file's units with NaN where a marker is missing, then :func:`finish_trial`
converts to metres (refusing implausible units), fills short gaps and builds
the :class:`MovementSet`.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ...preprocessing.gaps import fill_gaps
from .._loader_options import TrialOptions
from ..movement_set import MovementSet

__all__ = ["UNITS", "FormatError", "PointChoice"]

UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}
"""Length units the loaders understand, with their size in metres."""

PointChoice = Mapping[str, str] | Sequence[str] | None
"""Which points a loader keeps: ``{file label: point name}``, a list of labels, or all."""

_LARGEST_SPAN = 20.0  # metres; no capture volume is larger, so more means wrong units
_SMALLEST_SPAN = 0.005  # metres; several body points always lie further apart
_MISSING_CELLS = frozenset({"", "nan", "null", "-nan", "na"})


class FormatError(ValueError):
    """A file that breaks the rules of its format, with the place where it does.

    The message starts with the file and, where known, the line (1-based)
    and the column (a 1-based field number or a column name), then says what
    was expected. ``path``, ``line`` and ``column`` hold the same facts.

    Parameters
    ----------
    path : str or path-like
        The file.
    message : str
        What is wrong, and what was expected.
    line : int, optional
        The line (1-based), where known.
    column : int or str, optional
        The column: a 1-based field number or a column name, where known.
    """

    def __init__(self, path, message: str, *, line: int | None = None, column=None) -> None:
        place = str(path)
        if line is not None:
            place += f", line {line}"
        if column is not None:
            place += f", column {column}"
        super().__init__(f"{place}: {message}")
        self.path = str(path)
        self.line = line
        self.column = column


# ----------------------------------------------------------------- reading text


def read_text_lines(path: Path) -> list[str]:
    """The file's lines without line endings (UTF-8, with or without BOM, else Latin-1).

    Exporters on Windows write marker names in the local code page; Latin-1
    decodes every byte, so a file is never refused for its encoding (a binary
    file then fails on its first malformed line, with that line named).
    """
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {path}")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return text.splitlines()


def parse_number(cell: str, path: Path, line: int, column) -> float:
    """A numeric cell; empty, ``nan`` or ``null`` cells are missing (NaN).

    Raises
    ------
    FormatError
        For text that is not a number, or an infinite value.
    """
    text = cell.strip()
    if text.lower() in _MISSING_CELLS:
        return np.nan
    try:
        value = float(text)
    except ValueError:
        raise FormatError(path, f"{cell!r} is not a number", line=line, column=column) from None
    if not np.isfinite(value):
        raise FormatError(
            path,
            f"{cell!r} is not a finite number (leave the cell empty for a missing marker)",
            line=line,
            column=column,
        )
    return value


def frame_rows(
    lines: list[str], first: int, n_frames: int, key: str, path, separator: str | None = "\t"
) -> list[tuple[int, list[str]]]:
    """(line number, fields) of every non-blank line from index ``first`` on.

    Raises
    ------
    FormatError
        If their number is not the ``n_frames`` the header's ``key`` states
        (a truncated file), or there are none.
    """
    body = [
        (k + 1, cells)
        for k, cells in enumerate((line.split(separator) for line in lines[first:]), start=first)
        if any(cell.strip() for cell in cells)
    ]
    if len(body) != n_frames:
        raise FormatError(
            path,
            f"{len(body)} frame rows but {key} says {n_frames}; the file may be truncated",
            line=body[-1][0] if body else len(lines),
        )
    if not body:
        raise FormatError(path, f"no frames ({key} 0)", line=len(lines))
    return body


def frame_table(
    body: list[tuple[int, list[str]]], columns: list[int], width: int, path
) -> np.ndarray:
    """The chosen columns of the frame rows as numbers, NaN where a cell is empty.

    ``body`` holds (line number, fields) per frame row, at least one. Every
    row must have as many fields as the first, which holds ``width`` values
    and then only empty fields (a trailing separator): a row with one field
    more or less is ragged, and reading it would shift its values into
    another marker's columns.
    """
    first_line, first = body[0]
    n_fields = len(first)
    if n_fields < width or any(cell.strip() for cell in first[width:]):
        raise FormatError(path, f"{n_fields} fields where {width} were expected", line=first_line)
    raw = np.empty((len(body), len(columns)))
    for k, (line, cells) in enumerate(body):
        if len(cells) != n_fields:
            raise FormatError(
                path,
                f"{len(cells)} fields where the first frame row (line {first_line}) has "
                f"{n_fields}; leave a lost marker's cells empty rather than dropping them",
                line=line,
            )
        raw[k] = [parse_number(cells[c], path, line, c + 1) for c in columns]
    return raw


def parse_count(cell: str, path: Path, line: int, what: str, *, column=None) -> int:
    """A non-negative integer header value (a number of frames or markers)."""
    text = cell.strip()
    if not text.isdigit():
        raise FormatError(
            path, f"{what} must be a whole number (got {cell!r})", line=line, column=column
        )
    return int(text)


def parse_rate(cell: str, path: Path, line: int, what: str, *, column=None) -> float:
    """A positive frame rate in Hz from a header cell."""
    try:
        rate = float(cell.strip())
    except ValueError:
        rate = np.nan
    if not np.isfinite(rate) or rate <= 0:
        raise FormatError(
            path,
            f"{what} must be a positive frame rate in Hz (got {cell!r})",
            line=line,
            column=column,
        )
    return rate


# --------------------------------------------------------------- choosing points


def select_points(
    labels: Sequence[str], point_names: PointChoice, path
) -> tuple[list[str], list[int]]:
    """Point names and indices (into ``labels``) of the chosen points.

    ``point_names`` maps the file's labels to point names, in the order wanted
    (``{"RFIN": "index_tip"}``), or lists labels kept under their own names;
    ``None`` keeps every label. A label matches exactly or, failing that,
    after a ``subject:`` prefix (Vicon writes ``Anna:RFIN``).
    """
    labels = list(labels)
    if point_names is None:
        return labels, list(range(len(labels)))
    if isinstance(point_names, str):
        raise TypeError("point_names must be a mapping or a list of labels (got one str)")
    if isinstance(point_names, Mapping):
        wanted = {str(k): str(v) for k, v in point_names.items()}
    else:
        wanted = {str(name): str(name) for name in point_names}
    if not wanted:
        raise ValueError("point_names is empty; name at least one point or pass None for all")
    rows = [_find_label(labels, label, path) for label in wanted]
    return list(wanted.values()), rows


def _find_label(labels: list[str], wanted: str, path) -> int:
    if wanted in labels:
        return labels.index(wanted)
    stripped = [name.rsplit(":", 1)[-1] for name in labels]
    if stripped.count(wanted) == 1:
        return stripped.index(wanted)
    shown = ", ".join(labels) if labels else "none"
    raise ValueError(f"{path} has no marker labelled {wanted!r}; its markers are {shown}")


# ------------------------------------------------------------------ the trial set


def to_metres(X: np.ndarray, units: str, n_points: int, path) -> np.ndarray:
    """Coordinates scaled to metres, after checking that the units are plausible."""
    if units not in UNITS:
        raise ValueError(f"unknown units {units!r} for {path}; expected one of {', '.join(UNITS)}")
    X = X * UNITS[units]
    valid = X[np.isfinite(X) & (X != 0.0)]
    if valid.size:
        span = float(valid.max() - valid.min())
        if span > _LARGEST_SPAN:
            raise ValueError(
                f"{path}: coordinates span {span:.0f} m in units={units!r}, more than any "
                "capture volume; are they millimetres (units='mm')?"
            )
        if n_points > 1 and span < _SMALLEST_SPAN:
            raise ValueError(
                f"{path}: {n_points} points lie within {1000 * span:.2f} mm of each other in "
                f"units={units!r}; are the coordinates metres (units='m')?"
            )
    return X


def file_units(stated: str, override: str | None, path, where: str) -> str:
    """The units to read with: ``override`` if given, else the file's, which must be known."""
    if override is not None:
        return override
    units = stated.strip()
    if units not in UNITS:
        raise ValueError(
            f"{path} states units {stated!r} ({where}), which are not one of "
            f"{', '.join(UNITS)}; pass units= to say what they are"
        )
    return units


def check_rate(rate) -> float:
    """A user's ``rate=`` argument as a positive float."""
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real) or not rate > 0:
        raise ValueError(f"rate must be a positive frame rate in Hz (got {rate!r})")
    return float(rate)


def setting_rows(setting, n_trials: int) -> np.ndarray:
    """Settings as (n_trials, d): one row for every trial, or one row per trial."""
    if setting is None:
        return np.zeros((n_trials, 0))
    rows = np.asarray(setting, dtype=float)
    if rows.ndim <= 1:
        rows = np.repeat(rows.reshape(1, -1), n_trials, axis=0)
    elif rows.shape[0] != n_trials:
        raise ValueError(
            f"setting has {rows.shape[0]} rows for {n_trials} trials; give one setting for "
            "all or one row per trial"
        )
    if not np.all(np.isfinite(rows)):
        raise ValueError(f"setting must be finite (got {setting!r})")
    return rows


def trial_labels(label, n_trials: int) -> list[str]:
    """Movement types: one str for every trial, or one per trial."""
    labels = [label] * n_trials if isinstance(label, str) else list(label)
    if len(labels) != n_trials:
        raise ValueError(f"label has {len(labels)} entries for {n_trials} trials")
    for name in labels:
        if not isinstance(name, str):
            raise TypeError(f"label must be a str or a list of str (got {type(name).__name__})")
    return labels


def finish_trial(
    raw: np.ndarray, *, rate: float, names: list[str], units: str, path, options: TrialOptions
) -> np.ndarray:
    """Raw coordinates (n_frames, n_axes * n_points) in ``units`` -> metres, gaps filled."""
    X = to_metres(raw, units, len(names), path)
    return fill_gaps(
        X,
        rate=rate,
        max_gap=options.max_gap,
        point_names=names,
        zero_is_gap=options.zero_is_gap,
        source=str(path),
    )


def single_trial(
    raw: np.ndarray,
    *,
    rate: float,
    names: list[str],
    units: str,
    path,
    options: TrialOptions,
    file_format: str,
    point_dim: int = 3,
    **metadata,
) -> MovementSet:
    """A file read as one trial: :func:`finish_trial`, then :func:`trial_set`."""
    X = finish_trial(raw, rate=rate, names=names, units=units, path=path, options=options)
    return trial_set(
        [X],
        rate=rate,
        names=names,
        path=path,
        options=options,
        file_format=file_format,
        point_dim=point_dim,
        **metadata,
    )


def trial_set(
    sequences: list[np.ndarray],
    *,
    rate: float,
    names: list[str],
    path,
    options: TrialOptions,
    file_format: str,
    point_dim: int = 3,
    units: str = "m",
    **metadata,
) -> MovementSet:
    """The loaded trials as a :class:`MovementSet` (metadata: source, format)."""
    return MovementSet(
        sequences,
        trial_labels(options.label, len(sequences)),
        setting_rows(options.setting, len(sequences)),
        float(rate),
        point_names=names,
        point_dim=point_dim,
        units=units,
        subjects=[options.subject] * len(sequences),
        metadata={"source": str(path), "format": file_format, **metadata},
    )
