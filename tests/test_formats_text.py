"""Text exports of capture systems: Vicon Nexus CSV, Qualisys TSV, OpenSim / Motion Analysis TRC."""

import re

import numpy as np
import pytest

from _formats import (
    LABELS,
    MAPPING,
    movement,
    write_motion_analysis_trc,
    write_qualisys_tsv,
    write_vicon_csv,
)
from parametric_hmm.datasets import (
    POINT_NAMES,
    FormatError,
    load_movements,
    load_qualisys_tsv,
    load_trc,
    load_vicon_csv,
    save_trc,
)


@pytest.fixture(scope="module")
def X():
    return movement()


def edit_line(path, line, change):
    """Replace line `line` (1-based) of a text file by change(old line)."""
    lines = path.read_text().splitlines()
    lines[line - 1] = change(lines[line - 1])
    path.write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------ Vicon CSV


def test_vicon_csv_trajectories_load_after_a_devices_section_in_metres(tmp_path, X):
    path = write_vicon_csv(tmp_path / "trial.csv", X, LABELS, rate=100)
    loaded = load_vicon_csv(path, point_names=MAPPING, label="grasp", setting=(0.15, 0.3))
    assert loaded.point_names == list(POINT_NAMES) and loaded.rate == 100.0
    assert loaded.labels == ["grasp"] and loaded.metadata["format"] == "Vicon Nexus CSV"
    np.testing.assert_allclose(loaded[0], X, atol=1e-9, rtol=0)  # mm printed to 1e-6
    everything = load_vicon_csv(path)
    assert everything.point_names == [f"Anna:{name}" for name in LABELS]


def test_vicon_csv_skips_velocity_columns_and_fills_empty_cells(tmp_path, X):
    holed = X.copy()
    holed[50:54, 9:12] = np.nan  # the wrist lost for 4 frames
    path = write_vicon_csv(tmp_path / "v.csv", holed, LABELS, devices=False, velocities=True)
    loaded = load_vicon_csv(path, point_names=["RWRA", "RFIN"])[0]
    np.testing.assert_allclose(loaded[:, 3:], X[:, 12:15], atol=1e-9)
    np.testing.assert_allclose(loaded[50:54, :3], X[50:54, 9:12], atol=0.005)
    with pytest.raises(ValueError, match=r"v\.csv: marker 'RWRA' is missing in frames 50-53"):
        load_vicon_csv(path, point_names=["RWRA", "RFIN"], max_gap=0.02)


def vicon_cases():
    """(edit of a good export, message): each kind of malformed Nexus export."""
    return [
        (
            lambda s: s.replace("Trajectories", "Model Outputs"),
            r"no Trajectories section .*; its sections are Devices, Model Outputs",
        ),
        (
            lambda s: s.replace("Trajectories\r\n100", "Trajectories\r\nfast"),
            r"line 11, column 1: the Trajectories rate must be a positive frame rate in Hz",
        ),
        (
            lambda s: s.replace("Frame,Sub Frame,X,Y,Z,X,Y,Z", "Frame,Sub Frame,X,Y,Q,X,Y,Z"),
            r"line 13, column 3: marker 'Anna:STRN' has no Z column",
        ),
        (lambda s: s.replace(",,mm,mm,mm,", ",,in,in,in,"), r"units \['in', 'mm'\]; pass units="),
        (
            lambda s: s.replace("\r\n3,0,", "\r\n3,0,oops,", 1),
            r"line 17: 25 fields where the first frame row \(line 15\) has 24",
        ),
        (
            lambda s: s.replace("\r\n4,0,", "\r\n5,0,", 1),
            r"line 18, column 1: frame '5' where frame 4",
        ),
        (
            lambda s: s.replace("\r\n2,0,", "\r\n2,0,1.2.3", 1),
            r"line 16, column 3: '1.2.3\S*' is not a",
        ),
        (
            lambda s: re.sub(r"\r\n6,0,[^,]*,", "\r\n6,0,inf,", s, count=1),
            r"line 20, column 3: 'inf\S*' is not a finite",
        ),
    ]


@pytest.mark.parametrize(("edit", "message"), vicon_cases())
def test_malformed_vicon_csv_names_file_line_and_column(tmp_path, X, edit, message):
    path = write_vicon_csv(tmp_path / "bad.csv", X, LABELS)
    edited = edit(path.read_bytes().decode())  # keeps Nexus's \r\n line ends
    assert edited != path.read_bytes().decode()
    path.write_bytes(edited.encode())
    with pytest.raises(ValueError, match=r"bad\.csv.*" + message):
        load_vicon_csv(path)


# --------------------------------------------------------------- Qualisys TSV


def test_qualisys_tsv_loads_with_events_and_zeros_as_gaps(tmp_path, X):
    holed = X.copy()
    holed[30:33, 12:15] = np.nan  # written as 0.000, the QTM way
    path = write_qualisys_tsv(
        tmp_path / "t.tsv", holed, LABELS, events=[("Start", 12), ("End", 80)]
    )
    loaded = load_qualisys_tsv(path, point_names=MAPPING, subject="S2")
    assert loaded.point_names == list(POINT_NAMES) and loaded.rate == 100.0
    assert loaded.metadata["events"] == [["Start", 12, 0.11], ["End", 80, 0.79]]
    assert loaded.subjects == ["S2"]
    keep = np.ones(len(X), bool)
    keep[30:33] = False
    np.testing.assert_allclose(loaded[0][keep], X[keep], atol=1e-6)  # mm printed to 1e-3
    np.testing.assert_allclose(loaded[0][30:33, 12:15], X[30:33, 12:15], atol=0.005)


def test_old_qualisys_tsv_without_the_column_row_loads_the_same(tmp_path, X):
    new = load_qualisys_tsv(write_qualisys_tsv(tmp_path / "new.tsv", X, LABELS))
    old = load_qualisys_tsv(write_qualisys_tsv(tmp_path / "old.tsv", X, LABELS, column_row=False))
    np.testing.assert_array_equal(old[0], new[0])
    assert old.point_names == new.point_names == LABELS


def qualisys_cases():
    return [
        (
            lambda s: s.replace("NO_OF_FRAMES\t", "NO_OF_FRAMES\t9"),
            r"line \d+: \d+ frame rows but "
            r"NO_OF_FRAMES says 9\d+; the file may be truncated",
        ),
        (
            lambda s: s.replace("NO_OF_MARKERS\t7", "NO_OF_MARKERS\t6"),
            r"line 10: 7 marker names but NO_OF_MARKERS says 6",
        ),
        (lambda s: s.replace("FREQUENCY\t100\n", ""), r"line 11: the header lacks FREQUENCY"),
        (
            lambda s: s.replace("FREQUENCY\t100", "FREQUENCY\t-100"),
            r"line 4: FREQUENCY must be a positive frame rate",
        ),
        (
            lambda s: s.replace("RELB Y", "RELB y"),
            r"line 12, column 10: expected 'RELB Y' \(got 'RELB y'\)",
        ),
        (
            lambda s: s.replace("DATA_INCLUDED\t3D", "DATA_INCLUDED\t6D"),
            r"line 9: DATA_INCLUDED is '6D'",
        ),
        (
            lambda s: s.replace("\n3\t0.02000\t", "\n3\t0.02000\tx\t", 1),
            r"line 15: 25 fields where the first frame row \(line 13\) has 24",
        ),
        (
            lambda s: s.replace("\n5\t0.04000\t", "\n5\t0.04000\t--", 1),
            r"line 17, column 3: '---?\d\S*' is not a number",
        ),
        (
            lambda s: s.replace("NO_OF_CAMERAS", "no_of_cameras"),
            r"line 2: 'no_of_cameras' is not a",
        ),
    ]


@pytest.mark.parametrize(("edit", "message"), qualisys_cases())
def test_malformed_qualisys_tsv_names_file_line_and_column(tmp_path, X, edit, message):
    path = write_qualisys_tsv(tmp_path / "bad.tsv", X, LABELS)
    edited = edit(path.read_text())
    assert edited != path.read_text()
    path.write_text(edited, encoding="utf-8")
    with pytest.raises(FormatError, match=r"bad\.tsv, " + message):
        load_qualisys_tsv(path)


# ------------------------------------------------------------------------ TRC


def test_trc_round_trip_gives_the_same_numbers(tmp_path, X):
    holed = X.copy()
    holed[10:12, 3:6] = np.nan
    for units in ("mm", "m"):
        path = save_trc(tmp_path / f"{units}.trc", holed, POINT_NAMES, 120.0, units=units)
        loaded = load_trc(path, max_gap=0.0 if units == "m" else 0.2, point_names=["sternum"])
        np.testing.assert_allclose(loaded[0], X[:, :3], rtol=1e-15, atol=0)  # shortest repr
        assert loaded.rate == 120.0 and loaded.metadata["format"] == "TRC"
        full = load_trc(path)
        np.testing.assert_allclose(full[0][12:], X[12:], rtol=1e-15, atol=0)
        np.testing.assert_allclose(full[0][10:12, 3:6], X[10:12, 3:6], atol=0.005)  # filled
    with pytest.raises(ValueError, match=r"m\.trc: marker 'shoulder' is missing in frames 10-11"):
        load_trc(tmp_path / "m.trc", max_gap=0.0)


def test_trc_from_motion_analysis_with_trailing_tabs_and_no_blank_line(tmp_path, X):
    path = write_motion_analysis_trc(tmp_path / "cortex.trc", X, LABELS, rate=60.0)
    loaded = load_trc(path, point_names=MAPPING)
    assert loaded.rate == 60.0 and loaded.point_names == list(POINT_NAMES)
    np.testing.assert_allclose(loaded[0], X, atol=1e-9)
    np.testing.assert_allclose(
        load_trc(path, units="cm", point_names=["STRN"])[0], X[:, :3] * 10, atol=1e-8
    )


def trc_cases():
    return [
        (1, lambda s: "PathType\t4", r"line 1: a TRC file starts with 'PathFileType'"),
        (2, lambda s: s.replace("Units", "Unit"), r"line 2: the header keys lack Units"),
        (3, lambda s: s.replace("\tmm\t", "\t"), r"line 3: 7 values for the 8 header keys"),
        (
            3,
            lambda s: s.replace("\tmm\t", "\tinch\t"),
            r"states units 'inch' \(line 3\).*pass units=",
        ),
        (
            3,
            lambda s: s.replace("\t7\t", "\t6\t"),
            r"line 4: expected 'Frame#', 'Time' and 6 marker",
        ),
        (3, lambda s: s.replace("60.00\t", "0\t", 1), r"line 3: DataRate must be a positive frame"),
        (
            3,
            lambda s: s.replace("\t7\t", "\tseven\t"),
            r"line 3: NumMarkers must be a whole number",
        ),
        (5, lambda s: s.replace("\tZ7", ""), r"line 5: 20 component labels"),
        (
            9,
            lambda s: s + "\t1.0\t2.0",
            r"line 9: 26 fields where the first frame row \(line 6\) has 24",
        ),
        (9, lambda s: s.replace("\t", "\tabc", 3), r"line 9, column 3: 'abc\S*' is not a number"),
    ]


@pytest.mark.parametrize(("line", "edit", "message"), trc_cases())
def test_malformed_trc_names_file_line_and_column(tmp_path, X, line, edit, message):
    path = write_motion_analysis_trc(tmp_path / "bad.trc", X, LABELS)
    edit_line(path, line, edit)
    with pytest.raises(ValueError, match=r"bad\.trc.*" + message):
        load_trc(path)


def test_truncated_trc_is_refused_by_its_frame_count(tmp_path, X):
    path = write_motion_analysis_trc(tmp_path / "cut.trc", X, LABELS)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(FormatError, match=rf"{len(X) - 3} frame rows but NumFrames says {len(X)}"):
        load_trc(path)


def test_save_trc_refuses_bad_input(tmp_path, X):
    with pytest.raises(ValueError, match=r"X must have shape \(n_frames, 3 \* n_points\)"):
        save_trc(tmp_path / "a.trc", X, ["one"], 60.0)
    with pytest.raises(ValueError, match="free of tabs"):
        save_trc(tmp_path / "a.trc", X[:, :3], ["a\tb"], 60.0)
    with pytest.raises(ValueError, match="rate must be a positive frame rate"):
        save_trc(tmp_path / "a.trc", X[:, :3], ["a"], 0.0)


# ------------------------------------------------------------------ detection


def test_text_exports_are_recognised_by_their_content_whatever_their_suffix(tmp_path, X):
    from parametric_hmm.datasets import detect_format

    files = {
        "vicon-csv": write_vicon_csv(tmp_path / "nexus.csv", X, LABELS),
        "qualisys-tsv": write_qualisys_tsv(tmp_path / "qtm.txt", X, LABELS),
        "trc": save_trc(tmp_path / "markers.data", X, POINT_NAMES, 60.0),
    }
    for name, path in files.items():
        assert detect_format(path) == name
        loaded = load_movements(path, label="grasp")
        assert loaded.labels == ["grasp"] and loaded.n_dims == 21
    with pytest.raises(ValueError, match="TRC file at 60 Hz, which disagrees with rate=100"):
        load_movements(files["trc"], rate=100.0)
