"""NumPy ``.npy`` / ``.npz`` arrays, read without pickle."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from .._set_file import FORMAT
from ..movement_set import MovementSet
from ._common import check_rate, finish_trial, trial_set

__all__ = ["load_numpy"]


@renamed_keyword("parameter", "setting")
@shared_options("label", "setting", "units", "max_gap", "zero_is_gap", "subject")
def load_numpy(
    path,
    *,
    rate: float | None = None,
    point_names: Sequence[str] | None = None,
    point_dim: int = 3,
    label: str = "unlabelled",
    setting=None,
    units: str = "m",
    max_gap: float = 0.2,
    zero_is_gap: bool = False,
    subject: str = "",
) -> MovementSet:
    """Load sequences from ``.npy`` / ``.npz`` files (read without pickle).

    Parameters
    ----------
    path : str or path-like
        An ``.npy`` holding one array of shape (n_frames, D); an ``.npz``
        holding several (one sequence each, in archive order, all with the
        same label and setting); or a file from :meth:`MovementSet.save`,
        returned as saved (the other arguments are then not used).
    rate : float
        Frame rate, Hz (required for plain arrays).
    point_names : sequence of str, optional
        Names of the points (the arrays carry none); default one per
        ``point_dim`` columns.
    point_dim : {3, 2}, default 3
        Coordinates per point (the arrays do not say).
    {shared_options}

    Returns
    -------
    MovementSet
    """
    path = Path(path)
    content = np.load(path, allow_pickle=False)
    if isinstance(content, np.ndarray):
        arrays = [content]
    else:
        with content:
            if "format" in content.files and str(content["format"]) == FORMAT:
                return MovementSet.load(path)
            arrays = [content[name] for name in content.files]
    if not arrays:
        raise ValueError(f"{path} holds no arrays")
    if rate is None:
        raise ValueError(f"{path} holds plain arrays without a frame rate; pass rate= (Hz)")
    rate = check_rate(rate)
    options = TrialOptions(label, setting, max_gap, zero_is_gap, subject)
    if isinstance(point_names, str):
        raise TypeError("point_names must be a list of point names (got one str)")
    sequences = []
    for k, array in enumerate(arrays):
        X = np.asarray(array, dtype=float)
        if X.ndim != 2:
            raise ValueError(
                f"{path}: array {k} must have shape (n_frames, n_dims) (got {X.shape})"
            )
        names = (
            list(point_names)
            if point_names is not None
            else _default_names(X.shape[1], point_dim, path)
        )
        sequences.append(
            finish_trial(
                X,
                rate=rate,
                names=names,
                units=units,
                path=f"{path} (sequence {k})" if len(arrays) > 1 else path,
                options=options,
            )
        )
    return trial_set(
        sequences,
        rate=rate,
        names=names,
        path=path,
        options=options,
        file_format="NumPy",
        point_dim=point_dim,
    )


def _default_names(n_dims: int, point_dim: int, path: Path) -> list[str]:
    if n_dims % point_dim:
        raise ValueError(
            f"{path}: {n_dims} columns are not {point_dim}-D points; pass point_names or point_dim"
        )
    return [f"p{k}" for k in range(n_dims // point_dim)]
