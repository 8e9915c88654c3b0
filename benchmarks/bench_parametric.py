"""Time ParametricHMM training and synthesis on the paper protocol against their targets.

One movement type of the simulated paper protocol (``ph.datasets.paper_protocol``):
the 90 pointing sequences of the 3x3 training raster, 10 repetitions per
setting, 7 points (21-D), 60 Hz, with the paper's model (20 states,
durations 4..6, sequences resampled to 100 frames, full covariances).

* ``fit``: the global model plus the 9 synchronized exemplar models, median
  of ``--repeat`` fits after one warm-up fit (numba compilation and caches
  are excluded; the first fit in a fresh process is slower).
* ``model_at + synthesize``: one call of each at a random setting inside the
  table region, median over many settings.

Targets: fit < 2 s, model_at + synthesize < 5 ms. Run by hand (``--out FILE``
also writes the figures as JSON for the manual):

    .venv/bin/python benchmarks/bench_parametric.py [--repeat 5] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path

import numpy as np

import parametric_hmm as ph
from _results import write_results
from parametric_hmm._core.jit import BACKEND
from parametric_hmm.datasets import TABLE_REGION, paper_protocol

FIT_TARGET = 2.0  # seconds
SYNTHESIS_TARGET = 5e-3  # seconds


def _median_seconds(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), float(np.min(times)), float(np.max(times))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="fits to time (default 5)")
    parser.add_argument("--settings", type=int, default=200, help="synthesis settings (200)")
    parser.add_argument("--out", type=Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)

    movements = paper_protocol(seed=0)["train"].select(label="point")
    n_settings = len(np.unique(movements.settings, axis=0))
    print(
        f"data: {len(movements)} sequences, {n_settings} settings, {movements.n_dims}-D, "
        f"{movements.rate:g} Hz; backend {BACKEND}; {os.cpu_count()} CPUs"
    )

    def fit():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ph.ConvergenceWarning)
            return ph.ParametricHMM().fit(movements)

    model = fit()  # warm-up
    fit_median, fit_min, fit_max = _median_seconds(fit, args.repeat)
    history = model.global_model_.log_likelihood_history_
    print(
        f"global model: {len(history)} EM iterations, "
        f"{'converged' if model.global_model_.converged_ else 'NOT converged'}"
    )

    rng = np.random.default_rng(0)
    x_min, x_max, y_min, y_max = TABLE_REGION
    settings = rng.uniform((x_min, y_min), (x_max, y_max), size=(args.settings, 2))
    model.synthesize(settings[0])  # warm-up
    times = []
    for p in settings:
        start = time.perf_counter()
        model.model_at(p)
        model.synthesize(p)
        times.append(time.perf_counter() - start)
    synthesis_median = float(np.median(times))

    print(f"{'step':<28}{'median':>10}{'range':>22}{'target':>10}  met")
    print(
        f"{'fit (90 seq., 9 exemplars)':<28}{fit_median:>9.3f}s"
        f"{f'{fit_min:.3f}-{fit_max:.3f} s':>22}{'< 2 s':>10}  "
        f"{'yes' if fit_median < FIT_TARGET else 'NO'}"
    )
    print(
        f"{'model_at + synthesize':<28}{synthesis_median * 1e3:>8.2f}ms"
        f"{f'{min(times) * 1e3:.2f}-{max(times) * 1e3:.2f} ms':>22}{'< 5 ms':>10}  "
        f"{'yes' if synthesis_median < SYNTHESIS_TARGET else 'NO'}"
    )
    if args.out:
        figures = {
            "benchmark": "bench_parametric",
            "settings": {
                "n_sequences": len(movements),
                "n_settings": n_settings,
                "n_dims": movements.n_dims,
                "repeat": args.repeat,
                "synthesis_settings": args.settings,
                "backend": BACKEND,
            },
            "steps": {
                "fit": {
                    "median_s": fit_median,
                    "range_s": [fit_min, fit_max],
                    "target_s": FIT_TARGET,
                    "met": fit_median < FIT_TARGET,
                },
                "model_at + synthesize": {
                    "median_s": synthesis_median,
                    "range_s": [min(times), max(times)],
                    "target_s": SYNTHESIS_TARGET,
                    "met": synthesis_median < SYNTHESIS_TARGET,
                },
            },
            "em_iterations": len(history),
            "converged": bool(model.global_model_.converged_),
        }
        quick = (args.repeat, args.settings) < (
            parser.get_default("repeat"),
            parser.get_default("settings"),
        )
        write_results(args.out, figures, quick=quick, packages=("numba",))


if __name__ == "__main__":
    main()
