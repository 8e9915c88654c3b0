"""A :class:`~parametric_hmm.datasets.MovementSet` as one ``.npz`` archive of plain arrays.

The archive holds a format marker and version, every sequence stacked into
one ``data`` array with their ``lengths``, and the labels, settings, rates,
point names, coordinates per point, extra column names, units, subjects and
JSON metadata; nothing is pickled.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["FORMAT", "FORMAT_VERSION", "read_set", "write_set"]

FORMAT = "parametric-hmm/MovementSet"
"""The marker that tells a saved set from other ``.npz`` files."""

FORMAT_VERSION = 2
"""The newest archive layout this library writes and reads.

Version 2 added ``point_dim``, ``column_names`` and ``units``; a version 1
file has no extra columns, so its points split its columns evenly, and its
units are those its metadata recorded.
"""


def write_set(movements, path) -> Path:
    """Write ``movements`` to ``path`` exactly as given; returns the path."""
    path = Path(path)
    with path.open("wb") as stream:
        np.savez_compressed(
            stream,
            format=np.array(FORMAT),
            format_version=np.array(FORMAT_VERSION),
            data=np.concatenate(movements.sequences),
            lengths=movements.lengths,
            labels=np.array(movements.labels, dtype=str),
            parameters=movements.settings,  # the file format keeps its key
            rates=movements.rates,
            point_names=np.array(movements.point_names, dtype=str),
            point_dim=np.array(movements.point_dim),
            column_names=np.array(movements.column_names, dtype=str),
            units=np.array(movements.units),
            subjects=np.array(movements.subjects, dtype=str),
            metadata=np.array(json.dumps(movements.metadata)),
        )
    return path


def read_set(path) -> dict:
    """The constructor arguments of the set saved in ``path``, as keywords.

    Raises
    ------
    ValueError
        If the file is not a MovementSet archive or has a newer format.
    """
    with np.load(Path(path), allow_pickle=False) as archive:
        if "format" not in archive.files or str(archive["format"]) != FORMAT:
            raise ValueError(
                f"{path} is not a MovementSet file (no '{FORMAT}' marker); "
                "to read plain arrays use parametric_hmm.datasets.load_numpy"
            )
        version = int(archive["format_version"])
        if version > FORMAT_VERSION:
            raise ValueError(
                f"{path} has MovementSet format version {version}, newer than this "
                f"library reads ({FORMAT_VERSION}); upgrade parametric-hmm"
            )
        boundaries = np.cumsum(archive["lengths"])[:-1]
        point_names = [str(name) for name in archive["point_names"]]
        metadata = json.loads(str(archive["metadata"]))
        if version == 1:
            layout = {
                "point_dim": archive["data"].shape[1] // len(point_names),
                "units": metadata["units"] if isinstance(metadata.get("units"), str) else "",
            }
        else:
            layout = {
                "point_dim": int(archive["point_dim"]),
                "column_names": [str(name) for name in archive["column_names"]],
                "units": str(archive["units"]),
            }
        return {
            "sequences": np.split(archive["data"], boundaries),
            "labels": [str(name) for name in archive["labels"]],
            "settings": archive["parameters"],
            "rate": archive["rates"],
            "point_names": point_names,
            **layout,
            "subjects": [str(name) for name in archive["subjects"]],
            "metadata": metadata,
        }
