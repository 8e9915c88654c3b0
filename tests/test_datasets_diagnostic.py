"""The 1-nearest-neighbour diagnostic-feature baseline on the simulated data."""

import numpy as np
import pytest

from parametric_hmm.datasets import (
    MovementSet,
    diagnostic_baseline,
    diagnostic_feature,
    paper_protocol,
)


@pytest.fixture(scope="module")
def protocol():
    return paper_protocol(0)


def test_the_feature_is_the_point_where_it_is_farthest_from_its_start():
    X = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 4.0], [2.0, 2.0]])
    np.testing.assert_array_equal(diagnostic_feature(X, slice(0, 2)), [3.0, 4.0])
    with pytest.raises(ValueError, match="must select a point's columns"):
        diagnostic_feature(X, slice(2, 4))


def test_one_feature_does_not_tell_pointing_from_grasping(protocol):
    # The paper's point: diagnostic features fail, the parametric HMM does not.
    result = diagnostic_baseline(protocol["train"], protocol["test"])
    assert len(result.predicted) == len(protocol["test"])
    assert result.labels == protocol["test"].labels
    assert 0.6 < result.accuracy < 0.9  # better than chance, far from perfect


def test_the_baseline_agrees_with_scikit_learns_nearest_neighbour(protocol):
    from sklearn.neighbors import KNeighborsClassifier

    train, test = protocol["train"], protocol["test"][::7]
    columns = train.point_columns("index_tip")
    features = [np.array([diagnostic_feature(X, columns) for X in s]) for s in (train, test)]
    peer = KNeighborsClassifier(n_neighbors=1).fit(features[0], train.labels)
    result = diagnostic_baseline(train, test)
    assert result.predicted == list(peer.predict(features[1]))
    assert result.accuracy == pytest.approx(np.mean(peer.predict(features[1]) == test.labels))


def test_a_perfectly_separated_toy_set_is_classified_perfectly():
    def movement(end):
        return np.linspace([0.0, 0.0, 0.0], end, 5)

    train = MovementSet(
        [movement([1, 0, 0]), movement([0, 1, 0])],
        ["a", "b"],
        [[0], [0]],
        10.0,
        point_names=["tip"],
    )
    test = MovementSet(
        [movement([0.9, 0.1, 0]), movement([0.1, 1.1, 0])],
        ["a", "b"],
        [[0], [0]],
        10.0,
        point_names=["tip"],
    )
    assert diagnostic_baseline(train, test, point="tip").accuracy == 1.0


def test_bad_baseline_input_is_refused(protocol):
    with pytest.raises(TypeError, match="train must be a MovementSet"):
        diagnostic_baseline([np.zeros((3, 21))], protocol["test"])
    other = MovementSet([np.zeros((3, 3))], ["a"], [[0.0]], 60.0, point_names=["tip"])
    with pytest.raises(ValueError, match="same points"):
        diagnostic_baseline(protocol["train"], other)
    with pytest.raises(ValueError, match="no point named 'nose'"):
        diagnostic_baseline(protocol["train"], protocol["test"], point="nose")
