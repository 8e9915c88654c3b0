"""What a reproduction measures (:class:`Protocol`), the paper's numbers, and the data."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parametric_hmm._validation import check_count
from parametric_hmm.preprocessing.settings import group_settings

MODELS = ("full", "corners")
"""Keys of the two model sets: every training exemplar, and the four outer corners."""

PAPER = {
    "synthesis_inner_cm": 1.8,
    "position_error_cm": 2.0,
    "classification": {"corners": 0.94, "full": 0.93},
    "noise_free_below_cm": 15.0,
}
"""The paper's reported numbers (docs/design.md §1.6)."""


@dataclass(frozen=True)
class Protocol:
    """What one reproduction run measures.

    Parameters
    ----------
    train_repetitions, test_repetitions : int or None
        Keep at most this many repetitions per position and type (the
        first ones); ``None`` keeps all (the paper: 10 and 4).
    noise_levels : tuple of float
        Standard deviations of the added tracker noise, metres; must start at 0.
    synthesis_stride : int
        Measure the synthesis error at every ``synthesis_stride``-th row and
        column of the test raster (1: all positions).
    reference_states : int
        States of the HMM whose mean curve is the reference average.
    trim : float
        Fraction of the reference ignored at each end by the synthesis error.
    surface_shape : tuple of int
        (n_y, n_x) settings at which the log-likelihood surface is evaluated.
    """

    train_repetitions: int | None = None
    test_repetitions: int | None = None
    noise_levels: tuple[float, ...] = (0.0, 0.01, 0.02, 0.05, 0.10, 0.15, 0.20, 0.30)
    synthesis_stride: int = 1
    reference_states: int = 80
    trim: float = 0.1
    surface_shape: tuple[int, int] = (31, 61)

    def __post_init__(self):
        for name in ("train_repetitions", "test_repetitions"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, int) or value < 1):
                raise ValueError(f"{name} must be None or an integer >= 1 (got {value!r})")
        levels = tuple(float(s) for s in self.noise_levels)
        if not levels or levels[0] != 0.0 or np.any(np.diff(levels) <= 0):
            raise ValueError(
                f"noise_levels must increase from 0 (metres), got {self.noise_levels!r}"
            )
        check_count(self.synthesis_stride, "synthesis_stride")


FULL = Protocol()
"""The paper's design: all repetitions, sigma in {0, 1, 2, 5, 10, 15, 20, 30} cm."""

QUICK = Protocol(
    test_repetitions=1,
    noise_levels=(0.0, 0.05, 0.15),
    synthesis_stride=2,
    surface_shape=(13, 25),
)
"""The same code on less data: about a minute on a 2-core machine."""


# ---------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------


def load_data(path: str | Path | None = None, *, seed: int = 0) -> dict:
    """The training and test sets: simulated, or read from a folder.

    Parameters
    ----------
    path : str or path-like, optional
        A folder with two MovementSet files, ``train.npz`` and ``test.npz``
        (written by :meth:`MovementSet.save`), each holding every movement
        type, settings table-top (x, y) in metres on a raster; or a folder
        of recorded trials (C3D, CSV, NumPy) with a ``settings.csv`` table
        (columns ``file, label, split, x, y``; see
        :func:`parametric_hmm.datasets.load_table`). Default: the simulated
        paper protocol.
    seed : int
        Seed of the simulation (ignored for a folder).

    Returns
    -------
    dict
        ``{"train": MovementSet, "test": MovementSet}``.
    """
    from parametric_hmm.datasets import MovementSet, paper_protocol

    if path is None:
        return paper_protocol(seed)
    folder = Path(path)
    if not folder.is_dir():
        raise ValueError(
            f"--data must be a folder holding train.npz and test.npz (MovementSet files) "
            f"or recorded trials with a settings.csv table; "
            f"{folder} is not a folder"
        )
    table = folder / "settings.csv"
    if table.is_file() and not (folder / "train.npz").is_file():
        from parametric_hmm.datasets import load_table

        data = load_table(table)
        if not isinstance(data, dict) or set(data) != {"train", "test"}:
            raise ValueError(
                f"{table} needs a split column with the values train and test "
                "(one row per trial: file, label, split, x, y)"
            )
        _check_data(data["train"], data["test"])
        return data
    data = {}
    for split in ("train", "test"):
        file = folder / f"{split}.npz"
        if not file.is_file():
            raise FileNotFoundError(
                f"{file} is missing: a data folder holds train.npz and test.npz, "
                "MovementSets written with MovementSet.save"
            )
        data[split] = MovementSet.load(file)
    _check_data(data["train"], data["test"])
    return data


def _check_data(train, test) -> None:
    for split, movements in (("train", train), ("test", test)):
        if movements.settings.shape[1] != 2:
            raise ValueError(
                f"the {split} set has {movements.settings.shape[1]}-D settings; the paper's "
                "protocol needs 2-D table-top positions (x, y)"
            )
    unknown = set(test.labels) - set(train.labels)
    if unknown:
        raise ValueError(f"test movement types {sorted(unknown)} have no training data")
    if len(set(train.labels)) < 2:
        raise ValueError(
            f"recognition needs at least two movement types, got {sorted(set(train.labels))}"
        )


def subsample_repetitions(movements, n: int | None):
    """The first ``n`` sequences of every (type, setting) pair, in order; all if ``n`` is None.

    Parameters
    ----------
    movements : MovementSet
    n : int or None

    Returns
    -------
    MovementSet
    """
    if n is None:
        return movements
    setting_index = group_settings(movements.settings, tol=0.0).index
    seen: dict = {}
    keep = np.zeros(len(movements), dtype=bool)
    for k, key in enumerate(zip(movements.labels, setting_index, strict=True)):
        seen[key] = seen.get(key, 0) + 1
        keep[k] = seen[key] <= n
    return movements[keep]
