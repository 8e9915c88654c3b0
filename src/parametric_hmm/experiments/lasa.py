"""LASA handwriting benchmark: synthesis from a new start, and shape recognition.

Every LASA shape is a parametric movement whose setting is the start position
(scattered, not on a grid). For every shape and every one of its 7
demonstrations, the demonstration is left out, each method learns from the
other six and synthesizes the held-out one from its own start position:

- ``phmm``: our :class:`~parametric_hmm.ParametricHMM`, scattered layout, one
  exemplar per demonstration;
- ``promp``: a ProMP (``movement_primitives``) conditioned on the start;
- ``dmp``: a DMP (``movement_primitives``) with the mean of the six
  demonstrations' weights, run from the new start;
- ``mean_demo``: the time-normalised mean of the six demonstrations;
- ``nearest_demo``: the demonstration whose start is nearest to the new one.

Each synthesis is scored against the held-out demonstration by the RMSE after
resampling both to 1000 samples and by the DTW-aligned error of DESIGN.md
section 1.6 (one 2-D point). The same folds serve a 30-class recognition
test: :class:`~parametric_hmm.MovementRecognizer` over one PHMM per shape
(the held-out shape's PHMM trained without the held-out demonstration),
estimating the start position too, against 1-NN DTW.

Methods live in a registry, :data:`METHODS`, mapping a name to a function
``method(train_sequences, train_starts, new_start, n_frames, dt) ->
trajectory``, so a new method is one small function.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parametric_hmm.datasets import resample
from parametric_hmm.evaluation import classification_rate, dtw, synthesis_error

__all__ = [
    "METHODS",
    "METHOD_SETTINGS",
    "ClassificationResult",
    "FoldScore",
    "dmp",
    "dtw_error",
    "leave_one_out",
    "markdown_report",
    "mean_demo",
    "nearest_demo",
    "phmm",
    "promp",
    "run_classification",
    "run_lasa_benchmark",
    "run_synthesis",
    "summarize",
    "trajectory_rmse",
]

SCORE_SAMPLES = 1000
"""Both trajectories are resampled to this many samples before the RMSE."""

N_WEIGHTS_PER_DIM = 25
"""Basis functions per dimension for ProMP and DMP (the same for both)."""

PHMM_SETTINGS: dict[str, object] = {
    "n_states": 20,
    "min_duration": 4,
    "max_duration": 6,
    "n_samples": 100,
    "covariance_type": "full",
    "layout": "scattered",
}
"""Hyperparameters of every PHMM in the benchmark (the paper's, scattered layout)."""

DTW_SAMPLES = 100
"""1-NN DTW compares demonstrations resampled to this many samples."""

RECOGNIZERS: dict[str, float] = {"phmm": 0.0, "phmm_noise_1mm": 1.0}
"""Recognition runs by ``results.json`` key: the recognizer's ``observation_noise`` in mm.

``0`` is the library default. With one demonstration per exemplar the state
covariances only hold the within-demonstration scatter, so a new
demonstration is far less likely than the training ones; 1 mm of assumed
noise (about three LASA pixels) accounts for the demo-to-demo variation.
"""

EXAMPLE_SHAPES = ("Angle", "Sshape", "Multi_Models_1", "heee")
"""Shapes drawn in the example figure (when they are part of the run)."""

Method = Callable[[Sequence[np.ndarray], np.ndarray, np.ndarray, int, float], np.ndarray]


# ---------------------------------------------------------------------------
# Folds and scores
# ---------------------------------------------------------------------------


def leave_one_out(n_demos: int) -> Iterator[tuple[int, np.ndarray]]:
    """Leave-one-out folds over ``n_demos`` demonstrations.

    Yields
    ------
    held_out : int
        Index of the demonstration left out.
    train : ndarray of int, shape (n_demos - 1,)
        Indices of the demonstrations to train on, in increasing order.
    """
    if isinstance(n_demos, bool) or not isinstance(n_demos, int | np.integer):
        raise TypeError(f"n_demos must be an integer (got {type(n_demos).__name__})")
    if n_demos < 2:
        raise ValueError(f"leave-one-out needs at least 2 demonstrations (got {n_demos})")
    indices = np.arange(n_demos)
    for held_out in range(n_demos):
        yield held_out, indices[indices != held_out]


def trajectory_rmse(
    synthesis: np.ndarray, reference: np.ndarray, n_samples: int = SCORE_SAMPLES
) -> float:
    """Root-mean-square point distance after resampling both to ``n_samples``.

    Parameters
    ----------
    synthesis, reference : array of shape (n_frames, n_dims)
        Two trajectories of one point, any lengths; both are resampled in
        normalised time to ``n_samples`` frames (:func:`parametric_hmm.resample`,
        a cubic spline through the frames).
    n_samples : int, default 1000

    Returns
    -------
    float
        ``sqrt(mean_t ||synthesis_t - reference_t||^2)``, in the units of
        the data.
    """
    a = _as_trajectory(synthesis, "synthesis")
    b = _as_trajectory(reference, "reference")
    if a.shape[1] != b.shape[1]:
        raise ValueError(
            f"synthesis and reference must have the same dimension (got {a.shape[1]} "
            f"and {b.shape[1]})"
        )
    difference = resample(a, n_samples) - resample(b, n_samples)
    return float(np.sqrt(np.mean(np.sum(difference**2, axis=1))))


def dtw_error(synthesis: np.ndarray, reference: np.ndarray) -> float:
    """DTW-aligned synthesis error of DESIGN.md section 1.6 for one point."""
    return synthesis_error(synthesis, reference, n_points=1, trim=0.1).rms


# ---------------------------------------------------------------------------
# Methods: function(train_sequences, train_starts, new_start, n_frames, dt)
# ---------------------------------------------------------------------------


def mean_demo(train_sequences, train_starts, new_start, n_frames, dt):
    """The frame-wise mean of the training demonstrations resampled to ``n_frames``.

    Ignores the start.
    """
    return np.mean([resample(sequence, n_frames) for sequence in train_sequences], axis=0)


def nearest_demo(train_sequences, train_starts, new_start, n_frames, dt):
    """The training demonstration whose start is nearest (Euclidean) to ``new_start``."""
    nearest = int(np.argmin(np.linalg.norm(np.asarray(train_starts) - new_start, axis=1)))
    return resample(train_sequences[nearest], n_frames)


def promp(train_sequences, train_starts, new_start, n_frames, dt):
    """ProMP mean trajectory conditioned on passing through ``new_start`` at time 0.

    ``movement_primitives.promp.ProMP`` with ``N_WEIGHTS_PER_DIM`` weights per
    dimension and its documented defaults (EM ``imitate`` with ``n_iter=1000,
    min_delta=1e-5``, RBF overlap 0.7), on normalised time [0, 1]; exact
    conditioning (``y_cov=0``) on the start at ``t=0``. Time arrays are passed
    as copies because ``ProMP`` normalises them in place.
    """
    from movement_primitives.promp import ProMP

    n_dims = np.shape(train_sequences[0])[1]
    model = ProMP(n_dims=n_dims, n_weights_per_dim=N_WEIGHTS_PER_DIM)
    times = [np.linspace(0.0, 1.0, len(sequence)) for sequence in train_sequences]
    model.imitate(times, [np.asarray(sequence, dtype=float) for sequence in train_sequences])
    conditioned = model.condition_position(np.asarray(new_start, dtype=float), t=0.0, t_max=1.0)
    return conditioned.mean_trajectory(np.linspace(0.0, 1.0, n_frames))


def dmp(train_sequences, train_starts, new_start, n_frames, dt):
    """DMP with the mean forcing weights of the training demonstrations, from ``new_start``.

    ``movement_primitives.dmp.DMP`` with ``N_WEIGHTS_PER_DIM`` weights per
    dimension and its documented defaults (``alpha_y=25``, ``beta_y=6.25``,
    no smooth scaling, RK4 integration). Each demonstration is imitated on its
    own time axis (frame period ``dt``); the weights are averaged (the forcing
    term lives in phase, so this is independent of the durations); the DMP
    runs from ``new_start`` to the mean training goal over the mean training
    duration and is resampled to ``n_frames`` (``open_loop`` may return one
    step more or fewer).
    """
    from movement_primitives.dmp import DMP

    n_dims = np.shape(train_sequences[0])[1]
    durations = [(len(sequence) - 1) * dt for sequence in train_sequences]
    weights = []
    for sequence, duration in zip(train_sequences, durations, strict=True):
        single = DMP(
            n_dims=n_dims, execution_time=duration, dt=dt, n_weights_per_dim=N_WEIGHTS_PER_DIM
        )
        single.imitate(np.linspace(0.0, duration, len(sequence)), np.asarray(sequence, float))
        weights.append(single.get_weights())
    model = DMP(
        n_dims=n_dims,
        execution_time=float(np.mean(durations)),
        dt=dt,
        n_weights_per_dim=N_WEIGHTS_PER_DIM,
    )
    model.set_weights(np.mean(weights, axis=0))
    goal = np.mean([sequence[-1] for sequence in train_sequences], axis=0)
    model.configure(start_y=np.asarray(new_start, dtype=float), goal_y=goal)
    _, trajectory = model.open_loop()
    return resample(trajectory, n_frames)


def fit_phmm(train_sequences: Sequence[np.ndarray], train_starts: np.ndarray, **overrides):
    """Fit a :class:`~parametric_hmm.ParametricHMM` (:data:`PHMM_SETTINGS`) on the demos."""
    from parametric_hmm import ParametricHMM

    settings = {**PHMM_SETTINGS, **overrides}
    return ParametricHMM(**settings).fit(list(train_sequences), np.asarray(train_starts))


def phmm(train_sequences, train_starts, new_start, n_frames, dt):
    """Our parametric HMM over the start positions, synthesized at ``new_start``.

    A held-out start often lies outside the convex hull of the six training
    starts; beyond the default extrapolation (barycentric weights down to
    -0.1) the model is evaluated at the nearest allowed setting
    (``clip=True``) instead of refusing.
    """
    model = fit_phmm(train_sequences, train_starts)
    start = np.asarray(new_start, dtype=float)
    return np.asarray(model.synthesize(start, n_frames=n_frames, clip=True))


def phmm_linear(train_sequences, train_starts, new_start, n_frames, dt):
    """Our parametric HMM with the affine least-squares layout (``layout="linear"``).

    Every demonstration takes part in every synthesis with the weights of a
    linear regression on the start, instead of the three of one Delaunay
    triangle; held-out starts beyond the widened bounding box are clipped.
    """
    model = fit_phmm(train_sequences, train_starts, layout="linear")
    start = np.asarray(new_start, dtype=float)
    return np.asarray(model.synthesize(start, n_frames=n_frames, clip=True))


METHODS: dict[str, Method] = {
    "phmm": phmm,
    "phmm_linear": phmm_linear,
    "promp": promp,
    "dmp": dmp,
    "mean_demo": mean_demo,
    "nearest_demo": nearest_demo,
}
"""The compared methods, by the keys used in ``results.json``."""

METHOD_SETTINGS: dict[str, str] = {
    "phmm": "ParametricHMM("
    + ", ".join(f"{key}={value!r}" for key, value in PHMM_SETTINGS.items())
    + "), one exemplar per training demonstration, parameter = start position",
    "phmm_linear": "as phmm, with layout='linear' (affine least-squares blend of all six)",
    "promp": f"movement_primitives 0.9.1 ProMP, {N_WEIGHTS_PER_DIM} weights per dimension, "
    "documented defaults, conditioned exactly on the start at t=0",
    "dmp": f"movement_primitives 0.9.1 DMP, {N_WEIGHTS_PER_DIM} weights per dimension, "
    "documented defaults, mean of the training weights, new start, mean training goal",
    "mean_demo": "mean of the training demonstrations in normalised time",
    "nearest_demo": "training demonstration with the nearest start position",
}
"""What each method is, as written to ``results.json``."""


# ---------------------------------------------------------------------------
# Synthesis benchmark
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class FoldScore:
    """Scores of one method on one held-out demonstration."""

    shape: str
    held_out: int
    method: str
    rmse: float
    dtw: float


def run_synthesis(
    movement_set,
    methods: Mapping[str, Method] | None = None,
    *,
    keep: Callable[[str, int], bool] | None = None,
    progress: bool = True,
) -> tuple[list[FoldScore], dict[tuple[str, int], dict[str, np.ndarray]]]:
    """Leave-one-out synthesis of every demonstration of every label.

    Parameters
    ----------
    movement_set : MovementSet
        Demonstrations with ``labels``, the start position as
        ``parameters`` and per-sequence ``rates`` in Hz.
    methods : mapping of str to method, default :data:`METHODS`
    keep : callable (label, held_out) -> bool, optional
        Which folds' syntheses to return (for figures); none by default.
    progress : bool, default True
        Show a tqdm progress bar.

    Returns
    -------
    scores : list of FoldScore
        One per fold and method.
    syntheses : dict
        ``{(label, held_out): {method: trajectory}}`` for the kept folds.
    """
    from tqdm import tqdm

    methods = dict(METHODS if methods is None else methods)
    groups = _groups(movement_set)
    n_folds = sum(len(indices) for indices in groups.values())
    scores: list[FoldScore] = []
    syntheses: dict[tuple[str, int], dict[str, np.ndarray]] = {}
    with tqdm(total=n_folds, desc="LASA synthesis", unit="fold", disable=not progress) as bar:
        for label, indices in groups.items():
            sequences = [np.asarray(movement_set.sequences[i], dtype=float) for i in indices]
            starts = np.asarray(movement_set.parameters, dtype=float)[indices]
            periods = 1.0 / movement_set.rates[indices]
            for held_out, train in leave_one_out(len(indices)):
                reference = sequences[held_out]
                train_sequences = [sequences[i] for i in train]
                outputs = {}
                for name, method in methods.items():
                    synthesis = np.asarray(
                        method(
                            train_sequences,
                            starts[train],
                            starts[held_out],
                            len(reference),
                            float(np.mean(periods[train])),
                        )
                    )
                    scores.append(
                        FoldScore(
                            label,
                            held_out,
                            name,
                            trajectory_rmse(synthesis, reference),
                            dtw_error(synthesis, reference),
                        )
                    )
                    outputs[name] = synthesis
                if keep is not None and keep(label, held_out):
                    syntheses[(label, held_out)] = outputs
                bar.update()
    return scores, syntheses


# ---------------------------------------------------------------------------
# Recognition benchmark
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ClassificationResult:
    """Leave-one-out classification of every demonstration.

    Attributes
    ----------
    labels : list of str
        True label of each demonstration.
    phmm_labels : list of str
        Label recognised by the MovementRecognizer.
    phmm_start_errors : ndarray of shape (n_sequences,)
        Distance between the estimated and the true start, data units.
    nn_dtw_labels : list of str
        Label of the 1-NN DTW neighbour among all other demonstrations.
    """

    labels: list[str]
    phmm_labels: list[str]
    phmm_start_errors: np.ndarray
    nn_dtw_labels: list[str]

    @property
    def phmm_accuracy(self) -> float:
        """Fraction of demonstrations the PHMM recognizer labels correctly."""
        return classification_rate(self.phmm_labels, self.labels)

    @property
    def nn_dtw_accuracy(self) -> float:
        """Fraction of demonstrations 1-NN DTW labels correctly."""
        return classification_rate(self.nn_dtw_labels, self.labels)


def run_classification(
    movement_set, *, observation_noise: float = 0.0, progress: bool = True
) -> ClassificationResult:
    """Leave-one-out shape classification with estimated start, PHMM vs 1-NN DTW.

    For the fold of demonstration ``j`` of label ``s``, the recognizer holds
    the PHMM of every other label trained on all its demonstrations and the
    PHMM of ``s`` trained on the other ones; 1-NN DTW searches all the other
    demonstrations. Both classify the same held-out demonstration.

    Parameters
    ----------
    movement_set : MovementSet
    observation_noise : float, default 0
        Passed to :class:`~parametric_hmm.MovementRecognizer`: standard
        deviation (data units, mm) added to every model coordinate.
    progress : bool, default True
    """
    from tqdm import tqdm

    from parametric_hmm import MovementRecognizer

    groups = _groups(movement_set)
    sequences = [np.asarray(sequence, dtype=float) for sequence in movement_set.sequences]
    starts = np.asarray(movement_set.parameters, dtype=float)
    n_folds = sum(len(indices) for indices in groups.values())
    labels, phmm_labels, start_errors = [], [], []
    with tqdm(
        total=len(groups) + n_folds, desc="LASA recognition", unit="model", disable=not progress
    ) as bar:
        full = {}
        for label, indices in groups.items():
            full[label] = fit_phmm([sequences[i] for i in indices], starts[indices])
            bar.update()
        order = []
        for label, indices in groups.items():
            for held_out, train in leave_one_out(len(indices)):
                index = int(indices[held_out])
                models = dict(full)
                models[label] = fit_phmm(
                    [sequences[indices[i]] for i in train], starts[indices[train]]
                )
                recognizer = MovementRecognizer(models, observation_noise=observation_noise)
                recognition = recognizer.recognize(sequences[index])
                labels.append(label)
                phmm_labels.append(str(recognition.label))
                start_errors.append(
                    float(
                        np.linalg.norm(
                            np.asarray(recognition.parameter, dtype=float) - starts[index]
                        )
                    )
                )
                order.append(index)
                bar.update()
    all_labels = np.asarray(movement_set.labels)
    nearest = _nearest_neighbours_dtw(sequences)
    nn_labels = [str(all_labels[nearest[index]]) for index in order]
    return ClassificationResult(labels, phmm_labels, np.asarray(start_errors), nn_labels)


def _nearest_neighbours_dtw(sequences: Sequence[np.ndarray]) -> np.ndarray:
    """Index of each sequence's DTW-nearest other sequence (resampled to DTW_SAMPLES)."""
    resampled = [resample(sequence, DTW_SAMPLES) for sequence in sequences]
    n = len(resampled)
    distances = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            distances[i, j] = distances[j, i] = dtw(resampled[i], resampled[j]).cost
    return np.argmin(distances, axis=1)


# ---------------------------------------------------------------------------
# Summary, report, figures
# ---------------------------------------------------------------------------


def summarize(scores: Sequence[FoldScore]) -> dict[str, dict]:
    """Per-method mean/median RMSE and DTW error over all folds and per shape.

    Returns
    -------
    dict
        ``{method: {"rmse_mean", "rmse_median", "dtw_mean", "dtw_median",
        "n_folds", "per_shape": {shape: {"rmse_mean", "rmse_median",
        "dtw_mean"}}}}``, data units.
    """
    summary: dict[str, dict] = {}
    for method in dict.fromkeys(score.method for score in scores):
        mine = [score for score in scores if score.method == method]
        per_shape = {}
        for shape in dict.fromkeys(score.shape for score in mine):
            rmse = [score.rmse for score in mine if score.shape == shape]
            dtw = [score.dtw for score in mine if score.shape == shape]
            per_shape[shape] = {
                "rmse_mean": float(np.mean(rmse)),
                "rmse_median": float(np.median(rmse)),
                "dtw_mean": float(np.mean(dtw)),
            }
        rmse = [score.rmse for score in mine]
        dtw = [score.dtw for score in mine]
        summary[method] = {
            "rmse_mean": float(np.mean(rmse)),
            "rmse_median": float(np.median(rmse)),
            "dtw_mean": float(np.mean(dtw)),
            "dtw_median": float(np.median(dtw)),
            "n_folds": len(mine),
            "per_shape": per_shape,
        }
    return summary


def markdown_report(summary: Mapping[str, dict], classification: Mapping | None = None) -> str:
    """The result tables in Markdown: overall, per shape, and recognition."""
    methods = list(summary)
    lines = [
        "| method | RMSE mean | RMSE median | DTW error mean | DTW error median |",
        "|---|---:|---:|---:|---:|",
    ]
    for method in methods:
        entry = summary[method]
        lines.append(
            f"| {method} | {entry['rmse_mean']:.2f} | {entry['rmse_median']:.2f} "
            f"| {entry['dtw_mean']:.2f} | {entry['dtw_median']:.2f} |"
        )
    shapes = list(summary[methods[0]]["per_shape"]) if methods else []
    lines += ["", "Mean RMSE per shape (best in bold):", ""]
    lines.append("| shape | " + " | ".join(methods) + " |")
    lines.append("|---|" + "---:|" * len(methods))
    for shape in shapes:
        values = [summary[method]["per_shape"][shape]["rmse_mean"] for method in methods]
        best = int(np.argmin(values))
        cells = [f"**{v:.2f}**" if k == best else f"{v:.2f}" for k, v in enumerate(values)]
        lines.append(f"| {shape} | " + " | ".join(cells) + " |")
    if classification is not None:
        lines += [
            "",
            "| classifier | accuracy | start error mean | start error median |",
            "|---|---:|---:|---:|",
        ]
        for key in RECOGNIZERS:
            entry = classification[key]
            lines.append(
                f"| MovementRecognizer, observation_noise={entry['observation_noise']:g} mm "
                f"| {entry['accuracy']:.1%} | {entry['start_error_mean']:.2f} "
                f"| {entry['start_error_median']:.2f} |"
            )
        lines.append(f"| 1-NN DTW | {classification['nn_dtw']['accuracy']:.1%} | n/a | n/a |")
    return "\n".join(lines) + "\n"


def _classification_summary(movement_set, progress: bool) -> dict:
    """Recognition results for every entry of :data:`RECOGNIZERS`, and 1-NN DTW."""
    summary: dict = {}
    for key, noise in RECOGNIZERS.items():
        result = run_classification(movement_set, observation_noise=noise, progress=progress)
        summary[key] = {
            "observation_noise": noise,
            "accuracy": result.phmm_accuracy,
            "start_error_mean": float(np.mean(result.phmm_start_errors)),
            "start_error_median": float(np.median(result.phmm_start_errors)),
            "errors": _confusions(result.labels, result.phmm_labels),
        }
    summary["nn_dtw"] = {
        "accuracy": result.nn_dtw_accuracy,
        "n_samples": DTW_SAMPLES,
        "errors": _confusions(result.labels, result.nn_dtw_labels),
    }
    summary["n_classes"] = len(set(result.labels))
    summary["n_folds"] = len(result.labels)
    return summary


def _confusions(truth: Sequence[str], predicted: Sequence[str]) -> list[list[str]]:
    """The misclassified items as [true, predicted] pairs."""
    return [[a, b] for a, b in zip(truth, predicted, strict=True) if a != b]


def _plot_per_shape(summary: Mapping[str, dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(summary)
    shapes = list(summary[methods[0]]["per_shape"])
    width = 0.8 / len(methods)
    x = np.arange(len(shapes))
    figure, axes = plt.subplots(figsize=(max(6.0, 0.55 * len(shapes) + 2.0), 4.5))
    for k, method in enumerate(methods):
        values = [summary[method]["per_shape"][shape]["rmse_mean"] for shape in shapes]
        axes.bar(x + (k - (len(methods) - 1) / 2) * width, values, width, label=method)
    axes.set_xticks(x, shapes, rotation=70, ha="right")
    axes.set_ylabel("leave-one-out RMSE, mean over demos [mm]")
    axes.set_title("LASA: synthesis of a held-out demonstration from its start")
    axes.legend(ncols=len(methods), fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def _plot_examples(movement_set, syntheses, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _groups(movement_set)
    keys = sorted(syntheses)
    columns = min(len(keys), 2)
    rows = -(-len(keys) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(5.5 * columns, 5.0 * rows), squeeze=False)
    for ax, (label, held_out) in zip(axes.flat, keys, strict=False):
        indices = groups[label]
        for position, index in enumerate(indices):
            demo = np.asarray(movement_set.sequences[index])
            if position != held_out:
                ax.plot(demo[:, 0], demo[:, 1], color="0.8", lw=1)
        reference = np.asarray(movement_set.sequences[indices[held_out]])
        ax.plot(reference[:, 0], reference[:, 1], color="k", lw=2.5, label="held-out demo")
        for method, trajectory in syntheses[(label, held_out)].items():
            ax.plot(trajectory[:, 0], trajectory[:, 1], lw=1.3, label=method)
        ax.plot(*reference[0], "ko")
        ax.set_title(f"{label}, demo {held_out} held out")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    for ax in list(axes.flat)[len(keys) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


# ---------------------------------------------------------------------------
# The whole benchmark
# ---------------------------------------------------------------------------


def run_lasa_benchmark(
    shapes: Sequence[str] | None = None,
    out: str | Path = "results/lasa",
    *,
    methods: Sequence[str] | None = None,
    classify: bool = True,
    progress: bool = True,
) -> dict:
    """Run the LASA benchmark and write ``results.json``, ``results.md`` and figures.

    Parameters
    ----------
    shapes : sequence of str, optional
        LASA shape names; all 30 by default.
    out : path, default ``results/lasa``
        Output folder, created if needed.
    methods : sequence of str, optional
        Keys of :data:`METHODS` to compare; all by default.
    classify : bool, default True
        Also run the recognition benchmark (needs all shapes' PHMMs).
    progress : bool, default True
        Show tqdm progress bars.

    Returns
    -------
    dict
        The content of ``results.json``: one entry per method (see
        :func:`summarize`), plus ``"classification"``, ``"settings"``,
        ``"shapes"``, ``"units"``, ``"runtime_seconds"`` and ``"folds"``.
    """
    from parametric_hmm.datasets import load_lasa

    chosen = _choose_methods(methods)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    movement_set = load_lasa(shapes)
    labels = list(_groups(movement_set))
    examples = [shape for shape in EXAMPLE_SHAPES if shape in labels] or labels[:4]
    scores, syntheses = run_synthesis(
        movement_set,
        chosen,
        keep=lambda label, held_out: label in examples and held_out == 0,
        progress=progress,
    )
    summary = summarize(scores)
    results: dict = dict(summary)
    if classify:
        results["classification"] = _classification_summary(movement_set, progress)
    results["settings"] = {name: METHOD_SETTINGS[name] for name in chosen}
    results["shapes"] = labels
    results["units"] = "mm (LASA data set units)"
    results["runtime_seconds"] = time.perf_counter() - started
    results["folds"] = [score.__dict__ for score in scores]
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    (out / "results.md").write_text(markdown_report(summary, results.get("classification")))
    _plot_per_shape(summary, out / "rmse_per_shape.png")
    _plot_examples(movement_set, syntheses, out / "examples.png")
    return results


# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------


def _choose_methods(methods: Sequence[str] | None) -> dict[str, Method]:
    if methods is None:
        return dict(METHODS)
    unknown = [name for name in methods if name not in METHODS]
    if unknown or not methods:
        raise ValueError(
            f"methods must be a non-empty list of {', '.join(METHODS)} (got {list(methods)})"
        )
    return {name: METHODS[name] for name in methods}


def _groups(movement_set) -> dict[str, np.ndarray]:
    """Indices of the sequences of each label, labels in order of first appearance."""
    labels = np.asarray(movement_set.labels)
    return {str(label): np.flatnonzero(labels == label) for label in dict.fromkeys(labels)}


def _as_trajectory(x, name: str) -> np.ndarray:
    array = np.asarray(x, dtype=float)
    if array.ndim != 2 or len(array) < 2:
        raise ValueError(f"{name} must have shape (n_frames >= 2, n_dims) (got {array.shape})")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return array
