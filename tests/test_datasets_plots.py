"""plot_movements: one 3-D panel per type, the paths it was given, the table raster."""

import numpy as np
import pytest

from parametric_hmm.datasets import TABLE_REGION, MovementSet, simulate_table_top
from parametric_hmm.plots import plot_movements


@pytest.fixture(scope="module")
def movements():
    positions = [[0.0, 0.2], [0.3, 0.3]]
    return simulate_table_top("point", positions, 2, seed=1) + simulate_table_top(
        "grasp", positions, 1, seed=2
    )


def test_one_panel_per_label_with_every_path_in_centimetres(movements, tmp_path):
    figure = plot_movements(movements, points=["index_tip", "wrist"])
    point, grasp = figure.axes
    assert point.get_title() == "point: 4 movements" and grasp.get_title() == "grasp: 2 movements"
    paths = [line for line in point.get_lines() if line.get_label() != "table region"]
    assert len(paths) == 4 * 2
    x, y, z = paths[0].get_data_3d()
    np.testing.assert_allclose(np.column_stack([x, y, z]), 100.0 * movements[0][:, 12:15])
    x, y, z = paths[4].get_data_3d()  # the second point's paths follow the first's
    np.testing.assert_allclose(np.column_stack([x, y, z]), 100.0 * movements[0][:, 9:12])
    figure.savefig(tmp_path / "movements.png")
    assert (tmp_path / "movements.png").stat().st_size > 0


def test_the_table_region_and_settings_are_drawn_on_the_table_plane(movements):
    axes = plot_movements(movements, labels=["grasp"]).axes
    assert len(axes) == 1
    outline = next(line for line in axes[0].get_lines() if line.get_label() == "table region")
    x, y, z = outline.get_data_3d()
    assert (min(x), max(x), min(y), max(y)) == pytest.approx(tuple(100 * v for v in TABLE_REGION))
    np.testing.assert_array_equal(z, 0.0)
    settings = axes[0].collections[0]._offsets3d
    np.testing.assert_allclose(sorted(settings[0]), [0.0, 30.0])
    without = plot_movements(movements, table=False).axes[0]
    assert all(line.get_label() != "table region" for line in without.get_lines())


def test_bad_plot_input_is_refused(movements):
    with pytest.raises(ValueError, match="no point named 'nose'"):
        plot_movements(movements, points=["nose"])
    with pytest.raises(ValueError, match=r"no movements labelled \['wave'\]"):
        plot_movements(movements, labels=["wave"])
    planar = MovementSet([np.zeros((3, 2))], ["a"], [[0.0]], 10.0, point_names=["pen"], point_dim=2)
    with pytest.raises(ValueError, match="draws 3-D points"):
        plot_movements(planar, points=["pen"])
