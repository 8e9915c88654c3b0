"""Recognition speed: our gradient search against a dense grid search, and streaming cost.

The paper setting: two movement types (point, grasp), each a 3x3 ParametricHMM
with 20 states, durations 4..6, 21-D full covariances, trained on the built-in
simulator's paper protocol. Times

* ``recognize`` of one test movement against both types (hierarchical
  gradient search of the setting for each type, then classification);
* the obvious brute force of the same accuracy: for each type, the
  log-likelihood on a 1 cm raster of the extended table region, then on a
  0.5 mm raster of +-1 cm around its best point, keeping the best;
* ``StreamingRecognizer.update`` per frame over a simulated 60 Hz session of
  movements with 3 cm tracker noise (including the recognitions at the ends
  of movements).

Medians over repeats, ours and the brute force in the same run, and the
speed-up. Run: ``.venv/bin/python benchmarks/bench_recognition.py [--quick]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import parametric_hmm as ph
from parametric_hmm.datasets import paper_protocol
from parametric_hmm.datasets.session import simulate_session
from parametric_hmm.experiments.training import fit_per_type

TARGETS_MS = {"recognize": 20.0, "stream update": 1.0}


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


def median_ms(function, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer movements and repeats")
    args = parser.parse_args(argv)
    n_test, n_dense, repeats = (6, 2, 3) if args.quick else (40, 6, 5)

    data = paper_protocol(seed=0)
    models = fit_per_type(data["train"], ("point", "grasp"))
    recognizer = ph.MovementRecognizer(models)
    test = data["test"]
    picks = np.linspace(0, len(test) - 1, n_test).astype(int)
    recognizer.recognize(test.sequences[0])  # compile and warm up

    ours = [median_ms(lambda X=test.sequences[k]: recognizer.recognize(X), repeats) for k in picks]
    print(
        f"recognize, 2 types x 3x3 PHMM (20 states, 21-D full): median {np.median(ours):.2f} ms "
        f"over {n_test} test movements (target {TARGETS_MS['recognize']:.0f} ms)"
    )

    region = [(-0.25 - 0.04, 0.55 + 0.04), (0.10 - 0.015, 0.40 + 0.015)]
    brute, agreement = [], []
    for k in picks[:: max(1, len(picks) // n_dense)][:n_dense]:
        X = test.sequences[k]
        start = time.perf_counter()
        dense = {kind: dense_search(model, X, region) for kind, model in models.items()}
        brute.append(1e3 * (time.perf_counter() - start))
        result = recognizer.recognize(X)
        best = max(dense, key=lambda kind: dense[kind][1])
        agreement.append(
            (best == result.label, np.linalg.norm(dense[best][0] - result.parameters[best]))
        )
    print(
        f"dense grid search of the same accuracy (1 cm, then 0.5 mm): median "
        f"{np.median(brute):.0f} ms per movement; "
        f"speed-up {np.median(brute) / np.median(ours):.0f}x"
    )
    same_label = np.mean([a for a, _ in agreement])
    distance = np.max([d for _, d in agreement])
    print(
        f"  agreement: same label {100 * same_label:.0f} %, largest setting difference "
        f"{1000 * distance:.2f} mm"
    )

    session = simulate_session(8 if args.quick else 30, tracker_noise=0.03, seed=1)
    online = ph.StreamingRecognizer(
        ph.MovementRecognizer(models, observation_noise=0.03), rate=session.rate
    )
    start = time.perf_counter()
    events = online.feed(session.frames)
    per_frame = 1e3 * (time.perf_counter() - start) / len(session.frames)
    print(
        f"stream update: {per_frame:.3f} ms per frame on average over {len(session.frames)} "
        f"frames at {session.rate:.0f} Hz ({len(events)} events for {len(session.movements)} "
        f"movements; target {TARGETS_MS['stream update']:.0f} ms)"
    )


if __name__ == "__main__":
    main()
