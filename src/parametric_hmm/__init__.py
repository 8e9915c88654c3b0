"""parametric-hmm: learn, synthesize and recognize parametric movements.

Implements the exemplar-based parametric hidden Markov models of Herzog,
Krueger & Grest (BMVC 2008): a duration-constrained left-right HMM per
demonstrated setting, synchronized through a shared global model and
interpolated over the setting space.

The package is layered (docs/design.md §2): ``_core`` (kernels) <
``preprocessing`` < ``execution`` < ``hmm``, ``layouts`` < ``search``,
``trajectory`` < ``parametric`` < ``recognition`` < ``io``, ``evaluation``
< ``plots`` < ``experiments`` < ``viewer`` < ``cli``, with ``datasets``
beside the models. The names below are the stable public API.
"""

from __future__ import annotations

from . import _aliases, datasets, evaluation, plots
from ._version import __version__
from .datasets import MovementSet
from .exceptions import ConvergenceWarning, OutOfRangeError
from .hmm import LeftRightHMM
from .io import load, save
from .parametric import ParametricHMM, SettingEstimate
from .preprocessing import resample
from .recognition import Event, MovementRecognizer, Recognition, StreamingRecognizer

_aliases.install()

__all__ = [
    "ConvergenceWarning",
    "Event",
    "LeftRightHMM",
    "MovementRecognizer",
    "MovementSet",
    "OutOfRangeError",
    "ParametricHMM",
    "Recognition",
    "SettingEstimate",
    "StreamingRecognizer",
    "__version__",
    "datasets",
    "evaluation",
    "load",
    "plots",
    "resample",
    "save",
]


def __getattr__(name: str):
    """Old module paths (``parametric_hmm.grid``, ...) and names as deprecated aliases."""
    if name == "ParameterEstimate":
        _aliases.deprecated_name("ParameterEstimate", "SettingEstimate")
        return SettingEstimate
    return _aliases.old_attribute(name)
