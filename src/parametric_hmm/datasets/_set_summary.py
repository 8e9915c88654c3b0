"""The text of :meth:`MovementSet.summary` and ``repr``: counts, plurals, rates."""

from __future__ import annotations

import numpy as np

from ..preprocessing.settings import group_settings

__all__ = ["counts", "format_rate", "summary_lines"]


def summary_lines(movements) -> list[str]:
    """A few lines describing a set: sizes, types, settings, rate, lengths, metadata."""
    lengths = movements.lengths
    durations = movements.durations
    points = movements.point_names
    lines = [
        f"{plural(len(movements), 'sequence')}, {movements.n_dims} dimensions "
        f"({len(points)} points x {movements.point_dim}: {', '.join(points)}"
        + "".join(f", {name}" for name in movements.column_names)
        + ")",
        f"units: {movements.units or 'not stated'}",
        f"rate: {format_rate(movements.rates)} Hz",
        f"frames per sequence: {lengths.min()}-{lengths.max()} (mean {lengths.mean():.1f}); "
        f"duration {durations.min():.2f}-{durations.max():.2f} s",
    ]
    for label, count in counts(movements.labels).items():
        mask = np.array([name == label for name in movements.labels])
        settings = group_settings(movements.settings[mask], tol=0.0).settings
        line = f"label {label!r}: {plural(count, 'sequence')} at {plural(len(settings), 'setting')}"
        if settings.shape[1]:
            low, high = settings.min(axis=0), settings.max(axis=0)
            line += ", range " + " x ".join(
                f"[{a:.3g}, {b:.3g}]" for a, b in zip(low, high, strict=True)
            )
        lines.append(line)
    subjects = sorted(set(movements.subjects) - {""})
    if subjects:
        lines.append(f"subjects: {', '.join(subjects)}")
    for key, value in movements.metadata.items():
        lines.append(f"{key}: {value}")
    return lines


def counts(values) -> dict[str, int]:
    """How often each value occurs, in order of first occurrence."""
    found: dict[str, int] = {}
    for value in values:
        found[value] = found.get(value, 0) + 1
    return found


def plural(count: int, noun: str) -> str:
    """``"1 sequence"``, ``"2 sequences"``."""
    return f"{count} {noun}" + ("" if count == 1 else "s")


def format_rate(rates: np.ndarray) -> str:
    """One rate (``"60"``) or the range of several (``"50-60"``), Hz."""
    if np.all(rates == rates[0]):
        return f"{rates[0]:g}"
    return f"{rates.min():g}-{rates.max():g}"
