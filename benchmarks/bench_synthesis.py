"""Synthesis speed: the trajectory distribution against the spline and ProMP conditioning.

The paper model (3x3 pointing exemplars of the simulated protocol, 20 states,
21-D) synthesizes 100 frames at an inner setting:

- ``spline``: the previous synthesis, the blended state means joined by PCHIP
  (``model_at(p).mean_trajectory(100)``);
- ``synthesize``: the minimum-jerk mean of the trajectory Gaussian, free,
  conditioned on a start and goal (42 constrained coordinates), and with
  ``return_std``;
- ``sample_trajectories(p, 100)`` conditioned on the start;
- movement_primitives' ProMP (25 weights per dimension) fitted on the ten
  demonstrations of the same setting: conditioning on the same start and goal
  plus its mean trajectory, and 100 samples of the conditioned ProMP.

Each is timed as the median over repeats of wall-clock and process CPU time
(the machine is shared: CPU time is what the call itself used). Target: the
conditioned synthesis (start + goal) in at most 2 ms of CPU time. Needs the ``bench`` extra
(``movement_primitives``). ``--out FILE`` also writes the figures as JSON for the
manual.

    .venv/bin/python benchmarks/bench_synthesis.py [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

import parametric_hmm as ph
from _results import write_results

TARGET_CASE, TARGET_MS = "synthesize, start + goal", 2.0  # CPU time
# Our call against another doing the same work (the previous synthesis, the peer's).
RATIOS = {
    "conditioned synthesize / spline": (TARGET_CASE, "spline (previous synthesize)"),
    "conditioned synthesize / ProMP": (TARGET_CASE, "ProMP condition start + goal, mean"),
    "100 samples / ProMP's 100 samples": (
        "sample_trajectories(p, 100), start",
        "ProMP condition start, 100 samples",
    ),
}


def timed(function, repeats):
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        function()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return 1e3 * float(np.median(wall)), 1e3 * float(np.median(cpu))


def main(argv=None) -> None:
    from movement_primitives.promp import ProMP

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="a tenth of the repeats, a short ProMP training"
    )
    parser.add_argument("--out", type=Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)

    train = ph.datasets.paper_protocol(seed=0)["train"].select(label="point")
    model = ph.ParametricHMM().fit(train)
    setting = model.exemplar_settings_[4]
    demos = [
        ph.resample(X, 100)
        for X, p in zip(train, train.settings, strict=True)
        if np.allclose(p, setting, atol=1e-3)
    ]
    start, goal = demos[0][0], demos[0][-1]
    promp = ProMP(n_dims=model.n_dims, n_weights_per_dim=25)
    # Its training (EM, up to 1000 iterations) is not timed: --quick stops it after 10.
    n_iter = 10 if args.quick else 1000
    promp.imitate([np.linspace(0.0, 1.0, 100) for _ in demos], demos, n_iter=n_iter)

    def promp_mean():
        conditioned = promp.condition_position(start, t=0.0, t_max=1.0)
        conditioned = conditioned.condition_position(goal, t=1.0, t_max=1.0)
        return conditioned.mean_trajectory(np.linspace(0.0, 1.0, 100))

    def promp_samples():
        conditioned = promp.condition_position(start, t=0.0, t_max=1.0)
        return conditioned.sample_trajectories(
            np.linspace(0.0, 1.0, 100), 100, np.random.default_rng(0)
        )

    cases = {
        "spline (previous synthesize)": (lambda: model.model_at(setting).mean_trajectory(100), 200),
        "synthesize, free": (lambda: model.synthesize(setting, n_frames=100), 200),
        "synthesize, start + goal": (
            lambda: model.synthesize(setting, n_frames=100, start=start, goal=goal),
            200,
        ),
        "synthesize, start + goal, return_std": (
            lambda: model.synthesize(
                setting, n_frames=100, start=start, goal=goal, return_std=True
            ),
            100,
        ),
        "ProMP condition start + goal, mean": (promp_mean, 50),
        "sample_trajectories(p, 100), start": (
            lambda: model.sample_trajectories(
                setting, 100, n_frames=100, start=start, random_state=0
            ),
            30,
        ),
        "ProMP condition start, 100 samples": (promp_samples, 10),
    }
    if args.quick:
        cases = {name: (function, max(1, n // 10)) for name, (function, n) in cases.items()}
    results = {name: timed(function, repeats) for name, (function, repeats) in cases.items()}
    print(f"load average before/after: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'case':42s} {'wall ms':>9s} {'CPU ms':>9s}")
    for name, (wall, cpu) in results.items():
        print(f"{name:42s} {wall:9.2f} {cpu:9.2f}")
    ratios = {
        label: {"ours": name, "against": other, "cpu": results[name][1] / results[other][1]}
        for label, (name, other) in RATIOS.items()
    }
    for label, ratio in ratios.items():
        print(f"{label + ':':<35}{ratio['cpu']:.2f} (CPU)")
    if args.out:
        figures = {
            "benchmark": "bench_synthesis",
            "peer": "movement_primitives ProMP",
            "settings": {"n_frames": 100, "n_dims": model.n_dims, "promp_weights_per_dim": 25},
            "cases": {
                name: {"wall_ms": wall, "cpu_ms": cpu, "repeats": cases[name][1]}
                for name, (wall, cpu) in results.items()
            },
            "ratios": ratios,
            "target": {
                "case": TARGET_CASE,
                "cpu_ms": TARGET_MS,
                "met": results[TARGET_CASE][1] <= TARGET_MS,
            },
        }
        write_results(args.out, figures, quick=args.quick, packages=("movement_primitives",))


if __name__ == "__main__":
    main()
