"""Wall-clock timing of the stages of an experiment run."""

from __future__ import annotations

import time


class Stopwatch:
    """Seconds spent in consecutive stages: ``lap(name)`` ends the stage ``name``.

    Attributes
    ----------
    laps : dict of str to float
        Seconds of every finished stage, in order.
    """

    def __init__(self) -> None:
        self.laps: dict[str, float] = {}
        self._clock = time.perf_counter()

    def lap(self, name: str) -> float:
        """End the current stage as ``name``; returns its seconds."""
        now = time.perf_counter()
        self.laps[name] = now - self._clock
        self._clock = now
        return self.laps[name]
