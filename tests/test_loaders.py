"""Loaders for recorded data (C3D, CSV, NumPy) and marker-gap filling."""

import csv

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.datasets import (
    POINT_NAMES,
    MovementSet,
    fill_gaps,
    load_c3d,
    load_csv,
    load_movements,
    load_numpy,
    missing_frames,
    simulate_table_top,
)

ezc3d = pytest.importorskip("ezc3d")

C3D_LABELS = ["STRN", "RSHO", "RELB", "RWRA", "RFIN", "RKNU", "RTHU"]
MAPPING = dict(zip(C3D_LABELS, POINT_NAMES, strict=True))


@pytest.fixture(scope="module")
def movement():
    """One simulated grasp, metres, with 1 mm marker noise."""
    return simulate_table_top("grasp", [[0.15, 0.3]], seed=2)[0]


def write_c3d(path, X, labels, *, rate=60.0, units="mm", scale=1000.0, residuals=None):
    """Write points (n_frames, 3 * n_markers) in metres to a real C3D file with ezc3d."""
    content = ezc3d.c3d()
    content["parameters"]["POINT"]["RATE"]["value"] = [rate]
    content["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    if units is not None:
        content["parameters"]["POINT"]["UNITS"]["value"] = [units]
    n_frames = len(X)
    points = np.ones((4, len(labels), n_frames))
    points[:3] = (scale * np.asarray(X)).reshape(n_frames, len(labels), 3).transpose(2, 1, 0)
    content["data"]["points"] = points
    if residuals is not None:  # a negative residual marks an invalid (occluded) marker
        content["data"]["meta_points"] = {
            "residuals": residuals[None],
            "camera_masks": np.zeros((7, len(labels), n_frames), dtype=bool),
        }
    content.write(str(path))
    return path


def write_csv(path, X, names, *, rate=None, fmt="%.9f"):
    header = [f"{name}_{axis}" for name in names for axis in "xyz"]
    data = np.asarray(X)
    if rate is not None:
        header = ["time", *header]
        data = np.column_stack([np.arange(len(X)) / rate, data])
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt=fmt)
    return path


# ------------------------------------------------------------------------ C3D


def test_c3d_round_trip_is_exact_to_a_micrometre(tmp_path, movement):
    path = write_c3d(tmp_path / "trial.c3d", movement, C3D_LABELS)
    loaded = load_c3d(path, point_names=MAPPING, label="grasp", setting=(0.15, 0.3), subject="S1")
    assert isinstance(loaded, MovementSet) and len(loaded) == 1
    assert loaded.point_names == list(POINT_NAMES)
    assert loaded.rate == 60.0
    assert loaded.labels == ["grasp"] and loaded.subjects == ["S1"]
    np.testing.assert_array_equal(loaded.settings, [[0.15, 0.3]])
    np.testing.assert_allclose(loaded[0], movement, atol=1e-6, rtol=0)


def test_c3d_markers_are_chosen_in_order_and_matched_after_a_subject_prefix(tmp_path, movement):
    prefixed = [f"Anna:{label}" for label in C3D_LABELS]
    path = write_c3d(tmp_path / "prefixed.c3d", movement, prefixed, rate=120.0)
    loaded = load_c3d(path, point_names={"RFIN": "index_tip", "STRN": "sternum"})
    assert loaded.point_names == ["index_tip", "sternum"]
    assert loaded.rate == 120.0
    np.testing.assert_allclose(loaded[0][:, :3], movement[:, 12:15], atol=1e-6)
    everything = load_c3d(path)
    assert everything.point_names == prefixed
    assert load_c3d(path, point_names=["Anna:RTHU"]).point_names == ["Anna:RTHU"]


def test_c3d_gaps_from_residuals_nan_and_zeros_are_filled(tmp_path, movement):
    residuals = np.zeros((len(C3D_LABELS), len(movement)))
    residuals[4, 40:44] = -1.0  # occluded fingertip
    X = movement.copy()
    X[60:63, 9:12] = np.nan  # wrist gap as NaN
    X[70:72, 0:3] = 0.0  # sternum gap as zeros
    path = write_c3d(tmp_path / "gaps.c3d", X, C3D_LABELS, residuals=residuals)
    loaded = load_c3d(path, point_names=MAPPING)[0]
    assert np.all(np.isfinite(loaded))
    np.testing.assert_allclose(loaded, movement, atol=0.005)


def test_c3d_gap_longer_than_the_limit_names_file_marker_and_frames(tmp_path, movement):
    residuals = np.zeros((len(C3D_LABELS), len(movement)))
    residuals[4, 30:50] = -1.0
    path = write_c3d(tmp_path / "long.c3d", movement, C3D_LABELS, residuals=residuals)
    message = r"long\.c3d: marker 'index_tip' is missing in frames 30-49 \(20 frames"
    with pytest.raises(ValueError, match=message):
        load_c3d(path, point_names=MAPPING)
    assert len(load_c3d(path, point_names=MAPPING, max_gap=0.5)) == 1


def test_c3d_bad_input_is_refused(tmp_path, movement):
    path = write_c3d(tmp_path / "trial.c3d", movement, C3D_LABELS)
    with pytest.raises(ValueError, match=r"no marker labelled 'LFIN'; its markers are STRN, RSHO"):
        load_c3d(path, point_names={"LFIN": "index_tip"})
    with pytest.raises(ValueError, match=r"span .* m in units='m'.*millimetres \(units='mm'\)"):
        load_c3d(path, units="m")  # the file is in millimetres
    with pytest.raises(ValueError, match="unknown units 'inch'"):
        load_c3d(path, units="inch")
    bare = write_c3d(tmp_path / "bare.c3d", movement, C3D_LABELS, units=None)
    with pytest.raises(ValueError, match=r"does not state POINT:UNITS; pass units='mm' or 'm'"):
        load_c3d(bare)
    np.testing.assert_allclose(load_c3d(bare, units="mm")[0], movement, atol=1e-6)
    with pytest.raises(FileNotFoundError, match="no such C3D file"):
        load_c3d(tmp_path / "absent.c3d")
    with pytest.raises(TypeError, match="point_names must be a mapping or a list"):
        load_c3d(path, point_names="RFIN")


# ------------------------------------------------------------------------ CSV


def test_csv_round_trip_is_exact_to_a_micrometre(tmp_path, movement):
    path = write_csv(tmp_path / "trial.csv", movement, POINT_NAMES)
    loaded = load_csv(path, rate=60.0, label="grasp", setting=(0.15, 0.3))
    assert loaded.point_names == list(POINT_NAMES) and loaded.rate == 60.0
    np.testing.assert_allclose(loaded[0], movement, atol=1e-6, rtol=0)


def test_csv_rate_comes_from_its_time_column_and_units_are_converted(tmp_path, movement):
    path = write_csv(tmp_path / "timed.csv", 1000.0 * movement, POINT_NAMES, rate=100.0)
    loaded = load_csv(path, units="mm", point_names=["wrist", "sternum"])
    assert loaded.rate == pytest.approx(100.0)
    assert loaded.point_names == ["wrist", "sternum"]
    np.testing.assert_allclose(loaded[0][:, :3], movement[:, 9:12], atol=1e-6)
    assert load_csv(path, units="mm", rate=100.0).rate == pytest.approx(100.0)


def test_csv_empty_cells_are_gaps_that_get_filled(tmp_path, movement):
    path = write_csv(tmp_path / "gappy.csv", movement, POINT_NAMES)
    with path.open(newline="") as stream:
        rows = list(csv.reader(stream))
    for frame in range(50, 54):
        rows[1 + frame][12:15] = ["", "", "nan"]
    with path.open("w", newline="") as stream:
        csv.writer(stream).writerows(rows)
    loaded = load_csv(path, rate=60.0)[0]
    np.testing.assert_allclose(loaded[50:54, 12:15], movement[50:54, 12:15], atol=0.005)


def test_planar_csv_gives_two_axes_per_point(tmp_path):
    path = tmp_path / "pen.csv"
    path.write_text("pen_x,pen_y\n0.0,0.1\n0.1,0.2\n0.2,0.4\n")
    loaded = load_csv(path, rate=10.0)
    assert loaded.n_axes == 2 and loaded.point_names == ["pen"]


@pytest.mark.parametrize(
    ("text", "options", "message"),
    [
        ("a_x,a_y,a_z\n1,2,3\n1,2\n", {"rate": 60.0}, r"line 3: 2 fields but the header has 3"),
        ("a_x,a_y,a_z\n1,2,x\n", {"rate": 60.0}, r"line 2, column 'a_z': 'x' is not a number"),
        ("a_x,a_y,a_z,b_x,b_y\n" + "0,0,1,1,1\n" * 3, {"rate": 60.0}, "'b' has no column b_z"),
        ("a_x,a_y,speed\n1,2,3\n", {"rate": 60.0}, "column 'speed' is not <point>_x"),
        ("a_x,a_y,a_z\n0.1,0.2,0.3\n", {}, "no time column; pass rate="),
        ("time,a_x,a_y,a_z\n0,0.1,0,0\n0.1,0.2,0,0\n0.3,0.3,0,0\n", {}, "not evenly spaced"),
        ("time,a_x,a_y,a_z\n0,0.1,0,0\n0.1,0.2,0,0\n", {"rate": 60.0}, "disagrees with its time"),
        ("time,a_x,a_y,a_z\n0,1,0,0\n0,2,0,0\n", {}, "must increase"),
        ("a_x,a_y,a_z\n0.1,0.2,0.3\n", {"rate": 60.0, "point_names": ["b"]}, "no point 'b'"),
        ("a_x,a_y,a_z\n0.1,0.2,0.3\n", {"rate": 60.0, "units": "yd"}, "unknown units 'yd'"),
        (
            "a_x,a_y,a_z,b_x,b_y,b_z\n0.1,0.2,0.3,0.1,0.2,0.301\n",
            {"rate": 60.0, "units": "mm"},
            r"are the coordinates metres \(units='m'\)",
        ),
        ("", {"rate": 60.0}, "is empty"),
        ("a_x,a_y,a_z\n", {"rate": 60.0}, "no frames"),
    ],
)
def test_bad_csv_is_refused_with_a_clear_message(tmp_path, text, options, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_csv(path, **options)


# ---------------------------------------------------------------------- NumPy


def test_numpy_files_load_as_sequences(tmp_path, movement):
    np.save(tmp_path / "one.npy", movement)
    one = load_numpy(tmp_path / "one.npy", rate=60.0, point_names=POINT_NAMES, label="grasp")
    np.testing.assert_array_equal(one[0], movement)
    np.savez(tmp_path / "reps.npz", first=movement, second=movement[::2])
    reps = load_numpy(tmp_path / "reps.npz", rate=60.0, setting=(0.15, 0.3))
    assert reps.lengths.tolist() == [len(movement), len(movement[::2])]
    assert reps.point_names == [f"p{k}" for k in range(7)]
    np.testing.assert_array_equal(reps.settings, [[0.15, 0.3]] * 2)
    saved = simulate_table_top("point", [[0.0, 0.2]], seed=1).save(tmp_path / "set.npz")
    assert load_numpy(saved).labels == ["point"]


def test_numpy_bad_input_is_refused(tmp_path, movement):
    np.save(tmp_path / "one.npy", movement)
    with pytest.raises(ValueError, match="without a frame rate; pass rate="):
        load_numpy(tmp_path / "one.npy")
    np.save(tmp_path / "flat.npy", movement[:, 0])
    with pytest.raises(ValueError, match=r"array 0 must have shape \(n_frames, n_dims\)"):
        load_numpy(tmp_path / "flat.npy", rate=60.0)
    np.save(tmp_path / "objects.npy", np.array([movement, None], dtype=object))
    with pytest.raises(ValueError, match="allow_pickle=False"):
        load_numpy(tmp_path / "objects.npy", rate=60.0)
    np.save(tmp_path / "mm.npy", 1000.0 * movement)
    with pytest.raises(ValueError, match="units='mm'"):
        load_numpy(tmp_path / "mm.npy", rate=60.0)
    assert load_numpy(tmp_path / "mm.npy", rate=60.0, units="mm")[0][0, 0] == pytest.approx(
        movement[0, 0]
    )


def test_load_movements_picks_the_loader_from_the_content_and_suffix(tmp_path, movement):
    write_c3d(tmp_path / "a.c3d", movement, C3D_LABELS)
    write_csv(tmp_path / "a.csv", movement, POINT_NAMES)
    np.save(tmp_path / "a.npy", movement)
    assert load_movements(tmp_path / "a.c3d").point_names == C3D_LABELS
    assert load_movements(tmp_path / "a.csv", rate=60.0).point_names == list(POINT_NAMES)
    assert load_movements(tmp_path / "a.npy", rate=60.0).n_dims == 21
    assert load_movements(tmp_path / "a.c3d", rate=60.0).rate == 60.0  # agrees with the file
    with pytest.raises(ValueError, match=r"at 60 Hz, which disagrees with rate=50\.0; omit rate"):
        load_movements(tmp_path / "a.c3d", rate=50.0)
    (tmp_path / "a.txt").write_text("just some notes\n")
    with pytest.raises(ValueError, match=r"cannot tell the format of .*a\.txt: expected C3D"):
        load_movements(tmp_path / "a.txt")
    with pytest.raises(FileNotFoundError, match="no such file"):
        load_movements(tmp_path / "b.csv")


# ---------------------------------------------------------------------- gaps


@pytest.fixture(scope="module")
def noisy_and_clean():
    positions = [[-0.2, 0.1], [0.15, 0.25], [0.5, 0.4]]
    noisy, clean = (
        [
            X
            for kind in ("point", "grasp")
            for X in simulate_table_top(kind, positions, 2, seed=9, marker_noise=noise)
        ]
        for noise in (0.001, 0.0)
    )
    return noisy, clean


def hold_out(X, columns, centre, length=5):
    gap = np.arange(centre - length // 2, centre - length // 2 + length)
    holed = X.copy()
    holed[gap, columns] = np.nan
    return holed, gap


def test_gap_filling_restores_a_held_out_marker_segment_within_5_mm(noisy_and_clean):
    wrist = slice(9, 12)
    at_rest, at_speed = [], []
    for X, truth in zip(*noisy_and_clean, strict=True):
        speed = np.linalg.norm(np.diff(truth[:, wrist], axis=0), axis=1)
        hold = len(X) // 2
        for centre, errors in ((hold, at_rest), (int(np.argmax(speed[:hold])), at_speed)):
            holed, gap = hold_out(X, wrist, centre)
            filled = fill_gaps(holed, rate=60.0, point_names=POINT_NAMES)
            errors.append(np.linalg.norm(filled[gap, wrist] - truth[gap, wrist], axis=1).max())
            kept = np.setdiff1d(np.arange(len(X)), gap)
            np.testing.assert_array_equal(filled[kept], X[kept])  # valid frames untouched
            np.testing.assert_array_equal(filled[:, :9], X[:, :9])
    assert max(at_rest) < 0.005  # 83 ms gap while the hand holds on the target
    assert np.median(at_speed) < 0.005 and max(at_speed) < 0.01  # at the wrist's peak speed


def test_smoothing_beats_interpolating_through_noisy_neighbours(noisy_and_clean):
    from scipy.interpolate import CubicSpline

    tip = slice(12, 15)
    ours, interpolated = [], []
    for X, truth in zip(*noisy_and_clean, strict=True):
        holed, gap = hold_out(X, tip, len(X) // 2)
        filled = fill_gaps(holed, rate=60.0, point_names=POINT_NAMES)
        valid = np.setdiff1d(np.arange(len(X)), gap)
        plain = CubicSpline(valid, X[valid, tip], axis=0)(gap)
        ours.append(np.linalg.norm(filled[gap, tip] - truth[gap, tip], axis=1).max())
        interpolated.append(np.linalg.norm(plain - truth[gap, tip], axis=1).max())
    assert np.median(ours) < np.median(interpolated)


def test_gap_filling_reproduces_a_straight_line_exactly_and_holds_at_the_ends():
    t = np.arange(40, dtype=float)
    X = np.column_stack([0.002 * t, 0.5 - 0.01 * t, 1.0 + 0.003 * t])
    holed = X.copy()
    holed[10:15] = np.nan
    holed[:3] = np.nan
    holed[-2:] = 0.0
    filled = fill_gaps(holed, rate=60.0, zero_is_gap=True)
    np.testing.assert_allclose(filled[10:15], X[10:15], atol=1e-9)  # smoothing keeps lines
    few = np.array([[0.0, 0.0, 1.0], [np.nan] * 3, [2.0, 0.0, 1.0], [3.0, 0.0, 1.0]])
    np.testing.assert_allclose(fill_gaps(few, rate=60.0)[1], [1.0, 0.0, 1.0])
    np.testing.assert_array_equal(filled[:3], np.repeat(X[3:4], 3, axis=0))
    np.testing.assert_array_equal(filled[-2:], np.repeat(X[-3:-2], 2, axis=0))
    np.testing.assert_array_equal(fill_gaps(X, rate=60.0), X)  # nothing to fill


def test_missing_frames_sees_nan_and_optionally_zeros():
    X = np.ones((4, 6))
    X[1, 0] = np.nan
    X[2, 3:] = 0.0
    np.testing.assert_array_equal(missing_frames(X, 2)[:, 0], [False, True, False, False])
    np.testing.assert_array_equal(
        missing_frames(X, 2, zero_is_gap=True)[:, 1], [False, False, True, False]
    )


@pytest.mark.parametrize(
    ("X", "options", "error", "message"),
    [
        (np.full((5, 3), np.nan), {}, ValueError, "marker 'p0' is missing in every frame"),
        (np.zeros(5), {}, ValueError, r"shape \(n_frames, n_dims\)"),
        (np.zeros((5, 3)), {"rate": 0.0}, ValueError, "rate must be a positive frame rate"),
        (np.zeros((5, 3)), {"max_gap": -1.0}, ValueError, "max_gap must be a duration >= 0"),
        (np.zeros((5, 4)), {}, ValueError, "pass point_names"),
        (np.full((5, 3), np.inf), {}, ValueError, "infinite coordinates"),
        (
            np.r_[np.ones((2, 3)), np.full((3, 3), np.nan)],
            {"max_gap": 0.0, "source": "run 7"},
            ValueError,
            r"run 7: marker 'p0' is missing in frames 2-4 \(3 frames",
        ),
    ],
)
def test_bad_gap_input_is_refused(X, options, error, message):
    with pytest.raises(error, match=message):
        fill_gaps(X, **({"rate": 60.0} | options))


# ------------------------------------------------------------- settings table


def test_a_settings_table_loads_a_folder_of_c3d_trials_with_labels_splits_and_settings(tmp_path):
    trials = simulate_table_top("point", [[0.0, 0.2], [0.3, 0.3]], seed=4)
    trials += simulate_table_top("grasp", [[0.1, 0.25]], seed=5)
    rows = ["file,label,split,x,y"]
    for k, (X, label, p) in enumerate(
        zip(trials.sequences, trials.labels, trials.settings, strict=True)
    ):
        write_c3d(tmp_path / f"trial{k}.c3d", X, C3D_LABELS)
        rows.append(f"trial{k}.c3d,{label},{'train' if k < 2 else 'test'},{p[0]},{p[1]}")
    (tmp_path / "settings.csv").write_text("\n".join(rows) + "\n")
    data = ph.datasets.load_table(tmp_path / "settings.csv", point_names=MAPPING)
    assert set(data) == {"train", "test"}
    assert data["train"].labels == ["point", "point"] and data["test"].labels == ["grasp"]
    np.testing.assert_allclose(data["train"].settings, trials.settings[:2])
    np.testing.assert_allclose(data["test"].sequences[0], trials.sequences[2], atol=1e-6)


def test_a_settings_table_without_needed_columns_or_numbers_is_refused(tmp_path):
    (tmp_path / "settings.csv").write_text("file,x\nt.c3d,0.1\n")
    with pytest.raises(ValueError, match=r"lacks the column\(s\) \['label'\]"):
        ph.datasets.load_table(tmp_path / "settings.csv")
    (tmp_path / "settings.csv").write_text("file,label,x\nt.c3d,point,left\n")
    with pytest.raises(ValueError, match="line 2: the settings \\['left'\\] are not all numbers"):
        ph.datasets.load_table(tmp_path / "settings.csv")


def test_linear_gap_filling_is_interpolation_between_valid_frames_with_no_limit():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(40, 5))  # five coordinates of one tracked body, dropped frames as NaN
    dropped = np.zeros(40, bool)
    dropped[[0, 1, 7, 8, 9, 10, 11, 12, 30, 39]] = True
    holed = X.copy()
    holed[dropped, 2] = np.nan  # one coordinate lost drops the whole frame
    filled = fill_gaps(holed, max_gap=None, point_names=["frame"], method="linear")
    frames = np.arange(40)
    for k in range(5):  # np.interp holds the ends, as the nearest valid frame does
        expected = np.interp(frames, frames[~dropped], X[~dropped, k])
        np.testing.assert_allclose(filled[:, k], expected, atol=1e-15)
    # The stream's path (whole dropped frames, no validation) is the same fill.
    np.testing.assert_array_equal(
        ph.preprocessing.fill_frames(holed, dropped, method="linear"), filled
    )
    with pytest.raises(ValueError, match="method must be one of spline, linear"):
        fill_gaps(holed, rate=60.0, method="cubic")
    with pytest.raises(ValueError, match="rate must be a positive frame rate"):
        fill_gaps(holed, point_names=["frame"])  # a max_gap in seconds needs the rate
