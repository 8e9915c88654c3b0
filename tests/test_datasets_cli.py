"""`phmm simulate` and `phmm data info`, end to end through cli.main."""

import re

import numpy as np
import pytest

from parametric_hmm.cli import main
from parametric_hmm.datasets import POINT_NAMES, MovementSet, paper_protocol, simulate_table_top


@pytest.mark.slow
def test_simulate_writes_the_papers_training_and_test_sets(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--out", str(out), "--seed", "2", "--marker-noise", "0"]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out / 'train.npz'}: MovementSet(180 sequences" in printed
    train, test = MovementSet.load(out / "train.npz"), MovementSet.load(out / "test.npz")
    expected = paper_protocol(2, marker_noise=0.0)
    assert (len(train), len(test)) == (180, 280)
    for loaded, made in ((train, expected["train"]), (test, expected["test"])):
        np.testing.assert_array_equal(np.concatenate(loaded.sequences), np.concatenate(made))
        assert loaded.labels == made.labels
        assert loaded.metadata["protocol"] == made.metadata["protocol"]


def test_data_info_summarises_a_movement_file(tmp_path, capsys):
    path = simulate_table_top("point", [[0.1, 0.2], [0.3, 0.2]], 2, seed=1).save(
        tmp_path / "set.npz"
    )
    assert main(["data", "info", str(path)]) == 0
    printed = capsys.readouterr().out
    assert "4 sequences, 21 dimensions (7 points x 3: sternum, shoulder" in printed
    assert "rate: 60 Hz" in printed
    assert "label 'point': 4 sequences at 2 settings, range [0.1, 0.3] x [0.2, 0.2]" in printed
    assert "frames per sequence:" in printed and "duration" in printed


def test_data_info_reads_csv_with_a_rate(tmp_path, capsys):
    X = simulate_table_top("grasp", [[0.1, 0.2]], seed=3)[0]
    path = tmp_path / "trial.csv"
    header = ",".join(f"{name}_{axis}" for name in POINT_NAMES for axis in "xyz")
    np.savetxt(path, X, delimiter=",", header=header, comments="")
    assert main(["data", "info", str(path), "--rate", "60"]) == 0
    assert "1 sequence, 21 dimensions" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["data", "info", "missing.npz"], "no such file"),
        (["data", "info", "notes.txt"], r"expected a \.c3d, \.csv, \.npy or \.npz file"),
    ],
)
def test_data_info_reports_bad_files_as_errors(tmp_path, monkeypatch, capsys, arguments, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("hello")
    assert main(arguments) == 2
    assert re.search(message, capsys.readouterr().err)
