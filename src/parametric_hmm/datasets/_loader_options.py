"""The keyword options the loaders share: checked once, documented once.

:class:`TrialOptions` holds what every trial of a file is given (its
movement type, setting, subject) and how marker gaps are treated, validated
on construction. :func:`shared_options` writes the numpydoc entries of the
shared options into a loader's docstring in place of its ``{shared_options}``
line, with the defaults taken from the loader's own signature, so each
option is described in one place (:data:`OPTION_DOCS`).
"""

from __future__ import annotations

import inspect
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["OPTION_DOCS", "TrialOptions", "shared_options"]

OPTION_DOCS: dict[str, str] = {
    "point_names": """point_names : mapping or sequence of str, optional
    Which markers to keep, in this order: a mapping from the file's marker
    label to the point name (e.g. ``{{"RFIN": "index_tip"}}``), or a list of
    labels kept under their own names. A label matches exactly or, if that
    fails, after a ``subject:`` prefix (Vicon writes ``Anna:RFIN``).
    Default: every marker, under its label.""",
    "label": """label : str or sequence of str, default {default}
    Movement type of every trial, or one per trial.""",
    "setting": """setting : array-like of shape (d,) or (n_trials, d), optional
    Setting of every trial, or one row per trial. Default: none (d = 0).
    (``parameter=`` is its deprecated name.)""",
    "units": """units : {{"m", "cm", "mm"}}, default {default}
    Units of the file's coordinates; they are converted to metres.""",
    "max_gap": """max_gap : float, default {default}
    Longest marker gap filled, seconds (see ``fill_gaps``); a longer one is
    an error.""",
    "zero_is_gap": """zero_is_gap : bool, default {default}
    Treat markers at exactly (0, 0, 0) as missing.""",
    "subject": """subject : str, default {default}
    Who performed the trials.""",
    "min_confidence": """min_confidence : float, default {default}
    Keypoints detected with a lower confidence (0 to 1; 0 means not
    detected) are gaps, filled like marker gaps (see ``max_gap``).""",
    "errors": """errors : {{"drop", "raise"}}, default {default}
    What a damaged trial file does (missing, empty, a truncated line, text
    in a number cell, time not increasing, too few frames, an unfillable
    gap): ``"drop"`` leaves the trial out, records ``{{file, reason, detail,
    line, column}}`` in ``metadata["dropped"]`` and warns once
    (``DroppedTrialsWarning``) counting them; ``"raise"`` raises a
    ``FormatError`` naming the file, line and column.""",
}
"""The numpydoc entry of each shared option; ``{default}`` is the loader's default."""


def shared_options(*names: str) -> Callable:
    """Decorator: document the shared options ``names`` in the loader's docstring.

    The line ``{shared_options}`` of the docstring is replaced by the
    entries of :data:`OPTION_DOCS` for ``names``, in that order, indented
    like that line, each with the default of the loader's signature.

    Raises
    ------
    ValueError
        At import time, if an option is not shared, not in the loader's
        signature, or the docstring has no ``{shared_options}`` line.
    """
    unknown = [name for name in names if name not in OPTION_DOCS]
    if unknown:
        raise ValueError(f"no shared option {unknown}; the shared options are {list(OPTION_DOCS)}")

    def document(function: Callable) -> Callable:
        signature = inspect.signature(function)
        lacking = [name for name in names if name not in signature.parameters]
        if lacking:
            raise ValueError(f"{function.__name__} has no parameter {lacking}")
        if function.__doc__ is None:  # docstrings stripped (python -OO)
            return function
        lines = function.__doc__.split("\n")
        marker = [k for k, line in enumerate(lines) if line.strip() == "{shared_options}"]
        if len(marker) != 1:
            raise ValueError(f"{function.__name__}'s docstring needs one {{shared_options}} line")
        line = lines[marker[0]]
        indent = line[: len(line) - len(line.lstrip())]
        entries = []
        for name in names:
            default = signature.parameters[name].default
            shown = f'"{default}"' if isinstance(default, str) else repr(default)
            text = OPTION_DOCS[name].format(default=shown)
            entries += [indent + row for row in text.split("\n")]
        lines[marker[0] : marker[0] + 1] = entries
        function.__doc__ = "\n".join(lines)
        return function

    return document


@dataclass(frozen=True)
class TrialOptions:
    """What every trial of a file is given, and how its marker gaps are treated.

    Parameters
    ----------
    label : str or sequence of str, default "unlabelled"
        Movement type of every trial, or one per trial.
    setting : array-like of shape (d,) or (n_trials, d), optional
        Setting of every trial, or one row per trial (checked against the
        number of trials when the set is built).
    max_gap : float, default 0.2
        Longest marker gap filled, seconds, >= 0.
    zero_is_gap : bool, default True
        Treat markers at exactly (0, 0, 0) as missing.
    subject : str, default ""
        Who performed the trials.

    Raises
    ------
    TypeError, ValueError
        For a label that is not a str (or a sequence of str), a negative or
        non-finite ``max_gap``, a non-bool ``zero_is_gap`` or a non-str
        ``subject``.
    """

    label: str | Sequence[str] = "unlabelled"
    setting: object = None
    max_gap: float = 0.2
    zero_is_gap: bool = True
    subject: str = ""

    def __post_init__(self) -> None:
        labels = [self.label] if isinstance(self.label, str) else self.label
        if not isinstance(labels, Sequence) or not all(isinstance(n, str) for n in labels):
            raise TypeError(f"label must be a str or a sequence of str (got {self.label!r})")
        if isinstance(self.max_gap, bool) or not isinstance(self.max_gap, numbers.Real):
            raise TypeError(f"max_gap must be a number of seconds (got {self.max_gap!r})")
        if not (np.isfinite(self.max_gap) and self.max_gap >= 0):
            raise ValueError(f"max_gap must be finite and >= 0 seconds (got {self.max_gap!r})")
        if not isinstance(self.zero_is_gap, (bool, np.bool_)):
            raise TypeError(f"zero_is_gap must be True or False (got {self.zero_is_gap!r})")
        if not isinstance(self.subject, str):
            raise TypeError(f"subject must be a str (got {type(self.subject).__name__})")
