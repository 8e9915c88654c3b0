"""Read recorded motion capture into a :class:`MovementSet`: the format of a file, and sessions.

Each format has its loader in :mod:`parametric_hmm.datasets.formats` (C3D,
Vicon Nexus CSV, Qualisys TSV, OpenSim TRC, BVH, plain CSV, NumPy). Every
loader converts to metres, takes the frame rate from the file when it has
one, fills short marker gaps (:func:`~parametric_hmm.datasets.fill_gaps`)
and refuses long ones, and names the file, line and column of malformed
input (:class:`~parametric_hmm.datasets.FormatError`).

:func:`detect_format` tells a file's format from its content (and suffix),
:func:`load_movements` reads any file with the loader it calls for, and
:func:`load_table` reads a recording session described by a settings table.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .formats import (
    load_bvh,
    load_c3d,
    load_csv,
    load_numpy,
    load_qualisys_tsv,
    load_trc,
    load_vicon_csv,
)
from .formats._common import read_text_lines
from .formats.bvh import is_bvh
from .formats.qualisys_tsv import is_qualisys_tsv
from .formats.trc import is_trc
from .formats.vicon_csv import is_vicon_csv
from .movement_set import MovementSet

__all__ = [
    "FORMATS",
    "detect_format",
    "load_movements",
    "load_sequence",
    "load_table",
]

FORMATS = {
    "c3d": ("C3D", load_c3d),
    "vicon-csv": ("Vicon Nexus CSV", load_vicon_csv),
    "qualisys-tsv": ("Qualisys TSV", load_qualisys_tsv),
    "trc": ("OpenSim TRC", load_trc),
    "bvh": ("BVH", load_bvh),
    "csv": ("CSV with <point>_x/_y/_z columns", load_csv),
    "numpy": ("NumPy .npy/.npz", load_numpy),
    "settings-table": ("settings table (CSV: file, label, setting columns)", None),
}
"""Format name -> (description, loader), for every format :func:`load_movements` reads."""

_NEEDS_RATE = ("csv", "numpy")  # formats that may not state a frame rate
_C3D_PROCESSORS = (84, 85, 86)  # Intel, DEC, MIPS: byte 4 of a C3D parameter section


def detect_format(path) -> str:
    """The format of a file, from its content (and, for plain CSV and C3D, its suffix).

    Parameters
    ----------
    path : str or path-like
        The file.

    Returns
    -------
    str
        A key of :data:`FORMATS`: ``"c3d"``, ``"vicon-csv"``, ``"qualisys-tsv"``,
        ``"trc"``, ``"bvh"``, ``"csv"``, ``"numpy"`` or ``"settings-table"`` (a CSV
        with ``file`` and ``label`` columns, read by :func:`load_table`).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the format is none of these.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {path}")
    with path.open("rb") as stream:
        head = stream.read(8)
        if _is_c3d(stream, head) or path.suffix.lower() == ".c3d":
            return "c3d"
    if head.startswith(b"\x93NUMPY") or (head.startswith(b"PK") and path.suffix.lower() == ".npz"):
        return "numpy"
    lines = read_text_lines(path)[:2]
    for name, test in (
        ("bvh", is_bvh),
        ("trc", is_trc),
        ("qualisys-tsv", is_qualisys_tsv),
        ("vicon-csv", is_vicon_csv),
    ):
        if test(lines):
            return name
    if path.suffix.lower() == ".csv":
        header = {cell.strip() for cell in next(csv.reader(lines[:1]), [])}
        return "settings-table" if {"file", "label"} <= header else "csv"
    raise ValueError(
        f"cannot tell the format of {path}: expected C3D, a Vicon Nexus CSV, a Qualisys TSV, "
        "an OpenSim TRC, a BVH, a CSV with <point>_x/_y/_z columns, or a NumPy .npy/.npz file"
    )


def _is_c3d(stream, head: bytes) -> bool:
    """C3D's signature: header byte 2 is 0x50 and the parameter section names its processor."""
    if len(head) < 2 or head[1] != 0x50 or head[0] < 2:
        return False
    stream.seek(512 * (head[0] - 1) + 3)
    processor = stream.read(1)
    return len(processor) == 1 and processor[0] in _C3D_PROCESSORS


def load_movements(path, *, rate: float | None = None, **options) -> MovementSet:
    """Load a file with the loader its format (:func:`detect_format`) calls for.

    Parameters
    ----------
    path : str or path-like
        The file, in any format of :data:`FORMATS` but a settings table.
    rate : float, optional
        Frame rate (Hz) for the formats that may lack one (CSV without a time
        column, plain arrays); a file that states its own rate must agree with it.
    **options
        Passed on to the loader (``point_names``, ``label``, ``setting``,
        ``units``, ``events``, ...).

    Returns
    -------
    MovementSet
    """
    path = Path(path)
    name = detect_format(path)
    description, loader = FORMATS[name]
    if loader is None:
        raise ValueError(f"{path} is a {description}; read it with load_table")
    if name in _NEEDS_RATE:
        return loader(path, rate=rate, **options)
    movements = loader(path, **options)
    if rate is not None and not np.allclose(movements.rates, rate, rtol=1e-3):
        raise ValueError(
            f"{path} is a {description} file at {movements.rates[0]:g} Hz, which disagrees "
            f"with rate={rate}; omit rate for files that state their own"
        )
    return movements


def load_table(path, *, rate: float | None = None, **options):
    """Load a recording session described by a settings table.

    The table is a CSV file with one row per trial: a ``file`` column (the
    trial's file in any format :func:`load_movements` reads, relative to the
    table's folder), a ``label`` column (the movement type), optionally a
    ``split`` column (e.g. ``train`` / ``test``), optionally a ``trial``
    column (which trial of the file, from 1, when files are cut into trials
    by ``events=``, see :func:`load_c3d`), and one column per setting
    coordinate (e.g. ``x,y`` in metres), in order. Each file is read once.

    Parameters
    ----------
    path : str or path-like
        The settings table.
    rate : float, optional
        Passed on to :func:`load_movements`.
    **options
        Passed on to :func:`load_movements`.

    Returns
    -------
    MovementSet, or dict of split name -> MovementSet when the table has a
    ``split`` column.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such settings table: {path}")
    with path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise ValueError(f"{path} has no trials: expected a header line and one row per trial")
    columns = list(rows[0])
    missing = {"file", "label"} - set(columns)
    if missing:
        raise ValueError(
            f"{path} lacks the column(s) {sorted(missing)}: a settings table has the columns "
            "file, label, optionally split and trial, and one column per setting coordinate"
        )
    setting_columns = [c for c in columns if c not in ("file", "label", "split", "trial")]
    loaded: dict[str, MovementSet] = {}
    groups: dict[str, list[MovementSet]] = {}
    for line, row in enumerate(rows, start=2):
        try:
            setting = [float(row[c]) for c in setting_columns]
        except (TypeError, ValueError):
            raise ValueError(
                f"{path}, line {line}: the settings {[row[c] for c in setting_columns]} "
                "are not all numbers"
            ) from None
        if row["file"] not in loaded:
            loaded[row["file"]] = load_movements(path.parent / row["file"], rate=rate, **options)
        trials = loaded[row["file"]]
        chosen = range(len(trials)) if "trial" not in columns else [_trial(row, trials, path, line)]
        groups.setdefault(row.get("split") or "", []).extend(
            _relabelled(trials, k, row["label"], setting) for k in chosen
        )
    sets = {name: MovementSet.concat(trials) for name, trials in groups.items()}
    return sets if "split" in columns else sets[""]


def _trial(row: dict, trials: MovementSet, path: Path, line: int) -> int:
    text = (row["trial"] or "").strip()
    if not text.isdigit() or not 1 <= int(text) <= len(trials):
        raise ValueError(
            f"{path}, line {line}: trial {row['trial']!r} is not one of 1-{len(trials)}, the "
            f"trials of {row['file']} (cut a file into trials with events=)"
        )
    return int(text) - 1


def _relabelled(trials: MovementSet, k: int, label: str, setting: list[float]) -> MovementSet:
    """Trial k of a set as a set of its own, with the table's label and setting."""
    metadata = trials.metadata
    if "trial_frames" in metadata:
        metadata["trial_frames"] = [metadata["trial_frames"][k]]
    return MovementSet(
        [trials[k]],
        [label],
        [setting],
        trials.rates[k],
        point_names=trials.point_names,
        point_dim=trials.point_dim,
        column_names=trials.column_names,
        units=trials.units,
        subjects=[trials.subjects[k]],
        metadata=metadata,
    )


def load_sequence(path, rate: float | None = None):
    """The one movement in a file: .c3d, .csv, .npy, or an .npz of one sequence.

    Parameters
    ----------
    path : str or path-like
    rate : float, optional
        Frame rate in Hz of a file that does not state one (.npy, CSV
        without a time column); the loaders fill short gaps with it.

    Returns
    -------
    array of shape (n_frames, n_dims)
        As the loaders read it (metres).

    Raises
    ------
    ValueError
        If the file holds more than one movement (or the loader refuses it).
    """
    from ..datasets import load_movements

    movements = load_movements(path, rate=rate)
    if len(movements.sequences) != 1:
        raise ValueError(
            f"{path} holds {len(movements.sequences)} movements; a path stands for one "
            "movement: give one file per movement, or load the file and pass its sequences."
        )
    return movements.sequences[0]
