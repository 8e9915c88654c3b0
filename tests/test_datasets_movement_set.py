"""MovementSet: validation, selection, container protocol, concatenation, files."""

import io
import json
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parametric_hmm.datasets import MovementSet


def small_set(rate=60.0):
    rng = np.random.default_rng(0)
    sequences = [rng.normal(size=(n, 6)) for n in (5, 7, 6, 4)]
    return MovementSet(
        sequences,
        ["point", "grasp", "point", "grasp"],
        [[0.1, 0.2], [0.1, 0.2], [0.3, 0.2], [0.3, 0.2]],
        rate,
        point_names=["wrist", "tip"],
        subjects=["anna", "anna", "ben", "ben"],
        metadata={"source": "test", "units": "m"},
    )


def test_attributes_describe_the_sequences():
    movements = small_set()
    assert len(movements) == 4
    assert movements.labels == ["point", "grasp", "point", "grasp"]
    assert movements.settings.shape == (4, 2)
    assert movements.rate == 60.0 and isinstance(movements.rate, float)
    assert movements.point_names == ["wrist", "tip"]
    assert (movements.n_dims, movements.n_axes) == (6, 3)
    np.testing.assert_array_equal(movements.lengths, [5, 7, 6, 4])
    np.testing.assert_allclose(movements.durations, np.array([4, 6, 5, 3]) / 60.0)
    assert movements.point_columns("tip") == slice(3, 6)
    assert isinstance(movements.sequences, list) and len(movements.sequences) == 4


def test_the_set_copies_its_input_and_its_arrays_are_read_only():
    X = np.zeros((3, 3))
    movements = MovementSet([X], ["a"], [[0.0]], 30.0)
    X[0, 0] = 5.0
    assert movements[0][0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        movements[0][0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        movements.settings[0, 0] = 1.0
    movements.sequences.append(X)  # a fresh list: the set does not change
    assert len(movements) == 1


def test_one_dimensional_parameters_are_a_single_setting_and_none_is_allowed():
    movements = MovementSet([np.zeros((2, 3))] * 2, ["a", "b"], np.array([0.1, 0.2]), 60.0)
    assert movements.settings.shape == (2, 1)
    unset = MovementSet([np.zeros((2, 3))], ["a"], np.zeros((1, 0)), 60.0)
    assert unset.settings.shape == (1, 0)
    assert "label 'a': 1 sequence at 1 setting" in unset.summary()


def test_per_sequence_rates_are_kept():
    movements = MovementSet(
        [np.zeros((3, 2))] * 2,
        ["a", "a"],
        [[0], [1]],
        [50.0, 100.0],
        point_names=["pen"],
        point_dim=2,
    )
    np.testing.assert_array_equal(movements.rate, [50.0, 100.0])
    np.testing.assert_array_equal(movements.rates, [50.0, 100.0])
    np.testing.assert_allclose(movements.durations, [2 / 50, 2 / 100])
    assert movements.n_axes == 2


def test_iteration_and_indexing():
    movements = small_set()
    for X, Y in zip(movements, movements.sequences, strict=True):
        assert X is Y
    assert movements[np.int64(1)].shape == (7, 6)
    assert movements[1:3].labels == ["grasp", "point"]
    assert movements[np.array([3, 0])].labels == ["grasp", "point"]
    assert movements[np.array([True, False, False, True])].subjects == ["anna", "ben"]
    with pytest.raises(ValueError, match=r"boolean mask must have shape \(4,\)"):
        movements[np.array([True, False])]
    with pytest.raises(TypeError, match="index a MovementSet with"):
        movements["point"]
    with pytest.raises(ValueError, match="the selection is empty"):
        movements[2:2]


def test_select_by_label_setting_and_subject():
    movements = small_set()
    assert movements.select(label="grasp").lengths.tolist() == [7, 4]
    assert len(movements.select(label=["grasp", "point"])) == 4
    assert movements.select(setting=(0.3, 0.2)).lengths.tolist() == [6, 4]
    assert movements.select(setting=(0.3005, 0.2), atol=0.001).lengths.tolist() == [6, 4]
    assert movements.select(label="point", subject="ben").lengths.tolist() == [6]
    with pytest.raises(ValueError, match=r"no sequence matches label='wave'.*'grasp', 'point'"):
        movements.select(label="wave")
    with pytest.raises(ValueError, match="setting must have 2 components"):
        movements.select(setting=0.3)


def test_concatenation_keeps_order_and_agreeing_metadata():
    a = small_set()
    b = MovementSet(
        [np.ones((3, 6))],
        ["wave"],
        [[0.0, 0.0]],
        60.0,
        point_names=["wrist", "tip"],
        metadata={"source": "other", "units": "m"},
    )
    both = a + b
    assert both.labels == [*a.labels, "wave"]
    assert both.metadata == {"units": "m"}
    assert both.subjects[-1] == ""
    np.testing.assert_array_equal(both[-1], b[0])
    assert MovementSet.concat([a]).labels == a.labels
    with pytest.raises(ValueError, match="different columns"):
        a + MovementSet([np.zeros((2, 6))], ["x"], [[0.0, 0.0]], 60.0)
    with pytest.raises(ValueError, match="settings of different dimension"):
        a + MovementSet([np.zeros((2, 6))], ["x"], [[0.0]], 60.0, point_names=["wrist", "tip"])
    with pytest.raises(ValueError, match="at least one MovementSet"):
        MovementSet.concat([])
    with pytest.raises(TypeError, match="concat joins MovementSets"):
        MovementSet.concat([a, [np.zeros((2, 6))]])


def test_map_applies_a_function_and_keeps_the_rest():
    movements = small_set()
    doubled = movements.map(lambda X: 2 * X)
    np.testing.assert_array_equal(doubled[2], 2 * movements[2])
    assert doubled.labels == movements.labels and doubled.rate == movements.rate
    halved = movements.map(lambda X: X[::2], rate=30.0)
    assert halved.rate == 30.0
    with pytest.raises(ValueError, match="do not split evenly"):
        movements.map(lambda X: X[:, :5])


def test_save_and_load_round_trip_exactly_without_pickle(tmp_path):
    movements = small_set() + MovementSet(
        [np.full((2, 6), 0.5)], ["wave"], [[9.0, 9.0]], 120.0, point_names=["wrist", "tip"]
    )
    path = movements.save(tmp_path / "set")  # no suffix appended
    assert path == tmp_path / "set" and path.is_file()
    with np.load(path, allow_pickle=False) as archive:  # plain arrays only
        assert str(archive["format"]) == "parametric-hmm/MovementSet"
    loaded = MovementSet.load(path)
    for X, Y in zip(movements, loaded, strict=True):
        np.testing.assert_array_equal(X, Y)
    assert loaded.labels == movements.labels
    assert loaded.subjects == movements.subjects
    np.testing.assert_array_equal(loaded.settings, movements.settings)
    np.testing.assert_array_equal(loaded.rates, movements.rates)
    assert loaded.point_names == movements.point_names
    assert loaded.metadata == movements.metadata


def test_loading_something_else_says_what_it_is(tmp_path):
    np.savez(tmp_path / "plain.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match=r"not a MovementSet file.*load_numpy"):
        MovementSet.load(tmp_path / "plain.npz")
    small_set().save(tmp_path / "new.npz")
    with zipfile.ZipFile(tmp_path / "new.npz") as archive:
        contents = {name: archive.read(name) for name in archive.namelist()}
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.array(99))
    contents["format_version.npy"] = buffer.getvalue()
    with zipfile.ZipFile(tmp_path / "newer.npz", "w") as archive:
        for name, data in contents.items():
            archive.writestr(name, data)
    with pytest.raises(ValueError, match="format version 99, newer than"):
        MovementSet.load(tmp_path / "newer.npz")


def test_summary_names_sizes_labels_settings_and_rate():
    text = small_set().summary()
    assert "4 sequences, 6 dimensions (2 points x 3: wrist, tip)" in text
    assert "rate: 60 Hz" in text
    assert "frames per sequence: 4-7" in text
    assert "label 'point': 2 sequences at 2 settings, range [0.1, 0.3] x [0.2, 0.2]" in text
    assert "subjects: anna, ben" in text
    assert repr(small_set()).startswith("MovementSet(4 sequences [point: 2, grasp: 2], D=6")


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"sequences": np.zeros((3, 3))}, TypeError, "wrap it in a list"),
        ({"sequences": 5}, TypeError, "must be a list of"),
        ({"sequences": []}, ValueError, "at least one sequence"),
        ({"sequences": [np.zeros(3)]}, ValueError, r"sequence 0 must be a 2-D array"),
        ({"sequences": [np.zeros((3, 3)), np.zeros((3, 6))]}, ValueError, "same number of columns"),
        ({"sequences": [np.full((3, 3), np.nan)]}, ValueError, "non-finite values in frames 0, 1"),
        ({"labels": "point"}, TypeError, "one per sequence"),
        ({"labels": ["a", "b"]}, ValueError, "one entry per sequence: 1"),
        ({"labels": [1]}, TypeError, "labels must be strings"),
        ({"parameters": [[0.0], [1.0]]}, ValueError, r"shape \(n_sequences, d\) = \(1, d\)"),
        ({"parameters": [[np.inf]]}, ValueError, "settings must be finite"),
        ({"rate": -60.0}, ValueError, "rate must be positive"),
        ({"rate": [60.0, 30.0]}, ValueError, r"one per sequence, shape \(1,\)"),
        ({"point_names": ["a", "a"]}, ValueError, "unique"),
        ({"point_names": ["a", "b"]}, ValueError, "do not split evenly"),
        ({"point_names": None, "sequences": [np.zeros((2, 4))]}, ValueError, "pass point_names"),
        ({"point_dim": 4}, ValueError, "point_dim must be 2 or 3"),
        ({"point_dim": True}, ValueError, "point_dim must be 2 or 3"),
        ({"column_names": ["a", "b", "c", "d"]}, ValueError, "name at most 3"),
        ({"column_names": "angle"}, TypeError, "one str"),
        (
            {"point_names": ["a"], "column_names": ["a"], "sequences": [np.zeros((2, 4))]},
            ValueError,
            "both point_names and column_names",
        ),
        ({"units": 1.0}, TypeError, "units must be a str"),
        ({"metadata": [1]}, TypeError, "metadata must be a mapping"),
        ({"metadata": {"a": object()}}, TypeError, "JSON serialisable"),
    ],
)
def test_bad_construction_is_refused(arguments, error, message):
    call = {
        "sequences": [np.zeros((3, 3))],
        "labels": ["a"],
        "parameters": [[0.0]],
        "rate": 60.0,
        "point_names": None,
    } | arguments
    with pytest.raises(error, match=message):
        MovementSet(
            call.pop("sequences"),
            call.pop("labels"),
            call.pop("parameters"),
            call.pop("rate"),
            **call,
        )


@settings(max_examples=25, deadline=None)
@given(
    lengths=st.lists(st.integers(1, 6), min_size=1, max_size=4),
    n_points=st.integers(1, 3),
    d=st.integers(0, 2),
    seed=st.integers(0, 2**16),
)
def test_any_valid_set_survives_a_file_round_trip(tmp_path_factory, lengths, n_points, d, seed):
    rng = np.random.default_rng(seed)
    movements = MovementSet(
        [rng.normal(size=(n, 3 * n_points)) for n in lengths],
        [str(rng.integers(3)) for _ in lengths],
        rng.normal(size=(len(lengths), d)),
        rng.uniform(1.0, 200.0, size=len(lengths)),
        metadata={"seed": seed},
    )
    path = tmp_path_factory.mktemp("sets") / "set.npz"
    loaded = MovementSet.load(movements.save(path))
    assert json.dumps(loaded.metadata) == json.dumps(movements.metadata)
    assert [X.tolist() for X in loaded] == [X.tolist() for X in movements]
    assert loaded.settings.tolist() == movements.settings.tolist()
    assert loaded.rates.tolist() == movements.rates.tolist()


def test_points_of_two_coordinates_are_stated_not_guessed_from_the_column_count():
    X = np.arange(12.0).reshape(2, 6)
    planar = MovementSet([X], ["a"], [[0.0]], 30.0, point_dim=2, units="px")
    assert planar.point_names == ["p0", "p1", "p2"] and planar.n_points == 3
    assert planar.point_dim == planar.n_axes == 2 and planar.units == "px"
    assert planar.point_columns("p1") == slice(2, 4)
    assert MovementSet([X], ["a"], [[0.0]], 30.0).point_names == ["p0", "p1"]
    with pytest.raises(ValueError, match="do not split evenly"):
        MovementSet([X], ["a"], [[0.0]], 30.0, point_names=["a", "b", "c"])


def derived_set(label="a", units="px"):
    X = np.arange(20.0).reshape(4, 5)  # two 2-D points, then an aperture column
    return MovementSet(
        [X, X + 1],
        [label, label],
        [[0.0], [1.0]],
        30.0,
        point_names=["thumb", "index"],
        point_dim=2,
        column_names=["aperture"],
        units=units,
    )


def test_named_extra_columns_follow_the_points():
    movements = derived_set()
    assert movements.column("aperture") == 4
    assert movements.point_columns("index") == slice(2, 4)
    assert "index, aperture" in movements.summary() and "units: px" in movements.summary()
    with pytest.raises(ValueError, match="no column named 'angle'; the named columns are aperture"):
        movements.column("angle")
    with pytest.raises(ValueError, match="no point named 'aperture'"):
        movements.point_columns("aperture")


def test_extra_columns_and_units_survive_save_load_subsets_concat_and_map(tmp_path):
    movements = derived_set()
    layout = ("point_names", "point_dim", "column_names", "units")
    loaded = MovementSet.load(movements.save(tmp_path / "set.npz"))
    joined = movements + derived_set("b")
    for derived in (loaded, movements[1:], movements.select(label="a"), joined):
        assert [getattr(derived, name) for name in layout] == [
            ["thumb", "index"],
            2,
            ["aperture"],
            "px",
        ]
    assert joined.labels == ["a", "a", "b", "b"]
    widened = movements.map(
        lambda X: np.column_stack([X, X[:, 4]]), column_names=["aperture", "twice"]
    )
    assert widened.column("twice") == 5 and widened.units == "px"
    with pytest.raises(ValueError, match="different columns"):
        movements + derived_set(units="m")
    with pytest.raises(ValueError, match="different columns"):
        movements + movements.map(lambda X: X, column_names=["width"])


def test_a_version_1_file_still_loads_with_its_points_and_units(tmp_path):
    path = tmp_path / "old.npz"
    np.savez_compressed(
        path,
        format=np.array("parametric-hmm/MovementSet"),
        format_version=np.array(1),
        data=np.zeros((5, 4)),
        lengths=np.array([2, 3]),
        labels=np.array(["a", "b"]),
        parameters=np.zeros((2, 0)),
        rates=np.array([60.0, 60.0]),
        point_names=np.array(["pen", "tip"]),
        subjects=np.array(["", ""]),
        metadata=np.array(json.dumps({"units": "mm"})),
    )
    old = MovementSet.load(path)
    assert (old.point_dim, old.column_names, old.units) == (2, [], "mm")
    assert old.lengths.tolist() == [2, 3]
