"""ParametricHMM: exemplar training, interpolation and synthesis."""

import numpy as np
import pytest

import parametric_hmm as ph
from conftest import GRID, reach, training_set
from parametric_hmm.layouts import LinearLayout, loo_ridge
from parametric_hmm.parametric.blending import blend_covariances, blend_duration_probs


def test_model_at_an_exemplar_setting_is_that_exemplars_model(toy_point_model):
    for e, setting in enumerate(toy_point_model.exemplar_settings_):
        model = toy_point_model.model_at(setting)
        own = toy_point_model.exemplar_models_[e]
        np.testing.assert_allclose(model.means_, own.means_, atol=1e-10)
        np.testing.assert_allclose(model.covars_, own.covars_, atol=1e-10)
        np.testing.assert_allclose(model.duration_probs_, own.duration_probs_, atol=1e-10)


def test_interpolated_means_are_exactly_bilinear_in_the_cell_coordinates(toy_point_model):
    grid = toy_point_model.layout_
    u = np.array([0.3, 0.8])  # inside the cell with lower corner node (1, 0)
    p = grid.to_setting(np.array([1.0, 0.0]) + u)
    corners = {
        (a, b): toy_point_model.exemplar_models_[grid.node_exemplar[1 + a, b]].means_
        for a in (0, 1)
        for b in (0, 1)
    }
    expected = (
        (1 - u[0]) * (1 - u[1]) * corners[0, 0]
        + (1 - u[0]) * u[1] * corners[0, 1]
        + u[0] * (1 - u[1]) * corners[1, 0]
        + u[0] * u[1] * corners[1, 1]
    )
    np.testing.assert_allclose(toy_point_model.model_at(p).means_, expected, atol=1e-12)


def test_repetitions_at_one_setting_form_one_exemplar(toy_point_model):
    assert len(toy_point_model.exemplar_models_) == 9
    np.testing.assert_allclose(
        np.sort(toy_point_model.exemplar_settings_, axis=0), np.sort(GRID, axis=0)
    )
    np.testing.assert_allclose(toy_point_model.exemplar_lengths_, 100.0)


def test_explicit_groups_override_setting_tolerance():
    sequences, parameters = training_set(repetitions=2)
    jittered = parameters + np.random.default_rng(0).normal(0, 0.005, parameters.shape)
    groups = np.repeat(np.arange(9), 2)
    model = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12, n_samples=None)
    model.fit(sequences, jittered, groups=groups)
    assert len(model.exemplar_models_) == 9
    np.testing.assert_allclose(model.exemplar_settings_[0], jittered[:2].mean(axis=0))


def test_states_are_synchronized_across_exemplars(toy_point_model):
    # The reach peaks (hand farthest out) in the middle of the movement: the
    # state holding that phase must be the same in every exemplar.
    peaks = []
    for model in toy_point_model.exemplar_models_:
        extension = np.linalg.norm(model.means_[:, :2], axis=1)
        peaks.append(int(np.argmax(extension)))
    assert len(set(peaks)) == 1
    assert 3 <= peaks[0] <= 6


def test_covariance_shrinkage_pools_the_exemplars_within_covariances():
    sequences, parameters = training_set(repetitions=4)
    options = dict(n_states=10, min_duration=8, max_duration=12, n_samples=None, local_iter=0)
    pooled = ph.ParametricHMM(covariance_shrinkage=1.0, **options).fit(sequences, parameters)
    free = ph.ParametricHMM(covariance_shrinkage=0.0, **options).fit(sequences, parameters)
    covars = np.stack([m.covars_ for m in pooled.exemplar_models_])
    np.testing.assert_allclose(covars, covars[:1].repeat(len(covars), axis=0), rtol=1e-12)
    # The pooled covariance is the mean of the exemplars' own (equal group sizes).
    own = np.stack([m.covars_ for m in free.exemplar_models_])
    np.testing.assert_allclose(covars[0], own.mean(axis=0), rtol=1e-10)
    # It holds the spread within an exemplar only, far below the global
    # model's, which also spans the differences between settings.
    assert np.trace(covars[0][5]) < 0.5 * np.trace(pooled.global_model_.covars_[5])


def test_synthesis_at_an_exemplar_stays_within_the_spread_of_its_repetitions(toy_point_model):
    rng = np.random.default_rng(5)
    p = GRID[4]
    repetitions = np.stack([reach(p, rng=rng) for _ in range(8)])
    synthesized = toy_point_model.synthesize(p)
    assert synthesized.shape == (100, 3)
    mean, spread = repetitions.mean(axis=0), repetitions.std(axis=0)
    # Noise is 1 cm per coordinate; the synthesis is a smooth mean curve.
    assert np.sqrt(np.mean((synthesized - mean) ** 2)) < np.mean(spread)


def test_synthesis_between_exemplars_matches_the_true_movement(toy_point_model):
    for p in ([0.2, 0.3], [0.65, 0.45]):
        error = np.sqrt(np.mean((toy_point_model.synthesize(p) - reach(p, noise=0)) ** 2))
        assert error < 0.01


def test_synthesis_starts_and_ends_near_the_first_and_last_state_means(toy_point_model):
    p = [0.3, 0.3]
    model = toy_point_model.model_at(p)
    trajectory, std = toy_point_model.synthesize(p, n_frames=57, return_std=True)
    assert trajectory.shape == std.shape == (57, 3)
    # The minimum-jerk tracking holds the resting ends within a tenth of their spread.
    state_std = np.sqrt(np.diagonal(model.covars_, axis1=1, axis2=2))
    assert np.all(np.abs(trajectory[0] - model.means_[0]) < 0.1 * state_std[0])
    assert np.all(np.abs(trajectory[-1] - model.means_[-1]) < 0.1 * state_std[-1])
    assert np.all(std > 0)
    # No overshoot beyond the state means' range by more than a millimetre.
    assert np.all(trajectory >= model.means_.min(axis=0) - 1e-3)
    assert np.all(trajectory <= model.means_.max(axis=0) + 1e-3)


def test_synthesis_restores_real_timing_from_the_training_rate():
    sequences, parameters = training_set(repetitions=2)
    model = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12, n_samples=None)
    model.fit(sequences, parameters, rate=50.0)
    assert len(model.synthesize(GRID[0])) == 100
    assert len(model.synthesize(GRID[0], rate=100.0)) == 200
    unknown = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12, n_samples=None)
    unknown.fit(sequences, parameters)
    with pytest.raises(ValueError, match="training frame rate is unknown"):
        unknown.synthesize(GRID[0], rate=100.0)


def test_model_at_outside_the_range_raises_and_clip_uses_the_border(toy_point_model):
    with pytest.raises(ph.OutOfRangeError, match="outside the model's range"):
        toy_point_model.model_at([1.5, 0.3])
    clipped = toy_point_model.model_at([1.5, 0.3], clip=True)
    border = toy_point_model.model_at([0.84, 0.3])
    np.testing.assert_allclose(clipped.means_, border.means_, atol=1e-6)


def test_corner_layout_blends_only_the_outer_exemplars(toy_point_model):
    interp = toy_point_model.interpolation([0.4, 0.35], exemplars="corners")
    settings = toy_point_model.exemplar_settings_
    outer = np.isclose(settings[:, :1], [0.0, 0.8]).any(axis=1) & np.isclose(
        settings[:, 1:], [0.2, 0.5]
    ).any(axis=1)
    corners = np.flatnonzero(outer)
    assert len(corners) == 4
    assert sorted(interp.indices.tolist()) == corners.tolist()


def test_blended_covariances_stay_positive_definite_for_negative_weights():
    first = np.diag([1.0, 1.0, 1.0, 1.0])
    second = np.diag([4.0, 0.01, 1.0, 1.0])
    covars = np.repeat(np.stack([first, second])[:, None], 2, axis=1)  # (2 exemplars, 2 states)
    weights = np.array([1.5, -0.5])  # the plain blend is indefinite here
    assert np.linalg.eigvalsh(np.tensordot(weights, covars, axes=1)).min() < 0
    blended = blend_covariances(covars, np.array([0, 1]), weights, "full", floor=1e-6)
    assert np.linalg.eigvalsh(blended).min() >= 1e-6 * (1 - 1e-9)


def test_blended_durations_are_distributions_equal_to_exemplars_at_their_weights():
    probs = np.array([[[0.0, 0.2, 0.8]], [[0.0, 0.6, 0.4]]])
    for weights in ([1.0, 0.0], [0.5, 0.5], [1.3, -0.3]):
        blended = blend_duration_probs(probs, np.array([0, 1]), np.array(weights))
        assert blended.sum() == pytest.approx(1.0)
        assert blended[0, 0] == 0.0 and np.all(blended[0, 1:] > 0)
    np.testing.assert_allclose(
        blend_duration_probs(probs, np.array([0, 1]), np.array([1.0, 0.0])), probs[0]
    )


def test_scattered_settings_train_and_interpolate():
    rng = np.random.default_rng(7)
    settings = rng.uniform([0.0, 0.2], [0.8, 0.5], (7, 2))
    sequences = [reach(p, rng=rng) for p in settings for _ in range(2)]
    model = ph.ParametricHMM(
        n_states=10, min_duration=8, max_duration=12, n_samples=None, layout="scattered"
    )
    model.fit(sequences, np.repeat(settings, 2, axis=0))
    p = settings[:3].mean(axis=0)
    assert type(model.layout_).__name__ == "ScatteredLayout"
    assert np.sqrt(np.mean((model.synthesize(p) - reach(p, noise=0)) ** 2)) < 0.02


def linear_model(ridge, noise=0.03):
    """A linear-layout model of seven scattered single reaches (noisy enough for a ridge)."""
    rng = np.random.default_rng(7)
    settings = rng.uniform([0.0, 0.2], [0.8, 0.5], (7, 2))
    sequences = [reach(p, rng=rng, noise=noise) for p in settings]
    model = ph.ParametricHMM(
        n_states=10, min_duration=8, max_duration=12, n_samples=None, layout="linear", ridge=ridge
    )
    return model.fit(sequences, settings)


SETTINGS_TO_CHECK = ([0.4, 0.35], [0.1, 0.3], [0.65, 0.45])


def test_ridge_loo_is_the_linear_layout_with_the_leave_one_out_ridge():
    model = linear_model("loo")
    means = np.stack([exemplar.means_ for exemplar in model.exemplar_models_])
    chosen = loo_ridge(model.exemplar_settings_, means)
    assert model.ridge == "loo"  # the hyperparameter is kept as given
    assert model.ridge_ == chosen > 0  # a ridge-0 choice would not tell the layouts apart
    assert type(model.layout_) is LinearLayout and model.layout_.ridge == chosen
    by_hand = LinearLayout(model.exemplar_settings_, extrapolation=0.1, ridge=chosen)
    plain = LinearLayout(model.exemplar_settings_, extrapolation=0.1)
    for p in SETTINGS_TO_CHECK:
        interp, expected = model.interpolation(p), by_hand.interpolate(p)
        np.testing.assert_array_equal(interp.indices, expected.indices)
        np.testing.assert_array_equal(interp.weights, expected.weights)
        np.testing.assert_array_equal(interp.jacobian, expected.jacobian)
        assert not np.allclose(interp.weights, plain.interpolate(p).weights, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(
            model.model_at(p).means_, model.blend(expected.indices, expected.weights).means_
        )


def test_a_fixed_ridge_is_used_as_given_and_zero_is_the_plain_linear_layout():
    model = linear_model(0.5)
    assert model.ridge_ == 0.5 and model.layout_.ridge == 0.5
    by_hand = LinearLayout(model.exemplar_settings_, ridge=0.5)
    for p in SETTINGS_TO_CHECK:
        np.testing.assert_array_equal(
            model.interpolation(p).weights, by_hand.interpolate(p).weights
        )
    plain = linear_model(0.0)
    assert plain.ridge_ == 0.0
    for p in SETTINGS_TO_CHECK:
        np.testing.assert_array_equal(
            plain.interpolation(p).weights,
            LinearLayout(plain.exemplar_settings_).interpolate(p).weights,
        )


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda m, s, p: m.fit(s, p[:-1]), r"settings must have shape \(72, d\)"),
        (lambda m, s, p: m.fit(s), "fit needs the setting of every sequence"),
        (lambda m, s, p: m.fit(s, np.zeros((72, 4))), "settings must have 1 to 3 coordinates"),
        (lambda m, s, p: m.fit(s, p, groups=[0, 1]), r"groups must have shape \(72,\)"),
        (lambda m, s, p: m.fit(s, np.full_like(p, np.nan)), "settings contain NaN"),
    ],
)
def test_bad_training_input_raises_clear_errors(call, message):
    sequences, parameters = training_set()
    model = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12, n_samples=None)
    with pytest.raises((ValueError, TypeError), match=message):
        call(model, sequences, parameters)


def test_untrained_model_says_how_to_train():
    with pytest.raises(ValueError, match=r"call fit\(sequences, settings\)"):
        ph.ParametricHMM().model_at([0.1, 0.2])


def test_states_are_synchronized_across_exemplars_on_the_simulator(paper_models):
    # The state where the index tip moves fastest on the way out is the same
    # phase of the movement in every exemplar: its index agrees across them.
    for model in paper_models.values():
        tip = slice(12, 15)  # index_tip columns
        fastest = []
        for exemplar in model.exemplar_models_:
            speed = np.linalg.norm(np.diff(exemplar.means_[:, tip], axis=0), axis=1)
            fastest.append(int(np.argmax(speed[: model.n_states // 2])))
        assert max(fastest) - min(fastest) <= 1, fastest


def test_from_exemplars_rebuilds_the_fitted_model_exactly(toy_point_model):
    fitted = toy_point_model
    rebuilt = ph.ParametricHMM.from_exemplars(
        fitted.global_model_,
        fitted.exemplar_models_,
        fitted.exemplar_settings_,
        fitted.exemplar_lengths_,
        rate=fitted.rate_,
        point_names=fitted.point_names_,
        fitted_ridge=fitted.ridge_,
        **fitted.get_params(),
    )
    X = reach([0.37, 0.31], noise=0.01, rng=np.random.default_rng(4))
    for a, b in zip(rebuilt.estimate(X), fitted.estimate(X), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(rebuilt.synthesize([0.4, 0.3]), fitted.synthesize([0.4, 0.3]))


def test_from_exemplars_refuses_mismatched_exemplar_arrays(toy_point_model):
    fitted = toy_point_model
    with pytest.raises(ValueError, match=r"exemplar_lengths must be 9 positive frame counts"):
        ph.ParametricHMM.from_exemplars(
            fitted.global_model_,
            fitted.exemplar_models_,
            fitted.exemplar_settings_,
            fitted.exemplar_lengths_[:-1],
            **fitted.get_params(),
        )
    with pytest.raises(ValueError, match=r"settings must have shape \(9, d\)"):
        ph.ParametricHMM.from_exemplars(
            fitted.global_model_,
            fitted.exemplar_models_,
            fitted.exemplar_settings_[:-1],
            fitted.exemplar_lengths_,
            **fitted.get_params(),
        )


def test_fitted_attributes_exist_only_after_fit():
    from sklearn.exceptions import NotFittedError
    from sklearn.utils.validation import check_is_fitted

    model = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12)
    assert not hasattr(model, "global_model_") and not hasattr(model, "layout_")
    with pytest.raises(NotFittedError):
        check_is_fitted(model)
    sequences, settings = training_set(repetitions=2)
    check_is_fitted(model.fit(sequences, settings))


def test_n_jobs_on_the_constructor_trains_the_serial_model():
    sequences, settings = training_set(repetitions=3)
    options = dict(n_states=10, min_duration=8, max_duration=12)
    serial = ph.ParametricHMM(**options).fit(sequences, settings)
    threaded = ph.ParametricHMM(**options, n_jobs=2).fit(sequences, settings)
    assert threaded.get_params()["n_jobs"] == 2
    for a, b in zip(serial.exemplar_models_, threaded.exemplar_models_, strict=True):
        np.testing.assert_array_equal(a.means_, b.means_)
        np.testing.assert_array_equal(a.covars_, b.covars_)


def test_deprecated_names_still_work_and_say_what_replaces_them(toy_point_model):
    p = [0.4, 0.35]
    with pytest.warns(DeprecationWarning, match="use exemplars='all'|'corners'"):
        old = toy_point_model.model_at(p, layout="corners")
    np.testing.assert_array_equal(
        old.means_, toy_point_model.model_at(p, exemplars="corners").means_
    )
    with pytest.warns(DeprecationWarning, match="use n_setting_dims"):
        assert toy_point_model.n_parameters == toy_point_model.n_setting_dims == 2
    sequences, settings = training_set(repetitions=2)
    model = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12)
    with pytest.warns(
        DeprecationWarning, match=r"fit\(parameters=...\) is deprecated: use settings="
    ):
        model.fit(sequences, parameters=settings)
    same = ph.ParametricHMM(n_states=10, min_duration=8, max_duration=12)
    same.fit(sequences, settings)
    np.testing.assert_array_equal(model.exemplar_settings_, same.exemplar_settings_)
    np.testing.assert_array_equal(model.global_model_.means_, same.global_model_.means_)
    with pytest.raises(ValueError, match="exemplars must be 'all' or 'corners'"):
        toy_point_model.model_at(p, exemplars="full")
