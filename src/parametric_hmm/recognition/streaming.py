"""Online recognition: detect movements in a live stream of frames and recognize each.

:class:`StreamingRecognizer` segments the stream by the noise-corrected
distance of the smoothed pose from the rest pose and hands every finished
movement to a :class:`~parametric_hmm.recognition.recognizer.MovementRecognizer`;
:meth:`StreamingRecognizer.current` gives a provisional estimate of the
movement under way from its prefix likelihood.
"""

from __future__ import annotations

import warnings
from collections import deque
from typing import NamedTuple

import numpy as np

from .._aliases import deprecated_name
from .._validation import check_count
from ..features import MIN_ADAPT_MOVEMENTS
from ..preprocessing.gaps import fill_frames
from .result import Recognition
from .segmentation import noise_free_distance

__all__ = ["ADAPT_KEPT", "Event", "StreamingRecognizer"]


class Event(NamedTuple):
    """One movement detected in a stream: its recognition and where it lies in the stream.

    ``label``, ``setting``, ``log_likelihoods`` and ``probabilities`` read
    the recognition's fields of the same names.

    Parameters
    ----------
    recognition : Recognition
        The offline recognition of the detected segment.
    start_frame : int
        First frame of the movement (with its padding), counted from the stream's start.
    end_frame : int
        Last frame of the movement (inclusive).
    """

    recognition: Recognition
    """The offline recognition of the detected segment."""
    start_frame: int
    """First frame of the movement (with its padding), counted from the stream's start."""
    end_frame: int
    """Last frame of the movement (inclusive)."""

    @property
    def label(self) -> str | None:
        """The recognized movement type; ``None`` if rejected."""
        return self.recognition.label

    @property
    def setting(self) -> np.ndarray | None:
        """(d,) estimated setting of that type (``None`` for plain HMMs or rejection)."""
        return self.recognition.setting

    @property
    def parameter(self) -> np.ndarray | None:
        """Deprecated name of :attr:`setting`."""
        deprecated_name("parameter", "setting")
        return self.recognition.setting

    @property
    def log_likelihoods(self) -> dict:
        """label -> maximised log-likelihood."""
        return self.recognition.log_likelihoods

    @property
    def probabilities(self) -> dict:
        """label -> posterior probability."""
        return self.recognition.probabilities


ADAPT_KEPT = 100
"""Movements of the person a stream with ``adapt=True`` adapts on (the latest)."""


class StreamingRecognizer:
    """Detect and recognize movements in a stream of frames separated by rest.

    Detection compares the current pose, averaged over the last ``window``
    seconds, with the *rest pose*, averaged over the last ``baseline``
    seconds of the rest before the movement. Distances (all coordinates
    stacked, data units) are corrected for the tracker noise an average
    still holds, ``D * sigma^2 / n``, so centimetres of noise do not look
    like motion. A movement starts when the distance from the rest pose
    exceeds ``start_threshold``; it began where that distance last rose
    above ``stop_threshold``. It ends once the arm has been still (the
    averaged pose moved less than ``stop_threshold`` in one window) for
    ``rest`` seconds *and* is back near rest: closer to the old rest pose
    than ``returned`` times the movement's largest distance from it. So a
    hold at the target does not end a movement, and neither does a person
    who comes to rest in a slightly different posture. The segment, with
    ``padding`` seconds of rest on both sides (as in the training data) and
    dropped frames (NaN rows) filled linearly, is then recognized offline
    and reported as one :class:`Event`.

    Parameters
    ----------
    recognizer : MovementRecognizer
    rate : float
        Nominal frame rate (Hz). Jitter in the real rate does not matter:
        the models are time-normalised.
    tracker_noise : float, optional
        Standard deviation of the tracker noise per coordinate (data units);
        by default the recognizer's ``observation_noise``.
    start_threshold, stop_threshold : float
        Distances from the rest pose, data units (metres for the built-in data).
    window, baseline, rest : float
        Seconds.
    returned : float
        Fraction of the movement's largest distance from rest below which
        the arm counts as back at rest.
    padding, min_duration : float
        Seconds.
    provisional_evaluations : int or None
        Likelihood passes per type in one :meth:`current` call. Each call
        evaluates the setting the previous call's search would have tried
        next, so one pass per type (the evaluation whose Gauss-Newton step
        the following call takes) follows the maximum as the movement
        unfolds at a fixed cost; ``None`` searches to convergence every call.
    adapt : bool
        Adapt to the person in the stream as their movements arrive: once
        :data:`~parametric_hmm.features.MIN_ADAPT_MOVEMENTS` movements have
        been detected, every later one is recognized by
        ``recognizer.adapt(the movements so far)`` (the last
        :data:`ADAPT_KEPT` of them), refitted after each movement; the
        ``recognizer`` given is not changed, :attr:`active_recognizer` is
        the one in use, and :meth:`reset` forgets the person. A recognizer
        without per-person feature states adapts to an unchanged copy.
    """

    def __init__(
        self,
        recognizer,
        rate,
        *,
        tracker_noise=None,
        start_threshold=0.15,
        stop_threshold=0.08,
        window=0.2,
        baseline=0.5,
        rest=0.3,
        returned=0.3,
        padding=0.25,
        min_duration=0.6,
        provisional_evaluations=1,
        adapt=False,
    ):
        if not rate > 0:
            raise ValueError(f"rate must be a positive frame rate in Hz, got {rate!r}.")
        if not 0 < stop_threshold <= start_threshold:
            raise ValueError("thresholds must satisfy 0 < stop_threshold <= start_threshold.")
        self.recognizer = recognizer
        self.rate = float(rate)
        self.tracker_noise = (
            recognizer.observation_noise if tracker_noise is None else float(tracker_noise)
        )
        self.start_threshold = start_threshold
        self.stop_threshold = stop_threshold
        self._window = max(1, round(window * rate))
        self._baseline_frames = max(self._window, round(baseline * rate))
        self._rest = max(1, round(rest * rate))
        self.returned = returned
        self._padding = round(padding * rate)
        self._min_length = round(min_duration * rate)
        if provisional_evaluations is not None:
            provisional_evaluations = check_count(
                provisional_evaluations, "provisional_evaluations"
            )
        self.provisional_evaluations = provisional_evaluations
        self.adapt = bool(adapt)
        self.reset()

    def reset(self):
        """Forget the stream so far (and, with ``adapt``, the person's movements)."""
        keep = self._baseline_frames + 2 * self._window + self._padding
        self._recent = deque(maxlen=keep)  # the last frames (NaN rows kept)
        self._distances = deque(maxlen=keep)  # (frame index, distance from rest)
        self._frames = []  # frames of the movement under way, from its padded start
        self._n_frames = 0
        self._rest_pose = None
        self._moving = False
        self._start = 0
        self._quiet = 0
        self._peak = 0.0
        self._starts = {}  # where each type's provisional search goes on in current()
        self.movements_ = deque(maxlen=ADAPT_KEPT)  # with adapt: the person's movements
        self.active_recognizer = self.recognizer

    def _average(self, n, end=0):
        """Mean of the valid frames among the n before the last ``end`` frames."""
        frames = list(self._recent)
        block = np.array(frames[len(frames) - end - n : len(frames) - end])
        valid = np.all(np.isfinite(block), axis=1)
        if valid.sum() < max(1, n // 2):
            return None, 0
        return block[valid].mean(axis=0), int(valid.sum())

    def _noise_free(self, squared, n_dims, n_valid):
        """Distance with the noise of an n_valid-frame average removed from its square."""
        return noise_free_distance(squared, n_dims, self.tracker_noise, n_valid)

    def _distance(self):
        pose, n_valid = self._average(self._window)
        if pose is None or self._rest_pose is None:
            return None
        return self._noise_free(np.sum((pose - self._rest_pose) ** 2), pose.size, n_valid)

    def _stillness(self):
        """How far the averaged pose moved over the last window (noise-corrected)."""
        now, n_now = self._average(self._window)
        before, n_before = self._average(self._window, end=self._window)
        if now is None or before is None:
            return np.inf
        n_effective = 1.0 / (1.0 / n_now + 1.0 / n_before)
        return self._noise_free(np.sum((now - before) ** 2), now.size, n_effective)

    def update(self, frame):
        """Feed one frame (a NaN row for a dropped frame); returns the events completed now.

        Parameters
        ----------
        frame : array of shape (n_dims,)

        Returns
        -------
        list of Event
        """
        frame = np.asarray(frame, dtype=float).ravel()
        if frame.shape != (self.recognizer.n_dims,):
            raise ValueError(
                f"a frame must have {self.recognizer.n_dims} values, got {frame.shape[0]}."
            )
        if not np.all(np.isfinite(frame)):
            frame = np.full_like(frame, np.nan)
        index = self._n_frames
        self._n_frames += 1
        self._recent.append(frame)
        if self._moving:
            self._frames.append(frame)
        if self._rest_pose is None:
            if len(self._recent) >= self._baseline_frames:
                self._rest_pose = self._average(self._baseline_frames)[0]
            return []
        distance = self._distance()
        if distance is None:
            return []
        self._distances.append((index, distance))
        if not self._moving:
            if distance > self.start_threshold:
                self._begin(index)
            elif distance < self.stop_threshold:
                rest_pose, _ = self._average(self._baseline_frames)
                if rest_pose is not None:
                    self._rest_pose = rest_pose
            return []
        self._peak = max(self._peak, distance)
        settled = self._stillness() < self.stop_threshold
        back = distance < max(self.stop_threshold, self.returned * self._peak)
        self._quiet = self._quiet + 1 if settled and back else 0
        if self._quiet >= self._rest:
            return self._finish()
        return []

    def _begin(self, index):
        # The movement left the rest pose where the distance last rose above
        # stop_threshold; the averaged pose lags the frames by half a window.
        onset = index
        for frame_index, distance in reversed(self._distances):
            if distance < self.stop_threshold:
                break
            onset = frame_index
        start = max(onset - self._window // 2 - self._padding, index - len(self._recent) + 1)
        self._frames = list(self._recent)[start - index - 1 :]
        self._start = start
        self._starts = {}
        self._moving = True
        self._quiet = 0
        self._peak = 0.0

    def _finish(self):
        # Settled since `_quiet` frames, judged on averages lagging a window
        # behind: the movement ended about a window before; keep padding.
        quiet_since = len(self._frames) - self._quiet
        keep = min(len(self._frames), quiet_since - self._window + self._padding)
        segment = np.array(self._frames[:keep])
        start, end = self._start, self._start + len(segment) - 1
        self._moving = False
        self._frames = []
        self._rest_pose = self._average(self._baseline_frames)[0]
        if len(segment) < self._min_length:
            return []
        filled = _fill_gaps(segment)
        if filled is None:
            return []
        event = Event(self.active_recognizer.recognize(filled), start, end)
        if self.adapt:
            self._adapt_to(filled)
        return [event]

    def _adapt_to(self, movement):
        """Refit the person's adaptation with one more of their movements."""
        self.movements_.append(movement)
        if len(self.movements_) < MIN_ADAPT_MOVEMENTS:
            return
        try:
            self.active_recognizer = self.recognizer.adapt(list(self.movements_))
        except ValueError as error:  # e.g. a feature constant over these movements
            warnings.warn(
                f"adaptation to the stream's movements failed ({error}); the previous "
                "recognizer stays in use.",
                RuntimeWarning,
                stacklevel=4,
            )

    def current(self):
        """Provisional recognition of the movement under way, or ``None`` at rest.

        Uses the frames seen so far as the start of a movement (the prefix
        likelihood: any state at the end); it sharpens as the movement
        proceeds. Each type's search goes on where its previous call of the
        same movement stopped and takes ``provisional_evaluations``
        likelihood passes (the first call of a movement searches to
        convergence), so calls are cheap enough for every frame and the
        estimate follows the maximum of the growing prefix, a Gauss-Newton
        step behind it.
        """
        if not self._moving or len(self._frames) < self._min_length:
            return None
        filled = _fill_gaps(np.array(self._frames))
        if filled is None:
            return None
        budget = self.provisional_evaluations if self._starts else None
        result, next_settings = self.active_recognizer.recognize_resumable(
            filled, complete=False, starts=self._starts, max_evaluations=budget
        )
        evaluated = {k: p for k, p in result.settings.items() if p is not None}
        self._starts = evaluated | next_settings
        return result

    def feed(self, frames):
        """:meth:`update` over many frames.

        Parameters
        ----------
        frames : iterable of arrays of shape (n_dims,)
            The frames, in order; NaN rows for dropped frames.

        Returns
        -------
        list of Event
            Every event completed by these frames.
        """
        events = []
        for frame in frames:
            events.extend(self.update(frame))
        return events


def _fill_gaps(segment):
    """Dropped frames (NaN rows) joined linearly; ``None`` if fewer than two frames are valid."""
    valid = np.all(np.isfinite(segment), axis=1)
    if valid.all():
        return segment  # nothing dropped (the common case): no gap filling
    if valid.sum() < 2:
        return None
    return fill_frames(segment, ~valid, method="linear")
