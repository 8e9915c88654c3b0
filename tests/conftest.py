"""Shared fixtures: a small synthetic parametric movement family with known structure."""

import os
from pathlib import Path

import numpy as np
import pytest

import parametric_hmm as ph


def real_capture(variable: str, folder: str) -> Path:
    """Where a real capture is kept: ``$variable``, else ``shared/data/<folder>`` beside
    the checkout. The tests that read it skip when it is absent (DEVELOPERS.md)."""
    beside = Path(__file__).resolve().parents[2] / "shared" / "data" / folder
    return Path(os.environ.get(variable, beside))


POINTING = real_capture("PARAMETRIC_HMM_POINTING", "vr-pointing")
GRASPING = real_capture("PARAMETRIC_HMM_RTG", "rtg")

GRID = np.array([[x, y] for x in (0.0, 0.4, 0.8) for y in (0.2, 0.35, 0.5)])


def reach(p, n_frames=100, noise=0.01, rng=None, kind="point"):
    """A rest-to-rest reach of one 3-D point toward table position p (metres).

    ``kind="grasp"`` lowers the hand onto the table; ``"point"`` stays 20 cm above.
    """
    t = np.linspace(0.0, 1.0, n_frames)
    profile = np.sin(np.pi * t) ** 2  # out and back, zero velocity at both ends
    height = 0.0 if kind == "grasp" else 0.2
    path = np.column_stack([p[0] * profile, p[1] * profile, 0.4 - (0.4 - height) * profile])
    if noise:
        rng = np.random.default_rng(0) if rng is None else rng
        path = path + rng.normal(0.0, noise, path.shape)
    return path


def training_set(kind="point", repetitions=8, seed=0, settings=GRID):
    rng = np.random.default_rng(seed)
    sequences, parameters = [], []
    for p in settings:
        for _ in range(repetitions):
            sequences.append(reach(p, rng=rng, kind=kind))
            parameters.append(p)
    return sequences, np.array(parameters)


def toy_model(kind="point", covariance_type="full", seed=0):
    """3x3 ParametricHMM (10 states, 8..12 frames) of the toy reach of one kind."""
    sequences, parameters = training_set(kind, seed=seed)
    model = ph.ParametricHMM(
        n_states=10,
        min_duration=8,
        max_duration=12,
        n_samples=None,
        covariance_type=covariance_type,
    )
    return model.fit(sequences, parameters)


@pytest.fixture(scope="session")
def toy_point_model():
    return toy_model("point")


@pytest.fixture(scope="session")
def toy_grasp_model():
    return toy_model("grasp", seed=1)


def pytest_collection_modifyitems(items):
    """Tests that use the PHMMs trained on the full paper protocol are slow."""
    for item in items:
        if "paper_models" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def paper_data():
    """The built-in simulated paper protocol (train 3x3 x 10, test 5x7 x 4, both kinds)."""
    return ph.datasets.paper_protocol(seed=0)


@pytest.fixture(scope="session")
def paper_models(paper_data):
    """Default 3x3 ParametricHMMs for pointing and grasping on the paper protocol."""
    from parametric_hmm.experiments.training import fit_per_type

    return fit_per_type(paper_data["train"], ("point", "grasp"))
