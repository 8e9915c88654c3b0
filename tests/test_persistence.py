"""Model files: bit-identical round trips, and every kind of bad file rejected clearly."""

import io
import json
import warnings
import zipfile

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm.io import model_files

# --------------------------------------------------------------------------
# Models to save
# --------------------------------------------------------------------------


def truth_model(rng, n_states=4, n_dims=3, covariance_type="full"):
    means = np.cumsum(rng.normal(size=(n_states, n_dims)), axis=0)
    if covariance_type == "full":
        factors = rng.normal(scale=0.2, size=(n_states, n_dims, n_dims))
        covars = factors @ np.swapaxes(factors, 1, 2) + 0.05 * np.eye(n_dims)
    elif covariance_type == "diag":
        covars = rng.uniform(0.05, 0.3, size=(n_states, n_dims))
    else:
        covars = rng.uniform(0.05, 0.3, size=n_states)
    probs = np.zeros((n_states, 4))
    probs[:, 1:] = rng.random((n_states, 3)) + 0.2
    probs /= probs.sum(axis=1, keepdims=True)
    return ph.LeftRightHMM.from_parameters(means, covars, probs, covariance_type=covariance_type)


def fitted_hmm(covariance_type, random_state=7):
    rng = np.random.default_rng(0)
    data = truth_model(rng, covariance_type=covariance_type).sample(6, random_state=1)
    model = ph.LeftRightHMM(
        n_states=4,
        min_duration=2,
        max_duration=4,
        covariance_type=covariance_type,
        n_iter=4,
        random_state=random_state,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.ConvergenceWarning)
        return model.fit(data)


def parametric_data(settings, repetitions=3, seed=0):
    """Sequences whose state means move linearly with the 2-D setting."""
    rng = np.random.default_rng(seed)
    base = truth_model(rng, covariance_type="diag")
    slope = rng.normal(size=(2, base.n_states, base.n_dims))
    sequences, parameters = [], []
    for p in settings:
        model = ph.LeftRightHMM.from_parameters(
            base.means_ + np.tensordot(p, slope, axes=1),
            base.covars_,
            base.duration_probs_,
            covariance_type="diag",
        )
        sequences += model.sample(repetitions, random_state=rng)
        parameters += [p] * repetitions
    return sequences, np.array(parameters)


GRID = [(x, y) for x in (0.0, 0.5, 1.0) for y in (0.0, 1.0)]
SCATTERED = [(0.0, 0.0), (1.0, 0.1), (0.2, 0.9), (0.9, 1.0), (0.5, 0.45)]


def fitted_parametric(settings, layout, covariance_type="full", ridge=0.0):
    sequences, parameters = parametric_data(settings)
    model = ph.ParametricHMM(
        n_states=4,
        min_duration=2,
        max_duration=4,
        n_samples=None,
        covariance_type=covariance_type,
        layout=layout,
        ridge=ridge,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.ConvergenceWarning)
        return model.fit(sequences, parameters, rate=50.0)


@pytest.fixture(scope="module")
def grid_model():
    return fitted_parametric(GRID, "grid")


@pytest.fixture(scope="module")
def hmm_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("files") / "hmm.phmm"
    ph.save(fitted_hmm("full"), path)
    return path


def assert_same_hmm(loaded, original):
    assert type(loaded) is ph.LeftRightHMM
    for name in ("means_", "covars_", "duration_probs_"):
        a, b = getattr(loaded, name), getattr(original, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    assert loaded.log_likelihood_history_ == original.log_likelihood_history_
    assert loaded.converged_ == original.converged_
    for name in ("n_states", "covariance_type", "min_covar", "n_iter", "tol"):
        assert getattr(loaded, name) == getattr(original, name), name
    for name in ("min_duration", "max_duration"):
        assert np.array_equal(getattr(loaded, name), getattr(original, name)), name


# --------------------------------------------------------------------------
# Round trips
# --------------------------------------------------------------------------


@pytest.mark.parametrize("covariance_type", ["full", "diag", "spherical"])
def test_left_right_hmm_round_trip_gives_identical_parameters_and_scores(tmp_path, covariance_type):
    model = fitted_hmm(covariance_type)
    path = ph.save(model, tmp_path / "model.phmm")
    loaded = ph.load(path)
    assert_same_hmm(loaded, model)
    test = truth_model(np.random.default_rng(5), covariance_type=covariance_type).sample(
        4, random_state=2
    )
    assert np.array_equal(loaded.score_many(test), model.score_many(test))
    for X in test:
        assert loaded.score(X) == model.score(X)
        log_prob, states = loaded.decode(X)
        assert (log_prob, states.tolist()) == (model.decode(X)[0], model.decode(X)[1].tolist())
    assert np.array_equal(loaded.mean_trajectory(30), model.mean_trajectory(30))
    assert all(np.array_equal(a, b) for a, b in zip(loaded.sample(3), model.sample(3), strict=True))


def test_per_state_duration_bounds_round_trip(tmp_path):
    probs = np.array([[0.0, 0.5, 0.5, 0.0], [0.2, 0.3, 0.4, 0.1], [0.0, 0.0, 1.0, 0.0]])
    model = ph.LeftRightHMM.from_parameters(
        np.arange(6.0).reshape(3, 2), np.ones((3, 2)), probs, covariance_type="diag"
    )
    loaded = ph.load(ph.save(model, tmp_path / "bounds.phmm"))
    assert_same_hmm(loaded, model)
    assert loaded.length_range == model.length_range == (6, 10)


def test_a_numpy_generator_random_state_resumes_where_it_was_saved(tmp_path):
    model = fitted_hmm("diag", random_state=np.random.default_rng(3))
    model.sample(2)  # advance the generator: the file must store its current state
    loaded = ph.load(ph.save(model, tmp_path / "generator.phmm"))
    assert isinstance(loaded.random_state, np.random.Generator)
    assert loaded.random_state is not model.random_state
    for a, b in zip(loaded.sample(3), model.sample(3), strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("settings", "layout", "expected"),
    [(GRID, "grid", "RectilinearGrid"), (SCATTERED, "auto", "ScatteredLayout")],
)
def test_parametric_round_trip_gives_identical_models_scores_and_synthesis(
    tmp_path, settings, layout, expected
):
    model = fitted_parametric(settings, layout)
    loaded = ph.load(ph.save(model, tmp_path / "parametric.phmm"))
    assert type(loaded) is ph.ParametricHMM
    assert type(loaded.layout_).__name__ == type(model.layout_).__name__ == expected
    assert_same_hmm(loaded.global_model_, model.global_model_)
    assert len(loaded.exemplar_models_) == len(model.exemplar_models_) == len(settings)
    for a, b in zip(loaded.exemplar_models_, model.exemplar_models_, strict=True):
        assert_same_hmm(a, b)
    assert np.array_equal(loaded.exemplar_settings_, model.exemplar_settings_)
    assert np.array_equal(loaded.exemplar_lengths_, model.exemplar_lengths_)
    assert loaded.rate_ == model.rate_ == 50.0
    assert loaded.point_names_ is model.point_names_ is None
    for name in ("n_samples", "local_iter", "covariance_shrinkage", "layout", "extrapolation"):
        assert getattr(loaded, name) == getattr(model, name), name
    test, _ = parametric_data([(0.3, 0.6)], repetitions=2, seed=9)
    for p in [(0.3, 0.6), (0.7, 0.2), settings[0]]:
        a, b = loaded.model_at(p), model.model_at(p)
        assert np.array_equal(a.score_many(test), b.score_many(test))
        for x, y in zip(
            loaded.synthesize(p, return_std=True), model.synthesize(p, return_std=True), strict=True
        ):
            assert np.array_equal(x, y)
        assert np.array_equal(loaded.synthesize(p, rate=25.0), model.synthesize(p, rate=25.0))
    corner = np.array(settings[0])
    assert np.array_equal(
        loaded.model_at(corner, exemplars="corners").means_,
        model.model_at(corner, exemplars="corners").means_,
    )


@pytest.fixture(scope="module")
def loo_model():
    return fitted_parametric(SCATTERED, "linear", ridge="loo")


def assert_same_synthesis(loaded, model, settings):
    for p in settings:
        a, b = loaded.interpolation(p), model.interpolation(p)
        assert np.array_equal(a.weights, b.weights) and np.array_equal(a.jacobian, b.jacobian)
        for x, y in zip(
            loaded.synthesize(p, return_std=True), model.synthesize(p, return_std=True), strict=True
        ):
            assert np.array_equal(x, y)


def test_the_linear_layouts_ridge_chosen_by_loo_round_trips(tmp_path, loo_model):
    assert loo_model.ridge_ > 0  # at 0 a file that lost the ridge would load the same
    path = ph.save(loo_model, tmp_path / "ridge.phmm")
    with np.load(path, allow_pickle=False) as archive:
        header = json.loads(str(archive["header"]))
    assert header["hyperparameters"]["ridge"] == "loo"
    assert header["fitted"]["ridge"] == loo_model.ridge_
    loaded = ph.load(path)
    assert loaded.ridge == "loo" and loaded.ridge_ == loo_model.ridge_
    assert type(loaded.layout_).__name__ == "LinearLayout"
    assert loaded.layout_.ridge == loo_model.layout_.ridge == loo_model.ridge_
    assert_same_synthesis(loaded, loo_model, [(0.3, 0.6), (0.7, 0.2), (1.05, -0.05)])
    fixed = fitted_parametric(SCATTERED, "linear", ridge=0.25)
    loaded = ph.load(ph.save(fixed, tmp_path / "fixed.phmm"))
    assert loaded.ridge == loaded.ridge_ == loaded.layout_.ridge == 0.25
    assert_same_synthesis(loaded, fixed, [(0.3, 0.6), (0.7, 0.2)])


def drop_ridge(header):
    """A header as files written before the ridge existed have it."""
    del header["hyperparameters"]["ridge"], header["fitted"]["ridge"]


@pytest.mark.parametrize(("settings", "layout"), [(SCATTERED, "linear"), (GRID, "grid")])
def test_files_without_a_ridge_load_with_ridge_zero(tmp_path, settings, layout):
    model = fitted_parametric(settings, layout)
    path = rewrite(ph.save(model, tmp_path / "new.phmm"), tmp_path / "old.phmm", drop_ridge)
    with np.load(path, allow_pickle=False) as archive:
        header = json.loads(str(archive["header"]))
    assert "ridge" not in header["hyperparameters"] and "ridge" not in header["fitted"]
    loaded = ph.load(path)
    assert loaded.ridge == 0.0 and loaded.ridge_ == 0.0
    if layout == "linear":
        assert loaded.layout_.ridge == 0.0
    assert_same_synthesis(loaded, model, [(0.3, 0.6), (0.7, 0.2)])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda h: h["fitted"].update(ridge=-0.5), r"ridge must be a finite number >= 0, got -0.5"),
        (
            lambda h: h["fitted"].update(ridge="loo"),
            r"ridge must be a finite number >= 0, got 'loo'",
        ),
        (lambda h: h["fitted"].update(ridge=None), r"ridge must be a finite number >= 0, got None"),
        (lambda h: h["fitted"].update(ridge=True), r"ridge must be a finite number >= 0, got True"),
        (
            lambda h: h["fitted"].update(ridge=float("nan")),
            r"ridge must be a finite number >= 0, got nan",
        ),
        (
            lambda h: h["hyperparameters"].update(ridge=-1),
            r"ridge must be a finite number >= 0 or 'loo', got -1",
        ),
        (
            lambda h: h["hyperparameters"].update(ridge=0.5),
            r"ridge 0.01\d* differs from the ridge=0.5 it was fitted with",
        ),
        (
            lambda h: (h["hyperparameters"].update(ridge=0.5), h["fitted"].pop("ridge")),
            r"ridge 0.0 differs from the ridge=0.5 it was fitted with",
        ),
    ],
)
def test_a_corrupt_ridge_is_reported_as_damage(tmp_path, loo_model, change, message):
    path = rewrite(ph.save(loo_model, tmp_path / "ridge.phmm"), tmp_path / "bad.phmm", change)
    with pytest.raises(ValueError, match=r"damaged ParametricHMM file: its layout's " + message):
        ph.load(path)


def test_a_ridge_on_another_layout_is_reported_as_damage(tmp_path, grid_model):
    path = rewrite(
        ph.save(grid_model, tmp_path / "grid.phmm"),
        tmp_path / "bad.phmm",
        lambda h: h["fitted"].update(ridge=0.5),
    )
    with pytest.raises(ValueError, match=r"damaged ParametricHMM file: .*differs from the ridge=0"):
        ph.load(path)
    path = rewrite(path, tmp_path / "both.phmm", lambda h: h["hyperparameters"].update(ridge=0.5))
    with pytest.raises(
        ValueError, match=r"damaged ParametricHMM file: ridge=0.5 penalises .* but layout='grid'"
    ):
        ph.load(path)


def test_point_names_of_the_training_set_survive(tmp_path, grid_model):
    named = fitted_parametric(GRID, "grid")
    named.point_names_ = ["hand"]  # as fit(movement_set) sets them: 3 columns per point
    loaded = ph.load(ph.save(named, tmp_path / "named.phmm"))
    assert loaded.point_names_ == ["hand"]


def test_save_writes_exactly_the_given_path_and_no_temporary_files(tmp_path, grid_model):
    written = ph.save(grid_model, tmp_path / "model.bin")
    assert written == tmp_path / "model.bin"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.bin"]
    ph.save(grid_model, str(tmp_path / "model.bin"))  # overwrites in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.bin"]


def test_the_file_holds_only_plain_arrays_readable_without_pickle(tmp_path, grid_model):
    path = ph.save(grid_model, tmp_path / "model.phmm")
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
    assert names and all(name.endswith(".npy") for name in names)
    with np.load(path, allow_pickle=False) as archive:
        assert "header" in archive.files
        for name in archive.files:
            assert archive[name].dtype.kind in "fiubU", name
        header = json.loads(str(archive["header"]))
    assert header["format"] == "parametric-hmm/model"
    assert header["format_version"] == 1
    assert header["library_version"] == ph.__version__
    assert header["kind"] == "ParametricHMM"
    assert header["hyperparameters"]["n_states"] == 4
    assert header["fitted"]["layout"] == "RectilinearGrid"
    assert header["fitted"]["rate"] == 50.0
    assert header["fitted"]["ridge"] == 0.0


# --------------------------------------------------------------------------
# Bad files
# --------------------------------------------------------------------------


def member_data_range(data, member):
    """Byte range of one member's compressed data inside a zip archive."""
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        info = archive.getinfo(member)
    offset = info.header_offset
    name_length = int.from_bytes(data[offset + 26 : offset + 28], "little")
    extra_length = int.from_bytes(data[offset + 28 : offset + 30], "little")
    start = offset + 30 + name_length + extra_length
    return start, start + info.compress_size


def rewrite(path, target, change_header=None, drop=()):
    """Copy a model file with its header changed or arrays removed."""
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files if name not in drop}
    if change_header is not None:
        header = json.loads(str(arrays["header"]))
        change_header(header)
        arrays["header"] = np.array(json.dumps(header))
    with target.open("wb") as stream:
        np.savez_compressed(stream, **arrays)
    return target


def npz_bytes(save=np.savez, **arrays):
    stream = io.BytesIO()
    save(stream, **arrays)
    return stream.getvalue()


def test_a_flipped_byte_in_the_stored_means_is_detected(tmp_path, hmm_file):
    data = hmm_file.read_bytes()
    start, stop = member_data_range(data, "means.npy")
    damaged = bytearray(data)
    damaged[(start + stop) // 2] ^= 0x01
    path = tmp_path / "flipped.phmm"
    path.write_bytes(bytes(damaged))
    with pytest.raises(ValueError, match=r"flipped.phmm is truncated or corrupt .*save the model"):
        ph.load(path)


def test_no_flipped_byte_anywhere_yields_a_different_model(tmp_path, hmm_file):
    """Every byte flip either raises a clear ValueError or changes nothing that matters."""
    original = ph.load(hmm_file)
    data = hmm_file.read_bytes()
    path = tmp_path / "flipped.phmm"
    outcomes = {"rejected": 0, "harmless": 0}
    for position in range(0, len(data), 5):
        damaged = bytearray(data)
        damaged[position] ^= 0xFF
        path.write_bytes(bytes(damaged))
        try:
            loaded = ph.load(path)
        except ValueError as error:
            assert str(error).startswith(str(path)), error
            assert "corrupt" in str(error) or "damaged" in str(error) or "not a" in str(error)
            outcomes["rejected"] += 1
        else:
            assert_same_hmm(loaded, original)  # a byte the zip format does not use
            outcomes["harmless"] += 1
    # Most of the file is compressed array data, which the CRC-32s cover.
    assert outcomes["rejected"] > 2 * outcomes["harmless"]


@pytest.mark.parametrize("keep", [4, 100, 0.5, -1])
def test_truncated_files_are_rejected(tmp_path, hmm_file, keep):
    data = hmm_file.read_bytes()
    keep = int(len(data) * keep) if isinstance(keep, float) else keep % len(data)
    path = tmp_path / "cut.phmm"
    path.write_bytes(data[:keep])
    with pytest.raises(ValueError, match=r"cut.phmm is truncated or corrupt"):
        ph.load(path)


@pytest.mark.parametrize(
    ("write", "message"),
    [
        (
            lambda p: p.write_text("means,covars\n1,2\n"),
            r"not a parametric-hmm model file \(not an",
        ),
        (lambda p: p.write_bytes(b""), r"not a parametric-hmm model file"),
        (
            lambda p: p.write_bytes(npz_bytes(np.save, arr=np.arange(3.0))),
            r"single NumPy array \(.npy\)",
        ),
        (
            lambda p: p.write_bytes(npz_bytes(means=np.zeros(3), labels=np.array(["a"]))),
            r"an .npz archive but not a parametric-hmm model file \(no 'header'; "
            r"it holds \['labels', 'means'\]\)",
        ),
        (
            lambda p: p.write_bytes(npz_bytes(header=np.array('{"format": "other"}'))),
            r"its header lacks the 'parametric-hmm/model' marker",
        ),
        (
            lambda p: p.write_bytes(npz_bytes(header=np.array("not json"))),
            r"its header lacks the 'parametric-hmm/model' marker",
        ),
        (
            lambda p: p.write_bytes(npz_bytes(header=np.arange(2))),
            r"its header lacks the 'parametric-hmm/model' marker",
        ),
        (
            lambda p: p.write_bytes(
                npz_bytes(format=np.array("parametric-hmm/MovementSet"), data=np.zeros((3, 3)))
            ),
            r"is a MovementSet file, not a model; read it with .*MovementSet.load",
        ),
    ],
    ids=["text", "empty", "npy", "npz", "other-format", "bad-json", "numeric-header", "movements"],
)
def test_foreign_files_are_rejected_with_what_they_are(tmp_path, write, message):
    path = tmp_path / "foreign.phmm"
    write(path)
    with pytest.raises(ValueError, match=message):
        ph.load(path)


def test_a_newer_format_version_asks_for_an_upgrade(tmp_path, hmm_file):
    def newer(header):
        header["format_version"] = 2
        header["library_version"] = "9.0.0"

    path = rewrite(hmm_file, tmp_path / "newer.phmm", newer)
    with pytest.raises(
        ValueError,
        match=r"model format version 2 \(written by parametric-hmm 9.0.0\), newer than this "
        r"library reads \(1\); upgrade parametric-hmm",
    ):
        ph.load(path)


def test_an_invalid_format_version_is_rejected(tmp_path, hmm_file):
    path = rewrite(hmm_file, tmp_path / "v.phmm", lambda h: h.update(format_version="1"))
    with pytest.raises(ValueError, match=r"invalid format_version '1'"):
        ph.load(path)


def test_unknown_kinds_and_unknown_hyperparameters_ask_for_an_upgrade(tmp_path, hmm_file):
    path = rewrite(hmm_file, tmp_path / "kind.phmm", lambda h: h.update(kind="HSMM"))
    with pytest.raises(ValueError, match=r"unknown model kind 'HSMM'.*upgrade parametric-hmm"):
        ph.load(path)
    path = rewrite(hmm_file, tmp_path / "hyper.phmm", lambda h: h["hyperparameters"].update(warp=3))
    with pytest.raises(
        ValueError,
        match=r"damaged LeftRightHMM file: it sets hyperparameters "
        r"\['warp'\] that this version .* upgrade parametric-hmm",
    ):
        ph.load(path)


def test_the_wrong_kind_of_model_is_rejected_when_a_kind_is_expected(
    tmp_path, hmm_file, grid_model
):
    assert type(ph.load(hmm_file, kind=ph.LeftRightHMM)) is ph.LeftRightHMM
    with pytest.raises(
        ValueError,
        match=r"holds a LeftRightHMM, not a ParametricHMM; load it with "
        r"kind=ph.LeftRightHMM",
    ):
        ph.load(hmm_file, kind=ph.ParametricHMM)
    path = ph.save(grid_model, tmp_path / "parametric.phmm")
    with pytest.raises(ValueError, match=r"holds a ParametricHMM, not a LeftRightHMM"):
        ph.load(path, kind=ph.LeftRightHMM)
    with pytest.raises(TypeError, match=r"kind must be ph.LeftRightHMM or ph.ParametricHMM"):
        ph.load(path, kind="ParametricHMM")


def test_missing_or_inconsistent_arrays_are_reported_as_damage(tmp_path, hmm_file, grid_model):
    path = rewrite(hmm_file, tmp_path / "missing.phmm", drop=("covars",))
    with pytest.raises(ValueError, match=r"damaged LeftRightHMM file: an array is missing"):
        ph.load(path)
    parametric = ph.save(grid_model, tmp_path / "parametric.phmm")
    path = rewrite(parametric, tmp_path / "count.phmm", lambda h: h["fitted"].update(n_exemplars=5))
    with pytest.raises(ValueError, match=r"damaged ParametricHMM file: .*hold 5 exemplars"):
        ph.load(path)
    path = rewrite(
        parametric, tmp_path / "layout.phmm", lambda h: h["fitted"].update(layout="Other")
    )
    with pytest.raises(ValueError, match=r"saved as a Other but rebuilds as a RectilinearGrid"):
        ph.load(path)


def test_a_missing_file_raises_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        ph.load(tmp_path / "nowhere.phmm")


def test_save_rejects_unfitted_models_other_objects_and_unstorable_hyperparameters(tmp_path):
    with pytest.raises(
        ValueError, match=r"LeftRightHMM is not trained yet: fit it before saving it"
    ):
        ph.save(ph.LeftRightHMM(), tmp_path / "a.phmm")
    with pytest.raises(ValueError, match=r"not trained yet"):
        ph.save(ph.ParametricHMM(), tmp_path / "b.phmm")
    with pytest.raises(TypeError, match=r"save writes a LeftRightHMM or a ParametricHMM, got dict"):
        ph.save({}, tmp_path / "c.phmm")
    model = fitted_hmm("diag", random_state=np.random.RandomState(0))
    with pytest.raises(TypeError, match=r"cannot store hyperparameter random_state="):
        ph.save(model, tmp_path / "d.phmm")
    assert list(tmp_path.iterdir()) == []


def test_format_constants_are_exposed():
    assert model_files.FORMAT == "parametric-hmm/model"
    assert model_files.FORMAT_VERSION == 1
