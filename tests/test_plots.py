"""Figures: they run, draw what they say (ellipse geometry, plotted data) and reject bad input."""

import warnings

import numpy as np
import pytest

import parametric_hmm as ph
from parametric_hmm import plots

N_STATES = 5
SETTINGS = [(x, y) for x in (0.0, 0.3, 0.6) for y in (0.1, 0.4)]
REPETITIONS = 3


def reach_sequences(seed=0):
    """Two 3-D points ("wrist", "tip") reaching toward the setting and back."""
    rng = np.random.default_rng(seed)
    probs = np.zeros((N_STATES, 4))
    probs[:, 1:] = 1.0 / 3.0
    phase = np.sin(np.linspace(0.0, np.pi, N_STATES)) ** 2
    sequences, parameters = [], []
    for x, y in SETTINGS:
        tip = np.column_stack([x * phase, y * phase, 0.3 - 0.2 * phase])
        means = np.hstack([0.8 * tip, tip])
        truth = ph.LeftRightHMM.from_parameters(
            means, np.full((N_STATES, 6), 1e-4), probs, covariance_type="diag"
        )
        sequences += truth.sample(REPETITIONS, random_state=rng)
        parameters += [(x, y)] * REPETITIONS
    return sequences, np.array(parameters)


def fit_model(point_names=("wrist", "tip")):
    sequences, parameters = reach_sequences()
    model = ph.ParametricHMM(n_states=N_STATES, min_duration=2, max_duration=4, n_samples=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.ConvergenceWarning)
        model.fit(sequences, parameters, rate=30.0)
    model.point_names_ = None if point_names is None else list(point_names)
    return model


@pytest.fixture(scope="module")
def model():
    return fit_model()


def ellipses(axes):
    from matplotlib.patches import Ellipse

    return [patch for patch in axes.patches if isinstance(patch, Ellipse)]


# --------------------------------------------------------------------------
# plot_state_gaussians
# --------------------------------------------------------------------------


def test_state_gaussians_draw_one_ellipse_per_state_of_every_model(model, tmp_path):
    from matplotlib.figure import Figure

    figure = plots.plot_state_gaussians(model, point="tip")
    assert isinstance(figure, Figure)
    (axes,) = figure.axes
    assert len(ellipses(axes)) == N_STATES * (1 + len(SETTINGS))
    assert len(axes.lines) == 1 + len(SETTINGS)  # one chain of means per model
    figure.savefig(tmp_path / "gaussians.png")
    assert (tmp_path / "gaussians.png").stat().st_size > 0


def test_a_setting_selects_the_nearest_exemplar_only(model):
    figure = plots.plot_state_gaussians(model, point="tip", setting=(0.58, 0.38))
    (axes,) = figure.axes
    assert len(ellipses(axes)) == 2 * N_STATES  # global + one exemplar
    exemplar_chain = axes.lines[1]
    nearest = int(np.argmin(np.sum((model.exemplar_settings_ - (0.6, 0.4)) ** 2, axis=1)))
    np.testing.assert_array_equal(
        exemplar_chain.get_xydata(), model.exemplar_models_[nearest].means_[:, 3:5]
    )


@pytest.mark.parametrize("n_std", [1.0, 2.0])
def test_ellipse_boundaries_lie_at_n_std_mahalanobis_distance(model, n_std):
    """The drawn boundary against the x-y marginal covariance of each global state."""
    figure = plots.plot_state_gaussians(model, point=1, n_std=n_std)
    global_ellipses = ellipses(figure.axes[0])[:N_STATES]
    covars = model.global_model_.covars_  # full, (N, 6, 6)
    for i, patch in enumerate(global_ellipses):
        # The on-curve end points of the path's Bezier segments (not their control points).
        ends = [vertices[-2:] for vertices, _ in patch.get_path().iter_segments()]
        boundary = patch.get_patch_transform().transform(np.array(ends))
        mean = model.global_model_.means_[i, 3:5]
        marginal = covars[i][np.ix_([3, 4], [3, 4])]
        offsets = boundary - mean
        distance = np.sqrt(np.einsum("ti,ij,tj->t", offsets, np.linalg.inv(marginal), offsets))
        np.testing.assert_allclose(distance, n_std, rtol=1e-9)


def test_state_gaussians_reject_unknown_points_and_bad_settings(model):
    with pytest.raises(ValueError, match=r"no point named 'elbow'; the model's points are"):
        plots.plot_state_gaussians(model, point="elbow")
    with pytest.raises(ValueError, match=r"point index 2 out of range: the model has 2 points"):
        plots.plot_state_gaussians(model, point=2)
    with pytest.raises(ValueError, match=r"setting must have 2 coordinates"):
        plots.plot_state_gaussians(model, point="tip", setting=(0.1, 0.2, 0.3))
    unnamed = fit_model(point_names=None)
    with pytest.raises(ValueError, match=r"no point names .* pass the point's index"):
        plots.plot_state_gaussians(unnamed)
    assert len(ellipses(plots.plot_state_gaussians(unnamed, point=0).axes[0])) > 0


# --------------------------------------------------------------------------
# plot_synthesis
# --------------------------------------------------------------------------


def test_synthesis_panels_show_the_synthesized_path_and_height_over_time(model, tmp_path):
    p = (0.45, 0.25)
    figure = plots.plot_synthesis(model, p, point="tip")
    plane, height = figure.axes
    trajectory, std = model.synthesize(p, return_std=True)
    (path,) = plane.lines
    np.testing.assert_array_equal(path.get_xydata(), trajectory[:, 3:5])
    (curve,) = height.lines
    t, z = curve.get_xydata().T
    np.testing.assert_allclose(t, np.arange(len(trajectory)) / 30.0)
    np.testing.assert_array_equal(z, trajectory[:, 5])
    (band,) = height.collections
    vertices = band.get_paths()[0].vertices
    assert np.isclose(vertices[:, 1].max(), (trajectory[:, 5] + std[:, 5]).max())
    assert height.get_xlabel() == "time (s)" and height.get_ylabel() == "z"
    figure.savefig(tmp_path / "synthesis.png")


def test_synthesis_outside_the_range_raises_unless_clipped(model):
    with pytest.raises(ph.OutOfRangeError, match=r"outside the model's range"):
        plots.plot_synthesis(model, (3.0, 3.0), point="tip")
    figure = plots.plot_synthesis(model, (3.0, 3.0), point="tip", clip=True)
    assert len(figure.axes) == 2


# --------------------------------------------------------------------------
# With recorded movements
# --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def movements():
    from parametric_hmm.datasets import MovementSet

    sequences, parameters = reach_sequences()
    labels = ["reach"] * len(sequences)
    return MovementSet(sequences, labels, parameters, 30.0, point_names=["wrist", "tip"])


def test_state_gaussians_draw_the_hand_paths_underneath(model, movements):
    (axes,) = plots.plot_state_gaussians(model, movements, point="tip").axes
    assert len(axes.lines) == len(movements) + 1 + len(SETTINGS)
    np.testing.assert_array_equal(axes.lines[0].get_xydata(), movements[0][:, 3:5])
    (axes,) = plots.plot_state_gaussians(model, movements, point="tip", setting=(0.3, 0.1)).axes
    assert len(axes.lines) == REPETITIONS + 2
    recorded = movements.select(setting=(0.3, 0.1))
    for line, X in zip(axes.lines[:REPETITIONS], recorded, strict=True):
        np.testing.assert_array_equal(line.get_xydata(), X[:, 3:5])


def test_synthesis_is_drawn_beside_the_movements_recorded_nearest_to_its_setting(model, movements):
    figure = plots.plot_synthesis(model, (0.32, 0.35), movements, point="wrist")
    plane, height = figure.axes
    assert len(plane.lines) == len(height.lines) == REPETITIONS + 1
    recorded = movements.select(setting=(0.3, 0.4))
    for k, X in enumerate(recorded):
        np.testing.assert_array_equal(plane.lines[k].get_xydata(), X[:, 0:2])
        t, z = height.lines[k].get_xydata().T
        np.testing.assert_allclose(t, np.arange(len(X)) / 30.0)
        np.testing.assert_array_equal(z, X[:, 2])
    assert "3 recorded at [0.3 0.4]" in figure.texts[0].get_text()


# --------------------------------------------------------------------------
# ax= and fig=, and no global side effects
# --------------------------------------------------------------------------


def test_one_panel_figures_draw_into_the_given_axes(model):
    from matplotlib.figure import Figure

    left, right = Figure().subplots(1, 2)
    figure = plots.plot_state_gaussians(model, point="tip", ax=right)
    assert figure is right.figure
    assert len(ellipses(right)) == N_STATES * (1 + len(model.exemplar_models_))
    assert not left.patches
    xs, ys = np.linspace(0.0, 0.6, 4), np.linspace(0.1, 0.4, 3)
    surface = plots.plot_loglik_surface(xs, ys, -np.add.outer(ys, xs), ax=left)
    assert surface is left.figure and left.collections


def test_many_panel_figures_fill_the_given_empty_figure_and_refuse_a_used_one(model):
    from matplotlib.figure import Figure

    empty = Figure()
    assert plots.plot_synthesis(model, (0.3, 0.25), point="tip", fig=empty) is empty
    assert len(empty.axes) == 2
    with pytest.raises(ValueError, match="fig must be an empty matplotlib Figure"):
        plots.plot_noise_curves([0.0, 5.0], [1.0, 0.9], [1.0, 2.0], fig=empty)


def test_figures_leave_the_callers_matplotlib_backend_alone(tmp_path):
    """Drawing (library and experiment figures) must not switch the backend the caller chose."""
    import subprocess
    import sys

    script = """
import matplotlib
matplotlib.use("svg")
import numpy as np
from parametric_hmm import plots
from parametric_hmm.experiments.lasa import plot_rmse_per_shape
from parametric_hmm.experiments.robot.pictures import plot_joint_trajectories
plots.plot_noise_curves([0.0, 5.0], [1.0, 0.9], [1.0, 2.0])
summary = {"phmm": {"per_shape": {"Line": {"rmse_mean": 1.0}}}}
plot_rmse_per_shape(summary).figure.savefig(r"%s")
plot_joint_trajectories({"x": np.zeros((5, 8))})
print(matplotlib.get_backend())
""" % (tmp_path / "bars.svg")
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    assert done.stdout.strip() == "svg"
    assert (tmp_path / "bars.svg").read_text().lstrip().startswith("<?xml")
