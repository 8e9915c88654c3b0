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
resampling both to 1000 samples and by the DTW-aligned error of docs/design.md
section 1.6 (one 2-D point). The same folds serve a 30-class recognition
test: :class:`~parametric_hmm.MovementRecognizer` over one PHMM per shape
(the held-out shape's PHMM trained without the held-out demonstration),
estimating the start position too, against 1-NN DTW.

Methods live in a registry, :data:`METHODS`, mapping a name to a function
``method(train_sequences, train_starts, new_start, n_frames, dt) ->
trajectory``, so a new method is one small function.

Modules
-------
``scores`` folds and scores; ``methods`` the method registry; ``benchmark``
the synthesis and recognition benchmarks; ``report`` summaries, Markdown
tables and figures; ``run`` :func:`run_lasa_benchmark`. Everything public is
importable from this package.
"""

from parametric_hmm.experiments.lasa.benchmark import (
    ClassificationResult,
    FoldScore,
    run_classification,
    run_synthesis,
)
from parametric_hmm.experiments.lasa.methods import (
    METHOD_SETTINGS,
    METHODS,
    dmp,
    fit_phmm,
    mean_demo,
    nearest_demo,
    phmm,
    phmm_average_timing,
    phmm_linear,
    phmm_linear_start,
    phmm_ridge,
    phmm_start_goal,
    promp,
)
from parametric_hmm.experiments.lasa.report import (
    markdown_report,
    plot_examples,
    plot_rmse_per_shape,
    summarize,
)
from parametric_hmm.experiments.lasa.run import (
    run_lasa_benchmark,
)
from parametric_hmm.experiments.lasa.scores import (
    dtw_error,
    leave_one_out,
    trajectory_rmse,
)

__all__ = [
    "METHODS",
    "METHOD_SETTINGS",
    "ClassificationResult",
    "FoldScore",
    "dmp",
    "dtw_error",
    "fit_phmm",
    "leave_one_out",
    "markdown_report",
    "mean_demo",
    "nearest_demo",
    "phmm",
    "phmm_average_timing",
    "phmm_linear",
    "phmm_linear_start",
    "phmm_ridge",
    "phmm_start_goal",
    "plot_examples",
    "plot_rmse_per_shape",
    "promp",
    "run_classification",
    "run_lasa_benchmark",
    "run_synthesis",
    "summarize",
    "trajectory_rmse",
]
