"""Feature transforms: per-frame features of a recording of points, fitted without labels.

Every transform maps a sequence of frames, shape (n_frames, n_in), to a
sequence of features, shape (n_frames, n_out), frame by frame or causally
(a feature of frame t reads frames up to t, except where a transform says
what else it reads), and states what it reads in ``reads``:

``"sequence"``
    the sequence itself only: allowed in every protocol, also on the first
    frames of an unfinished movement;
``"person"``
    a person's other movements: a per-person state, fitted by
    :meth:`PersonStandardise.fit_person` (the training people on their own
    movements; a new person only through
    :meth:`~parametric_hmm.recognition.MovementRecognizer.adapt`).

The input of a transform is described by a :class:`Layout`: its column
names and, while the columns are still points, the point names and their
dimension. A transform's state is plain numbers, so :meth:`to_dict` is
JSON and a model file can hold it.
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

__all__ = [
    "BodyScale",
    "Directions",
    "Distances",
    "FromStart",
    "Layout",
    "PersonStandardise",
    "Positions",
    "Relative",
    "Speeds",
    "Transform",
]

MIN_STD = 1e-9
"""A feature whose standard deviation over a person's frames is below this is constant."""


class Layout(NamedTuple):
    """What the columns of a sequence are."""

    columns: tuple[str, ...]
    """Name of every column."""
    points: tuple[str, ...] | None
    """Point names if the columns are points (``point_dim`` columns each), else ``None``."""
    point_dim: int | None
    """Coordinates per point (2 or 3), or ``None``."""

    @classmethod
    def of_points(cls, points, point_dim: int) -> Layout:
        """The layout of stacked points: columns ``<point>.x``, ``<point>.y`` (``.z``)."""
        axes = "xyz"[:point_dim]
        points = tuple(str(p) for p in points)
        return cls(tuple(f"{p}.{a}" for p in points for a in axes), points, int(point_dim))

    def point_index(self, name: str) -> int:
        """Position of point ``name``; a clear error if the columns are not points or lack it."""
        if self.points is None:
            raise ValueError(
                f"point {name!r} is asked for, but the columns are features {self.columns[:4]}, "
                "not points: put point transforms before Distances, Directions and Speeds."
            )
        if name not in self.points:
            raise ValueError(f"no point {name!r}; the points are {list(self.points)}")
        return self.points.index(name)


def _points(X, layout: Layout) -> np.ndarray:
    """X as (n_frames, n_points, point_dim)."""
    return X.reshape(len(X), len(layout.points), layout.point_dim)


def _pairs(pairs) -> list[tuple[str, str]]:
    pairs = [tuple(str(p) for p in pair) for pair in pairs]
    if not pairs or any(len(pair) != 2 or pair[0] == pair[1] for pair in pairs):
        raise ValueError(f"pairs must be one or more (point, other point) pairs, got {pairs!r}")
    return pairs


class Transform:
    """One feature transform (the base class: subclasses set ``reads`` and the methods)."""

    reads: ClassVar[str] = "sequence"
    """What the transform reads besides the frame: ``"sequence"`` or ``"person"``."""

    def output_layout(self, layout: Layout) -> Layout:
        """The layout of the features given the input's (checks that the input fits)."""
        raise NotImplementedError

    def fit(self, sequences, layout: Layout) -> Transform:
        """Learn what the transform needs from the training sequences (no labels); ``self``."""
        self.layout_ = layout
        return self

    def transform(self, X) -> np.ndarray:
        """The features of one sequence, array of shape (n_frames, n_out)."""
        raise NotImplementedError

    def config(self) -> dict:
        """The constructor arguments, JSON values."""
        raise NotImplementedError

    def state(self) -> dict:
        """What :meth:`fit` learned beyond the layout, JSON values."""
        return {}

    def set_state(self, state: dict) -> None:
        """Restore :meth:`state`."""

    def to_dict(self) -> dict:
        """The transform as JSON: its kind, configuration, input layout and state."""
        layout = self.layout_
        return {
            "kind": type(self).__name__,
            "config": self.config(),
            "layout": {
                "columns": list(layout.columns),
                "points": None if layout.points is None else list(layout.points),
                "point_dim": layout.point_dim,
            },
            "state": self.state(),
        }


class Relative(Transform):
    """Every point relative to one point of the same frame (e.g. the shoulder).

    Parameters
    ----------
    origin : str
        The reference point; it becomes 0 in every frame.
    """

    def __init__(self, origin: str):
        self.origin = str(origin)

    def output_layout(self, layout):
        layout.point_index(self.origin)
        return layout

    def transform(self, X):
        index = self.layout_.point_index(self.origin)
        points = _points(X, self.layout_)
        return (points - points[:, index : index + 1]).reshape(len(X), -1)

    def config(self):
        return {"origin": self.origin}


class BodyScale(Transform):
    """Every column divided by a body length: the median distance of two points over the frames.

    The length is measured on the sequence itself (e.g. shoulder width, or
    wrist to middle knuckle for the hand's size), so it needs no labels and
    makes the features independent of how far the person is from the camera.

    Parameters
    ----------
    a, b : str
        The two points.
    """

    def __init__(self, a: str, b: str):
        self.a, self.b = str(a), str(b)

    def output_layout(self, layout):
        layout.point_index(self.a), layout.point_index(self.b)
        return layout

    def length(self, X) -> float:
        """The median distance of the two points over the frames of X (data units)."""
        points = _points(X, self.layout_)
        a, b = self.layout_.point_index(self.a), self.layout_.point_index(self.b)
        length = float(np.median(np.linalg.norm(points[:, a] - points[:, b], axis=1)))
        if not length > 0:
            raise ValueError(f"points {self.a!r} and {self.b!r} coincide: no body length to use")
        return length

    def transform(self, X):
        return X / self.length(X)

    def config(self):
        return {"a": self.a, "b": self.b}


class Positions(Transform):
    """Only some points (e.g. the wrist), in the given order.

    Parameters
    ----------
    points : sequence of str
    """

    def __init__(self, points):
        self.points = [str(p) for p in points]
        if not self.points:
            raise ValueError("points must name at least one point")

    def output_layout(self, layout):
        for point in self.points:
            layout.point_index(point)
        return Layout.of_points(self.points, layout.point_dim)

    def transform(self, X):
        points = _points(X, self.layout_)
        index = [self.layout_.point_index(p) for p in self.points]
        return points[:, index].reshape(len(X), -1)

    def config(self):
        return {"points": list(self.points)}


class Distances(Transform):
    """The distance between the points of each pair (e.g. grip apertures), one column each.

    Parameters
    ----------
    pairs : sequence of (str, str)
    """

    def __init__(self, pairs):
        self.pairs = _pairs(pairs)

    def output_layout(self, layout):
        for a, b in self.pairs:
            layout.point_index(a), layout.point_index(b)
        return Layout(tuple(f"|{a}-{b}|" for a, b in self.pairs), None, None)

    def transform(self, X):
        points = _points(X, self.layout_)
        index = [(self.layout_.point_index(a), self.layout_.point_index(b)) for a, b in self.pairs]
        return np.column_stack(
            [np.linalg.norm(points[:, b] - points[:, a], axis=1) for a, b in index]
        )

    def config(self):
        return {"pairs": [list(pair) for pair in self.pairs]}


class Directions(Transform):
    """The unit direction from the first point of each pair to the second, ``point_dim`` columns.

    A frame where the two points coincide has no direction and raises.

    Parameters
    ----------
    pairs : sequence of (str, str)
    """

    def __init__(self, pairs):
        self.pairs = _pairs(pairs)

    def output_layout(self, layout):
        for a, b in self.pairs:
            layout.point_index(a), layout.point_index(b)
        axes = "xyz"[: layout.point_dim]
        return Layout(tuple(f"{a}->{b}.{x}" for a, b in self.pairs for x in axes), None, None)

    def transform(self, X):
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
        return {"pairs": [list(pair) for pair in self.pairs]}


class Speeds(Transform):
    """The speed of each point, data units per second, by backward differences.

    Frame t reads frames t-1 and t; the first frame takes the second's speed
    (0 for a one-frame sequence).

    Parameters
    ----------
    points : sequence of str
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
        for point in self.points:
            layout.point_index(point)
        return Layout(tuple(f"speed({p})" for p in self.points), None, None)

    def transform(self, X):
        points = _points(X, self.layout_)[:, [self.layout_.point_index(p) for p in self.points]]
        if len(X) < 2:
            return np.zeros((len(X), len(self.points)))
        speed = np.linalg.norm(np.diff(points, axis=0), axis=2) * self.rate
        return np.vstack([speed[:1], speed])

    def config(self):
        return {"points": list(self.points), "rate": self.rate}


class FromStart(Transform):
    """Every column minus its value in the sequence's first frame (the change since the start).

    It reads the first frame of the sequence, so the features of an
    unfinished movement are those of the first frames of the finished one.
    """

    def output_layout(self, layout):
        return Layout(tuple(f"{c}-start" for c in layout.columns), None, None)

    def transform(self, X):
        return X - X[:1]

    def config(self):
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
        return Layout(layout.columns, None, None)

    def fit(self, sequences, layout):
        super().fit(sequences, layout)
        self.mean_, self.std_ = self.fit_person(sequences)
        return self

    def fit_person(self, sequences) -> tuple[np.ndarray, np.ndarray]:
        """(mean, std), arrays of shape (n_columns,), over the frames of ``sequences``.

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
        mean, std = (self.mean_, self.std_) if person is None else person
        return (X - mean) / std

    def config(self):
        return {}

    def state(self):
        return {"mean": self.mean_.tolist(), "std": self.std_.tolist()}

    def set_state(self, state):
        self.mean_ = np.asarray(state["mean"], dtype=float)
        self.std_ = np.asarray(state["std"], dtype=float)


KINDS = {
    kind.__name__: kind
    for kind in (
        Relative,
        BodyScale,
        Positions,
        Distances,
        Directions,
        Speeds,
        FromStart,
        PersonStandardise,
    )
}
"""Transform classes by name (what :meth:`Transform.to_dict` stores as ``kind``)."""
