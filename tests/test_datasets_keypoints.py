"""MediaPipe landmark arrays and the named keypoint sets."""

import numpy as np
import pytest

from parametric_hmm.datasets import (
    HAND_21,
    MEDIAPIPE_LANDMARKS,
    MEDIAPIPE_POSE_33,
    OPENPOSE_BODY_25,
    from_mediapipe,
)


def test_the_named_sets_have_the_estimators_sizes_and_unique_names():
    for names, size in [(OPENPOSE_BODY_25, 25), (HAND_21, 21), (MEDIAPIPE_POSE_33, 33)]:
        assert len(names) == len(set(names)) == size
    assert MEDIAPIPE_POSE_33[15:17] == ("left_wrist", "right_wrist")
    assert HAND_21[0] == "wrist" and HAND_21[8] == "index_finger_tip"
    assert OPENPOSE_BODY_25[8] == "MidHip" and set(MEDIAPIPE_LANDMARKS) == {"pose", "hand"}


def test_a_pose_array_becomes_one_sequence_of_named_3d_points():
    rng = np.random.default_rng(0)
    array = rng.uniform(size=(10, 33, 3))
    movements = from_mediapipe(array, rate=30.0, label="wave")
    assert movements.point_names == list(MEDIAPIPE_POSE_33)
    assert (movements.point_dim, movements.units, movements.rate) == (3, "normalised", 30.0)
    np.testing.assert_array_equal(movements[0][:, movements.point_columns("nose")], array[:, 0])
    assert movements.labels == ["wave"] and movements.settings.shape == (1, 0)


def test_a_2d_hand_array_with_visibility_fills_the_unseen_landmarks():
    frames = np.arange(8.0)[:, None, None]
    array = np.broadcast_to(np.concatenate([frames, 2 * frames], axis=2), (8, 21, 2)).copy()
    visibility = np.ones((8, 21))
    visibility[3, 4] = 0.1
    array[3, 4] = 99.0
    movements = from_mediapipe(
        array, landmarks="hand", rate=30.0, visibility=visibility, units="px", setting=[0.05]
    )
    assert (movements.point_dim, movements.n_points, movements.units) == (2, 21, "px")
    np.testing.assert_allclose(movements[0][3, movements.point_columns("thumb_tip")], [3, 6])
    assert movements.settings.tolist() == [[0.05]]


@pytest.mark.parametrize(
    ("array", "arguments", "message"),
    [
        (np.zeros((4, 33, 3)), {"landmarks": "face"}, "landmarks must be one of pose, hand"),
        (np.zeros((4, 21, 3)), {}, r"shape \(n_frames, 33, 2 or 3\)"),
        (np.zeros((4, 33, 4)), {}, r"shape \(n_frames, 33, 2 or 3\)"),
        (np.zeros((4, 33, 3)), {"visibility": np.ones((4, 3))}, "visibility must have shape"),
    ],
)
def test_bad_arrays_are_refused(array, arguments, message):
    with pytest.raises(ValueError, match=message):
        from_mediapipe(array, rate=30.0, **arguments)
