"""The table-top simulator: kinematic realism, the paper's design, determinism, bad input."""

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.datasets import (
    KINDS,
    OBJECT_HEIGHT,
    POINT_NAMES,
    TABLE_REGION,
    HumanVariability,
    paper_protocol,
    rest_pose,
    simulate_table_top,
    table_raster,
)

H = 1.75
# Winter (2009), fig. 4.1: segment lengths as fractions of body height.
WINTER = {("shoulder", "elbow"): 0.186, ("elbow", "wrist"): 0.146}


@pytest.fixture(scope="module")
def exact():
    """The paper's protocol without measurement noise."""
    protocol = paper_protocol(0, marker_noise=0.0)
    return ph.MovementSet.concat([protocol["train"], protocol["test"]])


def point(X, name):
    k = POINT_NAMES.index(name)
    return np.asarray(X)[:, 3 * k : 3 * k + 3]


def test_paper_protocol_has_the_papers_design():
    protocol = paper_protocol(0)
    train, test = protocol["train"], protocol["test"]
    assert (len(train), len(test)) == (180, 280)
    for movements, n_positions, repetitions in ((train, 9, 10), (test, 35, 4)):
        assert movements.rate == 60.0
        assert movements.point_names == list(POINT_NAMES)
        assert movements.n_dims == 21
        for kind in KINDS:
            chosen = movements.select(label=kind)
            settings, counts = np.unique(chosen.settings, axis=0, return_counts=True)
            assert len(settings) == n_positions and set(counts) == {repetitions}
    test_settings = np.unique(test.settings, axis=0)
    assert len(np.unique(test_settings[:, 0])) == 7  # across the 80 cm width
    assert len(np.unique(test_settings[:, 1])) == 5  # across the 30 cm depth
    x_min, x_max, y_min, y_max = TABLE_REGION
    assert (x_max - x_min, y_max - y_min) == pytest.approx((0.80, 0.30))
    for settings in (np.unique(train.settings, axis=0), test_settings):
        np.testing.assert_allclose(settings.min(axis=0), [x_min, y_min])
        np.testing.assert_allclose(settings.max(axis=0), [x_max, y_max])


def test_movements_last_one_and_a_half_to_three_seconds(exact):
    assert exact.durations.min() >= 1.4
    assert exact.durations.max() <= 2.8


def test_segments_are_rigid_in_every_frame_and_as_long_as_winter_says(exact):
    for a, b in [("sternum", "shoulder"), *WINTER, ("wrist", "index_knuckle")]:
        lengths = np.concatenate([np.linalg.norm(point(X, a) - point(X, b), axis=1) for X in exact])
        assert np.ptp(lengths) < 0.001, (a, b)
        if (a, b) in WINTER:
            assert lengths.mean() == pytest.approx(WINTER[(a, b)] * H, abs=1e-9)


def test_segment_lengths_scale_with_the_subjects_height():
    tall = simulate_table_top("grasp", [[0.1, 0.3]], height=1.9, marker_noise=0.0)[0]
    upper = np.linalg.norm(point(tall, "shoulder") - point(tall, "elbow"), axis=1)
    np.testing.assert_allclose(upper, 0.186 * 1.9, atol=1e-9)


def test_movements_start_and_end_within_2_cm_of_the_rest_pose(exact):
    rest = rest_pose().reshape(7, 3)
    for X in exact:
        ends = np.asarray(X)[[0, -1]].reshape(2, 7, 3)
        assert np.linalg.norm(ends - rest, axis=2).max() < 0.02
    hanging = rest[POINT_NAMES.index("wrist"), 2] < rest[POINT_NAMES.index("elbow"), 2]
    assert hanging and rest[POINT_NAMES.index("index_tip"), 2] < -0.3  # below the table top


def test_grasp_brings_the_fingers_to_the_object(exact):
    grasps = exact.select(label="grasp")
    for X, (x, y) in zip(grasps, grasps.settings, strict=True):
        between = (point(X, "index_tip") + point(X, "thumb_tip")) / 2
        target = np.array([x, y, OBJECT_HEIGHT / 2])
        assert np.linalg.norm(between - target, axis=1).min() < 0.02
        assert np.linalg.norm(point(X, "index_knuckle") - target, axis=1).min() < 0.12


def test_pointing_stops_at_least_10_cm_short_of_the_target(exact):
    pointing = exact.select(label="point")
    shortfall = [
        np.linalg.norm(point(X, "index_tip") - [x, y, 0.0], axis=1).min()
        for X, (x, y) in zip(pointing, pointing.settings, strict=True)
    ]
    assert min(shortfall) >= 0.10
    assert 0.12 < np.mean(shortfall) < 0.20  # "some tens of cm", 15 cm on average


def test_pointing_leads_with_the_index_finger(exact):
    pointing = exact.select(label="point")
    for X, (x, y) in zip(pointing, pointing.settings, strict=True):
        target = np.array([x, y, 0.0])
        hold = len(X) // 2
        distance = {
            name: np.linalg.norm(point(X, name)[hold] - target)
            for name in ("index_tip", "index_knuckle", "thumb_tip", "wrist")
        }
        assert min(distance, key=distance.get) == "index_tip"


def test_grasp_aperture_opens_then_closes_while_pointing_keeps_it(exact):
    for kind in KINDS:
        chosen = exact.select(label=kind)
        for X in chosen:
            aperture = np.linalg.norm(point(X, "index_tip") - point(X, "thumb_tip"), axis=1)
            hold = len(X) // 2
            widest = int(np.argmax(aperture[:hold]))
            if kind == "grasp":
                assert aperture[widest] > aperture[0] + 0.02  # opens wider than at rest
                assert aperture[hold] < aperture[widest] - 0.04  # and closes on the object
            else:
                assert aperture[:hold].max() < aperture[0] + 0.005  # never opens


def test_point_and_grasp_share_start_pose_and_timing_but_not_hand_orientation(exact):
    test = exact[180:]
    durations = {k: test.select(label=k).durations for k in KINDS}
    assert np.mean(durations["point"]) == pytest.approx(np.mean(durations["grasp"]), rel=0.05)
    peaks = {}
    normals = {}
    for kind in KINDS:
        chosen = test.select(label=kind)
        peaks[kind] = [
            np.argmax(np.linalg.norm(np.diff(point(X, "wrist"), axis=0), axis=1)) / len(X)
            for X in chosen
        ]
        hold = [len(X) // 2 for X in chosen]
        normals[kind] = np.array(
            [
                np.cross(
                    point(X, "index_knuckle")[h] - point(X, "wrist")[h],
                    point(X, "thumb_tip")[h] - point(X, "wrist")[h],
                )
                for X, h in zip(chosen, hold, strict=True)
            ]
        )
        normals[kind] /= np.linalg.norm(normals[kind], axis=1, keepdims=True)
    assert np.mean(peaks["point"]) == pytest.approx(np.mean(peaks["grasp"]), abs=0.05)
    angle = np.degrees(np.arccos(np.clip(np.sum(normals["point"] * normals["grasp"], 1), -1, 1)))
    assert np.median(angle) > 20.0


def test_the_arm_does_not_go_through_the_table(exact):
    # Beyond the table's near edge (y > 0) no point dips more than 3 cm under its top
    # (the simplified finger kinematics' slack: fingertips rest on it when grasping);
    # the wrist and knuckle stay well above.
    lowest = {}
    for X in exact:
        for name in ("elbow", "wrist", "index_tip", "index_knuckle", "thumb_tip"):
            path = point(X, name)
            over = path[:, 1] > 0.0
            if over.any():
                lowest[name] = min(lowest.get(name, np.inf), path[over, 2].min())
    assert min(lowest.values()) > -0.03
    assert min(lowest["wrist"], lowest["index_knuckle"]) > 0.03


def test_joints_stay_in_their_range_of_motion(exact):
    def angle(a, b):
        cos = np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    wrist_bends = []
    for X in exact:
        upper = point(X, "elbow") - point(X, "shoulder")
        fore = point(X, "wrist") - point(X, "elbow")
        hand = point(X, "index_knuckle") - point(X, "wrist")
        assert angle(upper, fore).max() < 146.0  # elbow flexion ends at 145 degrees
        wrist_bends.append(angle(fore, hand).max())
        assert (point(X, "elbow")[:, 2] - point(X, "shoulder")[:, 2]).max() < 0.1
    # Wrist flexion ends near 80-90 degrees; only pointing right in front of the body
    # (the nearest row) comes close, typical movements bend the wrist far less.
    assert max(wrist_bends) < 90.0
    assert np.median(wrist_bends) < 40.0


@pytest.mark.slow
def test_same_seed_same_data_other_seed_other_data():
    a = simulate_table_top("point", table_raster(2, 2), 2, seed=4)
    b = simulate_table_top("point", table_raster(2, 2), 2, seed=4)
    c = simulate_table_top("point", table_raster(2, 2), 2, seed=5)
    for X, Y in zip(a, b, strict=True):
        np.testing.assert_array_equal(X, Y)
    assert not any(
        X.shape == Z.shape and np.allclose(X, Z, atol=0.005) for X, Z in zip(a, c, strict=True)
    )
    protocol = paper_protocol(3)
    again = paper_protocol(3)
    np.testing.assert_array_equal(
        np.concatenate(protocol["test"].sequences), np.concatenate(again["test"].sequences)
    )


def test_each_sequence_has_its_own_stream():
    few = simulate_table_top("grasp", table_raster(2, 2), 2, seed=8)
    more = simulate_table_top("grasp", np.vstack([table_raster(2, 2), [[0.1, 0.2]]]), 2, seed=8)
    for X, Y in zip(few, more[: len(few)], strict=True):
        np.testing.assert_array_equal(X, Y)


def test_marker_noise_is_1_mm_gaussian_on_top_of_the_kinematics():
    positions = table_raster(3, 3)
    clean = simulate_table_top("grasp", positions, 2, seed=6, marker_noise=0.0)
    noisy = simulate_table_top("grasp", positions, 2, seed=6)
    noise = np.concatenate([Y - X for X, Y in zip(clean, noisy, strict=True)])
    assert noise.std() == pytest.approx(0.001, rel=0.03)
    assert abs(noise.mean()) < 5e-5


def test_without_variability_repetitions_are_identical_and_with_it_they_vary():
    fixed = simulate_table_top(
        "point", [[0.2, 0.25]], 3, marker_noise=0.0, variability=HumanVariability.none()
    )
    for X in fixed[1:]:
        np.testing.assert_array_equal(X, fixed[0])
    varied = simulate_table_top("point", [[0.2, 0.25]], 3, marker_noise=0.0)
    tips = [point(X, "index_tip")[len(X) // 2] for X in varied]
    assert 0.002 < np.linalg.norm(tips[0] - tips[1]) < 0.15
    assert len({len(X) for X in varied}) > 1  # timing varies too


def test_table_raster_spans_the_region_row_by_row():
    raster = table_raster(5, 7)
    assert raster.shape == (35, 2)
    np.testing.assert_allclose(raster[:7, 1], TABLE_REGION[2])  # first row: nearest
    np.testing.assert_allclose(raster[:7, 0], np.linspace(TABLE_REGION[0], TABLE_REGION[1], 7))
    np.testing.assert_allclose(raster[-1], [TABLE_REGION[1], TABLE_REGION[3]])
    with pytest.raises(ValueError, match="n_width must be an integer >= 2"):
        table_raster(3, 1)


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"kind": "wave"}, ValueError, "kind must be one of"),
        ({"positions": [0.1, 0.2]}, ValueError, r"for one position pass \[\[x, y\]\]"),
        ({"positions": [[0.1, 0.2, 0.0]]}, ValueError, r"shape \(P, 2\)"),
        ({"positions": [[np.nan, 0.2]]}, ValueError, "finite"),
        ({"positions": [[0.1, 1.5]]}, ValueError, "out of reach"),
        ({"repetitions": 0}, ValueError, "repetitions must be a positive integer"),
        ({"rate": 5.0}, ValueError, "at least 10 Hz"),
        ({"marker_noise": -0.001}, ValueError, "marker_noise must be >= 0"),
        ({"marker_noise": 1.0}, ValueError, "at most 0.1"),
        ({"height": 175}, ValueError, "height must be a body height in metres"),
        ({"variability": {"duration": 0.1}}, TypeError, "variability must be a HumanVariability"),
        ({"subject": 3}, TypeError, "subject must be a str"),
    ],
)
def test_bad_simulator_input_is_refused(arguments, error, message):
    call = {"kind": "point", "positions": [[0.1, 0.2]]} | arguments
    with pytest.raises(error, match=message):
        simulate_table_top(call.pop("kind"), call.pop("positions"), **call)


def test_bad_variability_is_refused():
    with pytest.raises(ValueError, match=r"HumanVariability\.hold must be a finite number >= 0"):
        HumanVariability(hold=-0.1)
    with pytest.raises(ValueError, match="at most the mean rest time"):
        HumanVariability(rest=0.5)
    with pytest.raises(TypeError, match="seed must be an int"):
        paper_protocol(seed=1.5)
