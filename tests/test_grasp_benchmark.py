"""``phmm benchmark grasp`` end to end on small grasp-like files the tests write, and its clock."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from conftest import GRASPING
from parametric_hmm.cli import main
from parametric_hmm.experiments.grasp import benchmark
from parametric_hmm.experiments.grasp.data import FRACTIONS, JOINTS, cut, load_grasp_data
from parametric_hmm.experiments.grasp.methods import GraspMethod

pytestmark = pytest.mark.filterwarnings("ignore::parametric_hmm.exceptions.ConvergenceWarning")

EDGE_GAIN = {"S": 1.0, "M": 1.6, "L": 2.0}
RATE = 60.0


def _trial(rng, size, person):
    """(time, (n, n_joints, 2) pixels): a reach from 0.2 s to 0.7 s whose grip opens with size."""
    time = np.arange(0, 1.0, 1 / RATE)
    phase = np.clip((time - 0.2) / 0.5, 0, 1)[:, None]
    scale = 1.0 + 0.3 * person
    points = np.zeros((len(time), len(JOINTS), 2))
    index = {name: k for k, name in enumerate(JOINTS)}
    points[:, index["LShoulder"]] = [0.0, 0.0]
    points[:, index["RShoulder"]] = [100.0, 0.0]
    points[:, index["Neck"]] = [50.0, -10.0]
    wrist = np.column_stack([100 + 80 * phase[:, 0], 120 - 40 * phase[:, 0]])
    points[:, index["RElbow"]] = [110.0, 60.0]
    for name, k in index.items():
        if name.startswith("R") and name not in ("RShoulder", "RElbow"):
            points[:, k] = wrist + rng.normal(0, 3, 2)
    opening = 10 + 25 * EDGE_GAIN[size] * np.sin(np.pi * phase[:, 0] * 0.9)
    points[:, index["RThumb4FingerTip"]] = wrist + np.column_stack([opening, 0 * opening])
    points[:, index["RIndex4FingerTip"]] = wrist - np.column_stack([0 * opening, opening])
    points[:, index["RMiddle4FingerTip"]] = wrist - np.column_stack([opening / 2, opening])
    points = points * scale + [30.0 * person, 5.0 * person]
    return time, points + rng.normal(0, 0.5, points.shape)


def write_capture(root: Path, people=(1, 2, 3), per_size=4, seed=0) -> Path:
    """The reach-to-grasp layout with a few synthetic trials; the left hand is never seen."""
    rng = np.random.default_rng(seed)
    dataset = root / "dataset"
    spans = []
    for person in people:
        folder = dataset / "data" / f"P{person}"
        folder.mkdir(parents=True)
        for size in "SML":
            for number in range(1, per_size + 1):
                name = f"P{person}_{size}_{number:02d}.csv"
                time, points = _trial(rng, size, person)
                columns = [*JOINTS, "LPalmBase"]
                header = ["Time"] + [f"{j}.{c}" for j in columns for c in ("x", "y", "prob")]
                with (folder / name).open("w", newline="") as stream:
                    writer = csv.writer(stream)
                    writer.writerow(header)
                    for t, frame in zip(time, points, strict=True):
                        cells = [v for x, y in frame for v in (f"{x:.3f}", f"{y:.3f}", "0.9")]
                        writer.writerow([f"{t:.5f}", *cells, "0", "0", "0"])
                spans.append((name, 0.2, 0.7))
    with (dataset / "RtG_onset_end.csv").open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["Movement", "RtG onset", "RtG end"])
        writer.writerows(spans)
    return root


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    return write_capture(tmp_path_factory.mktemp("grasp"))


def test_the_benchmark_writes_every_output(capture, tmp_path):
    methods = ["phmm", "size_hmms", "extra_trees_per_fraction", "dtw_1nn"]
    results = benchmark.run_grasp_benchmark(capture, methods=methods, out=tmp_path)
    assert results["recommended"] == "phmm"
    stored = json.loads((tmp_path / "results.json").read_text())
    phmm = stored["methods"]["phmm"]
    assert set(phmm["early_movement"]) == {"0.2", "0.4", "0.6", "0.8", "1.0"}
    assert set(phmm["per_participant"]) == {"P1", "P2", "P3"}
    assert phmm["accuracy"] >= 0.9 and phmm["size_error_mean_mm"] < 15
    assert set(phmm["adapted"]) == {"all", "10"}
    assert len(stored["adaptation_trials"]["10"]["P1"]) == 10
    with (tmp_path / "predictions.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0]) == ["method", "participant", "file", "fraction", "adapt", "size_m"]
    plain = [r for r in rows if r["adapt"] == "0"]
    assert len(plain) == len(methods) * 36 * len(FRACTIONS)
    assert {r["adapt"] for r in rows if r["method"] == "phmm"} == {"0", "10", "all"}
    for name in ("report.md", "accuracy.png", "confusion.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_the_benchmark_loads_the_joints_it_needs_only(capture):
    from parametric_hmm.datasets import DroppedTrialsWarning, load_reach_to_grasp

    data = load_grasp_data(capture)
    assert len(data.sizes) == 36 and data.movements.point_names == list(JOINTS)
    with pytest.raises(ValueError, match="no usable trial"):
        with pytest.warns(DroppedTrialsWarning):
            load_reach_to_grasp(capture)  # every trial lacks the left hand
    with pytest.raises(ValueError, match="at least one joint"):
        load_reach_to_grasp(capture, joints=[])


class _Spy(GraspMethod):
    """Records what it is given; checks it is a prefix no longer than the cut."""

    seen: ClassVar[list] = []

    def fit(self, movements, sizes):
        return self

    def predict(self, X):
        _Spy.seen.append(np.array(X))
        return 0.055


def test_a_method_never_sees_frames_past_the_cut(capture, monkeypatch):
    monkeypatch.setitem(benchmark.METHODS, "spy", _Spy)
    _Spy.seen.clear()
    benchmark.run_grasp_benchmark(capture, methods=["spy"], protocol="mixed")
    data = load_grasp_data(capture)
    whole = {X[:2].tobytes(): X for X in data.movements.sequences}
    assert len(_Spy.seen) == len(data.sizes) * len(FRACTIONS)
    for k, X in enumerate(_Spy.seen):
        full = whole[X[:2].tobytes()]
        fraction = FRACTIONS[k % len(FRACTIONS)]
        np.testing.assert_array_equal(X, cut(full, fraction))
        assert len(X) == max(2, int(np.floor(fraction * (len(full) - 1) + 1e-9)) + 1)


def test_the_command_line_runs_a_quick_benchmark(capture, tmp_path, capsys):
    code = main(["benchmark", "grasp", "--data", str(capture), "--quick", "--methods", "phmm",
                 "--train", "1,2", "--test", "3", "--out", str(tmp_path)])  # fmt: skip
    assert code == 0
    assert "| phmm |" in capsys.readouterr().out
    assert json.loads((tmp_path / "results.json").read_text())["folds"] == ["P3"]


# The capture is not bundled: PARAMETRIC_HMM_RTG names the folder holding its dataset/.
REAL = GRASPING


@pytest.mark.skipif(not (REAL / "dataset").is_dir(), reason="the reach-to-grasp capture is absent")
def test_real_data_smoke(tmp_path):
    results = benchmark.run_grasp_benchmark(
        REAL, methods=["phmm"], participants=[1, 3], quick=True, out=tmp_path
    )
    phmm = results["methods"]["phmm"]
    # Every real trial of both people is scored once (a confusion row per size).
    assert np.sum(phmm["confusion"]) == results["n_trials"] == 180
    assert list(phmm["per_participant"]) == ["P1", "P3"]
    assert results["synthesis"]["mean"]["phmm"] > 0
