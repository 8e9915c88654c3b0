"""Pointing features and the pointing recognizer, on synthetic people with known answers."""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parametric_hmm as ph
from conftest import POINTING
from parametric_hmm.experiments.pointing.features import PointingFeatures
from parametric_hmm.experiments.pointing.pipeline import (
    PointingRecognizer,
    nearest_target,
    newton_step,
)
from parametric_hmm.experiments.pointing.rays import (
    ray_map,
    ray_rotation,
    reanchored_rays,
    unsupervised_map,
)

REAL = POINTING
NAMES = ["finger", "head", "shoulder"]
# No column straight ahead of the eyes (x = 0): there, targets in line with
# an eye cannot be told apart by a sighting ray, and the synthetic people
# below give no other depth cue.
GRID = np.array(
    [[x, y, z] for x in (-1.0, 0.4, 1.2) for y in (0.5, 1.5, 2.5) for z in (1.5, 2.5, 3.5)]
)


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --------------------------------------------------------------------------
# reanchored_rays
# --------------------------------------------------------------------------


def test_a_ray_through_a_target_at_the_anchor_distance_is_seen_from_the_reference_eye():
    rng = np.random.default_rng(0)
    reference, distance = np.array([0.0, 1.65, -0.25]), 2.0
    for _ in range(20):
        eye = reference + rng.normal(scale=0.15, size=3)
        direction = unit(rng.normal(size=3) + [0, 0, 3])
        target = eye + distance * direction
        finger = eye + rng.uniform(0.3, 0.8) * direction  # any arm length
        got = reanchored_rays(eye[None], finger[None], reference, distance)[0]
        np.testing.assert_allclose(got, unit(target - reference), atol=1e-12)


def test_rays_are_invariant_to_where_along_the_ray_the_finger_is():
    rng = np.random.default_rng(1)
    eye = rng.normal(size=(30, 3))
    finger = eye + rng.normal(size=(30, 3))
    stretched = eye + rng.uniform(0.2, 5.0, size=(30, 1)) * (finger - eye)
    reference = np.array([0.1, -0.2, 0.3])
    np.testing.assert_allclose(
        reanchored_rays(eye, finger, reference, 1.7),
        reanchored_rays(eye, stretched, reference, 1.7),
        atol=1e-12,
    )


def test_from_the_reference_eye_a_ray_is_the_plain_eye_finger_direction():
    rng = np.random.default_rng(2)
    finger = rng.normal(size=(10, 3))
    reference = np.array([0.0, 1.6, 0.0])
    eye = np.tile(reference, (10, 1))
    np.testing.assert_allclose(
        reanchored_rays(eye, finger, reference, 2.5), unit(finger - eye), atol=1e-12
    )


def test_ray_errors_say_what_is_wrong():
    eye = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"shape \(n_frames, 3\)"):
        reanchored_rays(eye, np.ones((4, 2)), np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="positive length"):
        reanchored_rays(eye, np.ones((4, 3)), np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="zero length"):
        reanchored_rays(eye, eye, np.ones(3), 1.0)


# --------------------------------------------------------------------------
# target prior, nearest target
# --------------------------------------------------------------------------


def test_newton_step_maximises_a_quadratic_plus_the_prior():
    # f(x) = -k/2 (x - m)^2 per axis; with the prior -x^2/(2 s^2) the maximum is
    # x = k m / (k + 1/s^2).
    k, m, s, h = np.array([50.0, 400.0, 10.0]), np.array([0.05, -0.02, 0.3]), 0.1, 0.025

    def f(x):
        return -0.5 * k * (x - m) ** 2

    values = np.stack([f(-h * np.ones(3)), f(np.zeros(3)), f(h * np.ones(3))], axis=1)
    expected = k * m / (k + 1 / s**2)
    np.testing.assert_allclose(newton_step(values, h, s), expected, rtol=1e-10)


def test_newton_step_stays_within_one_spread_and_ignores_convex_fits():
    rising = np.array([[0.0, 10.0, 20.0]])  # a steep slope, no curvature
    assert newton_step(rising, 0.01, 0.1)[0] == pytest.approx(0.1)
    convex = np.array([[5.0, 0.0, 6.0]])  # curvature far above the prior's
    assert newton_step(convex, 0.01, 0.1)[0] == 0.0


def test_nearest_target():
    assert nearest_target(GRID[7] + 0.3, GRID) == 7
    np.testing.assert_array_equal(nearest_target(GRID[[4, 2]] - 0.2, GRID), [4, 2])


# --------------------------------------------------------------------------
# Synthetic people pointing at a grid
# --------------------------------------------------------------------------


def person_pointing(target, eye_height, arm, rng, n_frames=60, bias=None):
    """Frames of finger, head and shoulder: rest at the chest, then along the eye ray.

    The person stands at the origin facing +z; the finger rises from in
    front of the chest onto the ray from the eye to the target (turned by
    the rotation ``bias``: the person's habit), at ``arm`` metres from the
    eye, and holds there.
    """
    head = np.array([0.0, eye_height, -0.25]) + rng.normal(scale=0.01, size=3)
    shoulder = head + [0.18, -0.25, -0.05]
    direction = unit(target - head) if bias is None else bias @ unit(target - head)
    rest = head + [-0.1, -0.5, 0.1]
    end = head + arm * direction
    phase = np.clip(np.linspace(-0.3, 1.4, n_frames), 0, 1)
    phase = phase**2 * (3 - 2 * phase)  # smooth start and stop
    finger = rest + phase[:, None] * (end - rest) + rng.normal(scale=0.003, size=(n_frames, 3))
    frames = np.hstack([finger, np.tile(head, (n_frames, 1)), np.tile(shoulder, (n_frames, 1))])
    return frames


def synthetic_people(heights, rng, repetitions=3, targets=GRID, biases=None):
    sequences, settings, subjects = [], [], []
    for k, height in enumerate(heights):
        arm = 0.55 + 0.2 * (height - 1.5)
        bias = None if biases is None else biases[k]
        for target in targets:
            for _ in range(repetitions):
                n_frames = int(rng.integers(50, 70))
                sequences.append(person_pointing(target, height, arm, rng, n_frames, bias))
                settings.append(target)
                subjects.append(str(k))
    return ph.MovementSet(
        sequences,
        ["point"] * len(sequences),
        np.array(settings),
        rate=50.0,
        point_names=NAMES,
        subjects=subjects,
    )


def test_features_fit_the_mean_eye_and_the_nearest_target_distance():
    rng = np.random.default_rng(4)
    movements = synthetic_people([1.55, 1.75], rng, repetitions=1)
    features = PointingFeatures(NAMES, eye="head", finger="finger").fit(
        movements.sequences, movements.settings
    )
    eyes = np.concatenate([X[:, 3:6] for X in movements])
    np.testing.assert_allclose(features.reference_eye_, eyes.mean(axis=0))
    nearest = np.linalg.norm(GRID - features.reference_eye_, axis=1).min()
    assert features.distance_ == pytest.approx(nearest)
    assert features.transform(movements.sequences[0]).shape == (len(movements.sequences[0]), 3)


def test_limb_directions_ignore_where_the_person_stands_and_their_size():
    rng = np.random.default_rng(6)
    movements = synthetic_people([1.6], rng, repetitions=1)
    features = PointingFeatures(
        NAMES, eye="head", finger="finger", directions=[("shoulder", "finger")]
    ).fit(movements.sequences, movements.settings)
    X = movements.sequences[3]
    moved = (1.3 * X.reshape(len(X), 3, 3) + [0.4, -0.1, 0.7]).reshape(len(X), 9)
    got, reference = features.transform(moved), features.transform(X)
    assert got.shape == (len(X), 6) and features.n_dims == 6
    np.testing.assert_allclose(got[:, 3:], reference[:, 3:], atol=1e-12)
    expected = unit(X[:, 0:3] - X[:, 6:9])
    np.testing.assert_allclose(reference[:, 3:], expected, atol=1e-12)


def test_features_name_missing_points_and_need_fitting():
    with pytest.raises(ValueError, match="the eye point 'hmd' is not among"):
        PointingFeatures(NAMES, eye="hmd", finger="finger")
    with pytest.raises(ValueError, match="the direction point 'elbow' is not among"):
        PointingFeatures(NAMES, eye="head", finger="finger", directions=[("elbow", "finger")])
    with pytest.raises(ValueError, match="pair of two different points"):
        PointingFeatures(NAMES, eye="head", finger="finger", directions=[("head", "head")])
    features = PointingFeatures(NAMES, eye="head", finger="finger")
    with pytest.raises(ValueError, match="not fitted yet"):
        features.transform(np.zeros((5, 9)))


def test_recognizer_finds_the_targets_of_a_person_of_unseen_height():
    rng = np.random.default_rng(5)
    train = synthetic_people([1.55, 1.70, 1.85], rng, repetitions=2)
    test = synthetic_people([1.62, 1.78], rng, repetitions=1)
    recognizer = PointingRecognizer(
        eye="head", finger="finger", directions=[("shoulder", "finger")]
    ).fit(train)
    predictions = np.array([recognizer.predict(X) for X in test])
    truth = np.asarray(test.settings)
    found = nearest_target(predictions, recognizer.targets_)
    np.testing.assert_allclose(recognizer.targets_[found], truth, atol=1e-9)
    assert np.linalg.norm(predictions - truth, axis=1).mean() < 0.1
    assert recognizer.predict_target(test.sequences[0]) == found[0]


def test_recognizer_names_targets_before_the_movement_ends():
    # The synthetic finger reaches the ray at 76 % of the frames and holds.
    rng = np.random.default_rng(7)
    train = synthetic_people([1.55, 1.70, 1.85], rng, repetitions=2)
    test = synthetic_people([1.66], rng, repetitions=1)
    recognizer = PointingRecognizer(eye="head", finger="finger").fit(train)
    truth = nearest_target(np.asarray(test.settings), recognizer.targets_)
    early = [recognizer.predict_target(X[: int(0.85 * len(X))], complete=False) for X in test]
    np.testing.assert_array_equal(early, truth)
    start = [recognizer.predict_target(X[:5], complete=False) for X in test]
    assert np.mean(np.array(start) == truth) < 0.5  # the rest posture says nothing yet


def test_plain_likelihood_search_without_the_target_prior():
    rng = np.random.default_rng(8)
    train = synthetic_people([1.55, 1.70, 1.85], rng, repetitions=2)
    test = synthetic_people([1.66], rng, repetitions=1)
    recognizer = PointingRecognizer(eye="head", finger="finger", target_spread=None).fit(train)
    predictions = np.array([recognizer.predict(X) for X in test])
    lateral = np.abs(predictions - np.asarray(test.settings))[:, :2]
    assert np.median(lateral) < 0.1


def test_recognizer_errors():
    with pytest.raises(ValueError, match="not trained yet"):
        PointingRecognizer().predict(np.zeros((10, 21)))
    with pytest.raises(TypeError, match="MovementSet"):
        PointingRecognizer().fit([np.zeros((10, 9))])
    flat = ph.MovementSet([np.ones((5, 9))], ["point"], [[0.0, 1.0]], rate=50.0, point_names=NAMES)
    with pytest.raises(ValueError, match=r"3-D target positions"):
        PointingRecognizer(eye="head", finger="finger", directions=()).fit(flat)


# --------------------------------------------------------------------------
# Personal calibration
# --------------------------------------------------------------------------


def test_ray_rotation_recovers_a_known_rotation_despite_an_outlier():
    rng = np.random.default_rng(11)
    bias = Rotation.from_rotvec([0.02, -0.07, 0.04]).as_matrix()
    targets = unit(rng.normal(size=(12, 3)))
    pointing = targets @ bias.T
    pointing[3] = unit(pointing[3] + [0.5, 0.0, 0.0])  # pointed elsewhere
    np.testing.assert_allclose(ray_rotation(pointing, targets), bias.T, atol=1e-12)
    assert np.linalg.det(ray_rotation(pointing[:2], targets[:2])) == pytest.approx(1.0)


def test_ray_rotation_errors():
    with pytest.raises(ValueError, match="at least two pointing trials"):
        ray_rotation(np.ones((1, 3)), np.ones((1, 3)))
    with pytest.raises(ValueError, match="all lie along one line"):
        ray_rotation(np.tile([0.0, 0.0, 1.0], (4, 1)), np.tile([0.0, 1.0, 0.0], (4, 1)))
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        ray_rotation(np.ones((4, 3)), np.ones((4, 2)))


def test_ray_map_recovers_a_known_gain_and_turn_despite_an_outlier():
    rng = np.random.default_rng(16)
    habit = np.diag([1.15, 0.95, 1.0]) @ Rotation.from_rotvec([0.03, 0.05, 0]).as_matrix()
    pointing = unit(rng.normal(size=(15, 3)))
    targets = unit(pointing @ habit.T + rng.normal(scale=0.005, size=(15, 3)))

    def normal_equations(d, t):  # the code uses an SVD solve
        return (np.linalg.inv(d.T @ d) @ d.T @ t).T

    np.testing.assert_allclose(
        ray_map(pointing, targets), normal_equations(pointing, targets), atol=1e-10
    )
    # When trial 4 pointed elsewhere, the trimmed refit fits the others.
    inliers = np.arange(15) != 4
    clean = normal_equations(pointing[inliers], targets[inliers])
    targets[4] = unit(targets[4] + [0.0, 0.6, 0.0])
    np.testing.assert_allclose(ray_map(pointing, targets), clean, atol=1e-10)
    with pytest.raises(ValueError, match="not all in one plane"):
        flat = unit(np.c_[rng.normal(size=(6, 2)), np.zeros(6)])
        ray_map(flat, flat)
    with pytest.raises(ValueError, match="at least three pointing trials"):
        ray_map(pointing[:2], targets[:2])


BIASES = [Rotation.from_rotvec(v).as_matrix() for v in ([0, 0.06, 0], [0.05, -0.03, 0], [0, 0, 0])]


@pytest.mark.parametrize("calibration", ["linear", "rotation"])
def test_calibration_turns_every_person_into_the_average_person(calibration):
    rng = np.random.default_rng(12)
    train = synthetic_people([1.6, 1.7, 1.8], rng, repetitions=1, biases=BIASES)
    recognizer = PointingRecognizer(eye="head", finger="finger", calibration=calibration)
    recognizer.fit(train)
    assert sorted(recognizer.corrections_) == ["0", "1", "2"]
    # C_s B_s is the same map for everybody (P^-1), so every person's rays
    # become the same. The finger's jitter (3 mm at 0.6 m: ~0.005 rad per
    # trial and axis, 27 trials each) leaves up to ~0.005 rad, most of it a
    # roll about the line of sight, which targets all in front fix least;
    # the biases differ by 0.06-0.07 rad.
    turned = [recognizer.corrections_[str(k)] @ bias for k, bias in enumerate(BIASES)]
    population = np.linalg.inv(recognizer.population_map_)
    for mapped in turned:
        assert np.abs(mapped - population).max() < 0.01
    assert np.abs(BIASES[0] - BIASES[1]).max() > 0.06


def test_a_calibrated_new_person_with_a_strong_habit_is_recognised():
    rng = np.random.default_rng(13)
    train = synthetic_people([1.6, 1.75], rng, repetitions=2, biases=[np.eye(3)] * 2)
    recognizer = PointingRecognizer(eye="head", finger="finger").fit(train)
    habit = [Rotation.from_rotvec([0.06, 0.08, 0.0]).as_matrix()]
    new = synthetic_people([1.68], rng, repetitions=1, biases=habit)
    truth = nearest_target(np.asarray(new.settings), recognizer.targets_)
    plain = [recognizer.predict_target(X) for X in new]
    recognizer.calibration = "rotation"  # for a few trials
    few = [0, 8, 18, 26]  # four corners of the grid
    recognizer.calibrate("new", [new.sequences[i] for i in few], new.settings[few])
    calibrated = [recognizer.predict_target(X, subject="new") for X in new]
    assert np.mean(np.array(plain) == truth) < 0.8
    assert np.mean(np.array(calibrated) == truth) > 0.95


def test_without_a_calibrated_subject_predictions_are_unchanged():
    rng = np.random.default_rng(14)
    train = synthetic_people([1.6, 1.8], rng, repetitions=1, biases=BIASES[:2])
    anonymous = ph.MovementSet(
        train.sequences, train.labels, train.settings, rate=50.0, point_names=NAMES
    )
    named = PointingRecognizer(eye="head", finger="finger").fit(train)
    plain = PointingRecognizer(eye="head", finger="finger").fit(anonymous)
    assert plain.corrections_ == {}
    X = train.sequences[5]
    reference = plain.predict(X)
    for subject in (None, "somebody else"):
        np.testing.assert_array_equal(named.predict(X, subject=subject), reference)
    assert not np.allclose(named.predict(X, subject="0"), reference, atol=1e-6)


def test_calibration_errors():
    with pytest.raises(ValueError, match="not trained yet"):
        PointingRecognizer().calibrate("a", [np.zeros((5, 21))], np.zeros((1, 3)))
    rng = np.random.default_rng(15)
    train = synthetic_people([1.7], rng, repetitions=1)
    recognizer = PointingRecognizer(eye="head", finger="finger").fit(train)
    trials = train.sequences[:3]
    with pytest.raises(ValueError, match=r"targets must have shape \(3, 3\)"):
        recognizer.calibrate("a", trials, train.settings[:2])
    with pytest.raises(TypeError, match="non-empty string"):
        recognizer.calibrate(7, trials, train.settings[:3])
    with pytest.raises(ValueError, match="at least three pointing trials"):
        recognizer.calibrate("a", trials[:2], train.settings[:2])
    with pytest.raises(ValueError, match="calibration must be one of"):
        PointingRecognizer(eye="head", finger="finger", calibration="affine").fit(train)


# --------------------------------------------------------------------------
# Adaptation without labels
# --------------------------------------------------------------------------


def test_unsupervised_rotation_recovers_a_habit_from_unlabelled_rays():
    rng = np.random.default_rng(20)
    habit = Rotation.from_rotvec([0.05, -0.07, 0.0]).as_matrix()
    eyes = np.zeros((20, 3))
    truth = GRID[rng.integers(len(GRID), size=20)]
    pointing = unit(truth) @ habit.T  # the person points turned by the habit
    found = unsupervised_map(eyes, pointing, GRID, prior=0.0)
    np.testing.assert_allclose(found, habit.T, atol=1e-9)
    # the prior holds one movement's rotation near none
    one = unsupervised_map(eyes[:1], pointing[:1], GRID, prior=3.0)
    assert np.degrees(Rotation.from_matrix(one).magnitude()) < 4.0
    np.testing.assert_array_equal(unsupervised_map(eyes[:0], pointing[:0], GRID), np.eye(3))


def test_unsupervised_linear_map_recovers_a_gain_from_unlabelled_rays():
    rng = np.random.default_rng(22)
    # the person over-rotates to both sides: their map M0 takes their
    # pointing direction to the target's, t = unit(M0 d)
    person = np.diag([1.12, 1.0, 1.0]) @ Rotation.from_rotvec([0.02, -0.03, 0.0]).as_matrix()
    eyes = np.zeros((40, 3))
    truth = GRID[rng.integers(len(GRID), size=40)]
    pointing = unit(unit(truth) @ np.linalg.inv(person).T)

    def worst_angle(mapping):
        cosines = np.sum(unit(pointing @ mapping.T) * unit(truth), axis=1)
        return np.degrees(np.arccos(np.clip(cosines, -1, 1))).max()

    linear = unsupervised_map(eyes, pointing, GRID, form="linear", prior=0.0)
    rotation = unsupervised_map(eyes, pointing, GRID, form="rotation", prior=0.0)
    assert worst_angle(linear) < 0.3 < 1.0 < worst_angle(rotation)
    # no movements: the prior's centre; one movement and a strong prior: near it
    centre = np.diag([1.05, 0.97, 1.0])
    np.testing.assert_array_equal(
        unsupervised_map(eyes[:0], pointing[:0], GRID, form="linear", centre=centre), centre
    )
    one = unsupervised_map(eyes[:1], pointing[:1], GRID, form="linear", centre=centre, prior=10)
    assert np.abs(one - centre).max() < 0.02
    with pytest.raises(ValueError, match="form must be"):
        unsupervised_map(eyes, pointing, GRID, form="affine")


def test_the_final_ray_term_picks_the_target_the_mapped_ray_points_at():
    rng = np.random.default_rng(23)
    train = synthetic_people([1.6, 1.8], rng, repetitions=1, biases=BIASES[:2])
    new = synthetic_people([1.7], rng, repetitions=1, biases=BIASES[2:])
    eyes = np.array([X[-1, 3:6] for X in train])
    population = ray_map(unit(np.array([X[-1, :3] for X in train]) - eyes), train.settings - eyes)
    ray_only = PointingRecognizer(eye="head", finger="finger", ray_concentration=1e9).fit(train)
    model_only = PointingRecognizer(eye="head", finger="finger", ray_concentration=0.0).fit(train)
    model = model_only.model_
    for X in new.sequences[::3]:
        eye, direction = X[-1, 3:6], unit(X[-1, :3] - X[-1, 3:6])
        cosines = unit(ray_only.targets_ - eye) @ unit(population @ direction)
        assert ray_only.predict_target(X) == np.argmax(cosines)
        frames = model.time_normalise(model_only.features_.transform(X), complete=True)
        scores = [hmm.score(frames) for hmm in model.exemplar_models_]
        assert model_only.predict_target(X) == np.argmax(scores)


@pytest.mark.parametrize(
    "habit",
    [
        Rotation.from_rotvec([0.06, 0.08, 0.0]).as_matrix(),
        np.diag([1.15, 1.0, 1.0]) @ Rotation.from_rotvec([0.0, 0.06, 0.0]).as_matrix(),
    ],
    ids=["turn", "gain"],
)
def test_adapting_to_a_new_person_without_labels_matches_calibration(habit):
    rng = np.random.default_rng(13)
    train = synthetic_people([1.6, 1.75], rng, repetitions=2, biases=[np.eye(3)] * 2)
    recognizer = PointingRecognizer(eye="head", finger="finger").fit(train)
    habit = [habit]
    new = synthetic_people([1.68], rng, repetitions=1, biases=habit)
    truth = nearest_target(np.asarray(new.settings), recognizer.targets_)
    plain = np.array([recognizer.predict_target(X) for X in new])
    order = rng.permutation(len(new))
    adapted = recognizer.adapt([new.sequences[i] for i in order[:10]])
    assert recognizer.adaptation_ is None  # the fitted recognizer is unchanged
    np.testing.assert_array_equal([recognizer.predict_target(X) for X in new], plain)
    rest = order[10:]
    after = np.array([adapted.predict_target(new.sequences[i]) for i in rest])
    assert np.mean(plain[rest] == truth[rest]) < 0.8
    assert np.mean(after == truth[rest]) > 0.95
    # a calibrated subject keeps their own calibration
    adapted.calibrate("known", new.sequences[:9], new.settings[:9])
    assert not np.allclose(adapted.corrections_["known"], adapted.adaptation_)


def test_adaptation_errors():
    rng = np.random.default_rng(21)
    train = synthetic_people([1.7], rng, repetitions=1)
    with pytest.raises(ValueError, match="not trained yet"):
        PointingRecognizer().adapt(train.sequences[:3])
    recognizer = PointingRecognizer(eye="head", finger="finger").fit(train)
    with pytest.raises(ValueError, match="at least one movement"):
        recognizer.adapt([])
    with pytest.raises(ValueError, match="9"):
        recognizer.adapt([np.zeros((30, 7))])
    one = recognizer.adapt(train.sequences[:1]).adaptation_
    assert np.abs(one - np.eye(3)).max() < 0.05  # the prior holds it near no correction


# --------------------------------------------------------------------------
# Real capture
# --------------------------------------------------------------------------


@pytest.mark.skipif(
    not (REAL / "raw_data").is_dir(),
    reason=f"the real VR pointing capture is not at {REAL} (it is not redistributed)",
)
def test_real_people_held_out_beat_the_headset_fingertip_ray():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.datasets.DroppedTrialsWarning)
        train = ph.datasets.load_vr_pointing(REAL, participants=[1, 2, 3, 4, 5, 6])
        test = ph.datasets.load_vr_pointing(REAL, participants=[7, 8])
    recognizer = PointingRecognizer().fit(train)
    targets = ph.datasets.vr_pointing_targets()
    truth = nearest_target(np.asarray(test.settings), targets)
    chosen = test.sequences[::2]
    ours = nearest_target(np.array([recognizer.predict(X) for X in chosen]), targets)
    eye, finger = test.point_columns("headset"), test.point_columns("index_finger")
    ray = []
    for X in chosen:
        direction = unit(X[-1, finger] - X[-1, eye])
        to_targets = targets - X[-1, eye]
        along = np.maximum(to_targets @ direction, 0)[:, None]
        ray.append(np.argmin(np.linalg.norm(to_targets - along * direction, axis=1)))
    ours_rate = np.mean(ours == truth[::2])
    assert ours_rate > np.mean(np.array(ray) == truth[::2])
    assert ours_rate > 0.7
