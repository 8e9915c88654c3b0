"""The paper's evaluation (docs/design.md §1.6) on the built-in data: ``phmm reproduce``.

Herzog, Krüger & Grest (BMVC 2008) train pointing and grasping PHMMs on a
3x3 raster of table-top positions and measure, on a denser 5x7 test raster,
how well the models synthesize and recognize. This module runs the same
protocol as small library functions and writes a report.

Protocol
--------
* **Data**: :func:`parametric_hmm.datasets.paper_protocol` (simulated, both
  kinds), or a folder holding two :class:`~parametric_hmm.datasets.MovementSet`
  files ``train.npz`` and ``test.npz`` (:func:`load_data`). Settings are
  table-top (x, y) in metres on rectilinear rasters.
* **Models**: one :class:`~parametric_hmm.ParametricHMM` per movement type
  with the library's default hyperparameters, trained on every training
  sequence (the "3x3 PHMM"), and a separate fit on the sequences of the four
  outer-corner exemplars only (the "2x2 PHMM", as in the paper).
* **Synthesis error** per test position: the reference is
  :func:`~parametric_hmm.evaluation.average_movement` of that position's test
  repetitions (the paper's 80-state HMM curve), the synthesis is
  ``model.synthesize(p_true, n_frames=len(reference))`` and the error is
  :func:`~parametric_hmm.evaluation.synthesis_error` with ``trim=0.1`` over
  the seven points. Means over the *inner region* (the test positions not on
  the test raster's outer border: 3x5 of the 5x7) and over all positions.
* **Recognition** of every test movement with
  :class:`~parametric_hmm.MovementRecognizer` over all types, for the 3x3 and
  the 2x2 models: classification rate, confusion matrix and the *position
  error*, the distance between the **true** type's estimated setting
  (``result.settings[true_label]``) and the true position; the error of the
  recognized type's estimate is reported too.
* **Noise robustness** (3x3 models): i.i.d. Gaussian noise of standard
  deviation sigma on every coordinate of the test movements (one fixed draw
  per sequence, scaled by sigma, so the levels are paired), recognized with
  ``MovementRecognizer(..., observation_noise=sigma)``: the recognizer is told
  the tracker's noise level, as a tracker's specification would. The change
  against sigma = 0 is tested with McNemar's exact test.
* **Timings**: training per model (seconds), recognition per movement
  (median, milliseconds), on whatever machine runs it.

:data:`FULL` is the paper's design; :data:`QUICK` runs the same code on less
(all training data, but one test repetition per position and type, whose
"average" is then that one movement; three noise levels; every second row
and column of the test raster for the synthesis error) to finish in under a
minute.

Modules
-------
``protocol`` what a run measures (:class:`Protocol`, :data:`FULL`,
:data:`QUICK`), the paper's numbers and the data; ``raster`` rectilinear
rasters of settings; ``stages`` training, synthesis error, recognition and
noise robustness; ``report`` the summary table, ``report.md``, figures and
JSON; ``run`` :func:`run_reproduction`, the stages in order. Everything
public is importable from this package; names with a leading underscore are
private to it.
"""

from __future__ import annotations

from parametric_hmm.experiments.paper.protocol import (
    FULL,
    MODELS,
    PAPER,
    QUICK,
    Protocol,
    load_data,
    subsample_repetitions,
)
from parametric_hmm.experiments.paper.raster import (
    Raster,
    corner_subset,
    inner_mask,
    raster_mean,
    raster_of,
)
from parametric_hmm.experiments.paper.report import (
    FIGURES,
    SummaryRow,
    demo_message,
    format_summary,
    markdown_report,
    summary_rows,
)
from parametric_hmm.experiments.paper.run import (
    run_reproduction,
)
from parametric_hmm.experiments.paper.stages import (
    RecognitionRun,
    evaluate_synthesis,
    mcnemar_p,
    noise_robustness,
    noisy_copies,
    recognize_all,
    reference_movements,
    summarize_recognition,
    synthesis_cells,
    synthesis_errors,
    train_models,
    wilcoxon_p,
)

__all__ = [
    "FIGURES",
    "FULL",
    "MODELS",
    "PAPER",
    "QUICK",
    "Protocol",
    "Raster",
    "RecognitionRun",
    "SummaryRow",
    "corner_subset",
    "demo_message",
    "evaluate_synthesis",
    "format_summary",
    "inner_mask",
    "load_data",
    "markdown_report",
    "mcnemar_p",
    "noise_robustness",
    "noisy_copies",
    "raster_mean",
    "raster_of",
    "recognize_all",
    "reference_movements",
    "run_reproduction",
    "subsample_repetitions",
    "summarize_recognition",
    "summary_rows",
    "synthesis_cells",
    "synthesis_errors",
    "train_models",
    "wilcoxon_p",
]
