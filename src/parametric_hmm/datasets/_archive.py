"""Archives of one file per trial: a damaged trial file is dropped with its reason, or raises.

An archive loader reads each trial through :meth:`TrialLog.attempt`. A
:class:`DamagedTrial` raised while reading (a missing or empty file, a
truncated last line, text in a number cell, time that does not increase,
too few frames, ...) then either drops the trial, recording
``{**entry, "file", "reason", "detail"}``, or, with ``errors="raise"``,
propagates: it is a :class:`~parametric_hmm.datasets.FormatError` naming the
file and, where known, the line and column. :meth:`TrialLog.warn` issues one
:class:`DroppedTrialsWarning` counting the dropped trials by reason.
"""

from __future__ import annotations

import csv
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .formats._common import FormatError, parse_number

__all__ = [
    "ERRORS",
    "DamagedTrial",
    "DroppedTrialsWarning",
    "TrialLog",
    "check_time",
    "read_trial_table",
]

ERRORS = ("drop", "raise")
"""What an archive loader does with a damaged trial file: leave it out, or raise."""


class DroppedTrialsWarning(UserWarning):
    """Some trials of the capture were broken and left out (see ``metadata["dropped"]``)."""


class DamagedTrial(FormatError):
    """A trial file that cannot be used, with a short ``reason`` (``"empty file"``, ...)."""

    def __init__(self, path, reason: str, message: str, *, line=None, column=None) -> None:
        super().__init__(path, message, line=line, column=column)
        self.reason = reason
        self.detail = message


class TrialLog:
    """The trials an archive loader dropped, and the policy that drops them.

    Parameters
    ----------
    errors : {"drop", "raise"}
        ``"drop"`` records a damaged trial and goes on; ``"raise"`` lets its
        :class:`DamagedTrial` propagate.
    """

    def __init__(self, errors: str) -> None:
        if errors not in ERRORS:
            raise ValueError(f"errors must be 'drop' or 'raise' (got {errors!r})")
        self.errors = errors
        self.dropped: list[dict] = []

    def attempt(self, entry: dict, read: Callable, *args, **kwargs):
        """``read(*args, **kwargs)``, or ``None`` when it raised :class:`DamagedTrial` and
        the trial was dropped (``entry`` identifies the trial in the record)."""
        try:
            return read(*args, **kwargs)
        except DamagedTrial as damage:
            if self.errors == "raise":
                raise
            record = {
                **entry,
                "file": Path(damage.path).name,
                "reason": damage.reason,
                "detail": damage.detail,
            }
            if damage.line is not None:
                record["line"] = damage.line
            if damage.column is not None:
                record["column"] = damage.column
            self.dropped.append(record)
            return None

    def warn(self, n_kept: int, *, stacklevel: int = 3) -> None:
        """One :class:`DroppedTrialsWarning` counting the dropped trials, if any."""
        if not self.dropped:
            return
        kinds: dict[str, int] = {}
        for item in self.dropped:
            kinds[item["reason"]] = kinds.get(item["reason"], 0) + 1
        counts = ", ".join(f"{count} {kind}" for kind, count in kinds.items())
        warnings.warn(
            f"dropped {len(self.dropped)} of {len(self.dropped) + n_kept} trials as broken "
            f"({counts}); the reasons are in metadata['dropped']",
            DroppedTrialsWarning,
            stacklevel=stacklevel,
        )


def read_trial_table(path: Path, columns: Sequence[str]) -> tuple[np.ndarray, list[int]]:
    """The named columns of a CSV trial file as numbers, and the line of each row.

    Empty and ``nan`` cells are NaN (a lost marker). Returns an array of
    shape (n_rows, len(columns)) and the 1-based line number of each row.

    Raises
    ------
    DamagedTrial
        ``"missing file"``, ``"empty file"``, ``"missing column"`` (line 1),
        ``"truncated line"`` (the last row has fewer fields than the header),
        ``"ragged line"`` (another row with a wrong number of fields) or
        ``"not a number"`` (a cell, with its line and column).
    """
    if not path.is_file():
        raise DamagedTrial(path, "missing file", "the trial file is missing")
    with path.open(newline="", encoding="utf-8-sig", errors="replace") as stream:
        rows = [(line, row) for line, row in enumerate(csv.reader(stream), start=1) if row]
    if not rows:
        raise DamagedTrial(path, "empty file", "the file is empty; expected a header row")
    header = [name.strip() for name in rows[0][1]]
    lacking = [name for name in columns if name not in header]
    if lacking:
        raise DamagedTrial(
            path, "missing column", f"the header has no column {', '.join(lacking)}", line=1
        )
    indices = [header.index(name) for name in columns]
    body = rows[1:]
    values = np.empty((len(body), len(columns)))
    for i, (line, row) in enumerate(body):
        if len(row) != len(header):
            last = i == len(body) - 1 and len(row) < len(header)
            raise DamagedTrial(
                path,
                "truncated line" if last else "ragged line",
                f"{len(row)} fields but the header has {len(header)}"
                + ("; the file ends mid-line" if last else ""),
                line=line,
            )
        for j, k in enumerate(indices):
            try:
                values[i, j] = parse_number(row[k], path, line, repr(header[k]))
            except FormatError as error:
                raise DamagedTrial(
                    path, "not a number", f"{row[k]!r} is not a number", line=line, column=header[k]
                ) from error
    return values, [line for line, _ in body]


def check_time(
    time: np.ndarray, lines: list[int], path: Path, min_frames: int, column: str
) -> None:
    """Refuse a trial with too few frames, a missing time or a time that does not increase.

    ``time`` (seconds) is the file's ``column``, ``lines`` the line of each frame.

    Raises
    ------
    DamagedTrial
        ``"too few frames"`` (fewer than ``min_frames``), ``"non-finite
        values"`` (an empty time cell) or ``"time not increasing"``, with the
        line of the first frame concerned.
    """
    if len(time) < min_frames:
        raise DamagedTrial(path, "too few frames", f"{len(time)} frames, fewer than {min_frames}")
    missing = np.flatnonzero(~np.isfinite(time))
    if missing.size:
        line = lines[int(missing[0])]
        raise DamagedTrial(
            path, "non-finite values", "the time cell is empty", line=line, column=column
        )
    steps = np.diff(time)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        k = int(bad[0]) + 1
        raise DamagedTrial(
            path,
            "time not increasing",
            f"time {time[k]!r} s does not follow {time[k - 1]!r} s",
            line=lines[k],
            column=column,
        )
