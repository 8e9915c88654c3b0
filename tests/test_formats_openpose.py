"""OpenPose --write_json folders, written here in OpenPose's own layout."""

import json

import numpy as np
import pytest

from parametric_hmm.datasets import (
    HAND_21,
    OPENPOSE_BODY_25,
    DroppedTrialsWarning,
    MovementSet,
    load_openpose,
)


def keypoints(n, frame, offset=0.0, confidence=0.9):
    """x, y, c per keypoint: keypoint k at (100 + 10 k + frame, 200 + offset)."""
    xy = np.column_stack([100.0 + 10 * np.arange(n) + frame, np.full(n, 200.0 + offset)])
    return np.column_stack([xy, np.full(n, confidence)]).ravel().tolist()


def write_frame(folder, video, frame, people):
    content = {"version": 1.3, "people": people}
    path = folder / f"{video}_{frame:012d}_keypoints.json"
    path.write_text(json.dumps(content))
    return path


def person(frame, hands=True):
    entry = {
        "person_id": [-1],
        "pose_keypoints_2d": keypoints(25, frame),
        "face_keypoints_2d": [],
        "pose_keypoints_3d": [],
    }
    if hands:
        entry["hand_left_keypoints_2d"] = keypoints(21, frame, offset=50.0)
        entry["hand_right_keypoints_2d"] = keypoints(21, frame, offset=-50.0)
    return entry


def write_video(folder, video="reach", n_frames=6, hands=True):
    return [write_frame(folder, video, f, [person(f, hands)]) for f in range(n_frames)]


def test_body_keypoints_are_2d_points_in_pixels(tmp_path):
    write_video(tmp_path)
    movements = load_openpose(tmp_path, rate=30.0, label="reach", subject="Ana")
    assert isinstance(movements, MovementSet) and len(movements) == 1
    assert movements.point_names == list(OPENPOSE_BODY_25)
    assert (movements.point_dim, movements.units, movements.n_dims) == (2, "px", 50)
    X = movements[0]
    assert X.shape == (6, 50)
    np.testing.assert_allclose(
        X[:, movements.point_columns("Neck")], [[110 + f, 200] for f in range(6)]
    )
    assert movements.labels == ["reach"] and movements.subjects == ["Ana"]
    assert movements.metadata["videos"] == ["reach"] and movements.metadata["frames"] == [[0, 5]]


def test_hands_follow_the_body_under_side_prefixed_names(tmp_path):
    write_video(tmp_path)
    movements = load_openpose(tmp_path, rate=30.0, parts=["body", "left_hand", "right_hand"])
    assert movements.n_points == 25 + 21 + 21
    assert (
        movements.point_names[25] == "left_wrist" and movements.point_names[-1] == "right_pinky_tip"
    )
    assert HAND_21[4] == "thumb_tip"
    np.testing.assert_allclose(
        movements[0][0, movements.point_columns("left_thumb_tip")], [140, 250]
    )
    hands = load_openpose(tmp_path, rate=30.0, parts="right_hand")
    np.testing.assert_allclose(hands[0][2, hands.point_columns("right_wrist")], [102, 150])


def test_low_confidence_zero_keypoints_and_missing_frames_become_filled_gaps(tmp_path):
    paths = write_video(tmp_path, n_frames=8)
    doubtful = person(3)
    flat = np.array(doubtful["pose_keypoints_2d"]).reshape(25, 3)
    flat[1] = [999.0, 999.0, 0.05]  # Neck, below min_confidence
    flat[2] = 0.0  # RShoulder not detected
    doubtful["pose_keypoints_2d"] = flat.ravel().tolist()
    write_frame(tmp_path, "reach", 3, [doubtful])
    paths[5].unlink()  # frame 5 missing
    write_frame(tmp_path, "reach", 6, [])  # nobody seen
    movements = load_openpose(tmp_path, rate=30.0)
    X = movements[0]
    assert X.shape == (8, 50) and np.all(np.isfinite(X))
    np.testing.assert_allclose(X[3, movements.point_columns("Neck")], [113, 200], atol=1e-6)
    np.testing.assert_allclose(
        X[5:7, movements.point_columns("RShoulder")], [[125, 200], [126, 200]], atol=1e-6
    )


def test_each_video_is_one_trial_and_damaged_ones_are_dropped_once(tmp_path):
    write_video(tmp_path, "a")
    write_video(tmp_path, "b")
    write_video(tmp_path, "c")
    write_video(tmp_path, "d", n_frames=1)
    (tmp_path / "b_000000000002_keypoints.json").write_text('{"people": [')
    (tmp_path / "c_000000000001_keypoints.json").write_text("")
    (tmp_path / "notes.txt").write_text("not a frame")
    with pytest.warns(DroppedTrialsWarning, match="dropped 3 of 4 trials") as caught:
        movements = load_openpose(tmp_path, rate=30.0)
    assert len(caught) == 1 and movements.metadata["videos"] == ["a"]
    reasons = {item["video"]: item["reason"] for item in movements.metadata["dropped"]}
    assert reasons == {"b": "not JSON", "c": "empty file", "d": "too few frames"}
    assert movements.metadata["dropped"][0]["file"] == "b_000000000002_keypoints.json"
    with pytest.raises(ValueError, match=r"b_000000000002_keypoints.json, line 1, column 13"):
        load_openpose(tmp_path, rate=30.0, errors="raise")


def test_a_gap_too_long_or_a_wrong_keypoint_count_drops_the_video(tmp_path):
    write_video(tmp_path, "long", n_frames=20)
    for frame in range(3, 15):
        write_frame(tmp_path, "long", frame, [])
    write_video(tmp_path, "short")
    write_frame(tmp_path, "short", 2, [{"pose_keypoints_2d": [1.0, 2.0, 0.9]}])
    write_video(tmp_path, "fine")
    with pytest.warns(DroppedTrialsWarning):
        movements = load_openpose(tmp_path, rate=30.0)
    reasons = {item["video"]: item["reason"] for item in movements.metadata["dropped"]}
    assert reasons == {"long": "unfillable gap", "short": "wrong keypoint count"}
    with pytest.warns(DroppedTrialsWarning, match="dropped 1 of 3"):
        lenient = load_openpose(tmp_path, rate=30.0, max_gap=1.0)
    assert lenient.metadata["videos"] == ["fine", "long"]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"rate": 0.0}, "rate must be a positive"),
        ({"rate": 30.0, "parts": ["face"]}, "parts must be distinct names"),
        ({"rate": 30.0, "min_confidence": 1.5}, r"min_confidence must lie in \[0, 1\]"),
        ({"rate": 30.0, "person": -1}, "person must be an index"),
        ({"rate": 30.0, "errors": "skip"}, "errors must be 'drop' or 'raise'"),
    ],
)
def test_bad_options_are_refused(tmp_path, arguments, message):
    write_video(tmp_path)
    with pytest.raises(ValueError, match=message):
        load_openpose(tmp_path, **arguments)


def test_a_folder_without_openpose_files_is_refused(tmp_path):
    with pytest.raises(ValueError, match="holds no OpenPose file"):
        load_openpose(tmp_path, rate=30.0)
    with pytest.raises(ValueError, match="is not a folder"):
        load_openpose(tmp_path / "nowhere", rate=30.0)
