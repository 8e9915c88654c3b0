"""Feature transforms: the layout of a sequence, the base class and the transforms that keep points.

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

This module holds :class:`Layout`, :class:`Transform` and the transforms
whose output is still points (:class:`Relative`, :class:`BodyScale`,
:class:`Positions`); :mod:`.feature_transforms` holds those whose output is
features.
"""

from __future__ import annotations

from typing import ClassVar, NamedTuple

import numpy as np

__all__ = ["BodyScale", "Layout", "Positions", "Relative", "Transform"]


class Layout(NamedTuple):
    """What the columns of a sequence are.

    Parameters
    ----------
    columns : tuple of str
        Name of every column.
    points : tuple of str or None
        Point names if the columns are points (``point_dim`` columns each, in
        point order), else ``None``.
    point_dim : int or None
        Coordinates per point (2 or 3) if the columns are points, else ``None``.
    """

    columns: tuple[str, ...]
    """Name of every column."""
    points: tuple[str, ...] | None
    """Point names if the columns are points (``point_dim`` columns each), else ``None``."""
    point_dim: int | None
    """Coordinates per point (2 or 3), or ``None``."""

    @classmethod
    def of_points(cls, points, point_dim: int) -> Layout:
        """Return the layout of stacked points: columns ``<point>.x``, ``<point>.y`` (``.z``).

        Parameters
        ----------
        points : sequence of str
            The point names, in column order.
        point_dim : int
            Coordinates per point: 2 (x, y) or 3 (x, y, z).

        Returns
        -------
        Layout
            ``point_dim`` columns per point, the points and ``point_dim`` set.
        """
        axes = "xyz"[:point_dim]
        points = tuple(str(p) for p in points)
        return cls(tuple(f"{p}.{a}" for p in points for a in axes), points, int(point_dim))

    def point_index(self, name: str) -> int:
        """Return the position of point ``name`` among the points.

        Parameters
        ----------
        name : str
            The point.

        Returns
        -------
        int
            Its index in ``points`` (its columns start at ``index * point_dim``).

        Raises
        ------
        ValueError
            If the columns are not points, or no point is called ``name``.
        """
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


class Transform:
    """One feature transform (the base class: subclasses set ``reads`` and the methods)."""

    reads: ClassVar[str] = "sequence"
    """What the transform reads besides the frame: ``"sequence"`` or ``"person"``."""

    def output_layout(self, layout: Layout) -> Layout:
        """Return the layout of the features for an input of ``layout``.

        Parameters
        ----------
        layout : Layout
            The input's columns (and points).

        Returns
        -------
        Layout
            The output's columns; its points if the output is still points.

        Raises
        ------
        ValueError
            If the input lacks what the transform reads (e.g. a named point).
        """
        raise NotImplementedError

    def fit(self, sequences, layout: Layout) -> Transform:
        """Learn what the transform needs from the training sequences (no labels).

        This base method stores ``layout`` as ``layout_``; a transform that
        learns numbers from the frames also sets them.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_in)
            The training sequences, in the columns of ``layout``.
        layout : Layout
            The input's columns (and points).

        Returns
        -------
        Transform
            ``self``, fitted.
        """
        self.layout_ = layout
        return self

    def transform(self, X) -> np.ndarray:
        """Return the features of one sequence.

        Parameters
        ----------
        X : array of shape (n_frames, n_in)
            One sequence, in the columns of the fitted layout ``layout_``.

        Returns
        -------
        ndarray of shape (n_frames, n_out)
            Its features, in the columns of :meth:`output_layout`.
        """
        raise NotImplementedError

    def config(self) -> dict:
        """Return the constructor arguments.

        Returns
        -------
        dict
            Keyword arguments (JSON values) that make this transform anew.
        """
        raise NotImplementedError

    def state(self) -> dict:
        """Return what :meth:`fit` learned beyond the layout.

        Returns
        -------
        dict
            JSON values; empty for a transform that learns nothing.
        """
        return {}

    def set_state(self, state: dict) -> None:
        """Restore what :meth:`fit` learned beyond the layout.

        This base method learns nothing and restores nothing.

        Parameters
        ----------
        state : dict
            What :meth:`state` returned.
        """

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
        """Return ``layout`` unchanged: the output is the same points.

        Parameters
        ----------
        layout : Layout
            The input's points.

        Returns
        -------
        Layout
            ``layout``.

        Raises
        ------
        ValueError
            If the input's columns are not points or lack ``origin``.
        """
        layout.point_index(self.origin)
        return layout

    def transform(self, X):
        """Subtract the origin's position from every point, frame by frame.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres).

        Returns
        -------
        ndarray of shape (n_frames, n_points * point_dim)
            Every point minus the origin of its frame, data units; the
            origin's columns are 0.
        """
        index = self.layout_.point_index(self.origin)
        points = _points(X, self.layout_)
        return (points - points[:, index : index + 1]).reshape(len(X), -1)

    def config(self):
        """Return the constructor arguments.

        Returns
        -------
        dict
            ``{"origin": origin}``.
        """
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
        """Return ``layout`` unchanged: the output is the same points.

        Parameters
        ----------
        layout : Layout
            The input's points.

        Returns
        -------
        Layout
            ``layout``.

        Raises
        ------
        ValueError
            If the input's columns are not points or lack ``a`` or ``b``.
        """
        layout.point_index(self.a), layout.point_index(self.b)
        return layout

    def length(self, X) -> float:
        """Return the median distance of points ``a`` and ``b`` over the frames of ``X``.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres).

        Returns
        -------
        float
            The body length, data units.

        Raises
        ------
        ValueError
            If the length is 0 (the two points coincide).
        """
        points = _points(X, self.layout_)
        a, b = self.layout_.point_index(self.a), self.layout_.point_index(self.b)
        length = float(np.median(np.linalg.norm(points[:, a] - points[:, b], axis=1)))
        if not length > 0:
            raise ValueError(f"points {self.a!r} and {self.b!r} coincide: no body length to use")
        return length

    def transform(self, X):
        """Divide every column by the sequence's body length, :meth:`length`.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres).

        Returns
        -------
        ndarray of shape (n_frames, n_points * point_dim)
            The points in body lengths (unitless).
        """
        return X / self.length(X)

    def config(self):
        """Return the constructor arguments.

        Returns
        -------
        dict
            ``{"a": a, "b": b}``.
        """
        return {"a": self.a, "b": self.b}


class Positions(Transform):
    """Only some points (e.g. the wrist), in the given order.

    Parameters
    ----------
    points : sequence of str
        The points to keep; the output has their columns in this order.
    """

    def __init__(self, points):
        self.points = [str(p) for p in points]
        if not self.points:
            raise ValueError("points must name at least one point")

    def output_layout(self, layout):
        """Return the layout of the kept points.

        Parameters
        ----------
        layout : Layout
            The input's points.

        Returns
        -------
        Layout
            ``points``, ``point_dim`` columns each, of the input's ``point_dim``.

        Raises
        ------
        ValueError
            If the input's columns are not points or lack one of ``points``.
        """
        for point in self.points:
            layout.point_index(point)
        return Layout.of_points(self.points, layout.point_dim)

    def transform(self, X):
        """Keep the columns of ``points``, in their order.

        Parameters
        ----------
        X : array of shape (n_frames, n_points * point_dim)
            Stacked points, data units (e.g. metres).

        Returns
        -------
        ndarray of shape (n_frames, len(points) * point_dim)
            The kept points, data units.
        """
        points = _points(X, self.layout_)
        index = [self.layout_.point_index(p) for p in self.points]
        return points[:, index].reshape(len(X), -1)

    def config(self):
        """Return the constructor arguments.

        Returns
        -------
        dict
            ``{"points": points}``.
        """
        return {"points": list(self.points)}
