"""``run_lasa_benchmark``: both benchmarks on LASA shapes, written to a folder."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path

from parametric_hmm.experiments.lasa.benchmark import _classification_summary, run_synthesis
from parametric_hmm.experiments.lasa.methods import METHOD_SETTINGS, _choose_methods
from parametric_hmm.experiments.lasa.report import (
    EXAMPLE_SHAPES,
    markdown_report,
    plot_examples,
    plot_rmse_per_shape,
    summarize,
)
from parametric_hmm.experiments.lasa.scores import _groups


def run_lasa_benchmark(
    shapes: Sequence[str] | None = None,
    out: str | Path = "results/lasa",
    *,
    methods: Sequence[str] | None = None,
    classify: bool = True,
    progress: bool = True,
    n_jobs: int | None = None,
    client=None,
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
    n_jobs : int, optional
        Worker processes for the folds (``-1``: every core).
    client : dask.distributed.Client, optional
        Run the folds as tasks on this Dask cluster instead. The results are
        those of the serial run either way (but for ``runtime_seconds``).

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
        n_jobs=n_jobs,
        client=client,
    )
    summary = summarize(scores)
    results: dict = dict(summary)
    if classify:
        results["classification"] = _classification_summary(
            movement_set, progress, n_jobs=n_jobs, client=client
        )
    results["settings"] = {name: METHOD_SETTINGS[name] for name in chosen}
    results["shapes"] = labels
    results["units"] = "mm (LASA data set units)"
    results["runtime_seconds"] = time.perf_counter() - started
    results["folds"] = [score.__dict__ for score in scores]
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    (out / "results.md").write_text(markdown_report(summary, results.get("classification")))
    bars = plot_rmse_per_shape(summary).figure
    bars.tight_layout()
    bars.savefig(out / "rmse_per_shape.png", dpi=120)
    examples_figure = plot_examples(movement_set, syntheses)
    examples_figure.tight_layout()
    examples_figure.savefig(out / "examples.png", dpi=120)
    return results
