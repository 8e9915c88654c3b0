"""What the viewer's JSON API computes, independent of the web framework.

Every function takes request values (strings, decoded JSON) and returns a
JSON-ready dict (NumPy arrays for the long float tables), or raises
:class:`RequestError` with the HTTP status and a message that says what was
wrong and what to do. The numbers come from the public library API only
(:meth:`ParametricHMM.synthesize`, :meth:`MovementRecognizer.recognize`,
:meth:`ParametricHMM.loglik_surface`), so a script gets the same numbers
from the API as from ``phmm synthesize``.
"""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import numpy as np

from ..datasets import MovementSet
from ..exceptions import OutOfRangeError
from ..io.model_files import load
from ..parametric.model import ParametricHMM
from ..recognition.recognizer import MovementRecognizer

__all__ = ["PLANE_MARGIN", "RequestError", "ViewerService", "load_models"]

PLANE_MARGIN = 0.1
"""The drawn setting plane extends the exemplars' bounding box by this fraction per side."""

SURFACE_POINTS = 24
"""Log-likelihood surface samples along the longer axis of the plane."""


class RequestError(ValueError):
    """A request the API refuses: ``status`` is the HTTP status, the message says what to do."""

    def __init__(self, message: str, status: int = 400):
        super().__init__(message)
        self.status = status


def load_models(paths) -> dict[str, ParametricHMM]:
    """Model files named by their stem (``point.phmm`` is ``"point"``), in the order given.

    Raises
    ------
    ValueError
        For a file that is not a ParametricHMM, two files of one name, or
        models of different frame dimensions.
    """
    models: dict[str, ParametricHMM] = {}
    for path in map(Path, paths):
        name = path.stem
        if name in models:
            raise ValueError(
                f"two model files are named {name!r} ({path}); the file name is the movement "
                "type, so rename one."
            )
        models[name] = load(path, kind=ParametricHMM)
    if not models:
        raise ValueError("give at least one model file (phmm train writes them).")
    return models


# --------------------------------------------------------------------------
# Request parsing
# --------------------------------------------------------------------------


def _reject_constant(name):
    raise RequestError(
        f"{name} is not a JSON number; send finite numbers only (fill tracking gaps first).",
        422,
    )


def parse_json(body: bytes):
    """Decode a request body as strict JSON (NaN and Infinity refused)."""
    try:
        return json.loads(body, parse_constant=_reject_constant)
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise RequestError(
            f"the request body is not valid JSON ({error}); send an object such as "
            '{"frames": [[...], ...], "rate": 60}.'
        ) from None


def parse_numbers(
    text: str | None, name: str, n_values: int, example: str, *, free: bool = False
) -> np.ndarray:
    """A comma-separated list of exactly ``n_values`` finite numbers.

    With ``free``, ``nan`` marks a coordinate left free (a start or goal
    frame constrains only its other coordinates).
    """
    if text is None or not text.strip():
        raise RequestError(f"{name} is missing; give {n_values} comma-separated numbers: {example}")
    try:
        values = np.array([float(value) for value in text.split(",")])
    except ValueError:
        raise RequestError(
            f"{name} must be comma-separated numbers such as {example}, got {text!r}."
        ) from None
    if np.any(np.isinf(values)) or (not free and np.any(np.isnan(values))):
        kind = "finite numbers or nan where free" if free else "finite numbers"
        raise RequestError(f"{name} must be {kind}, got {text!r}.", 422)
    if len(values) != n_values:
        raise RequestError(
            f"{name} has {len(values)} numbers but this model needs {n_values}: {example}", 422
        )
    return values


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def parse_frames(frames, n_dims: int, min_frames: int) -> np.ndarray:
    """A JSON list of frames, each a list of ``n_dims`` finite numbers, as an array."""
    if not isinstance(frames, list):
        raise RequestError(
            f'"frames" must be a list of frames, each a list of {n_dims} numbers, '
            f"got {type(frames).__name__}.",
            422,
        )
    if len(frames) < min_frames:
        raise RequestError(
            f"the movement has {len(frames)} frames, too few to recognize: send at least "
            f"{min_frames} (one per model state), the whole movement from rest to rest.",
            422,
        )
    for k, frame in enumerate(frames):
        if not isinstance(frame, list) or len(frame) != n_dims:
            got = f"{len(frame)} values" if isinstance(frame, list) else type(frame).__name__
            raise RequestError(
                f"frame {k} has {got}; every frame needs {n_dims} numbers (x, y, z of each "
                "point, in the models' point order).",
                422,
            )
        if not all(map(_is_number, frame)):
            column = next(c for c, value in enumerate(frame) if not _is_number(value))
            raise RequestError(
                f"frame {k}, column {column} is {json.dumps(frame[column])}, not a number; "
                "send finite numbers only (fill tracking gaps first).",
                422,
            )
    X = np.array(frames, dtype=float)
    if not np.all(np.isfinite(X)):
        raise RequestError("the frames hold a number too large for a float; send metres.", 422)
    return X


def parse_rate(rate) -> float | None:
    """An optional positive frame rate in Hz."""
    if rate is None:
        return None
    if not _is_number(rate) or not rate > 0 or not math.isfinite(rate):
        raise RequestError(
            f'"rate" must be a positive number of frames per second, got {json.dumps(rate)}.',
            422,
        )
    return float(rate)


# --------------------------------------------------------------------------
# The service
# --------------------------------------------------------------------------


def _settings_range(settings):
    lower, upper = settings.min(axis=0), settings.max(axis=0)
    margin = PLANE_MARGIN * (upper - lower)
    return lower, upper, lower - margin, upper + margin


class ViewerService:
    """The models and recordings a viewer serves, and what the API computes from them.

    Parameters
    ----------
    models : dict of str -> ParametricHMM
        One trained model per movement type; all of one frame dimension.
    recordings : MovementSet, optional
        Movements the page can pick and recognize.
    observation_noise : float
        Tracker noise per coordinate assumed by the recognizer (data units).
    """

    def __init__(
        self,
        models: dict[str, ParametricHMM],
        recordings: MovementSet | None = None,
        *,
        observation_noise: float = 0.0,
    ):
        for name, model in models.items():
            if not isinstance(model, ParametricHMM):
                raise TypeError(
                    f"model {name!r} is a {type(model).__name__}; the viewer needs a "
                    "ParametricHMM (a setting to synthesize at)."
                )
        self.recognizer = MovementRecognizer(dict(models), observation_noise=observation_noise)
        self.models = self.recognizer.models
        if recordings is not None and recordings.n_dims != self.recognizer.n_dims:
            raise ValueError(
                f"the recordings have {recordings.n_dims} columns per frame but the models "
                f"{self.recognizer.n_dims}; give recordings of the same points."
            )
        self.recordings = recordings
        self.min_frames = max(model.n_states for model in self.models.values())
        # The models cache factors per setting; one request computes at a time.
        self._lock = threading.Lock()

    def model(self, name: str | None) -> ParametricHMM:
        if name is None:
            raise RequestError(
                f"model is missing; add model=NAME, one of {', '.join(map(repr, self.models))}."
            )
        if name not in self.models:
            raise RequestError(
                f"unknown model {name!r}; the models are {', '.join(map(repr, self.models))} "
                "(GET /api/models lists them).",
                404,
            )
        return self.models[name]

    def describe(self) -> dict:
        """Every model's name, setting dimension and range, point names and rate."""
        described = []
        for name, model in self.models.items():
            settings = model.exemplar_settings_
            lower, upper, plane_lower, plane_upper = _settings_range(settings)
            described.append(
                {
                    "name": name,
                    "n_parameters": model.n_setting_dims,
                    "n_dims": model.n_dims,
                    "range": {"lower": lower.tolist(), "upper": upper.tolist()},
                    "plane": {"lower": plane_lower.tolist(), "upper": plane_upper.tolist()},
                    "exemplar_settings": settings.tolist(),
                    "point_names": list(model.point_names_ or []),
                    "rate": model.rate_,
                    "layout": type(model.layout_).__name__,
                }
            )
        return {"models": described}

    def synthesize(
        self, name: str | None, p: str | None, *, start=None, goal=None, clip=False
    ) -> dict:
        """The movement of model ``name`` at setting ``p`` and its standard deviation.

        ``start`` and ``goal`` (comma-separated frames, ``nan`` where free)
        make it pass exactly through its first and last frame
        (:meth:`ParametricHMM.synthesize` conditions on them).
        """
        model = self.model(name)
        d = model.n_setting_dims
        example = "p=" + ",".join(f"{v:g}" for v in model.exemplar_settings_[0])
        setting = parse_numbers(p, "p", d, example)
        kwargs = {}
        for key, text in (("start", start), ("goal", goal)):
            if text is not None:
                frame = f"x,y,z of each point in order ({model.n_dims} values, nan where free)"
                kwargs[key] = parse_numbers(text, key, model.n_dims, frame, free=True)
        with self._lock:
            used, clipped = setting, False
            try:
                frames, std = model.synthesize(setting, return_std=True, **kwargs)
            except OutOfRangeError as error:
                if not clip:
                    raise RequestError(
                        f"{error} In this API: pick a setting inside, or add &clip=1.", 422
                    ) from None
                used, clipped = model.interpolation(setting, clip=True).setting, True
                frames, std = model.synthesize(used, return_std=True, **kwargs)
            except ValueError as error:  # the library's own message says what to change
                raise RequestError(str(error), 422) from None
        return {
            "model": name,
            "setting": used.tolist(),
            "clipped": clipped,
            "rate": model.rate_,
            "frames": frames,
            "std": std,
        }

    def list_recordings(self) -> dict:
        """A short description of every recording."""
        if self.recordings is None:
            return {"recordings": []}
        rates = np.broadcast_to(self.recordings.rate, (len(self.recordings),))
        return {
            "recordings": [
                {
                    "index": k,
                    "label": label,
                    "setting": np.asarray(setting).tolist(),
                    "n_frames": len(X),
                    "rate": float(rate),
                }
                for k, (X, label, setting, rate) in enumerate(
                    zip(
                        self.recordings.sequences,
                        self.recordings.labels,
                        self.recordings.settings,
                        rates,
                        strict=True,
                    )
                )
            ]
        }

    def recording(self, index: str) -> dict:
        """One recording's frames, rate, label and setting."""
        n = 0 if self.recordings is None else len(self.recordings)
        if not index.isdigit() or int(index) >= n:
            hint = "start the viewer with --data FILE.npz" if n == 0 else f"0 to {n - 1}"
            raise RequestError(f"no recording {index!r}: {hint}.", 404)
        entry = self.list_recordings()["recordings"][int(index)]
        entry["frames"] = self.recordings.sequences[int(index)].tolist()
        return entry

    def recognize(self, body) -> dict:
        """Type, setting and probabilities of a movement, and the likelihood surface."""
        if not isinstance(body, dict) or "frames" not in body:
            raise RequestError(
                'send a JSON object {"frames": [[...], ...], "rate": 60}, one list of '
                f"{self.recognizer.n_dims} numbers per frame.",
                422,
            )
        X = parse_frames(body["frames"], self.recognizer.n_dims, self.min_frames)
        rate = parse_rate(body.get("rate"))
        with self._lock:
            try:
                result = self.recognizer.recognize(X)
            except ValueError as error:
                raise RequestError(str(error), 422) from None
            surface = self._surface(X, result)
        return {
            "label": result.label,
            "setting": None if result.setting is None else result.setting.tolist(),
            "probabilities": result.probabilities,
            "log_likelihoods": {
                k: v if math.isfinite(v) else None for k, v in result.log_likelihoods.items()
            },
            "settings": {k: v.tolist() for k, v in result.settings.items()},
            "n_frames": len(X),
            "duration": None if rate is None else len(X) / rate,
            "surface": surface,
        }

    def _surface(self, X, result) -> dict | None:
        """``log P(X | model_at(p))`` of the recognized type over its plane.

        A setting with more than two coordinates is cut through the estimate
        at its third coordinate, as the page shows it (a plane and a slider).
        """
        if result.label is None:
            return None
        model = self.models[result.label]
        _, _, lower, upper = _settings_range(model.exemplar_settings_)
        shown = min(2, model.n_setting_dims)
        extent = upper[:shown] - lower[:shown]
        counts = np.maximum(2, np.round(SURFACE_POINTS * extent / extent.max())).astype(int)
        axes = [np.linspace(lower[k], upper[k], counts[k]) for k in range(shown)]
        mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        settings = np.broadcast_to(result.setting, (*mesh.shape[:-1], model.n_setting_dims)).copy()
        settings[..., :shown] = mesh
        values = model.loglik_surface(
            X, settings, observation_noise=self.recognizer.observation_noise
        )
        return {
            "model": result.label,
            "axes": [axis.tolist() for axis in axes],
            "fixed": result.setting[shown:].tolist(),
            "log_likelihood": np.where(np.isfinite(values), values, None).tolist(),
        }
