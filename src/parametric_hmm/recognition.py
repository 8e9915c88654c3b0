"""Recognition: estimate the setting of a movement, classify it, and follow a live stream.

DESIGN.md §1.5. For one movement type the setting is the maximiser of
``l(p) = log P(X | model_at(p))``, found by a bounded quasi-Newton search
(scipy's L-BFGS-B) with the exact gradient of
:meth:`ParametricHMM.weight_gradient`. On a grid the search runs in grid
coordinates (a box), first on the coarse model of the outermost corners,
then on the cells around that estimate, moving the search box when the
optimum lands on its inner edge (a cell-boundary safeguard).
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

import numpy as np
from scipy.special import logsumexp

from .grid import RectilinearGrid
from .hmm import LeftRightHMM, check_sequence
from .parallel import Each, map_chunks
from .parametric import ParameterEstimate, ParametricHMM

__all__ = [
    "Event",
    "MovementRecognizer",
    "Recognition",
    "StreamingRecognizer",
    "estimate_parameter",
]


# --------------------------------------------------------------------------
# Setting estimation for one movement type
# --------------------------------------------------------------------------


class _Objective:
    """Negative log-likelihood over layout coordinates, counting evaluations."""

    def __init__(self, model, X, observation_noise):
        self.model = model
        self.X = X
        self.noise = observation_noise
        self.n_evaluations = 0

    def at(self, interp):
        self.n_evaluations += 1
        value, gradient = self.model.weight_gradient(
            self.X, interp.indices, interp.weights, observation_noise=self.noise
        )
        if value == -np.inf:
            raise ValueError(
                "the sequence has probability zero under the model (an emission density "
                "underflowed); check that its units match the training data."
            )
        return -value, -(interp.jacobian.T @ gradient)


def _search(
    function, start, lower, upper, *, inverse_hessian=None, max_iter=100, gtol=0.5, xtol=1e-4
):
    """Minimise ``function`` (returning value and gradient) over a box.

    A projected BFGS method: coordinates at a bound whose gradient points
    outward are held, the others take a quasi-Newton step, and a
    backtracking (Armijo) search along the projected path keeps every
    iterate inside the box. The settings have at most three dimensions, so
    this small dense method costs microseconds per step; scipy's L-BFGS-B
    spends milliseconds per call in its threaded BLAS set-up on a busy
    2-core machine, more than the likelihood evaluations themselves.

    ``gtol`` is in nats per unit of x, ``xtol`` in units of x (grid cells
    or setting units): the log-likelihood of a 100-frame movement curves by
    thousands of nats per cell, so both stop far below a millimetre.

    ``inverse_hessian`` is a starting curvature estimate (e.g. from a coarser
    stage); without one the first step is a short steepest-descent step and
    the estimate is scaled to the curvature it observes.

    Returns
    -------
    x : array of shape (d,)
    value : float
        Maximised log-likelihood (minus the minimised value).
    converged : bool
    inverse_hessian : array of shape (d, d)
        The final curvature estimate, to warm-start a refinement.
    """
    x = np.clip(np.asarray(start, dtype=float), lower, upper)
    value, gradient = function(x)
    n = len(x)
    first_update = inverse_hessian is None
    if first_update:
        inverse_hessian = np.eye(n) * min(1.0, 0.25 / max(np.max(np.abs(gradient)), 1e-12))
    for _ in range(max_iter):
        held = ((x <= lower) & (gradient > 0)) | ((x >= upper) & (gradient < 0))
        free = ~held
        if np.max(np.abs(gradient[free]), initial=0.0) < gtol:
            return x, -value, True, inverse_hessian
        direction = np.zeros(n)
        direction[free] = -inverse_hessian[np.ix_(free, free)] @ gradient[free]
        if direction @ gradient >= 0:  # not a descent direction: restart from steepest descent
            inverse_hessian = np.eye(n) * min(1.0, 0.25 / np.max(np.abs(gradient[free])))
            direction = np.where(free, -inverse_hessian.diagonal() * gradient, 0.0)
        step = 1.0
        for _ in range(30):
            candidate = np.clip(x + step * direction, lower, upper)
            new_value, new_gradient = function(candidate)
            if new_value <= value + 1e-4 * gradient @ (candidate - x):
                break
            step *= 0.5
        else:
            return x, -value, False, inverse_hessian
        s = candidate - x
        y = new_gradient - gradient
        x, value, gradient = candidate, new_value, new_gradient
        if np.max(np.abs(s)) < xtol:
            return x, -value, True, inverse_hessian
        curvature = s @ y
        if curvature > 1e-12 * np.linalg.norm(s) * np.linalg.norm(y):
            if first_update:  # scale the initial guess to the observed curvature
                inverse_hessian = np.eye(n) * (curvature / (y @ y))
                first_update = False
            rho = 1.0 / curvature
            left = np.eye(n) - rho * np.outer(s, y)
            inverse_hessian = left @ inverse_hessian @ left.T + rho * np.outer(s, s)
    return x, -value, False, inverse_hessian


def _estimate_on_grid(objective, grid, coarse, start, hierarchical):
    lower, upper = grid.grid_bounds
    converged = True
    curvature = None
    if start is not None:
        g = grid.to_grid(start, clip=True)
    elif hierarchical:
        coarse_lower, coarse_upper = coarse.grid_bounds
        g_coarse, _, converged, coarse_curvature = _search(
            lambda g: objective.at(coarse.at_grid(g)),
            np.full(grid.n_dims, 0.5),
            coarse_lower,
            coarse_upper,
            xtol=1e-2,  # it only picks the cells to refine in
        )
        g = grid.to_grid(coarse.to_setting(g_coarse), clip=True)
        # One coarse cell spans (n_k - 1) fine cells along axis k: carry the
        # curvature over so the refinement starts with Newton-like steps.
        scale = np.diag(np.array(grid.shape, dtype=float) - 1)
        curvature = scale @ coarse_curvature @ scale
    else:
        g = _best_node(objective, grid)
    # Refine on the cells around the estimate; if the optimum sits on an inner
    # edge of that box, the maximum may lie in the next cells: move and repeat.
    for _ in range(grid.n_dims * max(grid.shape)):
        cell = np.floor(np.clip(g, 0, np.array(grid.shape) - 1 - 1e-9))
        box_lower = np.maximum(lower, cell - 1)
        box_upper = np.minimum(upper, cell + 2)
        g, log_likelihood, converged, curvature = _search(
            lambda x: objective.at(grid.at_grid(x)),
            g,
            box_lower,
            box_upper,
            inverse_hessian=curvature,
        )
        on_inner_edge = ((g <= box_lower + 1e-7) & (box_lower > lower)) | (
            (g >= box_upper - 1e-7) & (box_upper < upper)
        )
        if not np.any(on_inner_edge):
            break
    return grid.to_setting(g), log_likelihood, converged


def _best_node(objective, grid):
    """Grid coordinates of the exemplar whose own model scores X highest."""
    nodes = list(np.ndindex(*grid.shape))
    values = [-objective.at(grid.at_grid(np.array(node, dtype=float)))[0] for node in nodes]
    return np.array(nodes[int(np.argmax(values))], dtype=float)


def _estimate_scattered(objective, layout, start):
    settings = layout.settings
    if start is None:
        values = []
        for e in range(len(settings)):
            interp = layout.interpolate(settings[e], clip=True)
            values.append(-objective.at(interp)[0])
        start = settings[int(np.argmax(values))]
    extent = np.ptp(settings, axis=0)
    lower = settings.min(axis=0) - layout.extrapolation * extent
    upper = settings.max(axis=0) + layout.extrapolation * extent
    p, log_likelihood, converged, _ = _search(
        lambda x: objective.at(layout.interpolate(x, clip=True)), start, lower, upper
    )
    return layout.interpolate(p, clip=True).setting, log_likelihood, converged


def estimate_parameter(
    model: ParametricHMM, X, *, start=None, hierarchical=True, observation_noise=0.0
):
    """The setting p maximising ``log P(X | model.model_at(p))``.

    Parameters
    ----------
    model : ParametricHMM
    X : array of shape (n_frames, n_dims)
        The observed movement (time-normalised internally).
    start : array of shape (d,), optional
        Starting setting; skips the coarse stage.
    hierarchical : bool
        Grid layouts: search the outer-corner model first, then refine
        (the paper's procedure). Otherwise start at the best exemplar.
    observation_noise : float
        Standard deviation of i.i.d. tracker noise on every coordinate
        (data units), added to the model covariances.

    Returns
    -------
    ParameterEstimate
    """
    objective = _Objective(model, model.prepare(X), observation_noise)
    if start is not None:
        start = np.asarray(start, dtype=float)
    layout = model.get_layout("full")
    if isinstance(layout, RectilinearGrid):
        coarse = model.get_layout("corners")  # cached on the model
        p, log_likelihood, converged = _estimate_on_grid(
            objective, layout, coarse, start, hierarchical
        )
    else:
        p, log_likelihood, converged = _estimate_scattered(objective, layout, start)
    return ParameterEstimate(p, log_likelihood, objective.n_evaluations, converged)


# --------------------------------------------------------------------------
# Classification over movement types
# --------------------------------------------------------------------------


class Recognition(NamedTuple):
    """Result of :meth:`MovementRecognizer.recognize`."""

    label: str | None
    """The most likely movement type; ``None`` if rejected."""
    parameter: np.ndarray | None
    """(d,) estimated setting of that type (``None`` for plain HMMs or rejection)."""
    log_likelihoods: dict
    """label -> maximised log-likelihood."""
    parameters: dict
    """label -> estimated setting (``None`` for plain HMMs)."""
    probabilities: dict
    """label -> posterior probability (Bayes with the priors)."""


class MovementRecognizer:
    """Classify movements among several types and estimate their settings.

    Parameters
    ----------
    models : dict of str -> ParametricHMM or LeftRightHMM
        One model per movement type. Plain LeftRightHMMs score the
        sequence as given (it must have a feasible length); ParametricHMMs
        time-normalise it and estimate the setting.
    priors : dict of str -> float, optional
        Prior probability of each type (default uniform).
    reject_below : float, optional
        Reject a movement (``label=None``) whose best log-likelihood per
        frame of the time-normalised sequence is below this value; see
        :meth:`calibrate_rejection`.
    observation_noise : float
        Tracker noise standard deviation assumed on every coordinate (data units).
    hierarchical : bool
        Passed to :func:`estimate_parameter`.
    """

    def __init__(
        self, models, *, priors=None, reject_below=None, observation_noise=0.0, hierarchical=True
    ):
        if not isinstance(models, dict) or not models:
            raise TypeError("models must be a non-empty dict of label -> model.")
        for label, model in models.items():
            if not isinstance(model, (ParametricHMM, LeftRightHMM)):
                raise TypeError(
                    f"model {label!r} is a {type(model).__name__}; expected a ParametricHMM "
                    "or a LeftRightHMM."
                )
        dims = {label: model.n_dims for label, model in models.items()}
        if len(set(dims.values())) != 1:
            raise ValueError(f"all models must have the same frame dimension, got {dims}.")
        if priors is None:
            priors = {label: 1.0 / len(models) for label in models}
        if set(priors) != set(models) or any(not value > 0 for value in priors.values()):
            raise ValueError("priors must give a positive probability for every model label.")
        total = sum(priors.values())
        self.models = dict(models)
        self.priors = {label: value / total for label, value in priors.items()}
        self.reject_below = reject_below
        self.observation_noise = observation_noise
        self.hierarchical = hierarchical

    @property
    def n_dims(self):
        return next(iter(self.models.values())).n_dims

    def _fit_one(self, model, X):
        if isinstance(model, ParametricHMM):
            estimate = estimate_parameter(
                model,
                X,
                hierarchical=self.hierarchical,
                observation_noise=self.observation_noise,
            )
            return estimate.log_likelihood, estimate.parameter, model.n_samples or len(X)
        if self.observation_noise:
            model = _with_noise(model, self.observation_noise)
        return model.score(X), None, len(X)

    def recognize(self, X):
        """Classify one movement and estimate its setting.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)

        Returns
        -------
        Recognition
        """
        X = check_sequence(X, self.n_dims)
        log_likelihoods, parameters, per_frame = {}, {}, {}
        for label, model in self.models.items():
            value, parameter, n_frames = self._fit_one(model, X)
            log_likelihoods[label] = value
            parameters[label] = parameter
            per_frame[label] = value / n_frames
        labels = list(self.models)
        joint = np.array([log_likelihoods[k] + np.log(self.priors[k]) for k in labels])
        if np.all(joint == -np.inf):
            probabilities = dict.fromkeys(labels, 0.0)
        else:
            posterior = np.exp(joint - logsumexp(joint)).tolist()
            probabilities = dict(zip(labels, posterior, strict=True))
        best = labels[int(np.argmax(joint))]
        if self.reject_below is not None and per_frame[best] < self.reject_below:
            return Recognition(None, None, log_likelihoods, parameters, probabilities)
        return Recognition(best, parameters[best], log_likelihoods, parameters, probabilities)

    def recognize_many(
        self, sequences, *, n_jobs=None, client=None, chunk_size=None, rate=None, progress=False
    ):
        """:meth:`recognize` for every sequence, list of Recognition in input order.

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims), or of paths
            A path (str or path-like) names a file of one movement, loaded
            where it is recognized (see :func:`parametric_hmm.parallel.load_sequence`).
        n_jobs : int, optional
            Worker processes on this machine (``-1``: every core). The
            search holds the GIL most of the time, so processes, not threads.
        client : dask.distributed.Client, optional
            Recognize on this Dask cluster instead: the models travel to each
            worker once per call, the sequences in chunks.
        chunk_size : int, optional
            Sequences per task (default: a few tasks per worker).
        rate : float, optional
            Frame rate (Hz) of path items whose files do not state one.
        progress : bool
            A progress bar over recognized movements.

        The results are identical whichever way they are computed.
        """
        task = Each(MovementRecognizer.recognize, paths=True, rate=rate)
        return map_chunks(
            task, list(sequences), shared=self, n_jobs=n_jobs, prefer="processes", client=client,
            chunk_size=chunk_size, progress=progress, description="recognize",
        )  # fmt: skip

    def calibrate_rejection(self, sequences, labels, *, quantile=0.01, margin=None):
        """Set ``reject_below`` from movements of known types.

        The threshold is the ``quantile`` of the per-frame log-likelihoods
        of the given movements under their own type's model, minus
        ``margin`` nats per frame. Movements at new settings and by new
        repetitions fit worse than the training movements themselves, so the
        default margin is one nat per coordinate and frame (``n_dims``): a
        movement is rejected when each of its coordinates is, frame by frame,
        e times less likely than the worst known movements. On the simulated
        paper protocol (21-D) the worst test movement lies 13 nats per frame
        below the training 1 % quantile, a random walk or a motionless arm
        thousands. Better still, calibrate on held-out movements.

        Returns
        -------
        float
            The threshold, also stored in ``reject_below``.
        """
        labels = list(labels)
        sequences = list(sequences)
        if len(labels) != len(sequences):
            raise ValueError(f"got {len(sequences)} sequences but {len(labels)} labels.")
        unknown = set(labels) - set(self.models)
        if unknown:
            raise ValueError(f"labels {sorted(unknown)} have no model.")
        per_frame = []
        for X, label in zip(sequences, labels, strict=True):
            value, _, n_frames = self._fit_one(self.models[label], check_sequence(X, self.n_dims))
            per_frame.append(value / n_frames)
        if margin is None:
            margin = float(self.n_dims)
        self.reject_below = float(np.quantile(per_frame, quantile) - margin)
        return self.reject_below


def _with_noise(model, sigma):
    noisy = LeftRightHMM.from_parameters(
        model.means_,
        model.covars_ + (sigma**2 * np.eye(model.n_dims) if model.covars_.ndim == 3 else sigma**2),
        model.duration_probs_,
        covariance_type=model.covariance_type,
    )
    return noisy


# --------------------------------------------------------------------------
# Online recognition of a live stream
# --------------------------------------------------------------------------


class Event(NamedTuple):
    """One movement detected in a stream."""

    label: str | None
    parameter: np.ndarray | None
    start_frame: int
    end_frame: int
    """Last frame of the movement (inclusive)."""
    log_likelihoods: dict
    probabilities: dict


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
    window, baseline, rest, padding, min_duration : float
        Seconds.
    returned : float
        Fraction of the movement's largest distance from rest below which
        the arm counts as back at rest.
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
        self.reset()

    def reset(self):
        """Forget the stream so far."""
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
        return float(np.sqrt(max(squared - n_dims * self.tracker_noise**2 / n_valid, 0.0)))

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
        result = self.recognizer.recognize(filled)
        return [
            Event(
                result.label,
                result.parameter,
                start,
                end,
                result.log_likelihoods,
                result.probabilities,
            )
        ]

    def current(self):
        """Provisional recognition of the movement under way, or ``None`` at rest.

        Uses the frames seen so far, recognized as if the movement ended
        now; it sharpens as the movement proceeds.
        """
        if not self._moving or len(self._frames) < self._min_length:
            return None
        filled = _fill_gaps(np.array(self._frames))
        return None if filled is None else self.recognizer.recognize(filled)

    def feed(self, frames):
        """:meth:`update` over many frames, list of every event completed."""
        events = []
        for frame in frames:
            events.extend(self.update(frame))
        return events


def _fill_gaps(segment):
    """Linearly interpolate NaN rows; ``None`` if fewer than two frames are valid."""
    valid = np.all(np.isfinite(segment), axis=1)
    if valid.sum() < 2:
        return None
    if valid.all():
        return segment
    index = np.arange(len(segment))
    filled = np.empty_like(segment)
    for k in range(segment.shape[1]):
        filled[:, k] = np.interp(index, index[valid], segment[valid, k])
    return filled
