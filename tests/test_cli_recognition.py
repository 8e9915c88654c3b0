"""`phmm recognize` and `phmm stream` end to end on small simulated data."""

import json

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.cli import main
from parametric_hmm.datasets import MovementSet, simulate_table_top, table_raster
from parametric_hmm.datasets.session import simulate_session


@pytest.fixture(scope="module")
def model_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("models")
    positions = table_raster(3, 3)
    paths = []
    for seed, kind in enumerate(("point", "grasp"), start=101):  # fixed seeds, unlike hash(str)
        train = simulate_table_top(kind, positions, repetitions=4, seed=seed)
        path = folder / f"{kind}.phmm"
        ph.save(ph.ParametricHMM().fit(train), path)
        paths.append(str(path))
    return paths


def test_recognize_prints_json_with_labels_settings_and_probabilities(
    model_files, tmp_path, capsys
):
    test = simulate_table_top("grasp", [[0.1, 0.25], [0.3, 0.15]], seed=7)
    test += simulate_table_top("point", [[0.0, 0.3]], seed=8)
    data = tmp_path / "test.npz"
    test.save(data)
    assert main(["recognize", *model_files, str(data), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["true_label"] for row in rows] == ["grasp", "grasp", "point"]
    assert [row["label"] for row in rows] == ["grasp", "grasp", "point"]
    for row, truth in zip(rows, test.settings, strict=True):
        assert np.linalg.norm(np.array(row["setting"]) - truth) < 0.05
        assert sum(row["probabilities"].values()) == pytest.approx(1.0)


def test_recognize_table_and_a_missing_file(model_files, tmp_path, capsys):
    data = tmp_path / "one.npz"
    simulate_table_top("point", [[0.2, 0.3]], seed=9).save(data)
    assert main(["recognize", *model_files, str(data)]) == 0
    out = capsys.readouterr().out
    assert "recognized" in out and "point" in out
    assert main(["recognize", *model_files, str(tmp_path / "missing.npz")]) == 2
    assert "phmm: error:" in capsys.readouterr().err


def test_stream_reports_each_movement_of_a_simulated_session(model_files, capsys):
    assert (
        main(["stream", "--simulate", "--models", *model_files, "--movements", "4", "--seed", "3"])
        == 0
    )
    out = capsys.readouterr().out
    assert "4 movements reported of 4" in out
    assert out.count("[true:") == 4


def test_stream_replays_a_recording_file(model_files, tmp_path, capsys):
    session = simulate_session(2, tracker_noise=0.01, drop_rate=0.0, seed=4)
    names = simulate_table_top("point", [[0.1, 0.2]]).point_names
    recording = MovementSet(
        [session.frames], ["session"], np.zeros((1, 0)), session.rate, point_names=names
    )
    path = tmp_path / "recording.npz"
    recording.save(path)
    assert main(["stream", str(path), "--models", *model_files, "--noise", "0.01"]) == 0
    assert "2 movements reported" in capsys.readouterr().out


def test_recognize_reads_several_data_files_including_a_recorded_csv_trial(
    model_files, tmp_path, capsys
):
    first = tmp_path / "first.npz"
    simulate_table_top("grasp", [[0.1, 0.25]], seed=10).save(first)
    trial = simulate_table_top("point", [[0.3, 0.2]], seed=11)
    header = ",".join(f"{name}_{axis}" for name in trial.point_names for axis in "xyz")
    csv = tmp_path / "trial.csv"
    np.savetxt(csv, trial.sequences[0], delimiter=",", header=header, comments="")
    assert main(["recognize", *model_files, str(first), str(csv), "--json", "--rate", "60"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["label"] for row in rows] == ["grasp", "point"]
    assert main(["recognize", str(first)]) == 2
    assert "at least one model file" in capsys.readouterr().err
