"""The classifier side of :class:`~parametric_hmm.MovementRecognizer`.

Labels, probabilities and accuracy in scikit-learn's conventions, and the rejection
threshold learned from movements of known types; they use the recognizer's
``recognize_many`` and its per-type fit.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_frames

__all__ = ["ClassifierMixin"]


class ClassifierMixin:
    """The methods of :class:`~parametric_hmm.MovementRecognizer` that classify."""

    def predict(self, sequences) -> list:
        """The label of every movement (``None`` where rejected), in ``n_jobs`` processes.

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims)
        """
        return [result.label for result in self.recognize_many(sequences)]

    def predict_proba(self, sequences) -> np.ndarray:
        """Posterior probability of every type, array of shape (n_sequences, n_classes).

        Column j is the type ``classes_[j]``; each row sums to one and is
        the movement's ``Recognition.probabilities`` (Bayes with the priors;
        the priors themselves if no type can produce it), also for a
        rejected movement. :meth:`predict` gives the label of the largest
        probability unless the movement is rejected.

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims)
        """
        classes = self.classes_
        return np.array(
            [[r.probabilities[k] for k in classes] for r in self.recognize_many(sequences)],
            dtype=float,
        ).reshape(-1, len(classes))

    def score(self, sequences, labels) -> float:
        """Fraction of movements whose recognized label equals ``labels`` (accuracy).

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims)
        labels : sequence of str
            The true type of each.
        """
        labels = list(labels)
        predicted = self.predict(sequences)
        if len(labels) != len(predicted):
            raise ValueError(f"got {len(predicted)} sequences but {len(labels)} labels.")
        return float(np.mean([p == t for p, t in zip(predicted, labels, strict=True)]))

    def calibrate_rejection(
        self, sequences, labels, *, quantile: float = 0.01, margin: float | None = None
    ) -> float:
        """Learn the rejection threshold ``reject_below_`` from movements of known types.

        The threshold is the ``quantile`` of the per-frame log-likelihoods
        of the given movements under their own type's model, minus
        ``margin`` nats per frame. Movements at new settings and by new
        repetitions fit worse than the training movements themselves, so the
        default margin is one nat per coordinate and frame (``n_dims``): a
        movement is rejected when each of its coordinates is, frame by frame,
        e times less likely than the worst known movements; a random walk or a
        motionless arm falls far below that. Better still, calibrate on held-out
        movements.

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims)
            Movements of known types.
        labels : sequence of str
            Their types, each a key of ``models``.
        quantile : float, default 0.01
            Quantile of the per-frame log-likelihoods that sets the threshold.
        margin : float, optional
            Nats per frame below that quantile; default ``n_dims``.

        Returns
        -------
        float
            The threshold, also stored in ``reject_below_`` (the constructor
            argument ``reject_below`` is left alone).
        """
        models = self._fitted_models()
        labels = list(labels)
        sequences = list(sequences)
        if len(labels) != len(sequences):
            raise ValueError(f"got {len(sequences)} sequences but {len(labels)} labels.")
        unknown = set(labels) - set(models)
        if unknown:
            raise ValueError(f"labels {sorted(unknown)} have no model.")
        per_frame = []
        for X, label in zip(sequences, labels, strict=True):
            X = self._model_input(models[label], check_frames(X, n_dims=self.n_dims), True, {})
            value, _, n_frames, _ = self._fit_one(models[label], X, True)
            per_frame.append(value / n_frames)
        if margin is None:
            margin = float(self.n_dims)
        self.reject_below_ = float(np.quantile(per_frame, quantile) - margin)
        return self.reject_below_
