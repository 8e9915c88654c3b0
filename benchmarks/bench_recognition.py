"""Recognition speed: the Gauss-Newton setting search, the previous searches, a dense grid.

The paper setting: two movement types (point, grasp), each a 3x3 ParametricHMM
with 20 states, durations 4..6, 21-D full covariances, trained on the built-in
simulator's paper protocol. In one run it times

* ``recognize`` of one test movement against both types with the setting
  search of each type by

  - ``search="gauss-newton"`` (the default): Gauss-Newton steps on each
    pass's weight model from an alignment-free start, with the compiled
    blend-to-gradient pass (``_fused``), and the pruning of a type whose
    likelihood bound cannot win (``prune=True``, the default);
  - the same without pruning (every type searched to its maximum);
  - ``search="hierarchical"``, the previous default (the paper's
    coarse-to-fine quasi-Newton search), with the compiled pass;
  - the same hierarchical search step by step (one kernel call per step:
    the search as it was before the compiled pass);

  with the passes per type, for the movement's own type and the other, and
  the passes per recognition (both types, pruning included);
* the share of each step of one likelihood-and-gradient evaluation
  (blend, factorisation, emissions, forward-backward, moments and gradient);
* the obvious brute force of the same accuracy: for each type, the
  log-likelihood on a 1 cm raster of the extended table region, then on a
  0.5 mm raster of +-1 cm around its best point, keeping the best;
* ``LeftRightHMM.score`` of one movement;
* ``StreamingRecognizer.update`` per frame over a simulated 60 Hz session of
  movements with 3 cm tracker noise (with and without the recognitions at the
  ends of movements), and ``current()`` (a provisional estimate of the
  movement under way, every 10th frame) with one pass per type and with
  full searches.

Medians over repeats. Targets: ``recognize`` 3 ms (wall), ``score`` 0.1 ms (wall),
``update`` 0.2 ms and ``current()`` with one pass per type 1 ms (CPU). Run:
``.venv/bin/python benchmarks/bench_recognition.py [--quick] [--out FILE]`` (``--out``
also writes the figures as JSON for the manual).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

import parametric_hmm as ph
from _results import write_results
from parametric_hmm._core import gaussian, kernels
from parametric_hmm.datasets import paper_protocol
from parametric_hmm.datasets.session import simulate_session
from parametric_hmm.experiments.training import fit_per_type
from parametric_hmm.hmm import gradient
from parametric_hmm.parametric import estimation
from parametric_hmm.parametric.blending import blend_covariances, blend_duration_probs, blend_means

TARGETS_MS = {"recognize": 3.0, "current": 1.0, "update": 0.2, "score": 0.1}


def dense_search(model, X, region):
    """Best setting on a 1 cm raster, refined on a 0.5 mm raster around it."""
    (x0, x1), (y0, y1) = region
    coarse = np.stack(
        np.meshgrid(np.arange(x0, x1 + 1e-9, 0.01), np.arange(y0, y1 + 1e-9, 0.01), indexing="ij"),
        axis=-1,
    )
    surface = model.loglik_surface(X, coarse)
    best = coarse[np.unravel_index(np.nanargmax(surface), surface.shape)]
    axes = [np.arange(b - 0.01, b + 0.01 + 1e-9, 0.0005) for b in best]
    fine = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    surface = model.loglik_surface(X, fine)
    index = np.unravel_index(np.nanargmax(surface), surface.shape)
    return fine[index], surface[index]


def median_ms(function, repeats, clock=time.perf_counter):
    times = []
    for _ in range(repeats):
        start = clock()
        function()
        times.append(clock() - start)
    return 1e3 * float(np.median(times))


def cpu_ms(function, repeats):
    """Median CPU time of this process (less sensitive than wall time to other jobs)."""
    return median_ms(function, repeats, clock=time.process_time)


def step_shares(model, X, repeats):
    """Median time of each step of one likelihood-and-gradient evaluation, ms."""
    interp = model.interpolation(model.exemplar_settings_.mean(axis=0))
    indices, weights = interp.indices, interp.weights
    stack = model._stack
    means = blend_means(stack.means, indices, weights)
    covars = blend_covariances(stack.covars, indices, weights, "full", model.min_covar)
    probs = blend_duration_probs(stack.duration_probs, indices, weights)
    factors = gaussian.factorize(means, covars, "full")
    with np.errstate(divide="ignore"):
        log_d = np.log(probs)
    frames = kernels.occupied_frames(log_d, len(X), True)  # as the search computes them
    log_b = gaussian.log_densities(X, factors, frames)
    result = kernels.forward_backward(log_b, log_d)
    steps = {
        "blend": lambda: (
            blend_means(stack.means, indices, weights),
            blend_covariances(stack.covars, indices, weights, "full", model.min_covar),
            blend_duration_probs(stack.duration_probs, indices, weights),
        ),
        "factorise": lambda: gaussian.factorize(means, covars, "full"),
        "emissions": lambda: gaussian.log_densities(X, factors, frames),
        "forward-backward": lambda: kernels.forward_backward(log_b, log_d),
        "moments + gradient": lambda: gaussian.log_density_gradients(
            X, result.state_posteriors, factors, "full"
        ),
    }
    return {
        name: median_ms(lambda f=f: [f() for _ in range(20)], repeats) / 20
        for name, f in steps.items()
    }


def count_passes(function):
    """Likelihood passes of the setting searches while function runs."""
    counter = [0]
    original = estimation.weight_gradient

    def counted(*args, **kwargs):
        counter[0] += 1
        return original(*args, **kwargs)

    estimation.weight_gradient = counted
    try:
        function()
    finally:
        estimation.weight_gradient = original
    return counter[0]


def with_path(fused, function):
    """Run function with the compiled blend pass on (fused) or off (step by step)."""
    saved = gradient.BACKEND
    gradient.BACKEND = saved if fused else "numpy"  # blended_gradient declines without numba
    try:
        return function()
    finally:
        gradient.BACKEND = saved


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer movements and repeats")
    parser.add_argument("--out", type=Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    n_test, n_dense, repeats = (6, 2, 3) if args.quick else (40, 6, 5)
    n_session = 8 if args.quick else 30
    print(f"load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")

    data = paper_protocol(seed=0)
    models = fit_per_type(data["train"], ("point", "grasp"))
    recognizer = ph.MovementRecognizer(models)
    test = data["test"]
    picks = np.linspace(0, len(test) - 1, n_test).astype(int)
    recognizer.recognize(test.sequences[0])  # compile and warm up

    variants = {
        "gauss-newton, pruning": ("gauss-newton", True, True),
        "gauss-newton, no pruning": ("gauss-newton", True, False),
        "hierarchical, compiled": ("hierarchical", True, False),
        "hierarchical, step by step": ("hierarchical", False, False),
    }
    timings, cpu, passes, per_recognition = {}, {}, {}, {}
    for name, (search, fused, prune) in variants.items():
        recognizer.search, recognizer.prune = search, prune
        per_recognition[name] = count_passes(
            lambda: [recognizer.recognize(test.sequences[k]) for k in picks]
        ) / len(picks)
        timings[name] = with_path(
            fused,
            lambda: [
                median_ms(lambda X=test.sequences[k]: recognizer.recognize(X), repeats)
                for k in picks
            ],
        )
        cpu[name] = with_path(
            fused,
            lambda: [cpu_ms(lambda X=test.sequences[k]: recognizer.recognize(X), 1) for k in picks],
        )
        passes[name] = {
            own: np.mean(
                [
                    models[kind].estimate(test.sequences[k], search=search).n_evaluations
                    for k in picks
                    for kind in models
                    if (kind == test.labels[k]) == own
                ]
            )
            for own in (True, False)
        }
    recognizer.search, recognizer.prune = "gauss-newton", True
    ours = np.median(timings["gauss-newton, pruning"])
    ours_cpu = np.median(cpu["gauss-newton, pruning"])
    print(
        f"recognize, 2 types x 3x3 PHMM (20 states, 21-D full), median over {n_test} test "
        f"movements (target {TARGETS_MS['recognize']:.0f} ms):"
    )
    for name in variants:
        wall, used = np.median(timings[name]), np.median(cpu[name])
        print(
            f"  {name:<27} {wall:6.2f} ms wall ({wall / ours:4.2f}x), {used:6.2f} ms CPU "
            f"({used / ours_cpu:4.2f}x); passes per type: {passes[name][True]:.1f} for the "
            f"movement's own type, {passes[name][False]:.1f} for the other; "
            f"{per_recognition[name]:.1f} per recognition"
        )
    evaluations = per_recognition["gauss-newton, pruning"] / 2

    model = models["point"]
    X = model.time_normalise(test.sequences[picks[0]])
    shares = step_shares(model, X, repeats)
    per_evaluation = sum(shares.values())
    interp = model.interpolation(model.exemplar_settings_.mean(axis=0))
    fused = (
        cpu_ms(
            lambda: [
                estimation.weight_gradient(model._stack, X, interp.indices, interp.weights)
                for _ in range(20)
            ],
            repeats,
        )
        / 20
    )
    print(f"one evaluation step by step, {per_evaluation:.3f} ms CPU:")
    for name, value in shares.items():
        print(f"  {name:<20} {value:.3f} ms  {100 * value / per_evaluation:4.0f} %")
    print(
        f"one evaluation by the compiled pass: {fused:.3f} ms CPU; per type "
        f"{evaluations * fused:.2f} ms in evaluations, "
        f"{ours_cpu / 2 - evaluations * fused:.2f} ms in the rest (bounds and search)"
    )

    region = [(-0.25 - 0.04, 0.55 + 0.04), (0.10 - 0.015, 0.40 + 0.015)]
    brute, agreement = [], []
    for k in picks[:: max(1, len(picks) // n_dense)][:n_dense]:
        X = test.sequences[k]
        start = time.perf_counter()
        dense = {kind: dense_search(model, X, region) for kind, model in models.items()}
        brute.append(1e3 * (time.perf_counter() - start))
        result = recognizer.recognize(X)  # the Gauss-Newton search
        best = max(dense, key=lambda kind: dense[kind][1])
        agreement.append(
            (
                best == result.label,
                np.linalg.norm(dense[best][0] - result.settings[best]),
                result.log_likelihoods[best] - dense[best][1],
            )
        )
    print(
        f"dense grid search of the same accuracy (1 cm, then 0.5 mm): median "
        f"{np.median(brute):.0f} ms per movement; speed-up {np.median(brute) / ours:.0f}x"
    )
    print(
        f"  agreement: same label {100 * np.mean([a[0] for a in agreement]):.0f} %, largest "
        f"setting difference {1000 * np.max([a[1] for a in agreement]):.2f} mm, smallest "
        f"log-likelihood gain over the raster {np.min([a[2] for a in agreement]):.4f}"
    )

    plain = model.model_at(model.exemplar_settings_.mean(axis=0))
    X = test.sequences[picks[0]]
    normalised = model.time_normalise(X)
    score = median_ms(lambda: [plain.score(normalised) for _ in range(50)], repeats) / 50
    score_cpu = cpu_ms(lambda: [plain.score(normalised) for _ in range(50)], repeats) / 50
    print(
        f"LeftRightHMM.score, 100 frames: {score:.3f} ms, CPU {score_cpu:.3f} ms "
        f"(target {TARGETS_MS['score']} ms)"
    )

    session = simulate_session(n_session, tracker_noise=0.03, seed=1)
    stream = {}
    for provisional in (1, None):
        online = ph.StreamingRecognizer(
            ph.MovementRecognizer(models, observation_noise=0.03),
            rate=session.rate,
            provisional_evaluations=provisional,
        )
        update_times, all_updates, current_times, n_events = [], [], [], 0
        clock = time.process_time
        for t, frame in enumerate(session.frames):
            start = clock()
            events = online.update(frame)
            elapsed = clock() - start
            n_events += len(events)
            all_updates.append(elapsed)
            if not events:
                update_times.append(elapsed)
            if t % 10 == 0:
                start = clock()
                provisional_result = online.current()
                if provisional_result is not None:
                    current_times.append(clock() - start)
        if provisional is not None:
            total = 1e3 * np.mean(all_updates)
            print(
                f"stream update (CPU): {1e3 * np.median(update_times):.3f} ms median per frame "
                f"without an ending movement, {total:.3f} ms on average with the recognitions "
                f"({n_events} events for {len(session.movements)} movements; target "
                f"{TARGETS_MS['update']} ms)"
            )
            stream.update(
                update_ms=1e3 * float(np.median(update_times)),
                update_mean_ms=float(total),
                events=n_events,
                movements=len(session.movements),
            )
        plural = "es" if provisional and provisional > 1 else ""
        how = f"{provisional} pass{plural} per type" if provisional else "full searches"
        print(
            f"current() mid-movement, {how} (CPU): median {1e3 * np.median(current_times):.2f} ms "
            f"over {len(current_times)} calls (target {TARGETS_MS['current']:.0f} ms)"
        )
        stream[f"current_ms, {how}"] = 1e3 * float(np.median(current_times))
    print(f"load average at end: {os.getloadavg()[0]:.1f}")
    if args.out:
        measured = {
            "recognize": (float(ours), "wall"),
            "score": (score, "wall"),
            "update": (stream["update_ms"], "CPU"),
            "current": (stream["current_ms, 1 pass per type"], "CPU"),
        }
        figures = {
            "benchmark": "bench_recognition",
            "settings": {
                "types": list(models),
                "test_movements": n_test,
                "dense_movements": n_dense,
                "repeats": repeats,
                "session_movements": n_session,
            },
            "recognize": {
                name: {
                    "wall_ms": float(np.median(timings[name])),
                    "cpu_ms": float(np.median(cpu[name])),
                    "wall_ratio": float(np.median(timings[name]) / ours),
                    "cpu_ratio": float(np.median(cpu[name]) / ours_cpu),
                    "passes_own_type": float(passes[name][True]),
                    "passes_other_type": float(passes[name][False]),
                    "passes_per_recognition": per_recognition[name],
                }
                for name in variants
            },
            "dense_grid": {
                "wall_ms": float(np.median(brute)),
                "over_ours": float(np.median(brute) / ours),
                "same_label": float(np.mean([a[0] for a in agreement])),
                "largest_setting_difference_mm": float(1000 * np.max([a[1] for a in agreement])),
            },
            "evaluation_ms": {"step by step": per_evaluation, "compiled": fused, **shares},
            "stream": stream,
            "targets": {
                name: {
                    "ms": value,
                    "clock": clock,
                    "target_ms": TARGETS_MS[name],
                    "met": value <= TARGETS_MS[name],
                }
                for name, (value, clock) in measured.items()
            },
        }
        write_results(args.out, figures, quick=args.quick, packages=("numba",))


if __name__ == "__main__":
    main()
