"""C3D: trials cut by events, writing C3D back (save_c3d) and the settings table per trial."""

import numpy as np
import pytest

import parametric_hmm as ph
from _formats import LABELS, MAPPING, movement
from parametric_hmm.datasets import POINT_NAMES, detect_format, load_c3d, save_c3d

ezc3d = pytest.importorskip("ezc3d")


@pytest.fixture(scope="module")
def session():
    """Three simulated movements one after another at 100 Hz, with the frame ranges of each."""
    moves = [movement(seed) for seed in (1, 2, 3)]
    frames = np.concatenate(moves)
    ends = np.cumsum([len(m) for m in moves])
    return frames, [(int(end - len(m)), int(end - 1)) for m, end in zip(moves, ends, strict=True)]


def write_session(path, frames, events, *, first_frame=1, rate=100.0):
    """A Vicon-like session C3D: points in mm, events (context, label, seconds), a first frame."""
    content = ezc3d.c3d()
    content["parameters"]["POINT"]["RATE"]["value"] = [rate]
    content["parameters"]["POINT"]["LABELS"]["value"] = tuple(f"Anna:{n}" for n in LABELS)
    content["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, len(LABELS), len(frames)))
    points[:3] = (1000.0 * frames).reshape(len(frames), len(LABELS), 3).transpose(2, 1, 0)
    content["data"]["points"] = points
    content["header"]["points"]["first_frame"] = first_frame - 1  # ezc3d counts from 0
    content.add_parameter("TRIAL", "ACTUAL_START_FIELD", [first_frame % 65536, first_frame >> 16])
    for side, label, seconds in events:
        content.add_event([int(seconds // 60), seconds % 60], context=side, label=label)
    content.write(str(path))
    return path


def seconds_of(row, first_frame, rate=100.0):
    """Capture time of data row `row` when the data start at capture frame `first_frame`."""
    return (row + first_frame - 1) / rate


@pytest.mark.parametrize("first_frame", [1, 250, 70_000])
def test_start_end_events_cut_a_session_into_trials(tmp_path, session, first_frame):
    frames, spans = session
    events = [
        ("General", name, seconds_of(row, first_frame))
        for first, last in spans
        for name, row in (("Start", first + 5), ("End", last - 5))
    ]
    path = write_session(tmp_path / "s.c3d", frames, events[::-1], first_frame=first_frame)
    trials = load_c3d(
        path,
        point_names=MAPPING,
        events=("Start", "End"),
        label=["point", "grasp", "point"],
        setting=[[0.1, 0.2], [0.3, 0.2], [0.1, 0.3]],
    )
    assert len(trials) == 3 and trials.point_names == list(POINT_NAMES)
    assert trials.labels == ["point", "grasp", "point"]
    np.testing.assert_array_equal(trials.settings, [[0.1, 0.2], [0.3, 0.2], [0.1, 0.3]])
    assert trials.metadata["trial_frames"] == [[a + 5, b - 5] for a, b in spans]
    for trial, (first, last) in zip(trials, spans, strict=True):
        np.testing.assert_allclose(trial, frames[first + 5 : last - 4], atol=1e-6)


def test_one_event_label_gives_cycles_per_context(tmp_path, session):
    frames, _ = session
    strikes = [("Left", "Foot Strike", t) for t in (0.10, 0.90, 1.70)]
    strikes += [("Right", "Foot Strike", t) for t in (0.50, 1.30)]
    path = write_session(tmp_path / "gait.c3d", frames, strikes)
    cycles = load_c3d(path, events="Foot Strike")
    assert cycles.metadata["trial_frames"] == [[10, 90], [50, 130], [90, 170]]  # by start
    right = load_c3d(path, events="Foot Strike", context="Right")
    assert right.metadata["trial_frames"] == [[50, 130]]
    np.testing.assert_allclose(right[0], frames[50:131], atol=1e-6)


def test_events_that_do_not_bound_trials_are_refused(tmp_path, session):
    frames, _ = session
    cases = [
        ([("General", "Start", 0.1)], "Start", r"one 'Start' event \(General\) bounds no trial"),
        (
            [("General", "Start", 0.1), ("General", "Start", 0.5)],
            ("Start", "End"),
            r"'Start' \(General\) at 0.100 s and again at 0.500 s without an 'End' between",
        ),
        (
            [("General", "End", 0.1)],
            ("Start", "End"),
            r"'End' \(General\) at 0.100 s has no 'Start' before",
        ),
        (
            [("General", "Start", 0.1)],
            ("Start", "End"),
            r"'Start' \(General\) at 0.100 s is never ended",
        ),
        (
            [("Left", "Foot Off", 0.1)],
            ("Start", "End"),
            r"has no Start / End events; its events are Left Foot Off",
        ),
        (
            [("General", "Start", 0.1), ("General", "End", 99.0)],
            ("Start", "End"),
            r"the event at 99.000 s falls on frame 9900 of the data, outside its \d+ frames",
        ),
    ]
    for k, (events, wanted, message) in enumerate(cases):
        path = write_session(tmp_path / f"bad{k}.c3d", frames, events)
        with pytest.raises(ValueError, match=rf"bad{k}\.c3d:? " + message):
            load_c3d(path, events=wanted)
    with pytest.raises(ValueError, match="context must be one of Left, Right, General"):
        load_c3d(path, events="Start", context="left")
    with pytest.raises(TypeError, match="events must be one event label or a pair"):
        load_c3d(path, events=("Start", "Middle", "End"))
    with pytest.raises(ValueError, match=r"label has 1 entries for 2 trials"):
        load_c3d(
            write_session(
                tmp_path / "two.c3d", frames, [("General", "S", t) for t in (0.1, 0.5, 0.9)]
            ),
            events="S",
            label=["point"],
        )


def test_a_long_gap_inside_a_trial_names_the_trial(tmp_path, session):
    frames, _ = session
    holed = frames.copy()
    holed[120:160, 12:15] = 0.0  # zeros: the Vicon way of losing a marker
    path = write_session(
        tmp_path / "gap.c3d", holed, [("General", "S", t) for t in (0.5, 1.0, 2.0)]
    )
    with pytest.raises(
        ValueError,
        match=r"gap\.c3d \(trial 2, frames 100-200\): marker 'index_tip' is missing in frames 20-",
    ):
        load_c3d(path, events="S", point_names=MAPPING)


def test_save_c3d_round_trip_gives_the_same_numbers_and_gaps(tmp_path):
    X = movement()
    X[40:45, 12:15] = np.nan
    path = save_c3d(
        tmp_path / "out.c3d",
        X,
        POINT_NAMES,
        60.0,
        events=[("General", "Start", 0.5), ("General", "End", 1.5)],
    )
    assert detect_format(path) == "c3d"
    content = ezc3d.c3d(str(path))
    assert list(content["parameters"]["POINT"]["LABELS"]["value"]) == list(POINT_NAMES)
    assert content["parameters"]["POINT"]["UNITS"]["value"] == ["mm"]
    assert content["parameters"]["POINT"]["RATE"]["value"][0] == 60.0
    with pytest.raises(ValueError, match=r"marker 'index_tip' is missing in frames 40-44"):
        load_c3d(path, max_gap=0.0)  # written as a gap, read as the same gap
    loaded = load_c3d(path)
    keep = np.ones(len(X), bool)
    keep[40:45] = False
    np.testing.assert_allclose(loaded[0][keep], X[keep], rtol=0, atol=1e-7)  # float32 in mm
    trial = load_c3d(path, events=("Start", "End"))
    assert trial.metadata["trial_frames"] == [[30, 90]]
    in_metres = load_c3d(save_c3d(tmp_path / "m.c3d", X[keep], POINT_NAMES, 60.0, units="m"))
    np.testing.assert_allclose(in_metres[0], X[keep], atol=1e-7)


def test_save_c3d_refuses_bad_input(tmp_path):
    X = movement()
    with pytest.raises(
        ValueError, match=r"X must have shape \(n_frames, 3 \* n_points\) = \(n, 6\)"
    ):
        save_c3d(tmp_path / "a.c3d", X, ["a", "b"], 60.0)
    with pytest.raises(ValueError, match="units must be 'mm' or 'm'"):
        save_c3d(tmp_path / "a.c3d", X, POINT_NAMES, 60.0, units="cm")
    with pytest.raises(ValueError, match="rate must be a positive frame rate"):
        save_c3d(tmp_path / "a.c3d", X, POINT_NAMES, -1.0)
    X[0, 0] = np.inf
    with pytest.raises(ValueError, match="infinite coordinates"):
        save_c3d(tmp_path / "a.c3d", X, POINT_NAMES, 60.0)


def test_a_settings_table_gives_each_trial_of_a_session_its_label_and_setting(tmp_path, session):
    frames, spans = session
    events = [("General", "Start", s / 100) for s, _ in spans] + [
        ("General", "End", e / 100) for _, e in spans
    ]
    write_session(tmp_path / "session.c3d", frames, events)
    (tmp_path / "settings.csv").write_text(
        "file,trial,label,split,x,y\n"
        "session.c3d,1,point,train,0.1,0.2\n"
        "session.c3d,3,grasp,test,0.4,0.3\n"
        "session.c3d,2,point,train,0.2,0.2\n"
    )
    data = ph.datasets.load_table(
        tmp_path / "settings.csv", events=("Start", "End"), point_names=MAPPING
    )
    assert data["train"].labels == ["point", "point"] and data["test"].labels == ["grasp"]
    np.testing.assert_array_equal(data["train"].settings, [[0.1, 0.2], [0.2, 0.2]])
    np.testing.assert_allclose(data["test"][0], frames[spans[2][0] : spans[2][1] + 1], atol=1e-6)
    np.testing.assert_allclose(data["train"][1], frames[spans[1][0] : spans[1][1] + 1], atol=1e-6)
    (tmp_path / "settings.csv").write_text("file,trial,label,x\nsession.c3d,4,point,0.1\n")
    with pytest.raises(
        ValueError, match=r"line 2: trial '4' is not one of 1-3, the trials of session\.c3d"
    ):
        ph.datasets.load_table(tmp_path / "settings.csv", events=("Start", "End"))
