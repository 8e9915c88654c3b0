"""The reach-to-grasp layout (dataset/data/P<i>/P<i>_<S|M|L>_<nn>.csv), written here."""

import numpy as np
import pytest

from _formats import DAMAGE_KINDS, damage_csv
from parametric_hmm.datasets import (
    REACH_TO_GRASP_EDGES,
    DroppedTrialsWarning,
    load_reach_to_grasp,
)

BODY = ["Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "MidHip"]
FINGERS = [
    "PalmBase", "Thumb1CMC", "Thumb2Knuckles", "Thumb3IP", "Thumb4FingerTip",
    *(f"{finger}{k}" for finger in ("Index", "Middle", "Ring", "Pinky")
      for k in ("1Knuckles", "2PIP", "3DIP", "4FingerTip")),
]  # fmt: skip
JOINTS = BODY + [f"L{name}" for name in FINGERS] + [f"R{name}" for name in FINGERS]
HEADER = ["Time", *(f"{joint}.{c}" for joint in JOINTS for c in ("x", "y", "prob"))]


def frame_row(t, k):
    """Joint j at x = 100 + j + 50 t, y = 200 - j, confidence 0.8."""
    cells = [f"{t!r}"]
    for j in range(len(JOINTS)):
        cells += [f"{100 + j + 50 * t:.6f}", f"{200 - j:.6f}", "0.8"]
    return cells


def write_trial(path, n_frames=40, rng=None):
    rng = rng or np.random.default_rng(0)
    time = np.concatenate([[0.0], np.cumsum(rng.uniform(0.012, 0.022, n_frames - 1))])
    rows = [HEADER] + [frame_row(float(t), k) for k, t in enumerate(time)]
    path.write_text("\n".join(",".join(row) for row in rows) + "\n")
    return time


def write_dataset(root, participants=(1, 2), sizes="SML", repetitions=2):
    dataset = root / "dataset"
    times = [["Movement", "RtG onset", "RtG end"]]
    rng = np.random.default_rng(1)
    for p in participants:
        folder = dataset / "data" / f"P{p}"
        folder.mkdir(parents=True)
        for size in sizes:
            for n in range(1, repetitions + 1):
                name = f"P{p}_{size}_{n:02d}.csv"
                time = write_trial(folder / name, rng=rng)
                times.append([name, repr(float(time[5])), repr(float(time[30]))])
    (dataset / "RtG_onset_end.csv").write_text("\n".join(",".join(r) for r in times) + "\n")
    return dataset


def test_reach_windows_cube_edges_subjects_and_names(tmp_path):
    dataset = write_dataset(tmp_path)
    movements = load_reach_to_grasp(tmp_path)
    assert len(movements) == 12 and movements.labels == ["grasp"] * 12
    assert movements.point_names == JOINTS and movements.point_dim == 2
    assert movements.units == "px" and movements.rate == 60.0
    assert movements.subjects[:6] == ["P1"] * 6
    assert movements.metadata["files"][:2] == ["P1_L_01.csv", "P1_L_02.csv"]
    edges = dict(zip(movements.metadata["files"], movements.settings[:, 0], strict=True))
    assert edges["P2_S_01.csv"] == REACH_TO_GRASP_EDGES["S"] == 0.025
    assert edges["P1_M_02.csv"] == 0.055 and edges["P1_L_01.csv"] == 0.075
    # the reach runs from time[5] to time[30]; x of joint 0 is 100 + 50 t
    first = movements[0]
    lines = (dataset / "data" / "P1" / "P1_L_01.csv").read_text().splitlines()
    onset = float(lines[6].split(",")[0])
    np.testing.assert_allclose(first[0, 0], 100 + 50 * onset, atol=1e-4)
    np.testing.assert_allclose(np.diff(first[:, 0]), 50 / 60.0, atol=1e-4)
    full = load_reach_to_grasp(dataset, participants=["P2", 1], window="full")
    assert full.subjects[0] == "P2" and full.metadata["participants"] == ["P2", "P1"]
    assert full.lengths[0] > movements.lengths[0]


def test_low_confidence_joints_are_filled_gaps(tmp_path):
    dataset = write_dataset(tmp_path, participants=(1,), sizes="S", repetitions=1)
    path = dataset / "data" / "P1" / "P1_S_01.csv"
    rows = [line.split(",") for line in path.read_text().splitlines()]
    wrist = HEADER.index("RWrist.x")
    for k in (10, 11):
        rows[k][wrist : wrist + 3] = ["0", "0", "0"]
    rows[12][wrist : wrist + 3] = ["999", "999", "0.05"]
    path.write_text("\n".join(",".join(r) for r in rows) + "\n")
    movements = load_reach_to_grasp(dataset, window="full", rate=30.0)
    X = movements[0][:, movements.point_columns("RWrist")]
    assert np.all(np.isfinite(X)) and X[:, 0].max() < 200
    np.testing.assert_allclose(X[:, 1], 197.0, atol=1e-6)


def damage(path, kind):
    damage_csv(path, kind, row=8, column=4, keep=3)


KINDS = DAMAGE_KINDS


def test_each_kind_of_damaged_file_is_dropped_with_one_warning(tmp_path):
    dataset = write_dataset(tmp_path, participants=(1,), sizes="SML", repetitions=3)
    names = sorted(p.name for p in (dataset / "data" / "P1").iterdir())
    for name, kind in zip(names, KINDS, strict=False):
        damage(dataset / "data" / "P1" / name, kind)
    with pytest.warns(DroppedTrialsWarning, match=r"dropped 6 of 9 trials") as caught:
        movements = load_reach_to_grasp(dataset)
    assert len(caught) == 1 and len(movements) == 3
    dropped = movements.metadata["dropped"]
    assert [item["reason"] for item in dropped] == KINDS
    assert [item["file"] for item in dropped] == names[:6]
    assert (dropped[2]["line"], dropped[2]["column"]) == (9, "RShoulder.x")
    assert (dropped[4]["line"], dropped[4]["column"]) == (10, "Time")


@pytest.mark.parametrize("kind", KINDS)
def test_errors_raise_names_the_file(tmp_path, kind):
    dataset = write_dataset(tmp_path, participants=(1,), sizes="S", repetitions=2)
    damage(dataset / "data" / "P1" / "P1_S_01.csv", kind)
    with pytest.raises(ValueError, match=r"P1_S_01.csv"):
        load_reach_to_grasp(dataset, errors="raise")


def test_a_trial_without_reach_times_is_dropped_only_for_the_reach_window(tmp_path):
    dataset = write_dataset(tmp_path, participants=(1,), sizes="S", repetitions=2)
    times = dataset / "RtG_onset_end.csv"
    times.write_text("\n".join(times.read_text().splitlines()[:2]) + "\n")
    with pytest.warns(DroppedTrialsWarning, match="1 no reach times"):
        assert len(load_reach_to_grasp(dataset)) == 1
    assert len(load_reach_to_grasp(dataset, window="full")) == 2


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"window": "grasp"}, 'window must be "reach" or "full"'),
        ({"rate": 0}, "rate must be a positive"),
        ({"min_confidence": 2.0}, r"min_confidence must lie in \[0, 1\]"),
        ({"participants": [9]}, "participant P9 is not in"),
        ({"participants": ["one"]}, "numbers or names like 3 or 'P3'"),
        ({"errors": "ignore"}, "errors must be 'drop' or 'raise'"),
    ],
)
def test_bad_options_are_refused(tmp_path, arguments, message):
    write_dataset(tmp_path, participants=(1,), sizes="S", repetitions=1)
    with pytest.raises(ValueError, match=message):
        load_reach_to_grasp(tmp_path, **arguments)


def test_a_folder_of_another_layout_is_refused(tmp_path):
    with pytest.raises(ValueError, match="does not hold the reach-to-grasp layout"):
        load_reach_to_grasp(tmp_path)
    with pytest.raises(ValueError, match="is not a folder"):
        load_reach_to_grasp(tmp_path / "nowhere")


def test_a_repeated_time_stamp_is_left_out_not_the_trial(tmp_path):
    dataset = write_dataset(tmp_path, participants=(1,), sizes="S", repetitions=1)
    path = dataset / "data" / "P1" / "P1_S_01.csv"
    lines = path.read_text().splitlines()
    cells = lines[-1].split(",")
    cells[0] = lines[-2].split(",")[0]  # the last frame repeats the time before it
    path.write_text("\n".join([*lines[:-1], ",".join(cells)]) + "\n")
    movements = load_reach_to_grasp(dataset, window="full")
    assert movements.metadata["dropped"] == [] and len(movements) == 1
