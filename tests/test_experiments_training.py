"""The helpers the experiments share: one PHMM per movement type, and stage timing."""

from types import SimpleNamespace

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.datasets import simulate_table_top, table_raster
from parametric_hmm.experiments import timing
from parametric_hmm.experiments.timing import Stopwatch
from parametric_hmm.experiments.training import fit_per_type

SMALL = {"n_states": 6, "min_duration": 3, "max_duration": 6, "n_samples": 30}


@pytest.fixture(scope="module")
def movements():
    corners = table_raster(2, 2)
    grasp = simulate_table_top("grasp", corners, repetitions=2, seed=1)
    return grasp + simulate_table_top("point", corners, repetitions=2, seed=2)


def test_fit_per_type_fits_each_label_as_a_separate_fit_would(movements):
    models = fit_per_type(movements, **SMALL)
    assert list(models) == ["grasp", "point"]  # labels in order of first appearance
    for kind, model in models.items():
        alone = ph.ParametricHMM(**SMALL).fit(movements.select(label=kind))
        assert model.n_states == 6 and model.n_samples == 30
        np.testing.assert_array_equal(model.global_model_.means_, alone.global_model_.means_)
        np.testing.assert_array_equal(model.exemplar_settings_, alone.exemplar_settings_)


def test_fit_per_type_trains_only_the_kinds_asked_for_in_their_order(movements):
    assert list(fit_per_type(movements, ["point"], **SMALL)) == ["point"]
    with pytest.raises(ValueError, match="no sequence matches label='wave'"):
        fit_per_type(movements, ["wave"], **SMALL)


def test_stopwatch_keeps_one_lap_per_stage_in_order_measured_by_its_clock(monkeypatch):
    readings = iter([10.0, 10.5, 12.0, 12.25])  # a scripted clock: no wall time
    monkeypatch.setattr(timing, "time", SimpleNamespace(perf_counter=lambda: next(readings)))
    watch = Stopwatch()
    assert watch.lap("data") == 0.5
    assert watch.lap("training") == 1.5
    assert watch.lap("test") == 0.25
    assert watch.laps == {"data": 0.5, "training": 1.5, "test": 0.25}
    assert list(watch.laps) == ["data", "training", "test"]
    assert sum(watch.laps.values()) == 12.25 - 10.0
