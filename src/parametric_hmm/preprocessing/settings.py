"""Which sequences share a setting: exemplars from the settings of many recordings."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["SettingGroups", "group_settings"]


class SettingGroups(NamedTuple):
    """Result of :func:`group_settings`."""

    index: np.ndarray
    """(K,) int: the group of every setting, numbered in order of first appearance."""
    settings: np.ndarray
    """(n_groups, d): the first setting of every group."""


def group_settings(parameters, tol: float = 1e-3) -> SettingGroups:
    """Group settings that agree within ``tol`` (max-norm, setting units).

    Greedy in the given order: a setting joins the first group whose first
    setting is within ``tol`` of it, else starts a new group. ``tol=0``
    groups exactly equal settings.

    Parameters
    ----------
    parameters : array_like of shape (K, d) or (K,)
    tol : float

    Returns
    -------
    SettingGroups
    """
    parameters = np.asarray(parameters, dtype=float)
    if parameters.ndim == 1:
        parameters = parameters[:, None]
    if parameters.ndim != 2:
        raise ValueError(f"parameters must have shape (K, d), got {parameters.shape}.")
    if not tol >= 0:
        raise ValueError(f"tol must be >= 0, got {tol!r}.")
    index = np.empty(len(parameters), dtype=np.int64)
    representatives: list[np.ndarray] = []
    for k, p in enumerate(parameters):
        for e, q in enumerate(representatives):
            if np.max(np.abs(p - q), initial=0.0) <= tol:
                index[k] = e
                break
        else:
            index[k] = len(representatives)
            representatives.append(p)
    settings = np.array(representatives).reshape(len(representatives), parameters.shape[1])
    return SettingGroups(index, settings)
