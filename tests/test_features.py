"""Feature pipelines: hand computations, invariances, storage in a model file, adaptation."""

from __future__ import annotations

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.datasets import MovementSet
from parametric_hmm.features import (
    BodyScale,
    Directions,
    Distances,
    FeaturePipeline,
    FromStart,
    PersonStandardise,
    Positions,
    Relative,
    Speeds,
    Stack,
)
from parametric_hmm.io import load_features
from parametric_hmm.preprocessing import resample
from parametric_hmm.recognition import MovementRecognizer

pytestmark = pytest.mark.filterwarnings("ignore::parametric_hmm.exceptions.ConvergenceWarning")

POINTS = ["S", "T", "W", "A", "B"]  # shoulder, other shoulder, wrist, two finger tips


def _frames(rng, n=12, shift=(0.0, 0.0), scale=1.0):
    base = np.array([[0, 0], [2, 0], [1, 1], [1.2, 1.5], [1.0, 1.8]], dtype=float)
    t = np.linspace(0, 1, n)[:, None, None]
    moving = base[None] + t * np.array([[0, 0], [0, 0], [1, 1], [1, 1.3], [1, 0.9]])[None]
    moving = moving + 0.02 * rng.standard_normal(moving.shape)
    return (scale * moving + np.asarray(shift)).reshape(n, -1)


def _set(rng, people=("P1", "P2"), per_person=4):
    sequences, subjects = [], []
    for k, person in enumerate(people):
        for _ in range(per_person):
            sequences.append(_frames(rng, shift=(3.0 * k, -k), scale=1 + 0.5 * k))
            subjects.append(person)
    edges = np.tile([0.025, 0.075], len(sequences) // 2)[:, None]
    return MovementSet(sequences, ["grasp"] * len(sequences), edges, 60.0, point_names=POINTS,
                       point_dim=2, subjects=subjects)  # fmt: skip


def _pipeline(person=True):
    steps = [Relative("S"), BodyScale("S", "T"), Stack([Distances([("A", "B")]), Positions(["W"])])]
    return FeaturePipeline(steps + ([PersonStandardise()] if person else []))


def _fitted_recognizer(movements):
    """A one-type recognizer with the test pipeline, fitted on `movements`."""
    models = {"grasp": ph.ParametricHMM(n_states=3, min_duration=1, max_duration=6,
                                        n_samples=12, n_iter=5)}  # fmt: skip
    recognizer = MovementRecognizer(models, features=_pipeline())
    return recognizer.fit(movements, ["grasp"] * len(movements))


def test_transforms_match_hand_computations():
    X = np.array([[0, 0, 2, 0, 1, 1, 1, 2, 4, 6], [0, 0, 4, 0, 2, 1, 1, 2, 1, 6]], dtype=float)
    movements = MovementSet([X], ["g"], [[0.0]], 10.0, point_names=POINTS, point_dim=2)
    distance = FeaturePipeline([Distances([("A", "B")])]).fit(movements)
    np.testing.assert_allclose(distance.transform(X), [[5.0], [4.0]])
    direction = FeaturePipeline([Directions([("A", "B")])]).fit(movements)
    np.testing.assert_allclose(direction.transform(X), [[0.6, 0.8], [0.0, 1.0]])
    scale = FeaturePipeline([BodyScale("S", "T")]).fit(movements)
    np.testing.assert_allclose(scale.transform(X), X / 3.0)  # median of 2 and 4
    speed = FeaturePipeline([Speeds(["W"], rate=10.0)]).fit(movements)
    np.testing.assert_allclose(speed.transform(X), [[10.0], [10.0]])
    relative = FeaturePipeline([Relative("W"), Positions(["S"])]).fit(movements)
    np.testing.assert_allclose(relative.transform(X), [[-1, -1], [-2, -1]])
    start = FeaturePipeline([Distances([("A", "B")]), FromStart()]).fit(movements)
    np.testing.assert_allclose(start.transform(X), [[0.0], [-1.0]])


def test_distances_per_a_reference_pair_are_ratios_frame_by_frame():
    # |A-B| = 5 and 4; the reference |S-T| = 2 and 4 (the second frame is seen twice as large)
    X = np.array([[0, 0, 2, 0, 1, 1, 1, 2, 4, 6], [0, 0, 4, 0, 2, 1, 1, 2, 1, 6]], dtype=float)
    movements = MovementSet([X], ["g"], [[0.0]], 10.0, point_names=POINTS, point_dim=2)
    ratios = FeaturePipeline([Distances([("A", "B"), ("W", "S")], per=("S", "T"))]).fit(movements)
    np.testing.assert_allclose(ratios.transform(X), [[2.5, np.sqrt(2) / 2], [1.0, np.sqrt(5) / 4]])
    assert ratios.columns == ("|A-B|/|S-T|", "|W-S|/|S-T|")
    # a zoom that changes from frame to frame cancels (a median length would not)
    zoom = np.array([1.0, 3.0, 0.5])[:, None, None]
    Y = np.vstack([X, X[:1]]).reshape(3, -1, 2)
    np.testing.assert_allclose(ratios.transform((zoom * Y).reshape(3, -1)),
                               ratios.transform(Y.reshape(3, -1)))  # fmt: skip
    again = FeaturePipeline.from_dict(ratios.to_dict())
    np.testing.assert_array_equal(again.transform(X), ratios.transform(X))
    coincide = X.copy()
    coincide[1, 2:4] = coincide[1, 0:2]
    with pytest.raises(ValueError, match="coincide"):
        ratios.transform(coincide)
    with pytest.raises(ValueError, match="pairs"):
        Distances([("A", "B")], per=("S", "S"))


def test_features_ignore_where_and_how_big_the_person_is():
    rng = np.random.default_rng(0)
    movements = _set(rng)
    pipeline = _pipeline(person=False).fit(movements)
    X = movements.sequences[0]
    moved = (X.reshape(len(X), -1, 2) * 2.5 + [40.0, -7.0]).reshape(len(X), -1)
    np.testing.assert_allclose(pipeline.transform(moved), pipeline.transform(X), atol=1e-12)


def test_features_of_a_prefix_are_the_first_frames_of_the_whole():
    rng = np.random.default_rng(1)
    movements = _set(rng)
    steps = [Relative("S"), Stack([Distances([("A", "B")]), Speeds(["W"], rate=60.0)])]
    pipeline = FeaturePipeline(steps + [FromStart()]).fit(movements)
    X = movements.sequences[0]
    np.testing.assert_allclose(pipeline.transform(X[:5]), pipeline.transform(X)[:5])


def test_training_people_are_standardised_over_their_own_frames():
    rng = np.random.default_rng(2)
    movements = _set(rng)
    features = _pipeline().fit_transform(movements)
    for person in ("P1", "P2"):
        frames = np.vstack([f for f, s in zip(features, movements.subjects, strict=True)
                            if s == person])  # fmt: skip
        np.testing.assert_allclose(frames.mean(axis=0), 0.0, atol=1e-9)
        np.testing.assert_allclose(frames.std(axis=0), 1.0, atol=1e-9)


def test_a_pipeline_round_trips_through_a_model_file(tmp_path):
    rng = np.random.default_rng(3)
    movements = _set(rng)
    options = dict(n_states=3, min_duration=1, max_duration=6, n_samples=12, n_iter=5)
    recognizer = MovementRecognizer({"grasp": ph.ParametricHMM(**options)}, features=_pipeline())
    recognizer.fit(movements, ["grasp"] * len(movements))
    adapted = recognizer.adapt(movements.sequences[:3]).features_
    path = ph.io.save(recognizer.models_["grasp"], tmp_path / "m.phmm", features=adapted)
    loaded = load_features(path)
    X = movements.sequences[5]
    np.testing.assert_array_equal(loaded.transform(X), adapted.transform(X))
    again = MovementRecognizer({"grasp": ph.io.load(path)}, features=loaded)
    expected = recognizer.adapt(movements.sequences[:3]).recognize(X).setting
    np.testing.assert_array_equal(again.recognize(X).setting, expected)


def test_a_model_file_without_features_loads_none(tmp_path):
    rng = np.random.default_rng(4)
    model = ph.LeftRightHMM(n_states=2, min_duration=1, max_duration=8, n_iter=2)
    model.fit([rng.standard_normal((10, 2)) for _ in range(3)])
    path = ph.io.save(model, tmp_path / "old.phmm")
    assert load_features(path) is None
    assert isinstance(ph.io.load(path), ph.LeftRightHMM)


def test_adaptation_leaves_the_recognizer_unchanged_and_rejects_bad_input():
    rng = np.random.default_rng(5)
    movements = _set(rng)
    recognizer = _fitted_recognizer(movements)
    before = recognizer.features_.transform(movements.sequences[0])
    adapted = recognizer.adapt(movements.sequences[4:])
    np.testing.assert_array_equal(recognizer.features_.transform(movements.sequences[0]), before)
    assert recognizer.features_.person_ is None and adapted.features_.person_ is not None
    with pytest.raises(ValueError, match="at least 2 movements"):
        recognizer.adapt([])
    with pytest.raises(ValueError, match="at least 2 movements"):
        recognizer.adapt(movements.sequences[:1])
    with pytest.raises(ValueError, match="dimensions"):
        recognizer.adapt([np.zeros((5, 3)), np.zeros((5, 3))])
    still = np.tile(movements.sequences[0][:1], (6, 1))
    with pytest.raises(ValueError, match="constant"):
        recognizer.adapt([still, still])


def test_a_recognizer_takes_raw_frames_of_the_pipeline_width():
    rng = np.random.default_rng(6)
    movements = _set(rng)
    recognizer = _fitted_recognizer(movements)
    assert recognizer.n_dims == 10
    with pytest.raises(ValueError, match="dimensions"):
        recognizer.recognize(np.zeros((8, 4)))
    with pytest.raises(TypeError, match="MovementSet"):
        fresh = MovementRecognizer(recognizer.models, features=_pipeline())
        fresh.fit(movements.sequences, ["grasp"] * 8)


def test_the_streaming_recognizer_takes_raw_frames_through_the_pipeline():
    rng = np.random.default_rng(7)
    movements = _set(rng)
    recognizer = _fitted_recognizer(movements)
    stream = ph.StreamingRecognizer(recognizer.adapt(movements.sequences[4:]), rate=60.0)
    X = resample(movements.sequences[0], 60)
    stream.feed(np.repeat(X[:1], 60, axis=0))
    events = stream.feed(np.vstack([X, X[::-1], np.repeat(X[:1], 90, axis=0)]))
    assert [event.label for event in events] == ["grasp"]


def test_a_stream_that_adapts_recognizes_each_movement_as_adapted_on_the_ones_before():
    rng = np.random.default_rng(8)
    movements = _set(rng)
    recognizer = _fitted_recognizer(movements)
    stream = ph.StreamingRecognizer(recognizer, rate=60.0, adapt=True)
    rest = np.repeat(resample(movements.sequences[4], 60)[:1], 90, axis=0)
    stream.feed(rest)
    events = []
    for X in movements.sequences[4:]:  # the second person's movements, one after another
        X = resample(X, 60)
        events += stream.feed(np.vstack([X, X[::-1], rest]))
    seen = list(stream.movements_)
    assert len(events) == len(seen) == 4
    # The first two are recognized by the recognizer as trained; each later one by a
    # copy adapted on the movements the stream saw before it, exactly as offline.
    for k, event in enumerate(events):
        expected = recognizer if k < 2 else recognizer.adapt(seen[:k])
        assert event.recognition.log_likelihoods == expected.recognize(seen[k]).log_likelihoods
    unadapted = recognizer.recognize(seen[3]).log_likelihoods
    assert events[3].recognition.log_likelihoods != unadapted  # adapting changed something
    assert recognizer.features_.person_ is None  # the given recognizer is unchanged
    assert stream.active_recognizer.features_.person_ is not None
    stream.reset()
    assert stream.active_recognizer is recognizer and not stream.movements_
