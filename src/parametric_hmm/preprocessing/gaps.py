"""Marker gaps: find the frames where a tracked point is missing and fill short ones.

Motion capture loses a marker when the cameras cannot see it (occlusion).
Files mark such frames with NaN, or (many Vicon exports) with zeros. Short
gaps are filled by a cubic smoothing spline through the point's valid frames
(smoothing chosen by generalised cross-validation, so measurement noise next
to a gap does not swing the fill); a gap longer than the limit cannot be
filled honestly and raises an error that names the file, the point and the
frames. The loaders and the streaming recognizer (dropped tracker frames,
filled linearly as they arrive) use this one implementation.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["fill_frames", "fill_gaps", "missing_frames"]


def missing_frames(X, n_points: int, *, zero_is_gap: bool = False) -> np.ndarray:
    """Which point is missing in which frame.

    Parameters
    ----------
    X : array-like of shape (n_frames, n_axes * n_points)
        Stacked point coordinates.
    n_points : int
        Number of points; each has ``n_axes`` consecutive columns.
    zero_is_gap : bool, default False
        Also count a point whose coordinates are all exactly 0 as missing.

    Returns
    -------
    ndarray of bool, shape (n_frames, n_points)
        True where a coordinate is NaN (or all are zero).
    """
    X = np.asarray(X, dtype=float)
    points = X.reshape(len(X), n_points, -1)
    missing = np.any(np.isnan(points), axis=2)
    if zero_is_gap:
        missing |= np.all(points == 0.0, axis=2)
    return missing


def fill_gaps(
    X,
    *,
    rate: float | None = None,
    max_gap: float | None = 0.2,
    point_names=None,
    zero_is_gap: bool = False,
    method: str = "spline",
    source: str = "the sequence",
) -> np.ndarray:
    """Fill short marker gaps by a curve through each point's valid frames.

    A gap is a run of consecutive frames in which a point is missing (see
    :func:`missing_frames`). Interior gaps are filled coordinate by
    coordinate by the cubic smoothing spline of the point's valid frames
    whose smoothing generalised cross-validation picks
    (:func:`scipy.interpolate.make_smoothing_spline`; with fewer than 5 valid
    frames the interpolating cubic spline); valid frames are never changed.
    A gap at the start or end (no valid frame on one side) holds the nearest
    valid position, since the arm rests there. ``method="linear"`` joins the
    valid frames by straight lines instead (cheap, for a live stream). On the simulator's movements
    with 1 mm marker noise a 5-frame gap (83 ms at 60 Hz) is restored to
    1-2 mm while the hand holds still and to 3 mm (median; 8 mm at worst) at
    the wrist's peak speed; the fast-turning fingertip comes out worse
    (6 mm median at peak speed), and errors grow quickly with the gap length.

    Parameters
    ----------
    X : array-like of shape (n_frames, n_axes * n_points)
        Stacked point coordinates, NaN (or zero) where missing.
    rate : float
        Frame rate, Hz (needed with a ``max_gap``).
    max_gap : float or None, default 0.2
        Longest fillable gap, seconds (``round(max_gap * rate)`` frames):
        over 0.2 s a reaching hand moves too far for a spline to guess.
        0 allows no gaps at all, ``None`` any gap.
    point_names : sequence of str, optional
        Names for the error messages; their number fixes the number of
        points. Default: one point per 3 columns.
    zero_is_gap : bool, default False
        Treat all-zero points as missing too.
    method : {"spline", "linear"}, default "spline"
        The smoothing cubic spline, or straight lines between valid frames.
    source : str
        What the data are, for error messages (a file name).

    Returns
    -------
    ndarray of shape (n_frames, n_axes * n_points)
        A copy with every gap filled.

    Raises
    ------
    ValueError
        If a gap is longer than ``max_gap``, a point is never seen, or the
        arguments are malformed.
    """
    X = np.array(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"X must have shape (n_frames, n_dims) (got {X.shape})")
    if max_gap is not None or rate is not None:
        if not isinstance(rate, numbers.Real) or not np.isfinite(rate) or rate <= 0:
            raise ValueError(f"rate must be a positive frame rate in Hz (got {rate!r})")
    if max_gap is not None and (
        not isinstance(max_gap, numbers.Real) or not np.isfinite(max_gap) or max_gap < 0
    ):
        raise ValueError(f"max_gap must be a duration >= 0 in seconds, or None (got {max_gap!r})")
    if method not in _CURVES:
        raise ValueError(f"method must be one of {', '.join(_CURVES)} (got {method!r})")
    names = _names(point_names, X.shape[1])
    n_axes = X.shape[1] // len(names)
    if np.any(np.isinf(X)):
        raise ValueError(f"{source} has infinite coordinates; mark missing values with NaN")
    missing = missing_frames(X, len(names), zero_is_gap=zero_is_gap)
    limit = len(X) if max_gap is None else round(max_gap * rate)
    for k, name in enumerate(names):
        gone = missing[:, k]
        if not gone.any():
            continue
        if gone.all():
            raise ValueError(f"{source}: marker {name!r} is missing in every frame")
        for first, last in _runs(gone):
            length = last - first + 1
            if length > limit:
                raise ValueError(
                    f"{source}: marker {name!r} is missing in frames {first}-{last} "
                    f"({length} frames, {length / rate:.3f} s), longer than "
                    f"max_gap={max_gap} s ({limit} frames); raise max_gap or cut the trial"
                )
        columns = slice(n_axes * k, n_axes * (k + 1))
        X[:, columns] = fill_frames(X[:, columns], gone, method=method)
    return X


def fill_frames(X: np.ndarray, gone: np.ndarray, *, method: str = "spline") -> np.ndarray:
    """Rows of X where ``gone`` is True refilled from the others: the core of :func:`fill_gaps`.

    No validation: ``X`` (n_frames, n_cols) float, ``gone`` (n_frames,)
    bool with at least one False row. Interior rows follow the curve
    through the other rows; rows before the first or after the last kept
    row hold it. The streaming recognizer calls it on whole dropped frames.

    Returns
    -------
    ndarray of shape (n_frames, n_cols), a copy
    """
    X = np.array(X, dtype=float)
    frames = np.arange(len(X))
    seen = frames[~gone]
    inside = gone & (frames > seen[0]) & (frames < seen[-1])
    if inside.any():
        X[inside] = _CURVES[method](seen, X[seen])(frames[inside])
    X[: seen[0]] = X[seen[0]]
    X[seen[-1] + 1 :] = X[seen[-1]]
    return X


def _spline(t: np.ndarray, values: np.ndarray):
    """Smoothing spline (GCV) of values (n, n_axes) over frames t, or interpolating if few."""
    # Imported here: scipy.interpolate is slow to import and only gap filling needs it
    # (worker processes, which import the library first, start sooner without it).
    from scipy.interpolate import CubicSpline, make_smoothing_spline

    if len(t) < 5:
        return CubicSpline(t, values, axis=0)
    splines = [make_smoothing_spline(t, values[:, k]) for k in range(values.shape[1])]
    return lambda query: np.column_stack([spline(query) for spline in splines])


def _line(t: np.ndarray, values: np.ndarray):
    """Straight lines through values (n, n_axes) over increasing frames t.

    All columns at once, by ``np.interp``'s formula (slope times the offset
    from the segment's left end), for query frames strictly inside t.
    """

    def line(query):
        right = np.searchsorted(t, query)
        left = right - 1
        slope = (values[right] - values[left]) / (t[right] - t[left])[:, None]
        return slope * (query - t[left])[:, None] + values[left]

    return line


_CURVES = {"spline": _spline, "linear": _line}


def _names(point_names, n_dims: int) -> list[str]:
    if point_names is None:
        if n_dims % 3:
            raise ValueError(f"cannot split {n_dims} columns into 3-D points; pass point_names")
        return [f"p{k}" for k in range(n_dims // 3)]
    names = [str(name) for name in point_names]
    if not names or n_dims % len(names):
        raise ValueError(f"{n_dims} columns do not split evenly over the points {names}")
    return names


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) frame of every run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))
