"""Parallel speed: n_jobs threads/processes and a 2-worker Dask LocalCluster against one process.

The paper setting: two movement types (point, grasp), 3x3 ParametricHMMs of
20 states and 21-D full covariances trained on the built-in simulator's
paper protocol (seed 0); the test movements of the protocols of seeds
0, 1, 2, ... (280 each, as many as ``--movements`` asks for). Times, in one
run, serial and parallel interleaved so that both see the same load:

* ``LeftRightHMM.score_many`` (threads), ``ParametricHMM.fit`` (threads for
  the exemplar models) and ``MovementRecognizer.recognize_many``
  (processes; and in threads, to show why not): serial and ``n_jobs=-1``,
  medians over repeats, and the ratio;
* ``phmm recognize`` on all the movements (one MovementSet file): one
  process, ``--jobs -1`` and ``--scheduler`` a running 2-worker
  ``LocalCluster``: throughput in movements/s, and the ratio to one process;
* the per-task overhead: a task that does nothing, on the cluster and in the
  local process pool, and what sending the models to the workers costs once
  per call.

Every parallel result is checked to equal the serial one exactly. The load
average of the machine and the cores each variant actually got (CPU seconds
of this process and its worker processes per wall second) are printed with
every figure: on a shared machine the ratios only mean something beside
them (Linux shares the CPU between sessions first, so two workers of one
busy session get no more than its share).
Run: ``.venv/bin/python benchmarks/bench_parallel.py [--quick] [--movements N] [--repeats R]``.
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
from parametric_hmm.execution.cluster import connect, map_chunks_on_cluster
from parametric_hmm.execution.local import Each, map_chunks

TARGETS = {"score_many": 1.6, "recognize_many": 1.6, "phmm recognize on the cluster": 1.5}


def _nothing(shared, chunk):
    return [None] * len(chunk)


def _load():
    return f"load {os.getloadavg()[0]:.1f}"


def tree_cpu_seconds():
    """CPU seconds (user + system) of this process and all its descendants (Linux /proc).

    Counts the worker processes of the local pool (children of the fork
    server) and of the LocalCluster (children of its nannies) alike.
    """
    parents, cpu = {}, {}
    tick = os.sysconf("SC_CLK_TCK")
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    fields = stat.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            parents[int(entry)] = int(fields[1])
            cpu[int(entry)] = (int(fields[11]) + int(fields[12])) / tick
    ours, total = {os.getpid()}, 0.0
    for pid in sorted(parents):
        chain, seen = pid, set()
        while chain not in ours and chain in parents and chain not in seen:
            seen.add(chain)
            chain = parents[chain]
        if chain in ours:
            ours.add(pid)
            total += cpu[pid]
    return total


def interleaved(functions, repeats):
    """Median wall and CPU seconds of each function, run in turn ``repeats`` times.

    Returns ``({name: (wall, cpu)}, {name: last result})``.
    """
    times = {name: [] for name in functions}
    results = {}
    for _ in range(repeats):
        for name, function in functions.items():
            cpu, start = tree_cpu_seconds(), time.perf_counter()
            results[name] = function()
            times[name].append((time.perf_counter() - start, tree_cpu_seconds() - cpu))
    medians = {name: tuple(np.median(values, axis=0)) for name, values in times.items()}
    return medians, results


def report(what, medians, unit_count=None, unit="movement"):
    """One line per variant: wall time, throughput, CPU per item, ratio to serial, cores got.

    CPU per item is the work a variant spends (all its processes); with the
    cores free its speed-up over serial is at most (cores) x (serial CPU per
    item / its CPU per item).
    """
    serial = next(iter(medians.values()))[0]
    for name, (seconds, cpu) in medians.items():
        line = f"  {what:<28} {name:<10} {seconds * 1e3:9.1f} ms"
        if unit_count:
            line += f"  {unit_count / seconds:7.1f} {unit}s/s  CPU {cpu / unit_count * 1e3:7.2f} ms"
        line += f"  x{serial / seconds:4.2f}  cores used {cpu / seconds:4.2f}  ({_load()})"
        print(line)


def same_recognitions(a, b):
    return len(a) == len(b) and all(
        x.label == y.label
        and x.log_likelihoods == y.log_likelihoods
        and x.probabilities == y.probabilities
        and all(np.array_equal(x.settings[k], y.settings[k]) for k in x.settings)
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
    parser.add_argument("--repeats", type=int, default=3, help="repeats of each timing")
    args = parser.parse_args(argv)
    n_movements = 280 if args.quick else args.movements
    repeats = 2 if args.quick else args.repeats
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
    # Threads for comparison: why recognize_many uses processes.
    in_threads = Each(ph.MovementRecognizer.recognize)
    medians, results = interleaved(
        {"serial": lambda: recognizer.recognize_many(subset),
         "n_jobs=-1": lambda: recognizer.recognize_many(subset, n_jobs=-1),
         "threads": lambda: map_chunks(in_threads, subset, shared=recognizer, n_jobs=-1)},
        repeats,
    )  # fmt: skip
    assert same_recognitions(results["serial"], results["n_jobs=-1"])
    assert same_recognitions(results["serial"], results["threads"])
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
            movements, list(test.labels)[:n_movements], test.settings[:n_movements],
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
            for name, (seconds, _) in tasks.items():
                print(f"  {name:<10} {seconds / n_tasks * 1e3:6.2f} ms per task ({_load()})")
            sent, _ = interleaved(
                {"with models": lambda: map_chunks_on_cluster(
                    client, _nothing, [0, 1], shared=recognizer, chunk_size=1),
                 "without": lambda: map_chunks_on_cluster(
                    client, _nothing, [0, 1], chunk_size=1)},
                repeats,
            )  # fmt: skip
            scatter = sent["with models"][0] - sent["without"][0]
            print(f"  sending the models ({len(models)} types) to the workers: "
                  f"{scatter * 1e3:.0f} ms per call")  # fmt: skip
    print("\ntargets: " + ", ".join(f"{k} >= {v}x" for k, v in TARGETS.items()))


if __name__ == "__main__":
    main()
