"""The loaders through the command line: `phmm synthesize -o out.c3d/.trc`, `phmm data info`."""

import numpy as np
import pytest

import parametric_hmm as ph
from _formats import LABELS, movement, write_qualisys_tsv, write_vicon_csv
from parametric_hmm.cli import main
from parametric_hmm.datasets import (
    POINT_NAMES,
    load_c3d,
    load_trc,
    save_trc,
    simulate_table_top,
    table_raster,
)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    """A small pointing model on a 2x2 raster (60 Hz)."""
    path = tmp_path_factory.mktemp("models") / "point.phmm"
    data = simulate_table_top("point", table_raster(2, 2), repetitions=3, seed=1)
    model = ph.ParametricHMM(n_states=8, min_duration=3, max_duration=6, n_samples=40).fit(data)
    ph.save(model, path)
    return path


def test_synthesize_writes_c3d_that_loads_back_as_the_synthesis(model_file, tmp_path, capsys):
    pytest.importorskip("ezc3d")
    out = tmp_path / "out.c3d"
    assert main(["synthesize", str(model_file), "--at", "0.1,0.25", "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    model = ph.load(model_file, kind=ph.ParametricHMM)
    expected = model.synthesize((0.1, 0.25))
    loaded = load_c3d(out, max_gap=0.0)
    assert loaded.point_names == list(POINT_NAMES) and loaded.rate == 60.0
    np.testing.assert_allclose(loaded[0], expected, rtol=0, atol=1e-7)  # float32 millimetres


def test_synthesize_writes_trc_at_the_rate_that_keeps_the_duration(model_file, tmp_path):
    model = ph.load(model_file, kind=ph.ParametricHMM)
    natural = model.synthesize((0.1, 0.25))
    out = tmp_path / "out.trc"
    argv = ["synthesize", str(model_file), "--at", "0.1,0.25", "-o", str(out), "--frames", "50"]
    assert main(argv) == 0
    loaded = load_trc(out, max_gap=0.0)
    np.testing.assert_allclose(loaded[0], model.synthesize((0.1, 0.25), n_frames=50), rtol=1e-12)
    assert loaded.rate == pytest.approx(60.0 * 50 / len(natural))  # same seconds, fewer frames
    assert main([*argv[:-2], "--rate", "30"]) == 0
    assert load_trc(out).rate == 30.0


def test_synthesize_refuses_c3d_for_a_model_without_3d_points(tmp_path, capsys):
    rng = np.random.default_rng(0)
    planar = [np.cumsum(rng.normal(0, 0.01, (30, 2)), axis=0) + p for p in ([0, 0], [1, 1])]
    model = ph.ParametricHMM(n_states=4, min_duration=2, max_duration=5, n_samples=20)
    ph.save(model.fit(planar * 3, [[0.0], [1.0]] * 3, rate=30.0), tmp_path / "pen.phmm")
    code = main(
        ["synthesize", str(tmp_path / "pen.phmm"), "--at", "0.5", "-o", str(tmp_path / "p.trc")]
    )
    assert code == 2
    assert "a .trc file holds 3-D points; the model's 2 coordinates" in capsys.readouterr().err


def test_data_info_names_the_format_of_each_export(tmp_path, capsys):
    X = movement()
    files = {
        "Vicon Nexus CSV": write_vicon_csv(tmp_path / "nexus.csv", X, LABELS),
        "Qualisys TSV": write_qualisys_tsv(tmp_path / "qtm.tsv", X, LABELS),
    }
    for name, path in files.items():
        assert main(["data", "info", str(path)]) == 0
        printed = capsys.readouterr().out
        assert printed.startswith(f"format: {name}\n1 sequence, 21 dimensions")
    bad = tmp_path / "bad.tsv"
    bad.write_text(files["Qualisys TSV"].read_text().replace("FREQUENCY\t100", "FREQUENCY\tx"))
    assert main(["data", "info", str(bad)]) == 2
    assert "bad.tsv, line 4: FREQUENCY must be a positive frame rate" in capsys.readouterr().err


def test_train_reads_a_settings_table_of_trials_in_any_format(tmp_path, capsys):
    data = simulate_table_top("point", table_raster(2, 2), repetitions=2, seed=4)
    rows = ["file,label,split,x,y"]
    for k, (X, p) in enumerate(zip(data.sequences, data.settings, strict=True)):
        name = f"trial{k}.trc" if k % 2 else f"trial{k}.csv"  # TRC and Vicon Nexus CSV mixed
        if k % 2:
            save_trc(tmp_path / name, X, POINT_NAMES, data.rate)
        else:
            write_vicon_csv(tmp_path / name, X, POINT_NAMES, rate=60, subject=None)
        rows.append(f"{name},point,{'test' if k == 7 else 'train'},{p[0]},{p[1]}")
    (tmp_path / "settings.csv").write_text("\n".join(rows) + "\n")
    out = tmp_path / "point.phmm"
    argv = [
        "train",
        str(tmp_path / "settings.csv"),
        "--label",
        "point",
        "--states",
        "6",
        "--samples",
        "25",
    ]
    assert main([*argv, "--min-duration", "2", "--max-duration", "5", "-o", str(out)]) == 0
    assert "'point' from 7 sequences at 4 settings" in capsys.readouterr().out
    assert main(["data", "info", str(tmp_path / "settings.csv")]) == 2
    assert "is a settings table (CSV: file, label, setting columns); read it with load_table" in (
        capsys.readouterr().err
    )
