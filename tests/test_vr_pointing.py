"""The loader of the modelling-human-pointing capture, on a self-written copy of its layout."""

import csv
import warnings
from pathlib import Path

import numpy as np
import pytest

import parametric_hmm as ph
from _formats import DAMAGE_KINDS, damage_csv
from _vr_pointing_fixture import TARGETS, write_capture, write_trial
from conftest import POINTING
from parametric_hmm.datasets import DroppedTrialsWarning

REAL = POINTING
needs_real = pytest.mark.skipif(
    not (REAL / "raw_data").is_dir(),
    reason=f"the real VR pointing capture is not at {REAL} (it is not redistributed)",
)


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    return write_capture(tmp_path_factory.mktemp("vr"), participants=(1, 2, 3), seed=1)


def load_quietly(root, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedTrialsWarning)
        return ph.datasets.load_vr_pointing(root, **options)


def read_rows(path):
    with Path(path).open(newline="") as stream:
        return list(csv.reader(stream))


# ---------------------------------------------------------------- the set


def test_loads_every_trial_with_target_subject_and_names(capture):
    movements = ph.datasets.load_vr_pointing(capture.parent)
    assert len(movements) == 3 * 27
    assert set(movements.labels) == {"point"}
    assert movements.subjects == ["1"] * 27 + ["2"] * 27 + ["3"] * 27
    assert movements.point_names == list(ph.datasets.VR_POINTING_POINTS)
    assert movements.n_dims == 21 and movements.rate == 50.0
    meta = movements.metadata
    assert "modelling-human-pointing" in meta["source"] and meta["dropped"] == []
    # every sequence's target is the one its trial id has in collections.csv
    for (pid, trial), target in zip(meta["trials"], movements.settings, strict=True):
        rows = {int(r[0]): r[1:] for r in read_rows(capture / pid / "collections.csv")[1:]}
        np.testing.assert_allclose(target, np.array(rows[trial], dtype=float))


def test_raw_data_folder_itself_is_accepted(capture):
    a = ph.datasets.load_vr_pointing(capture.parent, participants=[2])
    b = ph.datasets.load_vr_pointing(capture, participants=["2"])
    assert a.metadata["trials"] == b.metadata["trials"]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_participants_are_loaded_in_the_order_asked(capture):
    movements = ph.datasets.load_vr_pointing(capture, participants=[3, "1"])
    assert movements.subjects == ["3"] * 27 + ["1"] * 27
    assert movements.metadata["participants"] == ["3", "1"]


def test_resampling_interpolates_the_recorded_time_stamps(tmp_path):
    raw = write_capture(tmp_path, participants=(1,), targets=TARGETS[:1])
    time = np.concatenate([[0.0], np.cumsum(np.tile([0.017, 0.029, 0.021], 30))])
    # positions linear in time: any correct interpolation reproduces them exactly
    slope = np.linspace(-1.0, 1.0, 21)
    positions = 0.3 + time[:, None] * slope[None, :]
    write_trial(raw / "1" / "collection_0.csv", time, positions, np.random.default_rng(0))
    for rate in (50.0, 120.0):
        X = ph.datasets.load_vr_pointing(raw, rate=rate)[0]
        grid = time[-1] - np.arange(len(X))[::-1] / rate
        assert grid[0] >= 0.0 and grid[0] < 1.0 / rate
        np.testing.assert_allclose(X, 0.3 + grid[:, None] * slope[None, :], atol=1e-6)
        np.testing.assert_allclose(X[-1], positions[-1], atol=1e-6)  # the final posture kept


def test_calibration_and_body_measurements(capture):
    people = ph.datasets.load_vr_pointing_participants(capture.parent)
    assert list(people) == ["1", "2", "3"]
    person = people["2"]
    assert person.handedness == "Right" and person.gender == "Female"
    assert person.measurements["height"] == pytest.approx(1.7)
    assert person.measurements["forearm_length"] == pytest.approx(0.26)
    assert person.calibration.shape == (3, 21) and not person.calibration.flags.writeable
    rows = read_rows(capture / "2" / "calibration.csv")
    np.testing.assert_allclose(person.calibration, np.array(rows[1:], dtype=float)[:, 1:22])
    assert list(ph.datasets.load_vr_pointing_participants(capture, [3])) == ["3"]


def test_the_27_targets():
    targets = ph.datasets.vr_pointing_targets()
    assert targets.shape == (27, 3) and len(np.unique(targets, axis=0)) == 27
    assert {tuple(t) for t in targets} == {tuple(t) for t in TARGETS}


# ---------------------------------------------------------- broken trials


def test_broken_trials_are_dropped_with_reasons_and_one_warning(tmp_path):
    raw = write_capture(tmp_path, participants=(1, 2), broken=True)
    with pytest.warns(DroppedTrialsWarning, match=r"dropped 4 of 58 trials") as caught:
        movements = ph.datasets.load_vr_pointing(raw)
    assert len(caught) == 1
    assert len(movements) == 54
    reasons = {item["trial"]: item["reason"] for item in movements.metadata["dropped"]}
    assert reasons == {
        27: "missing file",
        28: "too few frames",
        29: "too long",
        30: "time not increasing",
    }
    assert all(item["participant"] == "1" for item in movements.metadata["dropped"])
    kept = {trial for pid, trial in movements.metadata["trials"] if pid == "1"}
    assert kept == set(range(27))


def test_duration_limits_are_settings(tmp_path):
    raw = write_capture(tmp_path, participants=(1,), broken=True)
    movements = load_quietly(raw, max_duration=20.0)
    assert {item["reason"] for item in movements.metadata["dropped"]} == {
        "missing file",
        "too few frames",
        "time not increasing",
    }
    assert np.max(movements.durations) > 11.0
    with pytest.raises(ValueError, match="max_duration must exceed min_duration"):
        ph.datasets.load_vr_pointing(raw, min_duration=2.0, max_duration=1.0)
    with pytest.raises(ValueError, match="rate must be positive"):
        ph.datasets.load_vr_pointing(raw, rate=0)


def test_no_usable_trial_is_an_error(tmp_path):
    raw = write_capture(tmp_path, participants=(1,), targets=TARGETS[:2])
    with pytest.warns(DroppedTrialsWarning), pytest.raises(ValueError, match="no usable trial"):
        ph.datasets.load_vr_pointing(raw, min_duration=5.0)


# ------------------------------------------------------------------ errors


def test_wrong_folder(tmp_path):
    with pytest.raises(ValueError, match="is not a folder"):
        ph.datasets.load_vr_pointing(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="does not hold the modelling-human-pointing layout"):
        ph.datasets.load_vr_pointing(tmp_path / "empty")


def test_missing_participant(capture):
    with pytest.raises(ValueError, match=r"participant 9 is not in .*found participants 1, 2, 3"):
        ph.datasets.load_vr_pointing(capture, participants=[1, 9])
    with pytest.raises(ValueError, match="whole numbers"):
        ph.datasets.load_vr_pointing(capture, participants=["one"])
    with pytest.raises(ValueError, match="at least one participant"):
        ph.datasets.load_vr_pointing(capture, participants=[])


def test_participant_without_a_row_in_participants_csv(tmp_path):
    raw = write_capture(tmp_path, participants=(1, 2), targets=TARGETS[:1])
    rows = read_rows(raw / "participants.csv")
    with (raw / "participants.csv").open("w", newline="") as stream:
        csv.writer(stream).writerows(rows[:2])
    with pytest.raises(ValueError, match=r"participants\.csv has no row for participant 2"):
        ph.datasets.load_vr_pointing_participants(raw)


def test_malformed_cell_names_file_line_and_column(tmp_path):
    raw = write_capture(tmp_path, participants=(1,), targets=TARGETS[:2])
    path = raw / "1" / "collection_1.csv"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:4] + [lines[4] + ",0.1"] + lines[5:]) + "\n")
    with pytest.raises(ValueError, match=r"collection_1.csv, line 5: 44 fields but the header"):
        ph.datasets.load_vr_pointing(raw, errors="raise")
    path.write_text("\n".join(lines) + "\n")
    rows = read_rows(path)
    rows[4][rows[0].index("hmd.Y")] = "1.5x"
    with path.open("w", newline="") as stream:
        csv.writer(stream).writerows(rows)
    with pytest.raises(
        ValueError, match=r"collection_1.csv, line 5, column hmd.Y: '1.5x' is not a number"
    ):
        ph.datasets.load_vr_pointing(raw, errors="raise")
    with pytest.warns(DroppedTrialsWarning, match="dropped 1 of 2 trials"):
        movements = ph.datasets.load_vr_pointing(raw)
    assert movements.metadata["dropped"] == [
        {
            "participant": "1",
            "trial": 1,
            "file": "collection_1.csv",
            "reason": "not a number",
            "detail": "'1.5x' is not a number",
            "line": 5,
            "column": "hmd.Y",
        }
    ]


def damage(path, kind):
    damage_csv(path, kind, row=3, column=2, keep=4)


KINDS = DAMAGE_KINDS


def test_each_kind_of_damaged_trial_file_is_dropped_and_counted_once(tmp_path):
    raw = write_capture(tmp_path, participants=(1,), targets=TARGETS[: len(KINDS) + 1])
    for trial, kind in enumerate(KINDS):
        damage(raw / "1" / f"collection_{trial}.csv", kind)
    with pytest.warns(DroppedTrialsWarning, match=f"dropped {len(KINDS)} of 7 trials") as caught:
        movements = ph.datasets.load_vr_pointing(raw)
    assert len(caught) == 1 and len(movements) == 1
    dropped = movements.metadata["dropped"]
    assert [item["reason"] for item in dropped] == KINDS
    assert [item["file"] for item in dropped] == [f"collection_{k}.csv" for k in range(6)]
    assert dropped[1]["line"] == len((raw / "1" / "collection_1.csv").read_text().splitlines())
    assert (dropped[2]["line"], dropped[2]["column"]) == (4, "indexfinger.Y")
    assert (dropped[4]["line"], dropped[4]["column"]) == (5, "time")


@pytest.mark.parametrize("kind", KINDS)
def test_errors_raise_names_the_damaged_file(tmp_path, kind):
    raw = write_capture(tmp_path, participants=(1,), targets=TARGETS[:2])
    damage(raw / "1" / "collection_0.csv", kind)
    with pytest.raises(ValueError, match=r"collection_0.csv"):
        ph.datasets.load_vr_pointing(raw, errors="raise")
    with pytest.raises(ValueError, match="errors must be 'drop' or 'raise'"):
        ph.datasets.load_vr_pointing(raw, errors="ignore")


def test_missing_column_and_malformed_target(tmp_path):
    raw = write_capture(tmp_path, participants=(1,), targets=TARGETS[:2])
    path = raw / "1" / "collections.csv"
    rows = read_rows(path)
    rows[2][2] = "high"
    with path.open("w", newline="") as stream:
        csv.writer(stream).writerows(rows)
    with pytest.raises(
        ValueError, match=r"collections.csv, line 3, column 'trueTarget.Y': 'high' is not"
    ):
        ph.datasets.load_vr_pointing(raw)
    rows[0][1] = "target.X"
    with path.open("w", newline="") as stream:
        csv.writer(stream).writerows(rows)
    with pytest.raises(ValueError, match=r"line 1: the header has no column trueTarget.X"):
        ph.datasets.load_vr_pointing(raw)


# --------------------------------------------------------------- real files


@needs_real
def test_real_capture_development_split():
    with pytest.warns(DroppedTrialsWarning, match=r"dropped (\d+) of 1080 trials"):
        movements = ph.datasets.load_vr_pointing(REAL)
    dropped = movements.metadata["dropped"]
    assert len(movements) + len(dropped) == 1080
    assert len(dropped) <= 20  # SOURCE.md: "a few are broken"
    assert sorted(set(movements.subjects), key=int) == [str(k) for k in range(1, 9)]
    assert {tuple(t) for t in movements.settings} == {
        tuple(t) for t in ph.datasets.vr_pointing_targets()
    }
    assert 0.5 <= movements.durations.min() and movements.durations.max() <= 10.0
    assert np.median(movements.durations) == pytest.approx(1.6, abs=0.2)
    # the final finger lies ahead of the person, the headset at eye height
    finger = np.array([X[-1, movements.point_columns("index_finger")] for X in movements])
    head = np.array([X[-1, movements.point_columns("headset")] for X in movements])
    assert np.all(finger[:, 2] > head[:, 2] - 0.3)
    assert 1.3 < np.median(head[:, 1]) < 1.9


@needs_real
def test_real_participants_file():
    people = ph.datasets.load_vr_pointing_participants(REAL)
    assert list(people) == [str(k) for k in range(1, 9)]
    for person in people.values():
        assert 1.5 < person.measurements["height"] < 2.1
        assert person.calibration.shape == (3, 21)
