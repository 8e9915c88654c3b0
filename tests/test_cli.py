"""The `phmm` command line, end to end on small simulated data; one section per command."""

import re

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.cli import main
from parametric_hmm.datasets import MovementSet, simulate_table_top, table_raster

CORNERS = table_raster(2, 2)


@pytest.fixture(scope="module")
def data_file(tmp_path_factory):
    """Pointing at a 2x2 raster, 3 repetitions each, plus one grasp (another label)."""
    path = tmp_path_factory.mktemp("data") / "train.npz"
    movements = simulate_table_top("point", CORNERS, repetitions=3, seed=1)
    movements += simulate_table_top("grasp", CORNERS[:1], seed=2)
    movements.save(path)
    return path


TRAIN_OPTIONS = ["--states", "8", "--min-duration", "3", "--max-duration", "6", "--samples", "40"]


@pytest.fixture(scope="module")
def model_file(data_file, tmp_path_factory):
    path = tmp_path_factory.mktemp("models") / "point.phmm"
    assert main(["train", str(data_file), "--label", "point", *TRAIN_OPTIONS, "-o", str(path)]) == 0
    return path


# --------------------------------------------------------------------------
# phmm train
# --------------------------------------------------------------------------


def test_train_saves_the_model_the_library_fits(data_file, tmp_path, capsys):
    path = tmp_path / "diag.phmm"
    argv = ["train", str(data_file), "--label", "point", *TRAIN_OPTIONS]
    assert main([*argv, "--covariance", "diag", "--layout", "grid", "-o", str(path)]) == 0
    captured = capsys.readouterr()
    assert f"wrote {path}: 'point' from 12 sequences at 4 settings (RectilinearGrid)" in (
        captured.out
    )
    assert "exemplar models" in captured.err  # the progress bar
    model = ph.load(path, kind=ph.ParametricHMM)
    settings = {
        "n_states": 8,
        "min_duration": 3,
        "max_duration": 6,
        "n_samples": 40,
        "covariance_type": "diag",
        "layout": "grid",
    }
    assert {name: getattr(model, name) for name in settings} == settings
    assert model.point_names_ == list(ph.datasets.POINT_NAMES)
    expected = ph.ParametricHMM(**settings).fit(MovementSet.load(data_file).select(label="point"))
    np.testing.assert_array_equal(model.global_model_.means_, expected.global_model_.means_)
    for a, b in zip(model.exemplar_models_, expected.exemplar_models_, strict=True):
        np.testing.assert_array_equal(a.covars_, b.covars_)


def test_train_reports_a_missing_file_an_unknown_label_and_a_foreign_file(
    data_file, tmp_path, capsys
):
    out = str(tmp_path / "m.phmm")
    assert main(["train", str(tmp_path / "missing.npz"), "--label", "point", "-o", out]) == 2
    assert "phmm: error:" in capsys.readouterr().err
    assert main(["train", str(data_file), "--label", "wave", "-o", out]) == 2
    assert "no sequence matches label='wave'" in capsys.readouterr().err
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.zeros(3))
    assert main(["train", str(foreign), "--label", "point", "-o", out]) == 2
    assert "is not a MovementSet file" in capsys.readouterr().err
    assert not (tmp_path / "m.phmm").exists()


def test_train_without_progress_draws_no_bar(data_file, tmp_path, capsys):
    path = tmp_path / "quiet.phmm"
    argv = ["train", str(data_file), "--label", "point", *TRAIN_OPTIONS, "-o", str(path)]
    assert main([*argv, "--no-progress"]) == 0
    assert "exemplar models" not in capsys.readouterr().err
    assert path.exists()


def test_train_requires_a_label_and_an_output(data_file, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["train", str(data_file), "-o", "x.phmm"])
    assert exit_info.value.code == 2
    assert "--label" in capsys.readouterr().err


# --------------------------------------------------------------------------
# phmm synthesize
# --------------------------------------------------------------------------


def read_csv(path):
    with open(path, encoding="utf-8") as stream:
        header = stream.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_synthesize_writes_the_synthesis_with_point_coordinate_columns(
    model_file, tmp_path, capsys
):
    out = tmp_path / "out.csv"
    assert main(["synthesize", str(model_file), "--at", "0.10,0.25", "-o", str(out)]) == 0
    header, values = read_csv(out)
    assert header[:4] == ["sternum_x", "sternum_y", "sternum_z", "shoulder_x"]
    assert header == [f"{p}_{a}" for p in ph.datasets.POINT_NAMES for a in "xyz"]
    model = ph.load(model_file)
    np.testing.assert_array_equal(values, model.synthesize((0.10, 0.25)))  # exact: %.18e
    assert f"wrote {out}: {len(values)} frames x 21 columns" in capsys.readouterr().out


def test_synthesize_with_frames_rate_and_a_plot(model_file, tmp_path):
    out, picture = tmp_path / "short.csv", tmp_path / "short.png"
    argv = ["synthesize", str(model_file), "--at", "0.1,0.25", "-o", str(out)]
    assert main([*argv, "--frames", "17", "--plot", str(picture)]) == 0
    assert read_csv(out)[1].shape == (17, 21)
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    model = ph.load(model_file)
    assert main([*argv, "--rate", "30"]) == 0
    np.testing.assert_array_equal(read_csv(out)[1], model.synthesize((0.1, 0.25), rate=30.0))
    assert len(read_csv(out)[1]) < len(model.synthesize((0.1, 0.25)))


def test_synthesize_names_columns_dim_k_for_a_model_without_point_names(tmp_path):
    movements = simulate_table_top("point", CORNERS, repetitions=2, seed=3)
    model = ph.ParametricHMM(n_states=6, min_duration=3, max_duration=6, n_samples=30)
    model.fit(movements.sequences, movements.settings)
    path = ph.save(model, tmp_path / "plain.phmm")
    out = tmp_path / "plain.csv"
    assert main(["synthesize", str(path), "--at", "0.0,0.2", "-o", str(out)]) == 0
    header, values = read_csv(out)
    assert header == [f"dim{k}" for k in range(21)]
    np.testing.assert_array_equal(values, model.synthesize((0.0, 0.2)))


@pytest.mark.parametrize("at", ["abc", "0.1,,0.2", "0.1;0.2", "nan,0.2"])
def test_synthesize_rejects_a_malformed_setting_with_exit_code_2(model_file, tmp_path, capsys, at):
    with pytest.raises(SystemExit) as exit_info:
        main(["synthesize", str(model_file), f"--at={at}", "-o", str(tmp_path / "x.csv")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "argument --at" in err
    assert "comma-separated numbers such as 0.10,0.25" in err or "must be finite" in err


@pytest.mark.parametrize(
    ("at", "extra", "message"),
    [
        ("0.1", [], r"the setting must have 2 coordinates"),
        ("2.0,2.0", [], r"outside the model's range.*pass clip=True"),
        ("0.1,0.25", ["--frames", "1"], r"n_frames must be an integer >= 2"),
    ],
)
def test_synthesize_reports_settings_the_model_cannot_use(
    model_file, tmp_path, capsys, at, extra, message
):
    out = tmp_path / "x.csv"
    assert main(["synthesize", str(model_file), "--at", at, "-o", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("phmm: error:")
    assert re.search(message, err)
    assert not out.exists()


def test_synthesize_clips_onto_the_range_when_asked(model_file, tmp_path):
    out = tmp_path / "clipped.csv"
    assert main(["synthesize", str(model_file), "--at", "2.0,2.0", "--clip", "-o", str(out)]) == 0
    model = ph.load(model_file)
    np.testing.assert_array_equal(read_csv(out)[1], model.synthesize((2.0, 2.0), clip=True))


def test_synthesize_rejects_missing_and_wrong_model_files(data_file, tmp_path, capsys):
    out = str(tmp_path / "x.csv")
    assert main(["synthesize", str(tmp_path / "none.phmm"), "--at", "0.1,0.2", "-o", out]) == 2
    assert "No such file" in capsys.readouterr().err
    assert main(["synthesize", str(data_file), "--at", "0.1,0.2", "-o", out]) == 2
    assert "is a MovementSet file, not a model" in capsys.readouterr().err
    hmm = ph.LeftRightHMM.from_parameters(
        np.zeros((2, 3)), np.ones((2, 3)), [[0.5, 0.5]] * 2, covariance_type="diag"
    )
    path = ph.save(hmm, tmp_path / "hmm.phmm")
    assert main(["synthesize", str(path), "--at", "0.1,0.2", "-o", out]) == 2
    assert "holds a LeftRightHMM, not a ParametricHMM" in capsys.readouterr().err


# --------------------------------------------------------------------------
# the command registry
# --------------------------------------------------------------------------


def test_every_registered_command_module_adds_a_command():
    import importlib

    from parametric_hmm.cli import COMMANDS, build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    for name in COMMANDS:
        assert callable(importlib.import_module(f"parametric_hmm.cli.{name}").register)
    expected = {"benchmark", "robot-demo", "reproduce", "demo", "recognize", "stream", "train"}
    assert expected | {"synthesize", "simulate", "data"} <= set(commands)
    # Shared options behave alike in every command that takes them.
    for name in ("reproduce", "demo", "robot-demo"):
        args = parser.parse_args([name, "--seed", "4", "--out", "d"])
        assert (args.seed, args.out, args.progress) == (4, "d", True)


def test_synthesize_passes_through_a_start_from_coordinates_or_a_csv_row(model_file, tmp_path):
    model = ph.load(model_file)
    free = model.synthesize((0.1, 0.25))
    start = free[0] + 0.02
    out = tmp_path / "out.csv"
    coordinates = ",".join(repr(float(v)) for v in start)
    argv = ["synthesize", str(model_file), "--at", "0.1,0.25", "-o", str(out)]
    assert main([*argv, "--start", coordinates]) == 0
    np.testing.assert_allclose(read_csv(out)[1][0], start, atol=1e-9)
    # A CSV holding only the fingertip's columns: its last row is the goal of those three.
    tip = tmp_path / "tip.csv"
    np.savetxt(
        tip,
        free[-2:, 12:15] + 0.01,
        delimiter=",",
        comments="",
        header="index_tip_x,index_tip_y,index_tip_z",
    )
    assert main([*argv, "--goal", str(tip)]) == 0
    values = read_csv(out)[1]
    np.testing.assert_allclose(values[-1, 12:15], free[-1, 12:15] + 0.01, atol=1e-9)
    assert not np.allclose(values[-1, :12], free[-1, :12], atol=1e-6)  # the arm follows
    assert main([*argv, "--start", f"{tip}:0"]) == 0
    np.testing.assert_allclose(read_csv(out)[1][0, 12:15], free[-2, 12:15] + 0.01, atol=1e-9)


def test_synthesize_refuses_a_start_of_the_wrong_length(model_file, tmp_path, capsys):
    argv = ["synthesize", str(model_file), "--at", "0.1,0.25", "-o", str(tmp_path / "o.csv")]
    assert main([*argv, "--start", "0.1,0.2"]) == 2
    assert "--start needs 21 values" in capsys.readouterr().err
    assert main([*argv, "--goal", "a,b"]) == 2
    assert "--goal must be 21 comma-separated numbers" in capsys.readouterr().err
