"""Labels, probabilities and accuracy in scikit-learn's conventions, from ``recognize_many``.

:class:`ClassifierMixin` is, like scikit-learn's mixin of that name, written
against a small public interface only: a host with ``recognize_many(sequences)``
returning :class:`~parametric_hmm.Recognition` objects and ``classes_``.
:class:`~parametric_hmm.MovementRecognizer` is that host.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ClassifierMixin"]


class ClassifierMixin:
    """``predict``, ``predict_proba`` and ``score`` from ``recognize_many`` and ``classes_``."""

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
