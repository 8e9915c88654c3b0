"""Methods of the pointing benchmark by name, and the specs a fold task carries.

A :class:`MethodSpec` is plain data (a name, a registered kind, options), so
a fold can be shipped to another process and the method built there. A new
method is one line: ``register_method("mine", MyMethod)`` with ``MyMethod``
following :class:`~parametric_hmm.experiments.pointing.methods.PointingMethod`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import NamedTuple

from .methods import (
    DefaultPHMM,
    FinalFrameSVM,
    HeadFingerRay,
    NearestPosture,
    PersonalPointingPipeline,
    PointingMethod,
    PointingPipeline,
)
from .peers import AdaptedRay, KinematicTemplates, PostureRegressor
from .promp import ProMPTarget
from .recommended import PointingPredictor

__all__ = [
    "METHODS",
    "MethodSpec",
    "default_specs",
    "make_method",
    "register_method",
    "specs_named",
]

METHODS: dict[str, Callable[..., PointingMethod]] = {
    "head_finger_ray": HeadFingerRay,
    "nearest_posture": NearestPosture,
    "svm_final_frame": FinalFrameSVM,
    "promp": ProMPTarget,
    "phmm_defaults": DefaultPHMM,
    "phmm_pipeline": PointingPipeline,
    "phmm_personal": PersonalPointingPipeline,
    "ray_adapted": AdaptedRay,
    "posture_regressor": PostureRegressor,
    "ktm": KinematicTemplates,
    "ktm_head_coupled": functools.partial(KinematicTemplates, head_coupled=True),
    "pointing": PointingPredictor,
}
"""Registered method kinds: name -> factory taking the spec's options as keywords."""


class MethodSpec(NamedTuple):
    """One method of a run: its name in the results, its kind, its options."""

    name: str
    kind: str
    options: Mapping | None = None
    """Keyword arguments of the kind's factory (``None``: its defaults)."""


def register_method(kind: str, factory: Callable[..., PointingMethod]) -> None:
    """Make ``factory`` available as ``MethodSpec(name, kind, options)``."""
    if not callable(factory):
        raise TypeError(f"factory must be callable (got {type(factory).__name__})")
    METHODS[kind] = factory


def make_method(spec: MethodSpec) -> PointingMethod:
    """A fresh, unfitted method for a spec.

    Raises
    ------
    ValueError
        If the kind is not registered.
    """
    if spec.kind not in METHODS:
        raise ValueError(f"unknown pointing method {spec.kind!r}; registered: {', '.join(METHODS)}")
    return METHODS[spec.kind](**dict(spec.options or {}))


def default_specs() -> list[MethodSpec]:
    """The methods of a full benchmark run, baselines first."""
    return [MethodSpec(kind, kind) for kind in METHODS]


def specs_named(kinds) -> list[MethodSpec]:
    """Specs of registered kinds by name, each with its defaults.

    Raises
    ------
    ValueError
        If a name is not registered or none is given.
    """
    names = [name.strip() for name in kinds if name.strip()]
    if not names:
        raise ValueError(f"name at least one method; registered: {', '.join(METHODS)}")
    unknown = [name for name in names if name not in METHODS]
    if unknown:
        raise ValueError(
            f"unknown pointing method {', '.join(unknown)}; registered: {', '.join(METHODS)}"
        )
    return [MethodSpec(name, name) for name in names]
