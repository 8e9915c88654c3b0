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


def _reach_to_height(p, rng, n_frames=60):
    """One 3-D point from rest at (0, 0, 0.4) out to (x, y, h) and back; p = (x, y, h), metres."""
    profile = np.sin(np.pi * np.linspace(0.0, 1.0, n_frames)) ** 2
    path = np.column_stack([p[0] * profile, p[1] * profile, 0.4 - (0.4 - p[2]) * profile])
    return path + rng.normal(0.0, 0.005, path.shape)


@functools.lru_cache(maxsize=1)
def three_setting_model():
    """A ParametricHMM of one point with 3-D settings (x, y, height) on a 2x2x2 grid."""
    rng = np.random.default_rng(3)
    grid = [(x, y, h) for x in (0.0, 0.4) for y in (0.2, 0.5) for h in (0.1, 0.3)]
    settings = np.repeat(np.array(grid), 3, axis=0)
    sequences = [_reach_to_height(p, rng) for p in settings]
    return ph.ParametricHMM(n_states=10, n_samples=50).fit(sequences, settings, rate=60.0)
