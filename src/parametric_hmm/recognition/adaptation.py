"""Raw recordings in, features out: the feature pipeline and the adaptation of a recognizer.

:class:`FeatureInput` is the part of
:class:`~parametric_hmm.recognition.MovementRecognizer` that turns a raw
movement into the features its models score, and :meth:`FeatureInput.adapt`
fits a new person's per-person feature states on their unlabelled movements.
"""

from __future__ import annotations

import copy

from .._validation import check_frames, check_sequences
from ..features import MIN_ADAPT_MOVEMENTS

__all__ = ["FeatureInput"]


class FeatureInput:
    """Mixin of MovementRecognizer: its ``features`` between the raw frames and the models."""

    @property
    def n_dims(self) -> int:
        """Dimension of a raw frame (the feature pipeline's input, if there is one)."""
        features = self._features()
        if features is not None:
            return features.n_inputs
        return next(iter(self._fitted_models().values())).n_dims

    def _features(self):
        """The feature pipeline in use (``features_`` after fit, else ``features``), or None."""
        return vars(self).get("features_", self.features)

    def _as_features(self, X):
        """One raw movement checked and, with a feature pipeline, turned into its features."""
        X = check_frames(X, n_dims=self.n_dims)
        features = self._features()
        return X if features is None else features.transform(X)

    def adapt(self, sequences) -> FeatureInput:
        """A copy adapted to one person from their unlabelled movements.

        Everything a recognizer learns from a new person goes through here:
        the per-person states of the feature pipeline (e.g.
        :class:`~parametric_hmm.features.PersonStandardise` over the
        person's frames) are fitted on ``sequences``. The models and ``self``
        are unchanged (the copy shares the models).

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims)
            Raw movements of the person, at least 2 (no labels).

        Returns
        -------
        MovementRecognizer
            Without a feature pipeline that reads the person, an unchanged
            copy (the movements are still checked).

        Raises
        ------
        ValueError
            Fewer than 2 movements, a movement of the wrong width, or a
            feature constant over the person's frames.
        """
        self._fitted_models()
        features = self._features()
        adapted = copy.copy(self)
        if features is None:
            if len(list(sequences)) < MIN_ADAPT_MOVEMENTS:
                raise ValueError(
                    f"adapt needs at least {MIN_ADAPT_MOVEMENTS} movements of the person"
                )
            check_sequences(sequences, n_dims=self.n_dims, name="movement")
            return adapted
        adapted.features_ = features.adapt(sequences)
        return adapted

    @property
    def threshold(self) -> float | None:
        """The rejection threshold in use: ``reject_below_`` if learned, else ``reject_below``."""
        return vars(self).get("reject_below_", self.reject_below)
