"""The pointing benchmark harness on a self-written capture (and on the real one when present)."""

import csv
import json

import numpy as np
import pytest

from _vr_pointing_fixture import TARGETS, write_capture
from conftest import POINTING
from parametric_hmm.datasets import VR_POINTING_POINTS, MovementSet
from parametric_hmm.experiments.pointing.clock import (
    MOVEMENT_FRACTIONS,
    angle_at_eye,
    cut_frame,
    movement_clock,
)
from parametric_hmm.experiments.pointing.methods import (
    HeadFingerRay,
    nearest_target,
    nearest_target_to_ray,
)
from parametric_hmm.experiments.pointing.promp import ProMPTarget, condition_on_frames
from parametric_hmm.experiments.pointing.protocols import (
    PointingData,
    adaptation_sets,
    leave_one_participant_out,
    participant_split,
    run_fold,
    thesis_folds,
)
from parametric_hmm.experiments.pointing.registry import MethodSpec, make_method
from parametric_hmm.experiments.pointing.report import score_predictions

REAL = POINTING


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("capture")
    write_capture(root, participants=(1, 2, 3), repetitions=2, seed=3)
    return PointingData.load(root)


# ------------------------------------------------------------------ protocols


def test_leave_one_participant_out_partitions_by_person(data):
    folds = leave_one_participant_out(data)
    assert [f.name for f in folds] == ["participant 1", "participant 2", "participant 3"]
    subjects = data.subjects
    for fold in folds:
        assert len(set(subjects[fold.test])) == 1
        assert not set(subjects[fold.test]) & set(subjects[fold.train])
        assert len(fold.train) + len(fold.test) == len(data.movements)
    assert sorted(np.concatenate([f.test for f in folds])) == list(range(len(data.movements)))


def test_thesis_folds_are_stratified_disjoint_and_cover_every_trial(data):
    folds = thesis_folds(data, n_folds=2, seed=0)
    tests = np.concatenate([f.test for f in folds])
    assert sorted(tests) == list(range(len(data.movements)))
    for fold in folds:
        assert np.intersect1d(fold.train, fold.test).size == 0
        # 6 trials per target, 2 folds: 3 of every target in every test fold
        classes = nearest_target(data.movements.settings[fold.test], data.targets)
        assert np.all(np.bincount(classes, minlength=27) == 3)
    with pytest.raises(ValueError, match="n_folds must be an integer >= 2"):
        thesis_folds(data, n_folds=1)


def test_participant_split_and_its_errors(data):
    (fold,) = participant_split(data, "1,2", [3])
    assert set(data.subjects[fold.train]) == {"1", "2"} and set(data.subjects[fold.test]) == {"3"}
    with pytest.raises(ValueError, match="participants 4 that are not in the data"):
        participant_split(data, [1], [4])
    with pytest.raises(ValueError, match="participants 2 are in both"):
        participant_split(data, [1, 2], [2])
    with pytest.raises(ValueError, match="--test must name at least one participant"):
        participant_split(data, [1], "")


def test_the_scoring_clock_by_hand():
    # the fingertip waits 5 frames, moves 1 m in 10 equal steps, then holds
    path = np.concatenate([np.zeros(5), np.linspace(0.1, 1.0, 10), np.ones(5)])
    X = np.zeros((20, 6))
    X[:, 0] = path
    onset, end = movement_clock(X, slice(0, 3))
    assert (onset, end) == (5, 14)  # 0.1 >= 5 % at frame 5; 1.0 >= 95 % first at frame 14
    assert [cut_frame(onset, end, f) for f in (0.0, 0.5, 1.0)] == [5, 9, 14]
    with pytest.raises(ValueError, match="fraction"):
        cut_frame(onset, end, 1.5)
    eyes = np.zeros((2, 3))
    angles = angle_at_eye(eyes, [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]], [[2.0, 0.0, 0.0]] * 2)
    np.testing.assert_allclose(angles, [0.0, 45.0])


def test_adaptation_sets_take_the_first_trials_in_recording_order(data):
    (fold,) = participant_split(data, [1, 2], [3])
    sets = adaptation_sets(data, fold.test, 5)
    adapt_on, scored = sets["3"]
    assert len(adapt_on) == 5 and len(scored) == len(fold.test) - 5
    assert np.all(np.diff(data.trials[np.concatenate([adapt_on, scored])]) > 0)
    everything, scored_all = adaptation_sets(data, fold.test, "all")["3"]
    np.testing.assert_array_equal(everything, scored_all)


# ------------------------------------------------------------------- scoring


def test_scores_by_hand():
    targets = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    truth = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    predictions = np.array([[0.1, 0.0, 0.0], [0.7, 0.0, 0.0], [1.0, 0.3, 0.0]])
    scores = score_predictions(predictions, truth, targets)
    assert scores["accuracy"] == pytest.approx(2 / 3)
    assert scores["error_mean_cm"] == pytest.approx((10 + 70 + 30) / 3)
    assert scores["error_median_cm"] == pytest.approx(30)
    first, second = scores["per_target"]
    assert first["n_trials"] == 2 and first["accuracy"] == 0.5 and second["accuracy"] == 1.0


def test_ray_distance_against_dense_sampling():
    rng = np.random.default_rng(0)
    for _ in range(20):
        origin, through = rng.normal(size=3), rng.normal(size=3)
        targets = rng.normal(scale=3.0, size=(6, 3))
        direction = (through - origin) / np.linalg.norm(through - origin)
        points = origin + np.linspace(0, 20, 200001)[:, None] * direction
        brute = [np.min(np.linalg.norm(points - t, axis=1)) for t in targets]
        assert nearest_target_to_ray(origin, through, targets) == int(np.argmin(brute))


# ------------------------------------------------------------------- methods


def test_the_ray_names_every_target_when_the_finger_is_on_the_ray(tmp_path):
    write_capture(tmp_path, participants=(1, 2), seed=4, finger_noise=0.0)
    data = PointingData.load(tmp_path)
    fold = leave_one_participant_out(data)[0]
    result = run_fold(MethodSpec("ray", "head_finger_ray"), fold.train, fold.test, data)
    truth = data.movements.settings[fold.test]
    np.testing.assert_array_equal(result.predictions, truth)
    assert set(result.scored.early) == set(MOVEMENT_FRACTIONS)
    # early on, the arm is still down: far fewer targets are named
    early = result.scored.early[0.2]
    assert np.mean(nearest_target(early, data.targets) == nearest_target(truth, data.targets)) < 0.5


def test_promp_weights_are_those_of_movement_primitives(data):
    from movement_primitives.promp import ProMP

    method = ProMPTarget(n_steps=30, n_weights_per_dim=6).fit(data.movements[:12], data.people)
    reference = ProMP(n_dims=24, n_weights_per_dim=6)
    phases = np.linspace(0.0, 1.0, 30)
    from parametric_hmm.datasets import resample

    weights = [
        reference.weights(
            phases.copy(), np.hstack([resample(X, 30), np.tile(t, (30, 1))]), lmbda=1e-6
        )
        for X, t in zip(data.movements[:12], data.movements.settings[:12], strict=True)
    ]
    np.testing.assert_allclose(method.promp_.weight_mean, np.mean(weights, axis=0), atol=1e-8)


def test_conditioning_matches_sequential_conditioning_of_movement_primitives():
    from movement_primitives.promp import ProMP

    rng = np.random.default_rng(1)
    n_w, n_channels = 5, 3  # two observed channels, one read off
    promp = ProMP(n_dims=n_channels, n_weights_per_dim=n_w)
    root = rng.normal(size=(n_channels * n_w, n_channels * n_w))
    mean = rng.normal(size=n_channels * n_w)
    cov = root @ root.T / 10 + 0.1 * np.eye(n_channels * n_w)
    promp.from_weight_distribution(mean, cov)
    phases = np.array([0.0, 0.3, 0.55, 0.8])
    values = rng.normal(size=(4, 2))
    noise = 0.2
    sequential = promp
    for t, y in zip(phases, values, strict=True):
        y_cov = np.diag([noise**2, noise**2, 1e12])  # the third channel is not observed
        sequential = sequential.condition_position(np.append(y, 0.0), y_cov, t=t)
    activations = np.array([promp._rbfs_1d_point(t) for t in phases])
    observed = slice(0, 2 * n_w)
    # ours: posterior of the observed weights, then the regression onto the third channel
    from scipy.linalg import cho_factor, cho_solve

    factor = cho_factor(cov[observed, observed])
    precision = cho_solve(factor, np.eye(2 * n_w))
    posterior = condition_on_frames(mean[observed], precision, activations, values, noise)
    regression = cho_solve(factor, cov[observed, 2 * n_w :]).T
    third = mean[2 * n_w :] + regression @ (posterior - mean[observed])
    np.testing.assert_allclose(posterior, sequential.weight_mean[observed], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(third, sequential.weight_mean[2 * n_w :], rtol=1e-5, atol=1e-6)


def linear_pointing(targets, mixing, start, rng, noise=0.005, lengths=(60, 100)):
    """Movements whose end posture is ``start + target @ mixing`` (plus noise)."""
    sequences = []
    for target in targets:
        n = int(rng.integers(lengths[0], lengths[1] + 1))
        tau = np.linspace(0.0, 1.0, n)[:, None]
        profile = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        end = start + target @ mixing + rng.normal(scale=noise, size=21)
        sequences.append(start + profile * (end - start) + rng.normal(scale=noise, size=(n, 21)))
    return MovementSet(
        sequences, ["point"] * len(targets), targets, 50.0, point_names=VR_POINTING_POINTS
    )


def test_promp_reads_off_a_target_that_is_linear_in_the_movement():
    # the ProMP is a joint Gaussian of movement and target: right when the relation is
    # linear (the simulated capture's is not: its finger only shows the direction)
    rng = np.random.default_rng(2)
    mixing, start = rng.normal(scale=0.3, size=(3, 21)), rng.normal(size=21)
    train = linear_pointing(np.repeat(TARGETS, 6, axis=0), mixing, start, rng)
    test = linear_pointing(TARGETS, mixing, start, rng)
    method = ProMPTarget().fit(train, {})
    predictions = np.array([method.predict(X, None) for X in test])
    assert np.max(np.linalg.norm(predictions - TARGETS, axis=1)) < 0.1
    # an unfinished movement: its phase is taken from the mean training length, right
    # when all trials last the same
    train = linear_pointing(np.repeat(TARGETS, 6, axis=0), mixing, start, rng, lengths=(80, 80))
    test = linear_pointing(TARGETS, mixing, start, rng, lengths=(80, 80))
    method = ProMPTarget().fit(train, {})
    early = np.array([method.predict(X[:40], None, complete=False) for X in test])
    assert np.max(np.linalg.norm(early - TARGETS, axis=1)) < 0.1


def test_final_posture_methods_on_repeated_identical_postures(tmp_path):
    # no finger noise: a person's repetitions end in the same posture; four of each target
    # dealt to two stratified folds, so every test trial has identical training twins
    write_capture(tmp_path, participants=(1,), repetitions=4, seed=5, finger_noise=0.0)
    data = PointingData.load(tmp_path)
    fold = thesis_folds(data, n_folds=2)[0]
    truth = data.movements.settings[fold.test]
    nearest = run_fold(MethodSpec("nn", "nearest_posture"), fold.train, fold.test, data)
    np.testing.assert_array_equal(nearest.predictions, truth)
    svm = run_fold(MethodSpec("svm", "svm_final_frame"), fold.train, fold.test, data, fractions=())
    assert np.mean(np.all(svm.predictions == truth, axis=1)) > 0.9
    assert svm.scored.early == {} and set(nearest.scored.early) == set(MOVEMENT_FRACTIONS)


def test_personal_pipeline_calibrates_known_people_only(data):
    train = thesis_folds(data, n_folds=2, seed=0)[0].train
    plain = make_method(MethodSpec("phmm_pipeline", "phmm_pipeline")).fit(
        data.movements[train], data.people
    )
    personal = make_method(MethodSpec("phmm_personal", "phmm_personal")).fit(
        data.movements[train], data.people
    )
    X, person = data.movements.sequences[0], data.people[data.subjects[0]]
    stranger = type(person)(**{**vars(person), "id": "not in the training set"})
    np.testing.assert_array_equal(personal.predict(X, stranger), plain.predict(X, stranger))
    expected = personal.recognizer_.predict(X, subject=person.id)
    np.testing.assert_array_equal(personal.predict(X, person), expected)
    assert not np.array_equal(expected, plain.predict(X, person))
    assert person.id in personal.recognizer_.corrections_


def test_unknown_method_and_bad_folds(data):
    with pytest.raises(ValueError, match="unknown pointing method 'nope'; registered: "):
        make_method(MethodSpec("x", "nope"))
    with pytest.raises(ValueError, match="both a training and a test trial"):
        run_fold(MethodSpec("ray", "head_finger_ray"), [0, 1], [1, 2], data)
    with pytest.raises(ValueError, match="a fold needs training and test trials"):
        run_fold(MethodSpec("ray", "head_finger_ray"), [], [1], data)
    assert isinstance(make_method(MethodSpec("r", "head_finger_ray")), HeadFingerRay)


# ----------------------------------------------------------------- real data


@pytest.mark.skipif(
    not (REAL / "raw_data").is_dir(),
    reason=f"the real VR pointing capture is not at {REAL} (it is not redistributed)",
)
def test_real_capture_ray_fold_names_trials_by_their_dataset_ids():
    data = PointingData.load(REAL, participants=[1, 2])
    (fold,) = participant_split(data, [2], [1])
    result = run_fold(MethodSpec("ray", "head_finger_ray"), fold.train, fold.test, data)
    rows = {
        int(r[0]): np.array(r[1:], dtype=float)
        for r in list(
            csv.reader((REAL / "raw_data" / "1" / "collections.csv").read_text().splitlines())
        )[1:]
    }
    truth = np.array([rows[int(data.trials[k])] for k in result.test])
    np.testing.assert_allclose(truth, data.movements.settings[result.test])
    accuracy = np.mean(
        nearest_target(result.predictions, data.targets) == nearest_target(truth, data.targets)
    )
    assert 0.2 < accuracy < 0.9  # SOURCE.md: 62 % across people; chance is 3.7 %
    assert json.dumps(data.dropped)  # the dropped trials stay reportable
    assert TARGETS.shape == data.targets.shape


# --------------------------------------------------------- peers, adaptation


def test_peers_predict_early_and_adapt_on_a_fold(data):
    (fold,) = participant_split(data, [1, 2], [3])
    truth = data.movements.settings[fold.test]
    for kind in ("ray_adapted", "posture_regressor", "ktm", "ktm_head_coupled", "pointing"):
        spec = MethodSpec(kind, kind, {"n_estimators": 10} if kind == "posture_regressor" else {})
        result = run_fold(spec, fold.train, fold.test, data, levels=(5, "all"))
        assert set(result.scored.early) == set(MOVEMENT_FRACTIONS), kind
        assert set(result.adapted) == {5, "all"}
        five = result.adapted[5]
        assert len(five.scored.test) == len(fold.test) - 5 and len(five.trials["3"]) == 5
        named = nearest_target(result.predictions, data.targets)
        assert np.mean(named == nearest_target(truth, data.targets)) > 0.3, kind


def test_kinematic_templates_take_the_travel_of_the_best_matching_template():
    from parametric_hmm.experiments.pointing.peers import KinematicTemplates, _pad, _turn_toward

    method = KinematicTemplates(start_angle=1.0)
    method.eye_, method.finger_, method.rate_ = slice(3, 6), slice(0, 3), 50.0
    method.rotation_ = np.eye(3)

    def sweep(speeds):  # the ray turns about the x axis at these degrees per frame
        angles = np.radians(np.concatenate([[0.0, 0.0], np.cumsum(speeds)]))
        finger = np.c_[np.zeros_like(angles), -np.cos(angles), np.sin(angles)]
        return np.hstack([finger, np.zeros_like(finger)])

    slow, fast = [2.0] * 20, [6.0] * 12
    method.templates_ = [method._profile(sweep(s))[2] for s in (slow, fast)]
    method.travel_ = np.array([40.0, 72.0])
    method._padded = _pad(method.templates_)
    observed = sweep(fast[:4])
    rays, start, _ = method._profile(observed)
    np.testing.assert_allclose(
        method.direction(observed, complete=False), _turn_toward(rays[start], rays[-1], 72.0)
    )
    np.testing.assert_allclose(method.direction(observed), rays[-1])  # complete: the ray now


def test_a_direction_method_adapted_on_nothing_is_unchanged(data):
    method = make_method(MethodSpec("ray_adapted", "ray_adapted")).fit(data.movements, data.people)
    copy = method.adapt([], None)
    np.testing.assert_array_equal(copy.rotation_, np.eye(3))
    assert copy is not method
