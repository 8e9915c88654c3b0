"""Simulated recordings: table rasters, single movements and the paper's design."""

from __future__ import annotations

import numbers
from dataclasses import asdict

import numpy as np

from ..._validation import check_count
from ..movement_set import MovementSet
from .body import KINDS, POINT_NAMES, TABLE_REGION, HumanVariability, _body
from .kinematics import _state_points
from .motion import _simulate_one
from .poses import _rest_state

# ------------------------------------------------------------------ public API


def table_raster(n_depth: int, n_width: int, region=TABLE_REGION) -> np.ndarray:
    """Positions of a regular raster over the table region.

    Parameters
    ----------
    n_depth : int
        Number of rows across the depth (y), at least 2.
    n_width : int
        Number of columns across the width (x), at least 2.
    region : tuple of 4 float, default TABLE_REGION
        (x_min, x_max, y_min, y_max), metres.

    Returns
    -------
    ndarray of shape (n_depth * n_width, 2)
        Table-top (x, y) in metres, rows near to far, x fastest.

    Examples
    --------
    >>> table_raster(5, 7).shape   # the paper's test raster
    (35, 2)
    """
    for name, value in (("n_depth", n_depth), ("n_width", n_width)):
        check_count(value, name, minimum=2)
    x_min, x_max, y_min, y_max = (float(v) for v in region)
    xs = np.linspace(x_min, x_max, n_width)
    ys = np.linspace(y_min, y_max, n_depth)
    grid_y, grid_x = np.meshgrid(ys, xs, indexing="ij")
    return np.column_stack([grid_x.ravel(), grid_y.ravel()])


def rest_pose(height: float = 1.75) -> np.ndarray:
    """The nominal resting posture (arm hanging down) of a subject, shape (21,), metres.

    Points in the order of ``POINT_NAMES``, 3 columns each. Simulated
    movements start and end near this pose (see ``HumanVariability.rest_pose``).

    Parameters
    ----------
    height : float, default 1.75
        Body height of the subject, metres.

    Returns
    -------
    ndarray of shape (21,)
    """
    body = _body(_check_height(height))
    return _state_points(body, _rest_state(body, None, HumanVariability.none()))


def simulate_table_top(
    kind: str,
    positions,
    repetitions: int = 1,
    seed: int | np.random.SeedSequence = 0,
    rate: float = 60.0,
    *,
    marker_noise: float = 0.001,
    height: float = 1.75,
    variability: HumanVariability | None = None,
    subject: str = "sim",
) -> MovementSet:
    """Simulate pointing or grasping movements at table-top positions.

    Parameters
    ----------
    kind : {"point", "grasp"}
        Movement type.
    positions : array-like of shape (P, 2)
        Targets' table-top (x, y), metres (see ``TABLE_REGION``).
    repetitions : int, default 1
        Repetitions per position.
    seed : int or numpy.random.SeedSequence, default 0
        Same seed, same data. Each sequence gets its own stream, so a
        sequence does not change when other positions are added after it.
    rate : float, default 60.0
        Frame rate, Hz (the paper's Vicon rate), at least 10.
    marker_noise : float, default 0.001
        Standard deviation of i.i.d. Gaussian measurement noise on every
        coordinate, metres (Vicon's marker jitter is about 1 mm); 0 for
        exact kinematics.
    height : float, default 1.75
        Body height of the subject, metres (1.2 to 2.2); all segment lengths
        scale with it.
    variability : HumanVariability, optional
        Per-repetition variability; default ``HumanVariability()``.
    subject : str, default "sim"
        Recorded as every sequence's subject.

    Returns
    -------
    MovementSet
        ``P * repetitions`` sequences (position-major) of shape (T_k, 21),
        points ``POINT_NAMES``, metres; ``labels`` all ``kind``;
        ``parameters`` the nominal targets, shape (P * repetitions, 2). About
        1.8 to 2.8 s per movement.

    Raises
    ------
    ValueError
        For an unknown kind, malformed or unreachable positions, or invalid
        numbers.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS} (got {kind!r})")
    targets = _check_positions(positions)
    check_count(repetitions, "repetitions")
    if not isinstance(rate, numbers.Real) or not np.isfinite(rate) or rate < 10:
        raise ValueError(f"rate must be a frame rate of at least 10 Hz (got {rate!r})")
    if not isinstance(marker_noise, numbers.Real) or not marker_noise >= 0:
        raise ValueError(f"marker_noise must be >= 0 metres (got {marker_noise!r})")
    if not np.isfinite(marker_noise) or marker_noise > 0.1:
        raise ValueError(
            f"marker_noise is a standard deviation in metres, at most 0.1 (got {marker_noise!r})"
        )
    if variability is None:
        variability = HumanVariability()
    elif not isinstance(variability, HumanVariability):
        raise TypeError(
            f"variability must be a HumanVariability (got {type(variability).__name__})"
        )
    if not isinstance(subject, str):
        raise TypeError(f"subject must be a str (got {type(subject).__name__})")
    body = _body(_check_height(height))
    streams = np.random.SeedSequence(seed) if not isinstance(seed, np.random.SeedSequence) else seed
    children = streams.spawn(len(targets) * repetitions)
    sequences, parameters = [], []
    for p, target in enumerate(targets):
        for r in range(repetitions):
            rng = np.random.default_rng(children[p * repetitions + r])
            X = _simulate_one(kind, target, body, variability, float(rate), rng)
            if marker_noise > 0:
                X = X + rng.normal(0.0, marker_noise, X.shape)
            sequences.append(X)
            parameters.append(target)
    metadata = {
        "source": "simulate_table_top",
        "height": float(height),
        "marker_noise": float(marker_noise),
        "variability": asdict(variability),
    }
    if not isinstance(seed, np.random.SeedSequence):
        metadata["seed"] = int(seed)
    return MovementSet(
        sequences,
        [kind] * len(sequences),
        np.array(parameters),
        float(rate),
        point_names=POINT_NAMES,
        units="m",
        subjects=[subject] * len(sequences),
        metadata=metadata,
    )


def paper_protocol(
    seed: int = 0,
    *,
    rate: float = 60.0,
    marker_noise: float = 0.001,
    height: float = 1.75,
    variability: HumanVariability | None = None,
) -> dict[str, MovementSet]:
    """The paper's recording design on simulated data (docs/design.md §1.6).

    Training: a 3x3 raster over the table region, 10 repetitions per
    position and type. Testing: a 5x7 raster (5 rows across the 30 cm depth,
    7 across the 80 cm width) on the same extent, 4 repetitions. Both types,
    pointing then grasping: 180 training and 280 test movements.

    Parameters
    ----------
    seed : int, default 0
        The four parts (train/test x point/grasp) draw from independent
        streams derived from it.
    rate, marker_noise, height, variability
        As in :func:`simulate_table_top`.

    Returns
    -------
    dict
        ``{"train": MovementSet, "test": MovementSet}``.
    """
    if not isinstance(seed, numbers.Integral):
        raise TypeError(f"seed must be an int (got {type(seed).__name__})")
    design = {"train": (table_raster(3, 3), 10), "test": (table_raster(5, 7), 4)}
    streams = iter(np.random.SeedSequence(int(seed)).spawn(2 * len(KINDS)))
    protocol = {}
    for split, (positions, repetitions) in design.items():
        parts = [
            simulate_table_top(
                kind,
                positions,
                repetitions,
                next(streams),
                rate,
                marker_noise=marker_noise,
                height=height,
                variability=variability,
            )
            for kind in KINDS
        ]
        combined = MovementSet.concat(parts)
        metadata = combined.metadata | {"protocol": f"paper/{split}", "seed": int(seed)}
        protocol[split] = MovementSet(
            combined.sequences,
            combined.labels,
            combined.settings,
            combined.rate,
            point_names=combined.point_names,
            units=combined.units,
            subjects=combined.subjects,
            metadata=metadata,
        )
    return protocol


# ----------------------------------------------------------------- validation


def _check_positions(positions) -> np.ndarray:
    array = np.array(positions, dtype=float)
    if array.ndim == 1 and array.shape == (2,):
        raise ValueError(
            "positions must have shape (P, 2); for one position pass [[x, y]] (got shape (2,))"
        )
    if array.ndim != 2 or array.shape[1] != 2 or len(array) == 0:
        raise ValueError(
            f"positions must be table-top (x, y) pairs, shape (P, 2) (got {np.shape(positions)})"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError("positions must be finite")
    return array


def _check_height(height) -> float:
    if not isinstance(height, numbers.Real) or not 1.2 <= height <= 2.2:
        raise ValueError(f"height must be a body height in metres, 1.2 to 2.2 (got {height!r})")
    return float(height)
