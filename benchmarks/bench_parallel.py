"""Parallel speed: n_jobs threads/processes and a 2-worker Dask LocalCluster against one process.

The paper setting: two movement types (point, grasp), 3x3 ParametricHMMs of
20 states and 21-D full covariances trained on the built-in simulator's
paper protocol (seed 0); the test movements of the protocols of seeds
0, 1, 2, ... (280 each, as many as ``--movements`` asks for). Times, in one
run, serial and parallel interleaved so that both see the same load:

* ``LeftRightHMM.score_many`` (threads), ``ParametricHMM.fit`` (threads for
  the exemplar models) and ``MovementRecognizer.recognize_many``
  (processes): serial and ``n_jobs=-1``, medians over repeats, and the ratio;
* ``phmm recognize`` on all the movements (one MovementSet file): one
  process, ``--jobs -1`` and ``--scheduler`` a running 2-worker
  ``LocalCluster``: throughput in movements/s, and the ratio to one process;
* the per-task overhead: a task that does nothing, on the cluster and in the
  local process pool, and what sending the models to the workers costs once
  per call.

Every parallel result is checked to equal the serial one exactly. The load
average of the machine is printed with every figure: on a shared machine the
ratios only mean something beside it.
Run: ``.venv/bin/python benchmarks/bench_parallel.py [--quick] [--movements N]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
import time

import numpy as np

import parametric_hmm as ph
from parametric_hmm.cli import main as phmm
from parametric_hmm.datasets import MovementSet, paper_protocol
from parametric_hmm.distributed import connect, map_chunks_on_cluster
from parametric_hmm.parallel import map_chunks

TARGETS = {"score_many": 1.6, "recognize_many": 1.6, "phmm recognize on the cluster": 1.5}


def _nothing(shared, chunk):
    return [None] * len(chunk)


def _load():
    return f"load {os.getloadavg()[0]:.1f}"


def interleaved(functions, repeats):
    """Median seconds of each function, run in turn ``repeats`` times; and their last results."""
    times = {name: [] for name in functions}
    results = {}
    for _ in range(repeats):
        for name, function in functions.items():
            start = time.perf_counter()
            results[name] = function()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(values)) for name, values in times.items()}, results


def report(what, medians, unit_count=None, unit="movement"):
    serial = medians["serial"]
    for name, seconds in medians.items():
        line = f"  {what:<28} {name:<10} {seconds * 1e3:9.1f} ms"
        if unit_count:
            line += f"  {unit_count / seconds:7.1f} {unit}s/s"
        line += f"  x{serial / seconds:4.2f}  ({_load()})"
        print(line)


def same_recognitions(a, b):
    return len(a) == len(b) and all(
        x.label == y.label
        and x.log_likelihoods == y.log_likelihoods
        and x.probabilities == y.probabilities
        and all(np.array_equal(x.parameters[k], y.parameters[k]) for k in x.parameters)
        for x, y in zip(a, b, strict=True)
    )


def quiet_phmm(argv):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = phmm(argv)
    if code != 0:
        raise RuntimeError(f"phmm {' '.join(argv)} failed with exit code {code}")
    return out.getvalue()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer movements and repeats")
    parser.add_argument("--movements", type=int, default=1120, help="movements for phmm recognize")
    args = parser.parse_args(argv)
    n_movements = 280 if args.quick else args.movements
    repeats = 2 if args.quick else 3
    print(f"{os.cpu_count()} cores, {_load()} at the start")

    train = paper_protocol(seed=0)["train"]
    models = {k: ph.ParametricHMM().fit(train.select(label=k)) for k in ("point", "grasp")}
    recognizer = ph.MovementRecognizer(models)
    tests = [paper_protocol(seed=s)["test"] for s in range(-(-n_movements // 280))]
    test = MovementSet.concat(tests)
    movements = list(test.sequences)[:n_movements]
    print(f"{len(movements)} test movements, {np.mean([len(X) for X in movements]):.0f} frames")

    print("\nn_jobs=-1 against serial (medians over repeats):")
    model = models["point"].model_at([0.10, 0.25])
    scored = [ph.resample(X, 100) for X in movements]
    medians, results = interleaved(
        {"serial": lambda: model.score_many(scored),
         "n_jobs=-1": lambda: model.score_many(scored, n_jobs=-1)},
        5 * repeats,
    )  # fmt: skip
    assert np.array_equal(results["serial"], results["n_jobs=-1"])
    report("score_many (threads)", medians, len(scored))

    subset = movements[: 60 if args.quick else 200]
    recognizer.recognize_many(subset[:8], n_jobs=-1)  # start the worker processes
    medians, results = interleaved(
        {"serial": lambda: recognizer.recognize_many(subset),
         "n_jobs=-1": lambda: recognizer.recognize_many(subset, n_jobs=-1)},
        repeats,
    )  # fmt: skip
    assert same_recognitions(results["serial"], results["n_jobs=-1"])
    report("recognize_many (processes)", medians, len(subset))

    point = train.select(label="point")
    medians, results = interleaved(
        {"serial": lambda: ph.ParametricHMM().fit(point),
         "n_jobs=-1": lambda: ph.ParametricHMM().fit(point, n_jobs=-1)},
        repeats,
    )  # fmt: skip
    a, b = results["serial"].exemplar_models_, results["n_jobs=-1"].exemplar_models_
    assert all(np.array_equal(x.covars_, y.covars_) for x, y in zip(a, b, strict=True))
    report("fit (exemplar threads)", medians, 1, unit="fit")

    with tempfile.TemporaryDirectory() as folder:
        files = []
        for kind, model in models.items():
            files.append(os.path.join(folder, f"{kind}.phmm"))
            ph.save(model, files[-1])
        data = os.path.join(folder, "movements.npz")
        MovementSet(
            movements, list(test.labels)[:n_movements], test.parameters[:n_movements],
            60.0, point_names=test.point_names,
        ).save(data)  # fmt: skip
        command = ["recognize", *files, data, "--json", "--no-progress"]
        start = time.perf_counter()
        with connect("local:2") as client:
            client.wait_for_workers(2)
            print(f"\nLocalCluster of 2 worker processes started in "
                  f"{time.perf_counter() - start:.1f} s ({_load()})")  # fmt: skip
            address = client.scheduler.address
            recognizer.recognize_many(movements[:8], client=client)  # workers import the library
            print(f"\nphmm recognize on {len(movements)} movements:")
            medians, outputs = interleaved(
                {"serial": lambda: quiet_phmm(command),
                 "--jobs -1": lambda: quiet_phmm([*command, "--jobs", "-1"]),
                 "cluster": lambda: quiet_phmm([*command, "--scheduler", address])},
                repeats,
            )  # fmt: skip
            assert outputs["serial"] == outputs["--jobs -1"] == outputs["cluster"]
            report("phmm recognize", medians, len(movements))

            print("\nper-task overhead (a task that does nothing), medians over repeats:")
            n_tasks = 200
            tasks, _ = interleaved(
                {"cluster": lambda: map_chunks_on_cluster(
                    client, _nothing, range(n_tasks), chunk_size=1),
                 "processes": lambda: map_chunks(
                    _nothing, range(n_tasks), n_jobs=2, prefer="processes", chunk_size=1)},
                repeats,
            )  # fmt: skip
            for name, seconds in tasks.items():
                print(f"  {name:<10} {seconds / n_tasks * 1e3:6.2f} ms per task ({_load()})")
            sent, _ = interleaved(
                {"with models": lambda: map_chunks_on_cluster(
                    client, _nothing, [0, 1], shared=recognizer, chunk_size=1),
                 "without": lambda: map_chunks_on_cluster(
                    client, _nothing, [0, 1], chunk_size=1)},
                repeats,
            )  # fmt: skip
            print(f"  sending the models ({len(models)} types) to the workers: "
                  f"{(sent['with models'] - sent['without']) * 1e3:.0f} ms per call")  # fmt: skip
    print("\ntargets: " + ", ".join(f"{k} >= {v}x" for k, v in TARGETS.items()))


if __name__ == "__main__":
    main()
