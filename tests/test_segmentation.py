"""The segmenter of a recorded movement: simulated timings, noise, the real capture's clock."""

import numpy as np
import pytest

import parametric_hmm as ph
from conftest import POINTING
from parametric_hmm.recognition.segmentation import noise_free_distance, reach_span

DATA = POINTING


def _finger(movements, name="index_tip"):
    return movements.point_columns(name)


def test_noisy_recordings_are_cut_where_the_exact_kinematics_move():
    # The same seeds with and without marker noise: the exact movement's
    # 5 % / 95 % frames are the known timings.
    exact = ph.datasets.simulate_table_top("point", [[0.2, 0.1], [-0.3, 0.2]], 3, marker_noise=0)
    noisy = ph.datasets.simulate_table_top("point", [[0.2, 0.1], [-0.3, 0.2]], 3, marker_noise=0.01)
    finger = _finger(exact)
    for clean, X in zip(exact.sequences, noisy.sequences, strict=True):
        onset, end = reach_span(clean, columns=finger, window=1)
        assert 0 < onset < end < len(clean) - 1
        found = reach_span(X, columns=finger, window=5, tracker_noise=0.01)
        assert abs(found[0] - onset) <= 3 and abs(found[1] - end) <= 3


def test_each_movement_of_a_session_is_found_inside_its_own_span():
    session = ph.datasets.simulate_session(6, tracker_noise=0.01, drop_rate=0.05, seed=3)
    for movement in session.movements:
        X = session.frames[movement.start_frame : movement.end_frame + 1]
        onset, end = reach_span(X, window=7, tracker_noise=0.01)
        assert 0 < onset < end < len(X) - 1


def test_still_input_and_bad_arguments():
    assert reach_span(np.zeros((10, 3))) == (0, 0)
    with pytest.raises(ValueError, match="onset < end"):
        reach_span(np.zeros((10, 3)), onset=0.9, end=0.5)
    with pytest.raises(ValueError, match="window"):
        reach_span(np.zeros((10, 3)), window=0)
    with pytest.raises(ValueError, match="two valid frames"):
        reach_span(np.full((10, 3), np.nan))
    with pytest.raises(ValueError, match="shape"):
        reach_span(np.zeros(10))


def test_noise_free_distance_removes_the_noise_of_the_averages():
    assert noise_free_distance(3 * 0.1**2 / 4, 3, 0.1, 4) == 0.0
    assert noise_free_distance(1.0 + 3 * 0.1**2, 3, 0.1, 1) == pytest.approx(1.0)
    np.testing.assert_allclose(noise_free_distance(np.array([4.0, 0.0]), 1, 0.0, 1), [2.0, 0.0])


@pytest.mark.skipif(not DATA.is_dir(), reason="the real pointing capture is not available")
def test_smoothed_segmenter_agrees_with_the_scoring_clock_on_the_real_capture():
    from parametric_hmm.experiments.pointing.clock import movement_clock

    movements = ph.datasets.load_vr_pointing(DATA, participants=["3"])
    finger = _finger(movements, "index_finger")
    offsets = np.array(
        [
            np.subtract(
                reach_span(X, columns=finger, tracker_noise=0.002), movement_clock(X, finger)
            )
            for X in movements.sequences
        ]
    )
    assert np.all(np.median(np.abs(offsets), axis=0) <= 2)
