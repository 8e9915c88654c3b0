"""``phmm benchmark pointing`` and run_pointing_benchmark on a self-written capture."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from _vr_pointing_fixture import write_capture
from conftest import POINTING
from parametric_hmm.cli import main
from parametric_hmm.experiments.pointing.benchmark import run_pointing_benchmark
from parametric_hmm.experiments.pointing.registry import METHODS

REAL = POINTING


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    root = tmp_path_factory.mktemp("capture")
    write_capture(root, participants=(1, 2), repetitions=2, broken=True, seed=7)
    return root


def read_csv(path):
    with Path(path).open(newline="") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope="module")
def quick_run(capture, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    results = run_pointing_benchmark(capture, out=out, quick=True, progress=False)
    return results, out


@pytest.mark.slow
def test_quick_run_writes_every_file(quick_run):
    results, out = quick_run
    for name in (
        "results.json",
        "predictions.csv",
        "report.md",
        "error_per_target.png",
        "early.png",
        "synthesis_example.png",
    ):
        assert (out / name).is_file(), name
    assert json.loads((out / "results.json").read_text()) == json.loads(json.dumps(results))
    assert set(results["methods"]) == set(METHODS)
    for scores in results["methods"].values():
        assert {"accuracy", "error_mean_cm", "error_median_cm", "per_target"} <= set(scores)
        assert len(scores["per_target"]) == 27
    fractions = {"0.2", "0.4", "0.5", "0.6", "0.8", "1.0"}
    levels = {"5", "10", "all"}
    assert results["recommended"] == "pointing" and results["recommended_adapt"] == "10"
    recommended = results["methods"]["pointing"]
    assert set(recommended["early_movement"]) == fractions
    assert set(recommended["early_movement"]["0.5"]) == {
        "n_trials",
        "accuracy",
        "angle_mean_deg",
        "angle_median_deg",
    }
    assert set(recommended["adapted"]) == levels
    assert set(recommended["adapted"]["10"]["early_movement"]) == fractions
    assert {"accuracy", "error_mean_cm"} <= set(recommended["adapted"]["5"])
    assert set(results["adaptation_trials"]) == levels
    assert [len(results["adaptation_trials"]["5"][pid]) for pid in ("1", "2")] == [5, 5]
    assert "adapted" not in results["methods"]["nearest_posture"]
    assert set(results["synthesis"]) == {"3x3x3", "2x2x2"}
    assert results["synthesis"]["2x2x2"]["n_targets"] == 19
    trials = results["trials"]
    assert trials["dropped"] == 4 and trials["used"] == 108 and trials["tested"] == 108
    report = (out / "report.md").read_text()
    assert "thesis (reference) | 87.46 %" in report and "## Synthesis" in report


@pytest.mark.slow
def test_predictions_name_trials_and_reproduce_the_scores(quick_run, capture):
    results, out = quick_run
    rows = read_csv(out / "predictions.csv")
    assert list(rows[0]) == ["method", "adapt", "participant", "trial", "x", "y", "z"]
    adapting = [name for name, scores in results["methods"].items() if "adapted" in scores]
    # 54 trials per person: adapted on 5 or 10 of them and scored on the rest, or on all
    assert len(rows) == len(METHODS) * 108 + len(adapting) * (98 + 88 + 108)
    targets = {}
    for pid in ("1", "2"):
        for line in read_csv(capture / "raw_data" / pid / "collections.csv"):
            targets[(pid, int(line["id"]))] = np.array(
                [float(line[f"trueTarget.{a}"]) for a in "XYZ"]
            )
    grid = np.unique(np.array(list(targets.values())), axis=0)
    runs = [(method, "0", scores) for method, scores in results["methods"].items()]
    runs += [
        (method, level, adapted)
        for method, scores in results["methods"].items()
        for level, adapted in scores.get("adapted", {}).items()
    ]
    for method, level, scores in runs:
        mine = [r for r in rows if r["method"] == method and r["adapt"] == level]
        predicted = np.array([[float(r[a]) for a in "xyz"] for r in mine])
        truth = np.array([targets[(r["participant"], int(r["trial"]))] for r in mine])
        named = np.argmin(np.linalg.norm(predicted[:, None] - grid[None], axis=2), axis=1)
        true = np.argmin(np.linalg.norm(truth[:, None] - grid[None], axis=2), axis=1)
        assert np.mean(named == true) == pytest.approx(scores["accuracy"], abs=1e-9)
        errors = 100 * np.linalg.norm(predicted - truth, axis=1)
        assert np.mean(errors) == pytest.approx(scores["error_mean_cm"], abs=0.01)


def test_cli_one_split_with_chosen_methods(capture, tmp_path, capsys):
    out = tmp_path / "split"
    argv = [
        "benchmark",
        "pointing",
        "--data",
        str(capture),
        "--train",
        "1",
        "--test",
        "2",
        "--methods",
        "head_finger_ray,nearest_posture",
        "--quick",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    assert "# Pointing benchmark: one split by participant" in capsys.readouterr().out
    results = json.loads((out / "results.json").read_text())
    assert results["protocol"] == "split" and results["folds"] == ["train 1 / test 2"]
    assert set(results["methods"]) == {"head_finger_ray", "nearest_posture"}
    assert {r["participant"] for r in read_csv(out / "predictions.csv")} == {"2"}


def test_cli_thesis_protocol_has_no_early_or_synthesis(capture, tmp_path):
    out = tmp_path / "thesis"
    argv = [
        "benchmark",
        "pointing",
        "--data",
        str(capture),
        "--protocol",
        "thesis",
        "--methods",
        "head_finger_ray",
        "--quick",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["folds"] == ["fold 1/5", "fold 2/5"]  # quick: 2 of the 5 folds
    ray = results["methods"]["head_finger_ray"]
    assert "early_movement" not in ray and "adapted" not in ray and results["synthesis"] == {}


def test_cli_errors(capture, tmp_path, capsys):
    base = ["benchmark", "pointing", "--quick", "--no-progress", "--out", str(tmp_path / "x")]
    assert main([*base, "--data", str(tmp_path / "nowhere")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert main([*base, "--data", str(capture), "--train", "1"]) == 2
    assert "give both --train and --test" in capsys.readouterr().err
    assert main([*base, "--data", str(capture), "--train", "1", "--test", "7"]) == 2
    assert "participants 7 that are not in the data" in capsys.readouterr().err
    assert main([*base, "--data", str(capture), "--methods", "ray"]) == 2
    assert "unknown pointing method ray" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.skipif(
    not (REAL / "raw_data").is_dir(),
    reason=f"the real VR pointing capture is not at {REAL} (it is not redistributed)",
)
def test_cli_on_the_real_capture(tmp_path):
    out = tmp_path / "real"
    argv = [
        "benchmark",
        "pointing",
        "--data",
        str(REAL),
        "--train",
        "2,3",
        "--test",
        "1",
        "--methods",
        "head_finger_ray,nearest_posture",
        "--quick",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["trials"]["tested"] == 134  # participant 1: 135 trials, 1 too long
    assert 0.2 < results["methods"]["head_finger_ray"]["accuracy"] < 0.9
    assert results["synthesis"]["2x2x2"]["phmm_cm"] < 40.0


def _without_timings(value):
    """The results with every wall-clock figure removed (they differ run to run)."""
    if isinstance(value, dict):
        return {
            key: _without_timings(item)
            for key, item in value.items()
            if key not in ("seconds", "predict_ms", "fit_seconds", "adapt_seconds")
        }
    if isinstance(value, list):
        return [_without_timings(item) for item in value]
    return value


@pytest.mark.slow
def test_folds_in_worker_processes_give_the_serial_results(capture, quick_run):
    serial, _ = quick_run
    parallel = run_pointing_benchmark(capture, quick=True, progress=False, n_jobs=2)
    assert _without_timings(parallel) == _without_timings(serial)
