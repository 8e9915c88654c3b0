"""Checks of a MovementRecognizer's hyperparameters."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..features import FeaturePipeline
from ..hmm.model import LeftRightHMM
from ..parametric.model import ParametricHMM
from ..search.setting_search import SEARCHES

__all__ = ["check_configuration"]


def check_configuration(models, priors, observation_noise, prune, features, search) -> dict:
    """Validate a recognizer's hyperparameters; returns label -> normalised prior."""
    if not isinstance(models, Mapping) or not models:
        raise TypeError("models must be a non-empty dict of label -> model.")
    for label, model in models.items():
        if not isinstance(model, (ParametricHMM, LeftRightHMM)):
            raise TypeError(
                f"model {label!r} is a {type(model).__name__}; expected a ParametricHMM "
                "or a LeftRightHMM."
            )
    if priors is None:
        priors = dict.fromkeys(models, 1.0)
    if set(priors) != set(models) or any(not value > 0 for value in priors.values()):
        raise ValueError("priors must give a positive probability for every model label.")
    if not observation_noise >= 0:
        raise ValueError(f"observation_noise must be >= 0, got {observation_noise!r}.")
    if not isinstance(prune, (bool, np.bool_)):
        raise TypeError(f"prune must be True or False, got {prune!r}.")
    if features is not None and not isinstance(features, FeaturePipeline):
        raise TypeError(
            f"features must be a FeaturePipeline or None, got {type(features).__name__}."
        )
    if search not in SEARCHES:
        raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}.")
    total = sum(priors.values())
    return {label: priors[label] / total for label in models}
