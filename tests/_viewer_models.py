"""Small models of the table-top simulator for the viewer's tests (built once per session)."""

import functools

import numpy as np

import parametric_hmm as ph

POSITIONS = np.array([[x, y] for x in (-0.2, 0.15, 0.5) for y in (0.12, 0.25, 0.38)])
"""A 3x3 raster over the table region (metres)."""


@functools.lru_cache(maxsize=1)
def table_top_models():
    """Point and grasp ParametricHMMs (10 states, 2 repetitions per setting), and recordings.

    Returns ``(models, recordings)``: the recordings are one new movement of
    each type at a setting between the exemplars.
    """
    models = {}
    for seed, kind in enumerate(("point", "grasp")):
        train = ph.datasets.simulate_table_top(kind, POSITIONS, repetitions=2, seed=seed)
        models[kind] = ph.ParametricHMM(n_states=10, n_samples=50).fit(train)
    recordings = ph.datasets.simulate_table_top(
        "point", [[0.0, 0.3]], seed=10
    ) + ph.datasets.simulate_table_top("grasp", [[0.3, 0.2]], seed=11)
    return models, recordings
