"""``MovementSet``: the container of recorded or simulated movements.

A movement set holds K sequences, each an array of shape (T_k, D): frames
by columns. The first columns are stacked point coordinates: point k of
``point_names`` occupies columns ``point_dim*k : point_dim*(k+1)``, with
``point_dim`` stated (3 for motion capture, x, y, z in metres; 2 for video
keypoints, x, y in pixels), never guessed from D. Any further columns are
derived features (apertures, angles, ...) named by ``column_names``. Each
sequence carries a ``label`` (its
movement type, e.g. ``"point"``), a ``parameter`` (its setting, a row of the
(K, d) array ``settings``, e.g. the table-top x, y in metres), a
``subject`` and a frame ``rate`` in Hz.

The set is validated once, on construction (consistent D, finite values,
matching lengths), and immutable by convention: its arrays are read-only and
every method that derives a set returns a new one. Values are gap-free:
loaders fill marker gaps (or refuse) before they build a set. Saved files are
one ``.npz`` archive of plain arrays (no pickle).
"""

from __future__ import annotations

import json
import numbers
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from .._aliases import deprecated_name, renamed_keyword
from ..preprocessing.settings import group_settings
from ._set_checks import (
    check_columns,
    check_joinable,
    check_metadata,
    check_rates,
    check_sequences,
    check_settings,
    check_strings,
)
from ._set_file import read_set, write_set
from ._set_summary import counts, format_rate, summary_lines

__all__ = ["MovementSet"]


class MovementSet:
    """Movements with their type, setting, subject and frame rate.

    Parameters
    ----------
    sequences : sequence of array-like, each of shape (T_k, D)
        The movements, frames by stacked point coordinates (metres for
        motion capture). At least one; all with the same D, at least one
        frame, finite values. Copied.
    labels : sequence of str, length K
        Movement type of each sequence.
    settings : array-like of shape (K, d) or (K,)
        Setting of each sequence (e.g. table-top x, y in metres); a 1-D
        array is read as d = 1. d = 0 (shape (K, 0)) means no setting.
        (``parameters=`` is its deprecated name.)
    rate : float or array-like of shape (K,)
        Frame rate in Hz, one for all sequences or one per sequence.
    point_names : sequence of str, optional
        Names of the tracked points, unique, in column order. Default:
        ``"p0", "p1", ...``, as many as the point columns hold.
    point_dim : {3, 2}, default 3
        Coordinates per point: columns ``point_dim*k : point_dim*(k+1)``
        are point k. D must equal ``len(point_names) * point_dim +
        len(column_names)``.
    column_names : sequence of str, optional
        Names of the columns after the points (derived features such as an
        aperture or an angle), unique and distinct from the point names.
        Default: none.
    units : str, default ""
        Units of the point coordinates (``"m"``, ``"px"``, ``"rad"``, ...);
        ``""`` when not stated.
    subjects : sequence of str, optional
        Who performed each sequence. Default: ``""`` (not recorded).
    metadata : mapping, optional
        Facts about the whole set (source, seed, units, ...), JSON
        serialisable. Copied.

    Attributes
    ----------
    sequences : list of ndarray of shape (T_k, D)
        A new list on every access; the arrays themselves are read-only.
    labels : list of str
    settings : ndarray of shape (K, d), read-only
    rate : float or ndarray of shape (K,)
        A float when all sequences share one rate (the usual case), else the
        per-sequence rates (see also :attr:`rates`).
    point_names : list of str
    point_dim : int
    column_names : list of str
    units : str
    subjects : list of str
    metadata : dict

    Notes
    -----
    Iterating over a set yields its sequences, so a set can be passed where
    a list of arrays is expected; ``len`` is K; ``movements[i]`` is sequence
    i and ``movements[1:3]``, an integer array or a boolean mask give a new
    set. ``a + b`` concatenates.
    """

    @renamed_keyword("parameters", "settings")
    def __init__(
        self,
        sequences: Sequence,
        labels: Sequence[str],
        settings=None,
        rate=None,
        *,
        point_names: Sequence[str] | None = None,
        point_dim: int = 3,
        column_names: Sequence[str] | None = None,
        units: str = "",
        subjects: Sequence[str] | None = None,
        metadata: Mapping | None = None,
    ) -> None:
        if settings is None or rate is None:
            raise TypeError("a MovementSet needs the settings and the rate of its sequences.")
        self._sequences = check_sequences(sequences)
        n_sequences = len(self._sequences)
        n_dims = self._sequences[0].shape[1]
        self._labels = check_strings(labels, n_sequences, "labels")
        self._settings = check_settings(settings, n_sequences)
        self._rates = check_rates(rate, n_sequences)
        self._point_names, self._point_dim, self._column_names, self._units = check_columns(
            point_names, point_dim, column_names, units, n_dims
        )
        if subjects is None:
            subjects = [""] * n_sequences
        self._subjects = check_strings(subjects, n_sequences, "subjects")
        self._metadata = check_metadata(metadata)

    # ------------------------------------------------------------ attributes

    @property
    def sequences(self) -> list[np.ndarray]:
        """The movements, a new list of read-only arrays of shape (T_k, D)."""
        return list(self._sequences)

    @property
    def labels(self) -> list[str]:
        """Movement type of each sequence."""
        return list(self._labels)

    @property
    def settings(self) -> np.ndarray:
        """Setting of each sequence, read-only array of shape (K, d)."""
        return self._settings

    @property
    def parameters(self) -> np.ndarray:
        """Deprecated name of :attr:`settings`."""
        deprecated_name("parameters", "settings")
        return self._settings

    @property
    def rate(self) -> float | np.ndarray:
        """Frame rate in Hz: a float if shared by all sequences, else an array of shape (K,)."""
        if np.all(self._rates == self._rates[0]):
            return float(self._rates[0])
        return self._rates

    @property
    def rates(self) -> np.ndarray:
        """Frame rate of each sequence in Hz, read-only array of shape (K,)."""
        return self._rates

    @property
    def point_names(self) -> list[str]:
        """Names of the tracked points, in column order."""
        return list(self._point_names)

    @property
    def point_dim(self) -> int:
        """Coordinates per point: 3 (x, y, z) or 2 (x, y)."""
        return self._point_dim

    @property
    def column_names(self) -> list[str]:
        """Names of the columns after the points (derived features), in order."""
        return list(self._column_names)

    @property
    def units(self) -> str:
        """Units of the point coordinates (``""`` when not stated)."""
        return self._units

    @property
    def subjects(self) -> list[str]:
        """Who performed each sequence (``""`` when not recorded)."""
        return list(self._subjects)

    @property
    def metadata(self) -> dict:
        """Facts about the whole set (a copy)."""
        return json.loads(json.dumps(self._metadata))

    @property
    def n_dims(self) -> int:
        """D, the number of columns of every sequence."""
        return self._sequences[0].shape[1]

    @property
    def n_axes(self) -> int:
        """Coordinates per point, the same as :attr:`point_dim`."""
        return self._point_dim

    @property
    def n_points(self) -> int:
        """Number of points (the point columns are ``n_points * point_dim``)."""
        return len(self._point_names)

    @property
    def lengths(self) -> np.ndarray:
        """Number of frames of each sequence, int array of shape (K,)."""
        return np.array([len(X) for X in self._sequences], dtype=np.int64)

    @property
    def durations(self) -> np.ndarray:
        """Duration of each sequence, (T_k - 1) / rate_k, seconds, shape (K,)."""
        return (self.lengths - 1) / self._rates

    def point_columns(self, name: str) -> slice:
        """Columns of one point, e.g. ``X[:, movements.point_columns("wrist")]``.

        Parameters
        ----------
        name : str

        Raises
        ------
        ValueError
            If the set has no point of that name.
        """
        if name not in self._point_names:
            raise ValueError(
                f"no point named {name!r}; the points are {', '.join(self._point_names)}"
            )
        k = self._point_names.index(name)
        return slice(self._point_dim * k, self._point_dim * (k + 1))

    def column(self, name: str) -> int:
        """Index of a named extra column, e.g. ``X[:, movements.column("aperture")]``.

        Parameters
        ----------
        name : str

        Raises
        ------
        ValueError
            If the set has no extra column of that name.
        """
        if name not in self._column_names:
            shown = ", ".join(self._column_names) or "none"
            raise ValueError(f"no column named {name!r}; the named columns are {shown}")
        return self._point_dim * len(self._point_names) + self._column_names.index(name)

    # ------------------------------------------------------- container protocol

    def __len__(self) -> int:
        return len(self._sequences)

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self._sequences)

    def __getitem__(self, index):
        if isinstance(index, numbers.Integral) and not isinstance(index, bool):
            return self._sequences[index]
        if isinstance(index, slice):
            return self._subset(range(len(self))[index])
        indices = np.asarray(index)
        if indices.dtype == bool:
            if indices.shape != (len(self),):
                raise ValueError(
                    f"a boolean mask must have shape ({len(self)},) (got {indices.shape})"
                )
            return self._subset(np.flatnonzero(indices))
        if indices.ndim == 1 and np.issubdtype(indices.dtype, np.integer):
            return self._subset(indices)
        raise TypeError(
            "index a MovementSet with an int, a slice, an integer array or a boolean mask "
            f"(got {type(index).__name__})"
        )

    def __add__(self, other: MovementSet) -> MovementSet:
        if not isinstance(other, MovementSet):
            return NotImplemented
        return MovementSet.concat([self, other])

    def __repr__(self) -> str:
        kinds = ", ".join(f"{k}: {n}" for k, n in counts(self._labels).items())
        return (
            f"MovementSet({len(self)} sequences [{kinds}], D={self.n_dims}, "
            f"d={self._settings.shape[1]}, rate={format_rate(self._rates)})"
        )

    # -------------------------------------------------------------- deriving

    @renamed_keyword("parameter", "setting")
    def select(
        self,
        label: str | Iterable[str] | None = None,
        setting=None,
        *,
        atol: float = 1e-9,
        subject: str | None = None,
    ) -> MovementSet:
        """The sequences of given type(s), setting and subject, as a new set.

        Parameters
        ----------
        label : str or iterable of str, optional
            Keep sequences with this label (or any of these labels).
        setting : array-like of shape (d,), optional
            Keep sequences whose setting equals this one within ``atol``
            (per component, in the units of the settings); ``parameter=`` is
            its deprecated name.
        atol : float, default 1e-9
            Tolerance for ``setting``.
        subject : str, optional
            Keep sequences of this subject.

        Returns
        -------
        MovementSet

        Raises
        ------
        ValueError
            If nothing matches (the message lists what there is), or
            ``setting`` has the wrong length.
        """
        keep = np.ones(len(self), dtype=bool)
        if label is not None:
            wanted = {label} if isinstance(label, str) else set(label)
            keep &= np.array([name in wanted for name in self._labels])
        if setting is not None:
            target = np.asarray(setting, dtype=float).reshape(-1)
            if target.shape != (self._settings.shape[1],):
                raise ValueError(
                    f"setting must have {self._settings.shape[1]} components like the "
                    f"set's settings (got shape {np.shape(setting)})"
                )
            keep &= np.all(np.abs(self._settings - target) <= atol, axis=1)
        if subject is not None:
            keep &= np.array([name == subject for name in self._subjects])
        if not keep.any():
            raise ValueError(
                f"no sequence matches label={label!r}, setting={setting!r}, "
                f"subject={subject!r}; labels are {sorted(set(self._labels))}, "
                f"{len(group_settings(self._settings, tol=0.0).settings)} distinct settings"
            )
        return self._subset(np.flatnonzero(keep))

    def map(
        self,
        function: Callable[[np.ndarray], np.ndarray],
        *,
        rate=None,
        point_names: Sequence[str] | None = None,
        point_dim: int | None = None,
        column_names: Sequence[str] | None = None,
        units: str | None = None,
    ) -> MovementSet:
        """Apply ``function`` to every sequence; labels, settings and subjects are kept.

        Parameters
        ----------
        function : callable
            Takes an array of shape (T_k, D), returns an array of shape
            (T'_k, D'), e.g. ``lambda X: center(X, names)``.
        rate : float or array-like of shape (K,), optional
            Frame rate of the results, Hz. Default: unchanged.
        point_names, point_dim, column_names, units : optional
            The results' points, coordinates per point, extra columns and
            units (see :class:`MovementSet`). Each defaults to the set's own,
            so a D' other than D needs new names, e.g.
            ``column_names=[*movements.column_names, "aperture"]`` for a
            function that appends an aperture column.

        Returns
        -------
        MovementSet
        """
        return MovementSet(
            [function(X) for X in self._sequences],
            self._labels,
            self._settings,
            self._rates if rate is None else rate,
            point_names=self._point_names if point_names is None else point_names,
            point_dim=self._point_dim if point_dim is None else point_dim,
            column_names=self._column_names if column_names is None else column_names,
            units=self._units if units is None else units,
            subjects=self._subjects,
            metadata=self._metadata,
        )

    @classmethod
    def concat(cls, sets: Iterable[MovementSet]) -> MovementSet:
        """Join sets with the same columns, units and setting dimension, in order.

        The result keeps the metadata entries on which all sets agree.

        Parameters
        ----------
        sets : iterable of MovementSet
            The sets, at least one.

        Raises
        ------
        ValueError
            If there are no sets, or their points, point_dim, named columns,
            units or d differ.
        """
        sets = check_joinable(list(sets), MovementSet)
        first = sets[0]
        metadata = {
            key: value
            for key, value in first._metadata.items()
            if all(key in item._metadata and item._metadata[key] == value for item in sets)
        }
        return cls(
            [X for item in sets for X in item._sequences],
            [name for item in sets for name in item._labels],
            np.concatenate([item._settings for item in sets]),
            np.concatenate([item._rates for item in sets]),
            point_names=first._point_names,
            point_dim=first._point_dim,
            column_names=first._column_names,
            units=first._units,
            subjects=[name for item in sets for name in item._subjects],
            metadata=metadata,
        )

    def _subset(self, indices) -> MovementSet:
        indices = [int(i) for i in indices]
        if not indices:
            raise ValueError("the selection is empty; a MovementSet holds at least one sequence")
        return MovementSet(
            [self._sequences[i] for i in indices],
            [self._labels[i] for i in indices],
            self._settings[indices],
            self._rates[indices],
            point_names=self._point_names,
            point_dim=self._point_dim,
            column_names=self._column_names,
            units=self._units,
            subjects=[self._subjects[i] for i in indices],
            metadata=self._metadata,
        )

    # ---------------------------------------------------------------- summary

    def summary(self) -> str:
        """A few lines describing the set: sizes, types, settings, rate, lengths."""
        return "\n".join(summary_lines(self))

    # ------------------------------------------------------------ persistence

    def save(self, path) -> Path:
        """Write the set to one ``.npz`` archive of plain arrays (no pickle).

        Parameters
        ----------
        path : str or path-like
            File to write, used exactly as given.

        Returns
        -------
        Path
            The file written.
        """
        return write_set(self, path)

    @classmethod
    def load(cls, path) -> MovementSet:
        """Read a set written by :meth:`save`.

        Parameters
        ----------
        path : str or path-like
            The ``.npz`` file.

        Raises
        ------
        ValueError
            If the file is not a MovementSet archive or has a newer format.
        """
        return cls(**read_set(path))
