"""Recognition: exact gradients, setting estimates, classification, rejection, streaming."""

import itertools

import numpy as np
import pytest

import parametric_hmm as ph
from conftest import GRID, reach, toy_model, training_set
from parametric_hmm.hmm import gradient as hmm_gradient
from parametric_hmm.search import box_search


@pytest.fixture(scope="module")
def diag_point_model():
    return toy_model("point", covariance_type="diag")


def central_difference(model, X, p, h=1e-6):
    gradient = []
    for k in range(len(p)):
        step = np.eye(len(p))[k] * h
        plus = model.log_likelihood_gradient(X, p + step)[0]
        minus = model.log_likelihood_gradient(X, p - step)[0]
        gradient.append((plus - minus) / (2 * h))
    return np.array(gradient)


@pytest.mark.parametrize("fixture", ["toy_point_model", "diag_point_model"])
@pytest.mark.parametrize(
    "p",
    [
        [0.25, 0.3],  # inside a cell
        [0.62, 0.41],  # inside another
        [0.4 - 1e-4, 0.3],  # just left of the cell boundary x = 0.4
        [0.4 + 1e-4, 0.3],  # just right of it
        [0.83, 0.21],  # extrapolating beyond the grid
    ],
)
def test_gradient_equals_central_finite_differences(request, fixture, p):
    model = request.getfixturevalue(fixture)
    X = reach([0.3, 0.33], rng=np.random.default_rng(1))
    p = np.array(p)
    value, gradient = model.log_likelihood_gradient(X, p)
    assert value == pytest.approx(model.model_at(p).score(X), rel=1e-12)
    np.testing.assert_allclose(gradient, central_difference(model, X, p), rtol=1e-5)


def test_gradient_includes_observation_noise(toy_point_model):
    X = reach([0.3, 0.33], noise=0.05, rng=np.random.default_rng(2))
    p = np.array([0.5, 0.3])
    value, gradient = toy_point_model.log_likelihood_gradient(X, p, observation_noise=0.05)
    h = 1e-6
    numeric = [
        (
            toy_point_model.log_likelihood_gradient(X, p + h * e, observation_noise=0.05)[0]
            - toy_point_model.log_likelihood_gradient(X, p - h * e, observation_noise=0.05)[0]
        )
        / (2 * h)
        for e in np.eye(2)
    ]
    np.testing.assert_allclose(gradient, numeric, rtol=1e-5)
    assert value > toy_point_model.log_likelihood_gradient(X, p)[0]  # noise-aware fits better


def test_box_search_finds_the_minimum_of_a_quadratic_inside_and_on_the_bounds():
    target = np.array([0.3, 1.7])
    curvature = np.array([[3.0, 1.0], [1.0, 2.0]])

    def f(x):
        r = x - target
        return 0.5 * r @ curvature @ r, curvature @ r

    x, _, converged, _ = box_search(
        f, np.zeros(2), np.array([-1.0, -1.0]), np.array([2.0, 2.0]), gtol=1e-9, xtol=1e-12
    )
    assert converged
    np.testing.assert_allclose(x, target, atol=1e-5)
    x, _, converged, _ = box_search(
        f, np.zeros(2), np.array([-1.0, -1.0]), np.array([2.0, 1.0]), gtol=1e-9, xtol=1e-12
    )
    assert converged and x[1] == 1.0
    # On the bound y = 1 the constrained minimum solves the x-equation alone.
    assert x[0] == pytest.approx(
        target[0] - curvature[0, 1] * (1.0 - target[1]) / curvature[0, 0], abs=1e-5
    )


def test_box_search_with_a_minimum_gain_stops_before_a_step_predicted_to_gain_less():
    """On a non-quadratic objective started with its exact curvature, the quasi-Newton
    model's predicted decrease bounds what the skipped steps would have found."""
    target = np.array([0.3, 0.7])

    def f(x):
        r = x - target
        return np.sum(r**2) + np.sum(r**4), 2 * r + 4 * r**3

    evaluations = []

    def counted(x):
        evaluations.append(x)
        return f(x)

    bounds = np.array([-1.0, -1.0]), np.array([2.0, 2.0])
    start = np.array([0.0, 0.0])
    inverse = np.linalg.inv(np.diag(2 + 12 * (start - target) ** 2))
    full = box_search(counted, start, *bounds, inverse_hessian=inverse, gtol=1e-12, xtol=1e-14)
    n_full, evaluations[:] = len(evaluations), []
    for min_gain in (1e-4, 1e-8):
        _, value, converged, _ = box_search(
            counted, start, *bounds, inverse_hessian=inverse, gtol=1e-12, xtol=1e-14,
            min_gain=min_gain,
        )  # fmt: skip
        assert converged and len(evaluations) < n_full
        assert -value <= -full[1] + min_gain  # within the predicted gain of the minimum
        evaluations[:] = []


def test_estimate_recovers_the_setting_of_sampled_movements(toy_point_model):
    p_true = np.array([0.27, 0.41])
    sequences = toy_point_model.model_at(p_true).sample(16, random_state=3)
    estimates = np.array([toy_point_model.estimate(X).setting for X in sequences])
    single = np.linalg.norm(estimates - p_true, axis=1)
    # Frames sampled i.i.d. from the state Gaussians are far noisier than a
    # real movement (a state spans ~10 frames of motion): cm-level scatter.
    assert np.median(single) < 0.04
    # Averaging 16 independent estimates shrinks the error well below a single one's.
    assert np.linalg.norm(estimates.mean(axis=0) - p_true) < 0.5 * np.median(single)


@pytest.mark.parametrize("p_true", [[0.15, 0.25], [0.45, 0.33], [0.7, 0.48]])
def test_both_grid_searches_agree_with_a_dense_grid_search(toy_point_model, p_true):
    X = reach(p_true, rng=np.random.default_rng(4))
    estimates = [toy_point_model.estimate(X, search=s) for s in ("gauss-newton", "hierarchical")]
    # Exhaustive: 1 cm raster over the whole extended domain, then 0.5 mm around its best.
    xs, ys = np.arange(-0.04, 0.841, 0.01), np.arange(0.185, 0.516, 0.01)
    coarse = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    surface = toy_point_model.loglik_surface(X, coarse)
    best = coarse[np.unravel_index(np.nanargmax(surface), surface.shape)]
    fine_axes = [np.arange(b - 0.01, b + 0.0101, 0.0005) for b in best]
    fine = np.stack(np.meshgrid(*fine_axes, indexing="ij"), axis=-1)
    surface = toy_point_model.loglik_surface(X, fine)
    dense = fine[np.unravel_index(np.nanargmax(surface), surface.shape)]
    for estimate in estimates:
        assert np.linalg.norm(estimate.setting - dense) < 0.001
        assert estimate.log_likelihood >= np.nanmax(surface) - 1e-6
        assert estimate.converged


def test_best_exemplar_and_started_searches_reach_the_same_optimum(toy_point_model):
    X = reach([0.55, 0.27], rng=np.random.default_rng(5))
    a = toy_point_model.estimate(X)
    b = toy_point_model.estimate(X, search="best-exemplar")
    c = toy_point_model.estimate(X, start=[0.1, 0.45])
    np.testing.assert_allclose(a.setting, b.setting, atol=1e-4)
    np.testing.assert_allclose(a.setting, c.setting, atol=1e-4)


def test_recognizer_separates_two_known_models(toy_point_model, toy_grasp_model):
    recognizer = ph.MovementRecognizer({"point": toy_point_model, "grasp": toy_grasp_model})
    rng = np.random.default_rng(6)
    correct, errors = 0, []
    for k in range(20):
        label = ("point", "grasp")[k % 2]
        p = rng.uniform([0.0, 0.2], [0.8, 0.5])
        X = recognizer.models[label].model_at(p).sample(1, random_state=k)[0]
        result = recognizer.recognize(X)
        correct += result.label == label
        errors.append(np.linalg.norm(result.setting - p))
        assert sum(result.probabilities.values()) == pytest.approx(1.0)
        assert set(result.settings) == {"point", "grasp"}
    assert correct == 20
    assert np.median(errors) < 0.04


def test_recognizer_accepts_plain_hmms_as_an_ordinary_classifier(toy_point_model, toy_grasp_model):
    recognizer = ph.MovementRecognizer(
        {"point": toy_point_model.model_at(GRID[4]), "grasp": toy_grasp_model.model_at(GRID[4])},
        priors={"point": 0.5, "grasp": 0.5},
    )
    X = reach(GRID[4], kind="grasp", rng=np.random.default_rng(7))
    result = recognizer.recognize(X)
    assert result.label == "grasp"
    assert result.setting is None


def test_rejection_flags_movements_that_fit_no_model(toy_point_model, toy_grasp_model):
    recognizer = ph.MovementRecognizer({"point": toy_point_model, "grasp": toy_grasp_model})
    sequences, _ = training_set("point", repetitions=1, seed=8)
    threshold = recognizer.calibrate_rejection(sequences, ["point"] * len(sequences))
    assert recognizer.reject_below_ == threshold
    assert recognizer.reject_below is None  # the constructor argument is left alone
    rng = np.random.default_rng(9)
    walk = np.cumsum(rng.normal(0, 0.02, (100, 3)), axis=0) + [0.3, 0.3, 0.3]
    assert recognizer.recognize(walk).label is None
    held_out = reach([0.5, 0.4], rng=rng)
    assert recognizer.recognize(held_out).label == "point"


def test_recognizer_rejects_bad_configuration_when_used(toy_point_model):
    # scikit-learn convention: the constructor stores, fit/recognize validate.
    X = reach([0.3, 0.3])
    with pytest.raises(TypeError, match="non-empty dict"):
        ph.MovementRecognizer({}).recognize(X)
    with pytest.raises(TypeError, match="expected a ParametricHMM or a LeftRightHMM"):
        ph.MovementRecognizer({"point": object()}).recognize(X)
    with pytest.raises(ValueError, match="positive probability for every model label"):
        ph.MovementRecognizer({"point": toy_point_model}, priors={"grasp": 1.0}).recognize(X)
    with pytest.raises(ValueError, match="observation_noise must be >= 0"):
        ph.MovementRecognizer({"point": toy_point_model}, observation_noise=-1).recognize(X)
    with pytest.raises(ValueError, match="not trained yet"):
        ph.MovementRecognizer({"point": ph.ParametricHMM()}).recognize(X)
    recognizer = ph.MovementRecognizer({"point": toy_point_model})
    with pytest.raises(ValueError, match="has 2 dimensions, the model expects 3"):
        recognizer.recognize(np.zeros((100, 2)))


# --------------------------------------------------------------------------
# On the built-in simulator
# --------------------------------------------------------------------------


def dense_maximum(model, X):
    """Exhaustive search: a 2 cm raster of the extended domain, then 2 mm and 0.25 mm rasters
    around the best point so far (the likelihood is smooth on the centimetre scale)."""
    lower, upper = model.layout_.grid_bounds
    corners = np.array(
        [
            model.layout_.to_setting(np.where(corner, upper, lower))
            for corner in itertools.product((0, 1), repeat=2)
        ]
    )
    axes = [
        np.arange(a, b + 1e-9, 0.02) for a, b in zip(corners.min(0), corners.max(0), strict=True)
    ]
    best, value = raster_maximum(model, X, axes)
    for step, half_width in ((0.002, 0.02), (0.00025, 0.002)):
        axes = [np.arange(b - half_width, b + half_width + 1e-9, step) for b in best]
        best, value = raster_maximum(model, X, axes)
    return best, value


def raster_maximum(model, X, axes):
    raster = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    surface = model.loglik_surface(X, raster)
    index = np.unravel_index(np.nanargmax(surface), surface.shape)
    return raster[index], surface[index]


def test_both_grid_searches_find_the_dense_grid_maximum_on_the_simulator(paper_data, paper_models):
    test = paper_data["test"]
    # Both kinds, corners and middle of the 5x7 raster, and twice the other type's
    # model (a poor fit, whose search takes the quasi-Newton hand-over).
    other = {"point": "grasp", "grasp": "point"}
    picks = [(k, test.labels[k]) for k in (0, 93, 188, 279)]
    picks += [(k, other[test.labels[k]]) for k in (0, 188)]
    for k, label in picks:
        model = paper_models[label]
        X = test.sequences[k]
        dense, best = dense_maximum(model, X)
        for search in ("gauss-newton", "hierarchical"):
            estimate = model.estimate(X, search=search)
            assert estimate.log_likelihood >= best - 1e-6, (k, search)
            assert np.linalg.norm(estimate.setting - dense) < 0.001, (k, search, dense)


def test_pruning_changes_no_label_setting_or_probability(paper_data, paper_models):
    test = paper_data["test"]
    pruning = ph.MovementRecognizer(paper_models)
    searching = ph.MovementRecognizer(paper_models, prune=False)
    picks = range(0, len(test), 9)
    n_started_only = 0
    for k in picks:
        X = test.sequences[k]
        pruned, full = pruning.recognize(X), searching.recognize(X)
        assert pruned.label == full.label == test.labels[k]
        assert pruned.probabilities == full.probabilities  # exactly: 0 stays 0
        np.testing.assert_array_equal(pruned.setting, full.setting)
        assert pruned.log_likelihoods[pruned.label] == full.log_likelihoods[full.label]
        assert list(pruned.log_likelihoods) == list(paper_models)
        for label, value in pruned.log_likelihoods.items():
            # Each type is either searched as without pruning or evaluated at its start only.
            start = paper_models[label].estimate(X, max_evaluations=1)
            assert value in (full.log_likelihoods[label], start.log_likelihood), (k, label)
            assert value <= full.log_likelihoods[label] + 1e-9  # a start, not the maximum
            n_started_only += value == start.log_likelihood != full.log_likelihoods[label]
    # On the noise-free simulator the other type is nearly always provably hopeless
    # (31 of these 32 movements): one pass for it instead of a search.
    assert n_started_only > 0.8 * len(picks)
    with pytest.raises(TypeError, match="prune must be True or False"):
        ph.MovementRecognizer(paper_models, prune="yes").recognize(test.sequences[0])


def test_streaming_reports_every_movement_once_matching_offline_recognition(paper_models):
    session = ph.datasets.simulate_session(30, tracker_noise=0.03, drop_rate=0.02, seed=11)
    recognizer = ph.MovementRecognizer(paper_models, observation_noise=0.03)
    online = ph.StreamingRecognizer(recognizer, rate=session.rate)
    events, provisional = [], []
    for t, frame in enumerate(session.frames):
        events.extend(online.update(frame))
        if t % 30 == 0 and online.current() is not None:
            provisional.append(online.current())
    assert provisional, "a provisional estimate is offered while a movement is under way"
    assert len(events) == len(session.movements)  # no misses, no duplicates
    errors = []
    for event, truth in zip(events, session.movements, strict=True):
        # Each event covers its own movement and is reported once it has ended.
        assert abs(event.start_frame - truth.start_frame) < 15
        assert abs(event.end_frame - truth.end_frame) < 20
        assert event.label == truth.label
        errors.append(np.linalg.norm(event.setting - truth.setting))
        segment = session.frames[event.start_frame : event.end_frame + 1]
        valid = np.all(np.isfinite(segment), axis=1)
        index = np.arange(len(segment))
        filled = np.column_stack(
            [np.interp(index, index[valid], segment[valid, k]) for k in range(segment.shape[1])]
        )
        offline = recognizer.recognize(filled)
        assert offline.label == event.label
        np.testing.assert_allclose(offline.setting, event.setting, atol=1e-9)
    assert np.median(errors) < 0.04  # 3 cm of noise on every coordinate


def test_streaming_tolerates_jitter_in_the_frame_rate(paper_models):
    # The tracker delivers frames at irregular times (+-40 % of the frame
    # interval) while the recognizer assumes the nominal 60 Hz.
    session = ph.datasets.simulate_session(10, tracker_noise=0.02, drop_rate=0.0, seed=12)
    rng = np.random.default_rng(13)
    nominal = np.arange(len(session.frames), dtype=float)
    jittered = np.clip(nominal + rng.uniform(-0.4, 0.4, len(nominal)), 0, nominal[-1])
    frames = np.column_stack(
        [np.interp(jittered, nominal, session.frames[:, k]) for k in range(session.frames.shape[1])]
    )
    recognizer = ph.MovementRecognizer(paper_models, observation_noise=0.02)
    events = ph.StreamingRecognizer(recognizer, rate=session.rate).feed(frames)
    assert [e.label for e in events] == [m.label for m in session.movements]
    errors = [
        np.linalg.norm(e.setting - m.setting)
        for e, m in zip(events, session.movements, strict=True)
    ]
    assert np.median(errors) < 0.04


def test_rejection_calibrated_on_training_data_keeps_test_movements_and_rejects_others(
    paper_models, paper_data
):
    # Time reversal is no test here: the simulated reach and return are
    # near mirror images, so a reversed movement is a plausible movement.
    recognizer = ph.MovementRecognizer(paper_models)
    train, test = paper_data["train"], paper_data["test"]
    recognizer.calibrate_rejection(train.sequences[::9], train.labels[::9])
    kept = [recognizer.recognize(X).label for X in test.sequences[::20]]
    assert all(label is not None for label in kept)
    rng = np.random.default_rng(14)
    walk = test.sequences[0][0] + np.cumsum(rng.normal(0, 0.01, (120, 21)), axis=0)
    still = np.repeat(test.sequences[0][:1], 120, axis=0) + rng.normal(0, 0.001, (120, 21))
    assert recognizer.recognize(walk).label is None
    assert recognizer.recognize(still).label is None


@pytest.mark.parametrize("layout", ["scattered", "linear"])
def test_estimate_on_scattered_and_linear_layouts_recovers_the_setting(layout):
    rng = np.random.default_rng(15)
    settings = rng.uniform([0.0, 0.2], [0.8, 0.5], (8, 2))
    sequences = [reach(p, rng=rng) for p in settings for _ in range(3)]
    model = ph.ParametricHMM(
        n_states=10, min_duration=8, max_duration=12, n_samples=None, layout=layout
    ).fit(sequences, np.repeat(settings, 3, axis=0))
    p_true = settings[:3].mean(axis=0)
    estimate = model.estimate(reach(p_true, rng=rng))
    assert estimate.converged
    assert np.linalg.norm(estimate.setting - p_true) < 0.03


def test_prefix_gradient_equals_central_finite_differences(toy_point_model):
    X = reach([0.3, 0.33], rng=np.random.default_rng(16))[:55]
    p = np.array([0.5, 0.3])
    value, gradient = toy_point_model.log_likelihood_gradient(X, p, complete=False)
    assert value == pytest.approx(toy_point_model.model_at(p).score_prefix(X), rel=1e-12)
    h = 1e-6
    numeric = [
        (
            toy_point_model.log_likelihood_gradient(X, p + h * e, complete=False)[0]
            - toy_point_model.log_likelihood_gradient(X, p - h * e, complete=False)[0]
        )
        / (2 * h)
        for e in np.eye(2)
    ]
    np.testing.assert_allclose(gradient, numeric, rtol=1e-5)


@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.8])
def test_prefix_estimate_reaches_the_dense_raster_maximum_of_the_prefix_likelihood(
    toy_point_model, fraction
):
    p_true = np.array([0.55, 0.3])
    X = reach(p_true, rng=np.random.default_rng(17))[: int(100 * fraction)]
    estimate = toy_point_model.estimate(X, complete=False)
    axes = [np.arange(-0.04, 0.841, 0.01), np.arange(0.185, 0.516, 0.01)]
    raster = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    values = [toy_point_model.model_at(p).score_prefix(X) for p in raster]
    best = raster[int(np.argmax(values))]
    assert estimate.log_likelihood >= max(values) - 1e-6
    fine = np.stack(
        np.meshgrid(*[np.arange(b - 0.01, b + 0.0101, 0.001) for b in best], indexing="ij"),
        axis=-1,
    ).reshape(-1, 2)
    fine_values = [toy_point_model.model_at(p, clip=True).score_prefix(X) for p in fine]
    assert estimate.log_likelihood >= max(fine_values) - 1e-6
    if fraction >= 0.6:  # past the turning point the target is seen: the setting is known
        assert np.linalg.norm(estimate.setting - p_true) < 0.03


def test_recognizer_classifies_an_unfinished_movement(toy_point_model, toy_grasp_model):
    recognizer = ph.MovementRecognizer({"point": toy_point_model, "grasp": toy_grasp_model})
    X = reach([0.3, 0.4], kind="grasp", rng=np.random.default_rng(18))[:60]
    result = recognizer.recognize(X, complete=False)
    assert result.label == "grasp"
    assert np.linalg.norm(result.setting - [0.3, 0.4]) < 0.03
    assert result.log_likelihoods["grasp"] == pytest.approx(
        toy_grasp_model.model_at(result.setting).score_prefix(X), rel=1e-9
    )


@pytest.mark.parametrize("complete", [True, False])
@pytest.mark.parametrize("p", [[0.25, 0.3], [0.83, 0.21]])
def test_compiled_blend_gradient_equals_the_step_by_step_path(
    monkeypatch, toy_point_model, complete, p
):
    X = reach([0.3, 0.33], noise=0.03, rng=np.random.default_rng(19))[: 100 if complete else 60]
    args = dict(observation_noise=0.02, complete=complete)
    fused = toy_point_model.log_likelihood_gradient(X, np.array(p), **args)
    monkeypatch.setattr(hmm_gradient, "BACKEND", "numpy")  # blended_gradient declines
    stepwise = toy_point_model.log_likelihood_gradient(X, np.array(p), **args)
    assert fused[0] == pytest.approx(stepwise[0], rel=1e-12)
    np.testing.assert_allclose(fused[1], stepwise[1], rtol=1e-9)


def _two_hmm_recognizer(**options):
    """A recognizer of two fitted 3-state 2-D LeftRightHMM types, and movements of each."""
    rng = np.random.default_rng(40)
    probs = np.zeros((3, 4))
    probs[:, 1:] = 1 / 3
    models, sequences, labels = {}, [], []
    for label, sign in (("a", 1.0), ("b", -1.0)):
        means = sign * np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]])
        models[label] = ph.LeftRightHMM.from_parameters(
            means, np.full(3, 0.3), probs, covariance_type="spherical"
        )
        sequences += models[label].sample(5, random_state=rng)
        labels += [label] * 5
    return ph.MovementRecognizer(models, **options), sequences, labels


def test_predict_proba_columns_follow_classes_and_agree_with_predict():
    recognizer, sequences, labels = _two_hmm_recognizer(priors={"b": 0.5, "a": 0.5})
    np.testing.assert_array_equal(recognizer.classes_, ["a", "b"])  # the models' order
    proba = recognizer.predict_proba(sequences)
    assert proba.shape == (10, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    predicted = recognizer.predict(sequences)
    assert predicted == list(recognizer.classes_[proba.argmax(axis=1)]) == labels
    for row, X in zip(proba, sequences, strict=True):
        assert (
            dict(zip(recognizer.classes_, row, strict=True))
            == recognizer.recognize(X).probabilities
        )
    assert recognizer.predict_proba([]).shape == (0, 2)


def test_a_rejected_movement_keeps_its_probabilities():
    recognizer, sequences, _ = _two_hmm_recognizer(reject_below=1e9)
    assert recognizer.predict(sequences[:2]) == [None, None]
    np.testing.assert_allclose(recognizer.predict_proba(sequences[:2]).sum(axis=1), 1.0)


def test_a_movement_no_type_can_produce_gets_the_priors():
    recognizer, _, _ = _two_hmm_recognizer(priors={"a": 1.0, "b": 3.0})
    result = recognizer.recognize(np.zeros((50, 2)))  # longer than any movement of the types
    assert result.log_likelihoods == {"a": -np.inf, "b": -np.inf}
    assert result.probabilities == pytest.approx({"a": 0.25, "b": 0.75})
    assert result.label == "b"


def test_the_constructor_n_jobs_reaches_recognize_many_and_the_keyword_overrides_it(monkeypatch):
    from parametric_hmm.recognition import recognizer as module

    seen = []

    def record(task, items, *, n_jobs, **options):
        seen.append(n_jobs)
        return [task(options["shared"], [x])[0] for x in items]

    monkeypatch.setattr(module, "map_chunks", record)
    recognizer, sequences, labels = _two_hmm_recognizer(n_jobs=3)
    assert recognizer.get_params()["n_jobs"] == 3
    recognizer.predict(sequences[:1])
    recognizer.predict_proba(sequences[:1])
    recognizer.score(sequences[:1], labels[:1])
    recognizer.recognize_many(sequences[:1], n_jobs=2)
    assert seen == [3, 3, 3, 2]


def test_recognize_resumable_returns_the_recognition_and_where_searches_go_on(toy_point_model):
    recognizer = ph.MovementRecognizer({"point": toy_point_model})
    X = reach([0.3, 0.2])[:60]
    result, next_settings = recognizer.recognize_resumable(X, complete=False, max_evaluations=1)
    assert set(next_settings) == {"point"}  # one pass: the search was cut short
    assert result.label == "point"
    full, rest = recognizer.recognize_resumable(X, complete=False)
    assert rest == {}  # converged
    plain = recognizer.recognize(X, complete=False)
    assert full.label == plain.label and full.log_likelihoods == plain.log_likelihoods
    np.testing.assert_array_equal(full.setting, plain.setting)


def test_an_event_holds_its_recognition_and_reads_its_fields():
    recognizer, sequences, _ = _two_hmm_recognizer()
    recognition = recognizer.recognize(sequences[0])
    event = ph.Event(recognition, 10, 20)
    assert event.recognition is recognition
    assert (event.start_frame, event.end_frame) == (10, 20)
    assert event.label == recognition.label == "a"
    assert event.setting is recognition.setting
    assert event.log_likelihoods is recognition.log_likelihoods
    assert event.probabilities is recognition.probabilities
    with pytest.raises(AttributeError):
        event.label = "b"
