"""Feature transforms whose output is features, not points.

:class:`Distances`, :class:`Directions` and :class:`Speeds` measure points;
:class:`FromStart` and :class:`PersonStandardise` work on any columns. The
base class, :class:`~parametric_hmm.features.Layout` and what a transform
may read are described in :mod:`.transforms`.
"""

from __future__ import annotations

import numpy as np

from .transforms import Layout, Transform, _points

__all__ = ["Directions", "Distances", "FromStart", "PersonStandardise", "Speeds"]

MIN_STD = 1e-9
"""A feature whose standard deviation over a person's frames is below this is constant."""


def _pairs(pairs) -> list[tuple[str, str]]:
    pairs = [tuple(str(p) for p in pair) for pair in pairs]
    if not pairs or any(len(pair) != 2 or pair[0] == pair[1] for pair in pairs):
        raise ValueError(f"pairs must be one or more (point, other point) pairs, got {pairs!r}")
    return pairs


class Distances(Transform):
    """The distance between the points of each pair (e.g. grip apertures), one column each.

    With ``per``, every distance is divided by the distance of a reference
    pair in the same frame (e.g. a length across the palm): the ratio has no
    units, and in a 2-D view the foreshortening the pairs share cancels.

    Parameters
    ----------
    pairs : sequence of (str, str)
        The point pairs; the two points of a pair differ.
    per : (str, str), optional
        The reference pair; ``None`` keeps the distances in data units.
    """

    def __init__(self, pairs, per=None):
        self.pairs = _pairs(pairs)
        self.per = None if per is None else _pairs([per])[0]

    def output_layout(self, layout):
        """Return the layout of the distances: one column ``|a-b|`` (``|a-b|/|c-d|``) per pair.

        Parameters
        ----------
        layout : Layout
            The input's points.

        Returns
        -------
        Layout
            Feature columns, no points.

        Raises
        ------
        ValueError
            If the input's columns are not points or lack a point of a pair.
        """
        for a, b in self.pairs + ([] if self.per is None else [self.per]):
            layout.point_index(a), layout.point_index(b)
        unit = "" if self.per is None else "/|{}-{}|".format(*self.per)
        return Layout(tuple(f"|{a}-{b}|{unit}" for a, b in self.pairs), None, None)

    def transform(self, X):
        """Return the Euclidean distance of each pair's points, frame by frame.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres).

        Returns
        -------
        ndarray of shape (n_frames, len(pairs))
            The distances, data units; with ``per``, divided by the reference
            pair's distance in the same frame (unitless).

        Raises
        ------
        ValueError
            With ``per``, if the reference points coincide in a frame.
        """
        points = _points(X, self.layout_)

        def lengths(pairs):
            index = [(self.layout_.point_index(a), self.layout_.point_index(b)) for a, b in pairs]
            return np.column_stack(
                [np.linalg.norm(points[:, b] - points[:, a], axis=1) for a, b in index]
            )

        distances = lengths(self.pairs)
        if self.per is None:
            return distances
        reference = lengths([self.per])
        if not np.all(reference > 0):
            raise ValueError("points {!r} and {!r} coincide in a frame: no length to divide by"
                             .format(*self.per))  # fmt: skip
        return distances / reference

    def config(self):
        """Return the constructor arguments.

        Returns
        -------
        dict
            ``{"pairs": [[a, b], ...], "per": [c, d] or None}``.
        """
        return {"pairs": [list(pair) for pair in self.pairs],
                "per": None if self.per is None else list(self.per)}  # fmt: skip


class Directions(Transform):
    """The unit direction from the first point of each pair to the second, ``point_dim`` columns.

    A frame where the two points coincide has no direction and raises.

    Parameters
    ----------
    pairs : sequence of (str, str)
        The (from, to) point pairs; the two points of a pair differ.
    """

    def __init__(self, pairs):
        self.pairs = _pairs(pairs)

    def output_layout(self, layout):
        """Return the layout of the directions: columns ``a->b.x``, ``a->b.y`` (``.z``) per pair.

        Parameters
        ----------
        layout : Layout
            The input's points.

        Returns
        -------
        Layout
            ``point_dim`` feature columns per pair, no points.

        Raises
        ------
        ValueError
            If the input's columns are not points or lack a point of a pair.
        """
        for a, b in self.pairs:
            layout.point_index(a), layout.point_index(b)
        axes = "xyz"[: layout.point_dim]
        return Layout(tuple(f"{a}->{b}.{x}" for a, b in self.pairs for x in axes), None, None)

    def transform(self, X):
        """Return the unit vector from each pair's first point to its second, frame by frame.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres).

        Returns
        -------
        ndarray of shape (n_frames, len(pairs) * point_dim)
            The directions, unit vectors (unitless), pair after pair.

        Raises
        ------
        ValueError
            If the two points of a pair coincide in a frame.
        """
        points = _points(X, self.layout_)
        columns = []
        for a, b in self.pairs:
            step = points[:, self.layout_.point_index(b)] - points[:, self.layout_.point_index(a)]
            norm = np.linalg.norm(step, axis=1, keepdims=True)
            if not np.all(norm > 0):
                raise ValueError(f"points {a!r} and {b!r} coincide in a frame: no direction")
            columns.append(step / norm)
        return np.column_stack(columns)

    def config(self):
        """Return the constructor arguments.

        Returns
        -------
        dict
            ``{"pairs": [[a, b], ...]}``.
        """
        return {"pairs": [list(pair) for pair in self.pairs]}


class Speeds(Transform):
    """The speed of each point, data units per second, by backward differences.

    Frame t reads frames t-1 and t; the first frame takes the second's speed
    (0 for a one-frame sequence).

    Parameters
    ----------
    points : sequence of str
        The points whose speed is measured, one column each.
    rate : float
        Frame rate, Hz.
    """

    def __init__(self, points, rate: float):
        self.points = [str(p) for p in points]
        self.rate = float(rate)
        if not self.points:
            raise ValueError("points must name at least one point")
        if not self.rate > 0:
            raise ValueError(f"rate must be a positive frame rate in Hz, got {rate!r}")

    def output_layout(self, layout):
        """Return the layout of the speeds: one column ``speed(point)`` per point.

        Parameters
        ----------
        layout : Layout
            The input's points.

        Returns
        -------
        Layout
            Feature columns, no points.

        Raises
        ------
        ValueError
            If the input's columns are not points or lack one of ``points``.
        """
        for point in self.points:
            layout.point_index(point)
        return Layout(tuple(f"speed({p})" for p in self.points), None, None)

    def transform(self, X):
        """Return each point's distance from the previous frame times ``rate``.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres), at ``rate`` frames per second.

        Returns
        -------
        ndarray of shape (n_frames, len(points))
            The speeds, data units per second; the first frame repeats the
            second's, and a one-frame sequence is 0.
        """
        points = _points(X, self.layout_)[:, [self.layout_.point_index(p) for p in self.points]]
        if len(X) < 2:
            return np.zeros((len(X), len(self.points)))
        speed = np.linalg.norm(np.diff(points, axis=0), axis=2) * self.rate
        return np.vstack([speed[:1], speed])

    def config(self):
        """Return the constructor arguments.

        Returns
        -------
        dict
            ``{"points": points, "rate": rate}``.
        """
        return {"points": list(self.points), "rate": self.rate}


class FromStart(Transform):
    """Every column minus its value in the sequence's first frame (the change since the start).

    It reads the first frame of the sequence, so the features of an
    unfinished movement are those of the first frames of the finished one.
    """

    def output_layout(self, layout):
        """Return the layout of the changes: column ``<column>-start`` per input column.

        Parameters
        ----------
        layout : Layout
            The input's columns (points or features).

        Returns
        -------
        Layout
            Feature columns, no points.
        """
        return Layout(tuple(f"{c}-start" for c in layout.columns), None, None)

    def transform(self, X):
        """Subtract the first frame from every frame.

        Parameters
        ----------
        X : array of shape (n_frames, n_in)
            One sequence, in the input's units.

        Returns
        -------
        ndarray of shape (n_frames, n_in)
            The change since the first frame, the input's units; the first row is 0.
        """
        return X - X[:1]

    def config(self):
        """Return the constructor arguments (there are none).

        Returns
        -------
        dict
            ``{}``.
        """
        return {}


class PersonStandardise(Transform):
    """Each column standardised over one person's frames: ``(x - mean) / std``.

    It reads a person's other movements (``reads = "person"``).
    :meth:`fit` learns the mean and standard deviation over all training
    frames (``mean_``, ``std_``), used for a person without a state of their
    own; :meth:`fit_person` returns a person's state, which
    :meth:`transform` uses when given it.
    """

    reads = "person"

    def output_layout(self, layout):
        """Return the layout of the standardised columns: the input's names, no points.

        Parameters
        ----------
        layout : Layout
            The input's columns (points or features).

        Returns
        -------
        Layout
            The same column names, no points.
        """
        return Layout(layout.columns, None, None)

    def fit(self, sequences, layout):
        """Learn the mean and standard deviation of every column over all training frames.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_in)
            The training sequences of every person, in the columns of ``layout``.
        layout : Layout
            The input's columns.

        Returns
        -------
        PersonStandardise
            ``self``, with ``mean_`` and ``std_`` (shape (n_in,)) set.

        Raises
        ------
        ValueError
            If a column is constant over those frames.
        """
        super().fit(sequences, layout)
        self.mean_, self.std_ = self.fit_person(sequences)
        return self

    def fit_person(self, sequences) -> tuple[np.ndarray, np.ndarray]:
        """Return one person's state: the mean and standard deviation of every column.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_in)
            The person's movements, in the columns of the fitted layout.

        Returns
        -------
        mean : ndarray of shape (n_in,)
            The mean of every column over the frames of ``sequences``.
        std : ndarray of shape (n_in,)
            Their standard deviation, the input's units.

        Raises
        ------
        ValueError
            If a column is constant over those frames.
        """
        frames = np.vstack(list(sequences))
        mean, std = frames.mean(axis=0), frames.std(axis=0)
        constant = [c for c, s in zip(self.layout_.columns, std, strict=True) if not s > MIN_STD]
        if constant:
            raise ValueError(
                f"features {constant} are constant over the person's {len(frames)} frames: "
                "they cannot be standardised"
            )
        return mean, std

    def transform(self, X, person=None):
        """Return ``(X - mean) / std`` with a person's state, or the training frames' without one.

        Parameters
        ----------
        X : array of shape (n_frames, n_in)
            One sequence, in the columns of the fitted layout.
        person : tuple of (ndarray, ndarray), optional
            ``(mean, std)`` from :meth:`fit_person`; ``None`` uses ``mean_``
            and ``std_`` from :meth:`fit`.

        Returns
        -------
        ndarray of shape (n_frames, n_in)
            The standardised columns (unitless).
        """
        mean, std = (self.mean_, self.std_) if person is None else person
        return (X - mean) / std

    def config(self):
        """Return the constructor arguments (there are none).

        Returns
        -------
        dict
            ``{}``.
        """
        return {}

    def state(self):
        """Return what :meth:`fit` learned over all training frames.

        Returns
        -------
        dict
            ``{"mean": [...], "std": [...]}``, one number per column.
        """
        return {"mean": self.mean_.tolist(), "std": self.std_.tolist()}

    def set_state(self, state):
        """Restore ``mean_`` and ``std_`` from :meth:`state`.

        Parameters
        ----------
        state : dict
            ``{"mean": [...], "std": [...]}``, one number per column.
        """
        self.mean_ = np.asarray(state["mean"], dtype=float)
        self.std_ = np.asarray(state["std"], dtype=float)
