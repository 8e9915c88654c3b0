"""``MovementSet``: the container of recorded or simulated movements.

A movement set holds K sequences, each an array of shape (T_k, D): frames
by stacked point coordinates. Point k of ``point_names`` occupies columns
``n_axes*k : n_axes*(k+1)`` (``n_axes = D // len(point_names)``, 3 for
motion capture: x, y, z in metres). Each sequence carries a ``label`` (its
movement type, e.g. ``"point"``), a ``parameter`` (its setting, a row of the
(K, d) array ``parameters``, e.g. the table-top x, y in metres), a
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

from ..preprocessing.settings import group_settings

__all__ = ["MovementSet"]

_FORMAT = "parametric-hmm/MovementSet"
_FORMAT_VERSION = 1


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
    parameters : array-like of shape (K, d) or (K,)
        Setting of each sequence (e.g. table-top x, y in metres); a 1-D
        array is read as d = 1. d = 0 (shape (K, 0)) means no setting.
    rate : float or array-like of shape (K,)
        Frame rate in Hz, one for all sequences or one per sequence.
    point_names : sequence of str, optional
        Names of the tracked points, unique; D must be a multiple of their
        number. Default: ``"p0", "p1", ...`` with 3 coordinates per point.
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
    parameters : ndarray of shape (K, d), read-only
    rate : float or ndarray of shape (K,)
        A float when all sequences share one rate (the usual case), else the
        per-sequence rates (see also :attr:`rates`).
    point_names : list of str
    subjects : list of str
    metadata : dict

    Notes
    -----
    Iterating over a set yields its sequences, so a set can be passed where
    a list of arrays is expected; ``len`` is K; ``movements[i]`` is sequence
    i and ``movements[1:3]``, an integer array or a boolean mask give a new
    set. ``a + b`` concatenates.
    """

    def __init__(
        self,
        sequences: Sequence,
        labels: Sequence[str],
        parameters,
        rate,
        *,
        point_names: Sequence[str] | None = None,
        subjects: Sequence[str] | None = None,
        metadata: Mapping | None = None,
    ) -> None:
        self._sequences = _check_sequences(sequences)
        n_sequences = len(self._sequences)
        n_dims = self._sequences[0].shape[1]
        self._labels = _check_strings(labels, n_sequences, "labels")
        self._parameters = _check_parameters(parameters, n_sequences)
        self._rates = _check_rates(rate, n_sequences)
        self._point_names = _check_point_names(point_names, n_dims)
        if subjects is None:
            subjects = [""] * n_sequences
        self._subjects = _check_strings(subjects, n_sequences, "subjects")
        self._metadata = _check_metadata(metadata)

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
    def parameters(self) -> np.ndarray:
        """Setting of each sequence, read-only array of shape (K, d)."""
        return self._parameters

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
        """Coordinates per point (3 for x, y, z)."""
        return self.n_dims // len(self._point_names)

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
        return slice(self.n_axes * k, self.n_axes * (k + 1))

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
        kinds = ", ".join(f"{k}: {n}" for k, n in _counts(self._labels).items())
        return (
            f"MovementSet({len(self)} sequences [{kinds}], D={self.n_dims}, "
            f"d={self._parameters.shape[1]}, rate={_format_rate(self._rates)})"
        )

    # -------------------------------------------------------------- deriving

    def select(
        self,
        label: str | Iterable[str] | None = None,
        parameter=None,
        *,
        atol: float = 1e-9,
        subject: str | None = None,
    ) -> MovementSet:
        """The sequences of given type(s), setting and subject, as a new set.

        Parameters
        ----------
        label : str or iterable of str, optional
            Keep sequences with this label (or any of these labels).
        parameter : array-like of shape (d,), optional
            Keep sequences whose setting equals this one within ``atol``
            (per component, in the units of the settings).
        atol : float, default 1e-9
            Tolerance for ``parameter``.
        subject : str, optional
            Keep sequences of this subject.

        Returns
        -------
        MovementSet

        Raises
        ------
        ValueError
            If nothing matches (the message lists what there is), or
            ``parameter`` has the wrong length.
        """
        keep = np.ones(len(self), dtype=bool)
        if label is not None:
            wanted = {label} if isinstance(label, str) else set(label)
            keep &= np.array([name in wanted for name in self._labels])
        if parameter is not None:
            target = np.asarray(parameter, dtype=float).reshape(-1)
            if target.shape != (self._parameters.shape[1],):
                raise ValueError(
                    f"parameter must have {self._parameters.shape[1]} components like the "
                    f"set's settings (got shape {np.shape(parameter)})"
                )
            keep &= np.all(np.abs(self._parameters - target) <= atol, axis=1)
        if subject is not None:
            keep &= np.array([name == subject for name in self._subjects])
        if not keep.any():
            raise ValueError(
                f"no sequence matches label={label!r}, parameter={parameter!r}, "
                f"subject={subject!r}; labels are {sorted(set(self._labels))}, "
                f"{len(group_settings(self._parameters, tol=0.0).settings)} distinct settings"
            )
        return self._subset(np.flatnonzero(keep))

    def map(
        self,
        function: Callable[[np.ndarray], np.ndarray],
        *,
        rate=None,
        point_names: Sequence[str] | None = None,
    ) -> MovementSet:
        """Apply ``function`` to every sequence; labels, settings and subjects are kept.

        Parameters
        ----------
        function : callable
            Takes an array of shape (T_k, D), returns an array of shape
            (T'_k, D'), e.g. ``lambda X: center(X, names)``.
        rate : float or array-like of shape (K,), optional
            Frame rate of the results, Hz. Default: unchanged.
        point_names : sequence of str, optional
            Names for the results' points. Default: unchanged (D' must then
            equal D).

        Returns
        -------
        MovementSet
        """
        return MovementSet(
            [function(X) for X in self._sequences],
            self._labels,
            self._parameters,
            self._rates if rate is None else rate,
            point_names=self._point_names if point_names is None else point_names,
            subjects=self._subjects,
            metadata=self._metadata,
        )

    @classmethod
    def concat(cls, sets: Iterable[MovementSet]) -> MovementSet:
        """Join sets with the same points and setting dimension, in order.

        The result keeps the metadata entries on which all sets agree.

        Raises
        ------
        ValueError
            If there are no sets, or their points, D or d differ.
        """
        sets = list(sets)
        if not sets:
            raise ValueError("concat needs at least one MovementSet (got none)")
        for item in sets:
            if not isinstance(item, MovementSet):
                raise TypeError(f"concat joins MovementSets (got {type(item).__name__})")
        first = sets[0]
        for item in sets[1:]:
            if item._point_names != first._point_names or item.n_dims != first.n_dims:
                raise ValueError(
                    "cannot concatenate sets with different points: "
                    f"{first._point_names} (D={first.n_dims}) vs "
                    f"{item._point_names} (D={item.n_dims})"
                )
            if item._parameters.shape[1] != first._parameters.shape[1]:
                raise ValueError(
                    "cannot concatenate sets with settings of different dimension: "
                    f"d={first._parameters.shape[1]} vs d={item._parameters.shape[1]}"
                )
        metadata = {
            key: value
            for key, value in first._metadata.items()
            if all(key in item._metadata and item._metadata[key] == value for item in sets)
        }
        return cls(
            [X for item in sets for X in item._sequences],
            [name for item in sets for name in item._labels],
            np.concatenate([item._parameters for item in sets]),
            np.concatenate([item._rates for item in sets]),
            point_names=first._point_names,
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
            self._parameters[indices],
            self._rates[indices],
            point_names=self._point_names,
            subjects=[self._subjects[i] for i in indices],
            metadata=self._metadata,
        )

    # ---------------------------------------------------------------- summary

    def summary(self) -> str:
        """A few lines describing the set: sizes, types, settings, rate, lengths."""
        lengths = self.lengths
        durations = self.durations
        lines = [
            f"{_plural(len(self), 'sequence')}, {self.n_dims} dimensions "
            f"({len(self._point_names)} points x {self.n_axes}: {', '.join(self._point_names)})",
            f"rate: {_format_rate(self._rates)} Hz",
            f"frames per sequence: {lengths.min()}-{lengths.max()} (mean {lengths.mean():.1f}); "
            f"duration {durations.min():.2f}-{durations.max():.2f} s",
        ]
        for label, count in _counts(self._labels).items():
            mask = np.array([name == label for name in self._labels])
            settings = group_settings(self._parameters[mask], tol=0.0).settings
            line = (
                f"label {label!r}: {_plural(count, 'sequence')} at "
                f"{_plural(len(settings), 'setting')}"
            )
            if settings.shape[1]:
                low, high = settings.min(axis=0), settings.max(axis=0)
                line += ", range " + " x ".join(
                    f"[{a:.3g}, {b:.3g}]" for a, b in zip(low, high, strict=True)
                )
            lines.append(line)
        subjects = sorted(set(self._subjects) - {""})
        if subjects:
            lines.append(f"subjects: {', '.join(subjects)}")
        for key, value in self._metadata.items():
            lines.append(f"{key}: {value}")
        return "\n".join(lines)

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
        path = Path(path)
        with path.open("wb") as stream:
            np.savez_compressed(
                stream,
                format=np.array(_FORMAT),
                format_version=np.array(_FORMAT_VERSION),
                data=np.concatenate(self._sequences),
                lengths=self.lengths,
                labels=np.array(self._labels, dtype=str),
                parameters=self._parameters,
                rates=self._rates,
                point_names=np.array(self._point_names, dtype=str),
                subjects=np.array(self._subjects, dtype=str),
                metadata=np.array(json.dumps(self._metadata)),
            )
        return path

    @classmethod
    def load(cls, path) -> MovementSet:
        """Read a set written by :meth:`save`.

        Raises
        ------
        ValueError
            If the file is not a MovementSet archive or has a newer format.
        """
        with np.load(Path(path), allow_pickle=False) as archive:
            if "format" not in archive.files or str(archive["format"]) != _FORMAT:
                raise ValueError(
                    f"{path} is not a MovementSet file (no '{_FORMAT}' marker); "
                    "to read plain arrays use parametric_hmm.datasets.load_numpy"
                )
            version = int(archive["format_version"])
            if version > _FORMAT_VERSION:
                raise ValueError(
                    f"{path} has MovementSet format version {version}, newer than this "
                    f"library reads ({_FORMAT_VERSION}); upgrade parametric-hmm"
                )
            boundaries = np.cumsum(archive["lengths"])[:-1]
            return cls(
                np.split(archive["data"], boundaries),
                [str(name) for name in archive["labels"]],
                archive["parameters"],
                archive["rates"],
                point_names=[str(name) for name in archive["point_names"]],
                subjects=[str(name) for name in archive["subjects"]],
                metadata=json.loads(str(archive["metadata"])),
            )


# ------------------------------------------------------------------ validation


def _check_sequences(sequences) -> tuple[np.ndarray, ...]:
    if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
        raise TypeError(
            "sequences must be a list of (T_k, D) arrays (got one 2-D array; wrap it in a list)"
        )
    try:
        items = list(sequences)
    except TypeError:
        raise TypeError(
            f"sequences must be a list of (T_k, D) arrays (got {type(sequences).__name__})"
        ) from None
    if not items:
        raise ValueError("a MovementSet needs at least one sequence (got none)")
    checked = []
    for k, item in enumerate(items):
        X = np.array(item, dtype=float)
        if X.ndim != 2 or X.shape[0] < 1 or X.shape[1] < 1:
            raise ValueError(
                f"sequence {k} must be a 2-D array of shape (n_frames, n_dims) with at least "
                f"one frame and one column (got shape {X.shape})"
            )
        if X.shape[1] != (checked[0].shape[1] if checked else X.shape[1]):
            raise ValueError(
                f"all sequences must have the same number of columns D: sequence 0 has "
                f"{checked[0].shape[1]}, sequence {k} has {X.shape[1]}"
            )
        if not np.all(np.isfinite(X)):
            frames = np.flatnonzero(~np.all(np.isfinite(X), axis=1))
            raise ValueError(
                f"sequence {k} has non-finite values in frames {_frame_list(frames)}; "
                "fill marker gaps first (parametric_hmm.datasets.fill_gaps)"
            )
        X.setflags(write=False)
        checked.append(X)
    return tuple(checked)


def _check_strings(values, n_sequences: int, name: str) -> tuple[str, ...]:
    if isinstance(values, str):
        raise TypeError(f"{name} must be a sequence of str, one per sequence (got one str)")
    values = tuple(values)
    if len(values) != n_sequences:
        raise ValueError(
            f"{name} must have one entry per sequence: {n_sequences} (got {len(values)})"
        )
    for value in values:
        if not isinstance(value, str):
            raise TypeError(f"{name} must be strings (got {type(value).__name__}: {value!r})")
    return values


def _check_parameters(parameters, n_sequences: int) -> np.ndarray:
    array = np.array(parameters, dtype=float)
    if array.ndim == 1:
        array = array.reshape(-1, 1)
    if array.ndim != 2 or array.shape[0] != n_sequences:
        raise ValueError(
            f"parameters must have shape (n_sequences, d) = ({n_sequences}, d) "
            f"(got {np.shape(parameters)})"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError("parameters must be finite")
    array.setflags(write=False)
    return array


def _check_rates(rate, n_sequences: int) -> np.ndarray:
    array = np.array(rate, dtype=float)
    if array.ndim == 0:
        array = np.full(n_sequences, float(array))
    if array.shape != (n_sequences,):
        raise ValueError(
            f"rate must be one number or one per sequence, shape ({n_sequences},) "
            f"(got shape {np.shape(rate)})"
        )
    if not np.all(np.isfinite(array) & (array > 0)):
        raise ValueError(f"rate must be positive and finite, in Hz (got {rate!r})")
    array.setflags(write=False)
    return array


def _check_point_names(point_names, n_dims: int) -> tuple[str, ...]:
    if point_names is None:
        if n_dims % 3:
            raise ValueError(
                f"cannot name points for D={n_dims} columns (not a multiple of 3); pass point_names"
            )
        return tuple(f"p{k}" for k in range(n_dims // 3))
    names = _check_strings(point_names, len(tuple(point_names)), "point_names")
    if not names:
        raise ValueError("point_names must name at least one point")
    if len(set(names)) != len(names):
        raise ValueError(f"point_names must be unique (got {list(names)})")
    if n_dims % len(names):
        raise ValueError(
            f"D={n_dims} columns do not split evenly over {len(names)} points {list(names)}"
        )
    return names


def _check_metadata(metadata) -> dict:
    if metadata is None:
        return {}
    if not isinstance(metadata, Mapping):
        raise TypeError(f"metadata must be a mapping (got {type(metadata).__name__})")
    try:
        return json.loads(json.dumps(dict(metadata)))
    except TypeError as error:
        raise TypeError(f"metadata must be JSON serialisable: {error}") from None


# --------------------------------------------------------------------- helpers


def _counts(values) -> dict[str, int]:
    counts: dict[str, int] = {}
    for value in values:
        counts[value] = counts.get(value, 0) + 1
    return counts


def _plural(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


def _format_rate(rates: np.ndarray) -> str:
    if np.all(rates == rates[0]):
        return f"{rates[0]:g}"
    return f"{rates.min():g}-{rates.max():g}"


def _frame_list(frames: np.ndarray, limit: int = 8) -> str:
    shown = ", ".join(str(int(f)) for f in frames[:limit])
    return shown + (f", ... ({len(frames)} frames)" if len(frames) > limit else "")
