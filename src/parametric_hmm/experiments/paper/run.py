"""``run_reproduction``: the whole evaluation, stage by stage, written to a folder."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from parametric_hmm import MovementRecognizer
from parametric_hmm.experiments.paper.protocol import (
    FULL,
    MODELS,
    QUICK,
    Protocol,
    load_data,
    subsample_repetitions,
)
from parametric_hmm.experiments.paper.raster import raster_of
from parametric_hmm.experiments.paper.report import (
    _hyperparameters,
    _jsonable,
    _movement_examples,
    _versions,
    _write_figures,
    markdown_report,
    summary_rows,
)
from parametric_hmm.experiments.paper.stages import (
    _surface,
    evaluate_synthesis,
    noise_robustness,
    recognize_all,
    summarize_recognition,
    train_models,
)
from parametric_hmm.experiments.timing import Stopwatch


def run_reproduction(
    out: str | Path = "results/reproduce",
    *,
    quick: bool = False,
    seed: int = 0,
    data: str | Path | None = None,
    protocol: Protocol | None = None,
    progress: bool = True,
) -> dict:
    """Run the paper's evaluation and write ``results.json``, ``report.md`` and figures.

    Parameters
    ----------
    out : str or path-like
        Output folder (created).
    quick : bool
        Use :data:`QUICK` instead of :data:`FULL`.
    seed : int
        Seed of the simulation and of the added noise.
    data : str or path-like, optional
        A folder with ``train.npz`` and ``test.npz`` (see :func:`load_data`);
        default: the simulated paper protocol.
    protocol : Protocol, optional
        Overrides ``quick`` (for smaller runs, e.g. in tests).
    progress : bool
        tqdm progress bars on stderr, one per stage.

    Returns
    -------
    dict
        Everything written to ``results.json`` (arrays as NumPy arrays).
    """
    protocol = protocol or (QUICK if quick else FULL)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log: list = []
    watch = Stopwatch()

    data_sets = load_data(data, seed=seed)
    train = subsample_repetitions(data_sets["train"], protocol.train_repetitions)
    test = subsample_repetitions(data_sets["test"], protocol.test_repetitions)
    kinds = list(dict.fromkeys(train.labels))
    raster = raster_of(test.settings)
    watch.lap("data")

    models, train_seconds = train_models(train, progress=progress, log=log)
    grids = {
        name: "x".join(map(str, raster_of(models[name][kinds[0]].exemplar_settings_).shape))
        for name in MODELS
    }
    watch.lap("training")

    synthesis = evaluate_synthesis(models, test, raster, protocol, log=log, progress=progress)
    watch.lap("synthesis")

    runs, recognition = _recognition(models, test, raster, kinds, grids, progress)
    watch.lap("recognition")

    noise = noise_robustness(
        models["full"],
        test,
        protocol.noise_levels,
        seed=seed,
        clean=runs["full"],
        progress=progress,
    )
    watch.lap("noise")

    surface = _central_surface(models["full"], test, protocol, grids["full"])
    watch.lap("loglik surface")

    results = {
        "seed": seed,
        "mode": {QUICK: "quick", FULL: "full"}.get(protocol, "custom"),
        "protocol": asdict(protocol) | {"inner_region": "test positions not on the border"},
        "data": {
            "source": str(data) if data else "simulated: parametric_hmm.datasets.paper_protocol",
            "n_train": len(train),
            "n_test": len(test),
            "types": kinds,
            "test_raster": list(raster.shape),
            "metadata": data_sets["test"].metadata,
        },
        "grids": grids,
        "hyperparameters": _hyperparameters(models["full"][kinds[0]]),
        "versions": _versions(),
        "synthesis": synthesis,
        "recognition": recognition,
        "noise": noise,
        "loglik_surface": {k: surface[k] for k in ("xs", "ys", "loglik", "estimate", "truth")},
        "timings": {
            "train_s": train_seconds,
            "recognition_ms_median": {
                name: recognition[name]["recognition_ms_median"] for name in MODELS
            },
            "stages_s": watch.laps,  # the figures' time is added below, before writing
        },
        "warnings": log,
        "summary": [],
    }
    results["summary"] = [row._asdict() for row in summary_rows(results)]
    movements = _movement_examples(models["full"], test, raster, ("elbow", "wrist", "index_tip"))
    _write_figures(out, results, raster, surface, movements)
    watch.lap("figures")
    (out / "results.json").write_text(json.dumps(_jsonable(results), indent=1), encoding="utf-8")
    (out / "report.md").write_text(markdown_report(results), encoding="utf-8")
    return results


def _recognition(models, test, raster, kinds, grids, progress):
    """Every test movement recognized by the 3x3 and the 2x2 models, and the summaries.

    Returns
    -------
    runs : dict of str to RecognitionRun
    recognition : dict of str to dict
        :func:`summarize_recognition` of each run.
    """
    runs = {
        name: recognize_all(
            MovementRecognizer(models[name]),
            test.sequences,
            test.labels,
            progress=progress,
            desc=f"recognize {grids[name]}",
        )
        for name in MODELS
    }
    recognition = {name: summarize_recognition(runs[name], test, raster, kinds) for name in MODELS}
    return runs, recognition


def _central_surface(models, test, protocol: Protocol, grid: str) -> dict:
    """The log-likelihood surface of the test movement nearest the centre, under its type."""
    centre = np.argmin(np.sum((test.settings - test.settings.mean(axis=0)) ** 2, axis=1))
    kind = test.labels[centre]
    surface = _surface(models[kind], test[centre], test.settings[centre], protocol.surface_shape)
    surface["title"] = (
        f"{kind} at ({100 * surface['truth'][0]:.0f}, "
        f"{100 * surface['truth'][1]:.0f}) cm, {grid} PHMM"
    )
    return surface
