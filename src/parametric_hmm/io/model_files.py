"""Versioned model files: :func:`save` and :func:`load`, no pickle.

A model file is one zip archive written by :func:`numpy.savez_compressed`:
plain numeric arrays plus ``header``, a 0-d string array holding JSON::

    {"format": "parametric-hmm/model", "format_version": 1,
     "library_version": "0.1.0", "kind": "ParametricHMM",
     "hyperparameters": {...every constructor argument...},
     "fitted": {...kind-specific facts: rate, point names, layout, ridge...},
     "features": {...the feature pipeline the model scores, if saved with one...}}

Arrays, by kind:

``LeftRightHMM``
    ``means`` (N, D), ``covars`` (shape by covariance type),
    ``duration_probs`` (N, max_duration), ``log_likelihood_history`` (I,),
    ``converged`` () bool.
``ParametricHMM``
    the global model's arrays prefixed ``global_``; the exemplar models'
    arrays stacked, prefixed ``exemplar_`` (``exemplar_means`` (E, N, D),
    ...; their histories concatenated with ``exemplar_history_lengths``
    (E,)); ``exemplar_settings`` (E, d) and ``exemplar_lengths`` (E,).
    Its fitted facts hold ``ridge``, the linear layout's slope penalty
    (``ridge_``, the value ``ridge="loo"`` chose); files written before it
    existed have none and load with ridge 0, the layout they were fitted with.

A model trained on features of the raw recordings is saved with its
:class:`~parametric_hmm.features.FeaturePipeline` (``save(model, path,
features=pipeline)``; :func:`load_features` reads it back, ``None`` from a
file without one, such as every file written before it existed).

Floats are stored as float64 arrays (or JSON numbers, which round-trip
exactly), so a loaded model scores and synthesizes bit for bit like the
saved one. Every archive member carries a CRC-32 that :func:`load` checks
before reading, so flipped bytes and truncation are detected.
"""

from __future__ import annotations

import inspect
import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from .._validation import check_nonnegative
from .._version import __version__
from ..exceptions import NotFittedError
from ..features import FeaturePipeline
from ..hmm.model import LeftRightHMM
from ..parametric.hyperparameters import check_ridge
from ..parametric.model import ParametricHMM

__all__ = ["FORMAT", "FORMAT_VERSION", "load", "load_features", "save"]

FORMAT = "parametric-hmm/model"
"""Marker in the header of every model file."""

FORMAT_VERSION = 1
"""Version of the file layout written by :func:`save`; :func:`load` reads up to it."""

_KINDS = {"LeftRightHMM": LeftRightHMM, "ParametricHMM": ParametricHMM}
_ZIP_MAGIC = b"PK\x03\x04"
_NPY_MAGIC = b"\x93NUMPY"


class _DamagedFile(Exception):
    """Internal: the archive is readable but its content is not a valid model."""


# --------------------------------------------------------------------------
# Hyperparameters <-> JSON
# --------------------------------------------------------------------------


def _hyperparameters(model):
    """Every constructor argument of the model, as JSON values."""
    names = [
        name
        for name, parameter in inspect.signature(type(model)).parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    ]
    return {name: _to_json(name, getattr(model, name)) for name in names}


def _to_json(name, value):
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        array = np.asarray(value)
        if array.dtype.kind in "iu":
            return array.tolist()
    if isinstance(value, np.random.Generator):
        return {"numpy_generator": value.bit_generator.state}
    raise TypeError(
        f"cannot store hyperparameter {name}={value!r} ({type(value).__name__}) without "
        "pickle: use a number, a string, an integer array or, for random_state, an int "
        "seed or a numpy Generator."
    )


def _from_json(value):
    if isinstance(value, list):
        return np.asarray(value, dtype=np.int64)
    if isinstance(value, dict) and "numpy_generator" in value:
        state = value["numpy_generator"]
        bit_generator = getattr(np.random, state["bit_generator"])()
        bit_generator.state = state
        return np.random.Generator(bit_generator)
    return value


def _construct(cls, hyperparameters, header):
    known = {
        name
        for name, parameter in inspect.signature(cls).parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    }
    unknown = sorted(set(hyperparameters) - known)
    if unknown:
        raise _DamagedFile(
            f"it sets hyperparameters {unknown} that this version of parametric-hmm does "
            f"not know (the file was written by version {header.get('library_version')}); "
            "upgrade parametric-hmm"
        )
    return cls(**{name: _from_json(value) for name, value in hyperparameters.items()})


# --------------------------------------------------------------------------
# Model <-> arrays
# --------------------------------------------------------------------------


def _hmm_arrays(model, prefix=""):
    return {
        f"{prefix}means": model.means_,
        f"{prefix}covars": model.covars_,
        f"{prefix}duration_probs": model.duration_probs_,
        f"{prefix}log_likelihood_history": np.asarray(model.log_likelihood_history_, dtype=float),
        f"{prefix}converged": np.asarray(bool(model.converged_)),
    }


def _set_hmm_parameters(template, means, covars, duration_probs, history, converged):
    """A fitted LeftRightHMM with the stored parameters and the hyperparameters of ``template``.

    Built by :meth:`LeftRightHMM.from_parameters`, which validates the
    parameters against the hyperparameters; the shapes are checked first so
    a damaged file says which array is wrong.
    """
    _, high = template.duration_bounds()
    means = np.array(means, dtype=float)
    if means.ndim != 2 or means.shape[0] != template.n_states:
        raise _DamagedFile(
            f"its means have shape {means.shape}, expected ({template.n_states}, n_dims)"
        )
    probs = np.array(duration_probs, dtype=float)
    if probs.ndim != 2 or probs.shape[0] != template.n_states or probs.shape[1] < high.max():
        raise _DamagedFile(
            f"its duration_probs have shape {probs.shape}, "
            f"expected ({template.n_states}, at least {high.max()})"
        )
    return LeftRightHMM.from_parameters(
        means,
        covars,
        probs,
        log_likelihood_history=history,
        converged=converged,
        **template.get_params(deep=False),
    )


def _encode(model):
    """(fitted facts for the header, arrays) of a fitted model."""
    if not hasattr(model, "means_" if isinstance(model, LeftRightHMM) else "exemplar_models_"):
        raise NotFittedError(
            f"this {type(model).__name__} is not trained yet: fit it before saving it."
        )
    if isinstance(model, LeftRightHMM):
        return {}, _hmm_arrays(model)
    exemplars = model.exemplar_models_
    histories = [np.asarray(m.log_likelihood_history_, dtype=float) for m in exemplars]
    arrays = _hmm_arrays(model.global_model_, "global_")
    arrays |= {
        "exemplar_means": np.stack([m.means_ for m in exemplars]),
        "exemplar_covars": np.stack([m.covars_ for m in exemplars]),
        "exemplar_duration_probs": np.stack([m.duration_probs_ for m in exemplars]),
        "exemplar_log_likelihood_history": np.concatenate(histories),
        "exemplar_history_lengths": np.array([len(h) for h in histories], dtype=np.int64),
        "exemplar_converged": np.array([bool(m.converged_) for m in exemplars]),
        "exemplar_settings": model.exemplar_settings_,
        "exemplar_lengths": model.exemplar_lengths_,
    }
    fitted = {
        "n_exemplars": len(exemplars),
        "rate": model.rate_,
        "point_names": model.point_names_,
        "layout": type(model.layout_).__name__,
        "ridge": model.ridge_,
    }
    return fitted, arrays


def _decode_hmm(header, archive):
    model = _construct(LeftRightHMM, header["hyperparameters"], header)
    return _set_hmm_parameters(
        model,
        archive["means"],
        archive["covars"],
        archive["duration_probs"],
        archive["log_likelihood_history"],
        archive["converged"],
    )


def _decode_parametric(header, archive):
    hyperparameters = _construct(ParametricHMM, header["hyperparameters"], header).get_params()
    base = ParametricHMM(**hyperparameters).base_model
    fitted = header["fitted"]
    global_model = _set_hmm_parameters(
        base(),
        archive["global_means"],
        archive["global_covars"],
        archive["global_duration_probs"],
        archive["global_log_likelihood_history"],
        archive["global_converged"],
    )
    settings = np.array(archive["exemplar_settings"], dtype=float)
    n_exemplars = int(fitted["n_exemplars"])
    lengths = archive["exemplar_history_lengths"]
    stacked = [
        archive[f"exemplar_{name}"] for name in ("means", "covars", "duration_probs", "converged")
    ]
    if len(settings) != n_exemplars or any(len(a) != n_exemplars for a in [lengths, *stacked]):
        raise _DamagedFile(f"its exemplar arrays do not all hold {n_exemplars} exemplars")
    histories = np.split(archive["exemplar_log_likelihood_history"], np.cumsum(lengths)[:-1])
    exemplars = [
        _set_hmm_parameters(base(), *(a[e] for a in stacked[:3]), histories[e], stacked[3][e])
        for e in range(n_exemplars)
    ]
    try:
        model = ParametricHMM.from_exemplars(
            global_model,
            exemplars,
            settings,
            np.array(archive["exemplar_lengths"], dtype=float),
            rate=fitted["rate"],
            point_names=fitted["point_names"],
            fitted_ridge=_fitted_ridge(hyperparameters["ridge"], fitted),
            **hyperparameters,
        )
    except ValueError as error:
        raise _DamagedFile(str(error).rstrip(".")) from None
    if type(model.layout_).__name__ != fitted["layout"]:
        raise _DamagedFile(
            f"its exemplar layout was saved as a {fitted['layout']} but rebuilds as a "
            f"{type(model.layout_).__name__}; load it with the library version that wrote it "
            f"({header.get('library_version')})"
        )
    return model


def _fitted_ridge(requested, fitted):
    """The stored ``ridge_``, checked; 0 in files written before it was stored."""
    try:
        ridge = check_nonnegative(fitted.get("ridge", 0.0), "ridge")
        requested = check_ridge(requested)
    except ValueError as error:
        raise _DamagedFile(f"its layout's {error}".rstrip(".")) from None
    if requested != "loo" and ridge != requested:
        raise _DamagedFile(
            f"its layout's ridge {ridge!r} differs from the ridge={requested!r} it was fitted with"
        )
    return ridge


_DECODERS = {"LeftRightHMM": _decode_hmm, "ParametricHMM": _decode_parametric}


# --------------------------------------------------------------------------
# Public functions
# --------------------------------------------------------------------------


def save(model, path, *, features: FeaturePipeline | None = None):
    """Write a fitted model to one file (a compressed ``.npz`` archive, no pickle).

    Parameters
    ----------
    model : LeftRightHMM or ParametricHMM
        A fitted model.
    path : str or path-like
        File to write, used exactly as given (no suffix is added; ``.phmm``
        is customary). The file is written to a temporary name first and
        renamed, so an interrupted save leaves no partial file behind.
    features : FeaturePipeline, optional
        The fitted pipeline whose features the model scores, stored as JSON
        in the header (read it with :func:`load_features`).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    TypeError
        If ``model`` is of another type, or a hyperparameter cannot be
        stored as JSON.
    ValueError
        If the model is not fitted.
    """
    if type(model) not in _KINDS.values():
        raise TypeError(
            f"save writes a LeftRightHMM or a ParametricHMM, got {type(model).__name__}."
        )
    fitted, arrays = _encode(model)
    if features is not None and not isinstance(features, FeaturePipeline):
        raise TypeError(f"features must be a FeaturePipeline, got {type(features).__name__}.")
    header = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "library_version": __version__,
        "kind": type(model).__name__,
        "hyperparameters": _hyperparameters(model),
        "fitted": fitted,
    }
    if features is not None:
        header["features"] = features.to_dict()
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with temporary.open("wb") as stream:
            np.savez_compressed(stream, header=np.array(json.dumps(header)), **arrays)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return path


def load(path, kind=None):
    """Read a model written by :func:`save`.

    Parameters
    ----------
    path : str or path-like
    kind : {LeftRightHMM, ParametricHMM}, optional
        The model class expected; a file holding the other kind is rejected.

    Returns
    -------
    LeftRightHMM or ParametricHMM
        Identical to the saved model: same parameters to the last bit, so
        the same scores and synthesized movements.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is not a parametric-hmm model (a text file, a plain
        ``.npz``, a MovementSet), is truncated or corrupt, was written in a
        newer format version, or holds another kind of model than ``kind``.
    """
    if kind is not None and kind not in _KINDS.values():
        raise TypeError(
            f"kind must be ph.LeftRightHMM or ph.ParametricHMM (or None), got {kind!r}."
        )
    data = Path(path).read_bytes()
    if not data.startswith(_ZIP_MAGIC):
        what = "a single NumPy array (.npy)" if data.startswith(_NPY_MAGIC) else "not an archive"
        raise ValueError(
            f"{path} is not a parametric-hmm model file ({what}); model files are written "
            "by ph.save(model, path)."
        )
    _check_archive(path, data)
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        header = _read_header(path, archive)
        if kind is not None and header["kind"] != kind.__name__:
            raise ValueError(
                f"{path} holds a {header['kind']}, not a {kind.__name__}; load it with "
                f"kind=ph.{header['kind']} (or without kind)."
            )
        try:
            return _DECODERS[header["kind"]](header, archive)
        except (_DamagedFile, KeyError, ValueError, TypeError) as error:
            reason = (
                f"an array is missing ({error.args[0]})"
                if isinstance(error, KeyError)
                else str(error)
            )
            raise ValueError(
                f"{path} is a damaged {header['kind']} file: {reason}; save the model again."
            ) from error


def load_features(path) -> FeaturePipeline | None:
    """The feature pipeline saved with a model (``save(..., features=)``), or ``None``.

    Raises
    ------
    ValueError
        If the file is not an intact model file, or its pipeline is damaged.
    """
    data = Path(path).read_bytes()
    if not data.startswith(_ZIP_MAGIC):
        raise ValueError(f"{path} is not a parametric-hmm model file; see ph.save.")
    _check_archive(path, data)
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        stored = _read_header(path, archive).get("features")
    if stored is None:
        return None
    try:
        return FeaturePipeline.from_dict(stored)
    except (ValueError, TypeError) as error:
        raise ValueError(f"{path} holds a damaged feature pipeline: {error}") from error


def _check_archive(path, data):
    """Raise ValueError unless every member of the zip archive is intact (CRC-32)."""
    damaged = (
        f"{path} is truncated or corrupt (its zip archive {{}}); the file was damaged after "
        "ph.save wrote it: save the model again or restore a copy."
    )
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            bad = archive.testzip()
    # Damaged bytes surface as many exception types (BadZipFile, zlib.error,
    # EOFError, NotImplementedError for a garbled compression method,
    # RuntimeError for a garbled encryption flag...): all mean the same here.
    except Exception as error:
        raise ValueError(damaged.format(f"cannot be read: {error}")) from error
    if bad is not None:
        raise ValueError(damaged.format(f"member {bad!r} fails its CRC-32 check"))


def _read_header(path, archive):
    if "header" not in archive.files:
        if "format" in archive.files and archive["format"].dtype.kind == "U":
            marker = str(archive["format"])
            if marker == "parametric-hmm/MovementSet":
                raise ValueError(
                    f"{path} is a MovementSet file, not a model; read it with "
                    "ph.datasets.MovementSet.load(path)."
                )
        raise ValueError(
            f"{path} is an .npz archive but not a parametric-hmm model file (no 'header'; "
            f"it holds {sorted(archive.files)[:8]}); model files are written by "
            "ph.save(model, path)."
        )
    stored = archive["header"]
    try:
        header = json.loads(str(stored)) if stored.dtype.kind == "U" else None
    except json.JSONDecodeError:
        header = None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ValueError(
            f"{path} is an .npz archive but not a parametric-hmm model file (its header "
            f"lacks the '{FORMAT}' marker); model files are written by ph.save(model, path)."
        )
    version = header.get("format_version")
    if not isinstance(version, int) or version < 1:
        raise ValueError(f"{path} has an invalid format_version {version!r}; save the model again.")
    if version > FORMAT_VERSION:
        raise ValueError(
            f"{path} has model format version {version} (written by parametric-hmm "
            f"{header.get('library_version')}), newer than this library reads "
            f"({FORMAT_VERSION}); upgrade parametric-hmm."
        )
    if header.get("kind") not in _KINDS:
        raise ValueError(
            f"{path} holds an unknown model kind {header.get('kind')!r}; this version of "
            f"parametric-hmm reads {sorted(_KINDS)}: upgrade parametric-hmm."
        )
    return header
