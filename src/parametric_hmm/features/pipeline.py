"""FeaturePipeline: transforms in sequence, fitted on a training set and applied per sequence.

The pipeline maps a raw recording (stacked points, shape (n_frames, n_points
* point_dim)) to features (shape (n_frames, n_features)). Its per-person
states (the transforms that read ``"person"``) are fitted on each training
person's own movements at :meth:`FeaturePipeline.fit_transform` and on a new
person's unlabelled movements by :meth:`FeaturePipeline.adapt`; without one,
such a transform uses what it learned over all training frames.
:meth:`FeaturePipeline.to_dict` is JSON (no pickle), so a model file can
store the pipeline.
"""

from __future__ import annotations

import copy

import numpy as np

from .._validation import check_frames, check_sequences
from ..exceptions import NotFittedError
from .feature_transforms import Directions, Distances, FromStart, PersonStandardise, Speeds
from .transforms import BodyScale, Layout, Positions, Relative, Transform

__all__ = ["MIN_ADAPT_MOVEMENTS", "FeaturePipeline", "Stack"]

MIN_ADAPT_MOVEMENTS = 2
"""Fewest movements :meth:`FeaturePipeline.adapt` accepts: one movement's frames
describe one repetition, not the person."""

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
"""Transform classes by name (what :meth:`Transform.to_dict` stores as ``kind``); a stored
:class:`Stack` is read by :func:`_from_dict`, which rebuilds the transforms it holds."""


class Stack(Transform):
    """Several transforms of the same input, their features side by side.

    Parameters
    ----------
    transforms : sequence of Transform
        Each reads the sequence only (a per-person state inside a stack is
        not supported: put :class:`PersonStandardise` after the stack).
    """

    def __init__(self, transforms):
        self.transforms = list(transforms)
        if not self.transforms or any(t.reads != "sequence" for t in self.transforms):
            raise ValueError("a Stack needs one or more transforms that read the sequence only")

    def output_layout(self, layout):
        """Return the layout of the stacked features: every transform's columns, in order.

        Parameters
        ----------
        layout : Layout
            The input's columns (and points), the same for every transform.

        Returns
        -------
        Layout
            Feature columns, no points.

        Raises
        ------
        ValueError
            If the input lacks what one of the transforms reads.
        """
        layouts = [t.output_layout(layout) for t in self.transforms]
        return Layout(tuple(c for out in layouts for c in out.columns), None, None)

    def fit(self, sequences, layout):
        """Fit every transform on the same training sequences.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_in)
            The training sequences, in the columns of ``layout``.
        layout : Layout
            The input's columns (and points).

        Returns
        -------
        Stack
            ``self``, every transform fitted.
        """
        super().fit(sequences, layout)
        for transform in self.transforms:
            transform.fit(sequences, layout)
        return self

    def transform(self, X):
        """Return every transform's features of one sequence, side by side.

        Parameters
        ----------
        X : array of shape (n_frames, n_in)
            One sequence, in the columns of the fitted layout.

        Returns
        -------
        ndarray of shape (n_frames, n_out)
            The transforms' features in their order; ``n_out`` is the sum of
            their widths.
        """
        return np.column_stack([t.transform(X) for t in self.transforms])

    def config(self):
        """Return the constructor arguments: every transform stored whole.

        Returns
        -------
        dict
            ``{"transforms": [...]}``, each transform's :meth:`to_dict`.
        """
        return {"transforms": [t.to_dict() for t in self.transforms]}


def _from_dict(entry: dict) -> Transform:
    kind = entry.get("kind")
    if kind == "Stack":
        transform = Stack([_from_dict(t) for t in entry["config"]["transforms"]])
    elif kind in KINDS:
        transform = KINDS[kind](**entry["config"])
    else:
        raise ValueError(f"unknown feature transform {kind!r}; known: {sorted(KINDS)} and Stack")
    stored = entry["layout"]
    points = stored["points"]
    transform.layout_ = Layout(
        tuple(stored["columns"]), None if points is None else tuple(points), stored["point_dim"]
    )
    transform.set_state(entry["state"])
    return transform


class FeaturePipeline:
    """Feature transforms applied one after the other.

    Parameters
    ----------
    steps : sequence of Transform
        E.g. ``[Relative("RShoulder"), BodyScale("RShoulder", "LShoulder"),
        Stack([Distances(...), Positions(["RWrist"])]), PersonStandardise()]``.

    Attributes
    ----------
    input_layout_ : Layout
        The raw recordings' columns and points (after :meth:`fit`).
    person_ : list or None
        The per-person state of every step (``None`` for a step that reads
        the sequence only) set by :meth:`adapt`; ``None`` before.
    """

    def __init__(self, steps):
        self.steps = list(steps)
        if not self.steps or not all(isinstance(s, Transform) for s in self.steps):
            raise TypeError("steps must be one or more feature transforms")
        self.person_ = None

    # ------------------------------------------------------------- fitting

    def fit(self, data) -> FeaturePipeline:
        """Fit every step on a MovementSet (no labels).

        Parameters
        ----------
        data : MovementSet
            Its ``point_names`` and ``point_dim`` name the columns; its
            ``subjects`` (when set) say whose each movement is.

        Returns
        -------
        FeaturePipeline
            ``self``, fitted, as by :meth:`fit_transform`.
        """
        self.fit_transform(data)
        return self

    def fit_transform(self, data) -> list[np.ndarray]:
        """Fit on a MovementSet and return its features, each person's with their own state.

        Parameters
        ----------
        data : MovementSet
            Its ``point_names`` and ``point_dim`` name the columns; its
            ``subjects`` (when set) say whose each movement is.

        Returns
        -------
        list of arrays of shape (n_frames_k, n_features)
        """
        if not (hasattr(data, "point_names") and hasattr(data, "point_dim")):
            raise TypeError("fit a FeaturePipeline on a MovementSet (it names the points)")
        layout = Layout.of_points(data.point_names, data.point_dim)
        sequences = check_sequences(data.sequences, n_dims=len(layout.columns))
        subjects = np.asarray(data.subjects or [""] * len(sequences), dtype=object)
        self.input_layout_ = layout
        for step in self.steps:
            layout = step.output_layout(layout)
        layout = self.input_layout_
        for step in self.steps:
            step.fit(sequences, layout)
            layout = step.output_layout(layout)
            if step.reads == "person":
                out = [None] * len(sequences)
                for person in dict.fromkeys(subjects):
                    rows = np.flatnonzero(subjects == person)
                    state = step.fit_person([sequences[k] for k in rows])
                    for k in rows:
                        out[k] = step.transform(sequences[k], state)
                sequences = out
            else:
                sequences = [step.transform(X) for X in sequences]
        self.person_ = None
        return sequences

    # ---------------------------------------------------------- inference

    def _check_fitted(self) -> None:
        if not hasattr(self, "input_layout_"):
            raise NotFittedError("this FeaturePipeline is not fitted: call fit(movement_set)")

    @property
    def n_inputs(self) -> int:
        """Columns of a raw recording."""
        self._check_fitted()
        return len(self.input_layout_.columns)

    @property
    def columns(self) -> tuple[str, ...]:
        """Names of the features."""
        self._check_fitted()
        layout = self.input_layout_
        for step in self.steps:
            layout = step.output_layout(layout)
        return layout.columns

    @property
    def reads_person(self) -> bool:
        """Whether a step has a per-person state (fitted by :meth:`adapt`)."""
        return any(step.reads == "person" for step in self.steps)

    def transform(self, X) -> np.ndarray:
        """The features of one raw recording, array of shape (n_frames, n_features).

        Parameters
        ----------
        X : array of shape (n_frames, n_inputs)
            Stacked points, in the columns the pipeline was fitted on.
        """
        self._check_fitted()
        X = check_frames(X, n_dims=self.n_inputs)
        for index, step in enumerate(self.steps):
            if step.reads == "person":
                X = step.transform(X, None if self.person_ is None else self.person_[index])
            else:
                X = step.transform(X)
        return X

    def adapt(self, sequences) -> FeaturePipeline:
        """A copy whose per-person states are fitted on one person's unlabelled movements.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_inputs)
            At least :data:`MIN_ADAPT_MOVEMENTS` (2) movements of the person.

        Returns
        -------
        FeaturePipeline
            ``self`` is unchanged. A pipeline without a per-person step
            returns an unchanged copy.

        Raises
        ------
        ValueError
            Fewer than 2 movements, a movement of the wrong width, or a
            feature that is constant over the person's frames.
        """
        self._check_fitted()
        sequences = list(sequences)
        if len(sequences) < MIN_ADAPT_MOVEMENTS:
            raise ValueError(
                f"adapt needs at least {MIN_ADAPT_MOVEMENTS} movements of the person, got "
                f"{len(sequences)}: one movement's frames describe one repetition, not the person"
            )
        sequences = check_sequences(sequences, n_dims=self.n_inputs, name="movement")
        adapted = copy.deepcopy(self)
        person = [None] * len(self.steps)
        for index, step in enumerate(self.steps):
            if step.reads == "person":
                person[index] = step.fit_person(sequences)
                sequences = [step.transform(X, person[index]) for X in sequences]
            else:
                sequences = [step.transform(X) for X in sequences]
        adapted.person_ = person
        return adapted

    # ------------------------------------------------------------ storage

    def to_dict(self) -> dict:
        """The fitted pipeline as JSON values (its per-person states included)."""
        self._check_fitted()
        person = None
        if self.person_ is not None:
            person = [None if s is None else [np.asarray(a).tolist() for a in s]
                      for s in self.person_]  # fmt: skip
        layout = self.input_layout_
        return {
            "input": {"points": list(layout.points), "point_dim": layout.point_dim},
            "steps": [step.to_dict() for step in self.steps],
            "person": person,
        }

    @classmethod
    def from_dict(cls, entry: dict) -> FeaturePipeline:
        """Return the pipeline :meth:`to_dict` described, fitted as it was.

        Parameters
        ----------
        entry : dict
            What :meth:`to_dict` returned (e.g. read back from JSON).

        Returns
        -------
        FeaturePipeline
            The fitted pipeline, its per-person states included.

        Raises
        ------
        ValueError
            If ``entry`` is not a stored pipeline or names an unknown transform.
        """
        try:
            pipeline = cls([_from_dict(step) for step in entry["steps"]])
            stored = entry["input"]
            pipeline.input_layout_ = Layout.of_points(stored["points"], stored["point_dim"])
            if entry.get("person") is not None:
                pipeline.person_ = [
                    None if s is None else tuple(np.asarray(a, dtype=float) for a in s)
                    for s in entry["person"]
                ]
        except (KeyError, TypeError) as error:
            raise ValueError(f"not a stored FeaturePipeline: {error!r}") from None
        return pipeline

    def __repr__(self) -> str:
        return f"FeaturePipeline([{', '.join(type(s).__name__ for s in self.steps)}])"
