"""Training shared by the experiments: one ParametricHMM per movement type."""

from __future__ import annotations

from collections.abc import Sequence

from parametric_hmm import MovementSet, ParametricHMM


def fit_per_type(
    movements: MovementSet,
    kinds: Sequence[str] | None = None,
    *,
    progress: bool = False,
    **hyperparameters,
) -> dict[str, ParametricHMM]:
    """One :class:`~parametric_hmm.ParametricHMM` per movement type, same hyperparameters.

    Parameters
    ----------
    movements : MovementSet
        Training movements of every type; each type's settings are its
        sequences' parameters.
    kinds : sequence of str, optional
        The types to train, in this order; default: every label of
        ``movements`` in order of first appearance.
    progress : bool, default False
        Progress bars over each model's exemplars.
    **hyperparameters
        Passed to every ``ParametricHMM`` (default: the library's).

    Returns
    -------
    dict of str to ParametricHMM
        Fitted models by type, in the order of ``kinds``.
    """
    kinds = list(dict.fromkeys(movements.labels)) if kinds is None else list(kinds)
    return {
        kind: ParametricHMM(**hyperparameters).fit(movements.select(label=kind), progress=progress)
        for kind in kinds
    }
