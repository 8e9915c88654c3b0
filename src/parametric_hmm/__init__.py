"""parametric-hmm: learn, synthesize and recognize parametric movements.

Implements the exemplar-based parametric hidden Markov models of Herzog,
Krueger & Grest (BMVC 2008): a duration-constrained left-right HMM per
demonstrated setting, synchronized through a shared global model and
interpolated over the setting space.
"""

from __future__ import annotations

from . import datasets, evaluation, plots
from ._version import __version__
from .datasets import MovementSet, resample
from .grid import OutOfRangeError
from .hmm import ConvergenceWarning, LeftRightHMM
from .parametric import ParameterEstimate, ParametricHMM
from .persistence import load, save
from .recognition import MovementRecognizer, Recognition
from .streaming import Event, StreamingRecognizer

__all__ = [
    "ConvergenceWarning",
    "Event",
    "LeftRightHMM",
    "MovementRecognizer",
    "MovementSet",
    "OutOfRangeError",
    "ParameterEstimate",
    "ParametricHMM",
    "Recognition",
    "StreamingRecognizer",
    "__version__",
    "datasets",
    "evaluation",
    "load",
    "plots",
    "resample",
    "save",
]
