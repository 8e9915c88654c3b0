"""Parallel speed: serial, threads, processes and a 2-worker LocalCluster; first and warm calls.

The paper setting: two movement types (point, grasp), 3x3 ParametricHMMs of
20 states and 21-D full covariances trained on the built-in simulator's
paper protocol (seed 0); the test movements of the protocols of seeds
0, 1, 2, ... (280 each, as many as the largest size asks for). In one run:

* ``recognize_many`` of 60, 200 and 2,000 movements: serial, in threads
  (``map_chunks(prefer="threads")``, to show why not), in processes
  (``n_jobs=-1``) and on a 2-worker ``LocalCluster`` (``client=``);
  - **first call**: each in a fresh Python process, timed from the call
    (the process has imported the library and loaded the models; for the
    cluster, the cluster has started, its start is reported beside);
  - **warm calls**: in this process, after one call of each kind, medians
    over repeats, the variants interleaved so that they see the same load;
* ``ParametricHMM.fit`` of one type (3x3 exemplars) and
  ``LeftRightHMM.score_many``: serial and ``n_jobs=-1``;
* ``phmm recognize`` of all the movements: one process, ``--jobs -1`` and
  ``--scheduler`` the running cluster;
* what the scaling model of docs/parallel.md needs: the per-movement cost,
  the per-task overhead of the cluster and of the local processes (a task
  that does nothing), the bytes of the models and of a movement.

Every parallel result is checked to equal the serial one exactly. The load
average of the machine and the cores each variant got (CPU seconds of this
process and its worker processes per wall second) are printed beside every
figure: on a shared machine the ratios only mean something beside them.
Run: ``.venv/bin/python benchmarks/bench_parallel.py [--quick] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import pickle
import subprocess
import sys
import tempfile
import time

import numpy as np

import parametric_hmm as ph
from parametric_hmm.cli import main as phmm
from parametric_hmm.datasets import MovementSet, paper_protocol
from parametric_hmm.execution.cluster import connect, map_chunks_on_cluster
from parametric_hmm.execution.local import Each, map_chunks

SIZES = (60, 200, 2000)
TARGETS = {
    "first call, 200 movements, processes": 1.0,
    "first call, 2000 movements, processes": 1.4,
    "warm, 60 movements, processes": 1.5,
    "warm, 200 movements, processes": 1.8,
    "warm, 2000 movements, processes": 1.8,
    "warm, 2000 movements, cluster": 1.6,
    "fit": 1.5,
}

FIRST_CALL = """
import contextlib, sys, time
import parametric_hmm as ph
from parametric_hmm.datasets import MovementSet
from parametric_hmm.execution.cluster import connect
from parametric_hmm.execution.local import Each, map_chunks
folder, n, variant = sys.argv[1], int(sys.argv[2]), sys.argv[3]
models = {k: ph.load(f"{folder}/{k}.phmm") for k in ("point", "grasp")}
recognizer = ph.MovementRecognizer(models)
movements = list(MovementSet.load(f"{folder}/movements.npz").sequences)[:n]
start = time.perf_counter()
with connect("local:2") if variant == "cluster" else contextlib.nullcontext() as c:
    if variant == "cluster":
        c.wait_for_workers(2)
    started = time.perf_counter() - start
    start = time.perf_counter()
    if variant == "threads":
        map_chunks(Each(ph.MovementRecognizer.recognize), movements, shared=recognizer, n_jobs=-1)
    else:
        where = {"serial": {}, "processes": {"n_jobs": -1}, "cluster": {"client": c}}[variant]
        recognizer.recognize_many(movements, **where)
    print(time.perf_counter() - start, started)
"""

VARIANTS = ("serial", "threads", "processes", "cluster")


def _nothing(shared, chunk):
    return [None] * len(chunk)


def _load():
    return f"load {os.getloadavg()[0]:.1f}"


def tree_cpu_seconds():
    """CPU seconds (user + system) of this process and all its descendants (Linux /proc).

    Counts the local worker processes and those of the LocalCluster (children
    of its nannies) alike.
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

    Returns ``{variant: ratio to the first variant}``.
    """
    serial = next(iter(medians.values()))[0]
    ratios = {}
    for name, (seconds, cpu) in medians.items():
        ratios[name] = serial / seconds
        line = f"  {what:<26} {name:<10} {seconds * 1e3:9.1f} ms"
        if unit_count:
            line += f"  {unit_count / seconds:7.1f} {unit}s/s"
            if cpu:
                line += f"  CPU {cpu / unit_count * 1e3:6.2f} ms"
        line += f"  x{ratios[name]:4.2f}"
        if cpu:
            line += f"  cores used {cpu / seconds:4.2f}"
        print(line + f"  ({_load()})")
    return ratios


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


def first_calls(folder, sizes, repeats):
    """Median seconds of the first call of each variant and size, each in a fresh process."""
    times = {(n, v): [] for n in sizes for v in VARIANTS}
    starts = []
    # Once, untimed: the compiled kernels' disk cache is filled before any timing.
    subprocess.run(
        [sys.executable, "-c", FIRST_CALL, folder, "2", "serial"], check=True, capture_output=True
    )
    for _ in range(repeats):
        for n in sizes:
            for variant in VARIANTS:
                out = subprocess.run(
                    [sys.executable, "-c", FIRST_CALL, folder, str(n), variant],
                    check=True, capture_output=True, text=True,
                ).stdout.split()  # fmt: skip
                times[n, variant].append(float(out[0]))
                if variant == "cluster":
                    starts.append(float(out[1]))
    print(f"\nfirst call of a fresh process (medians of {repeats}; the cluster's start, "
          f"{np.median(starts):.1f} s, not included):")  # fmt: skip
    ratios = {}
    for n in sizes:
        medians = {v: (float(np.median(times[n, v])), 0.0) for v in VARIANTS}
        for v, r in report(f"recognize_many {n}", medians, n).items():
            ratios[f"first call, {n} movements, {v}"] = r
    return ratios


def warm_calls(recognizer, movements, client, sizes, repeats):
    in_threads = Each(ph.MovementRecognizer.recognize)
    for kind in ({"n_jobs": -1}, {"client": client}):
        recognizer.recognize_many(movements[:400], **kind)  # start and warm the workers
    print(f"\nwarm calls (medians of {repeats} or more, interleaved):")
    ratios = {}
    for n in sizes:
        medians, results = interleaved(
            _variants(recognizer, movements[:n], client, in_threads),
            repeats if n >= 1000 else 3 * repeats,
        )
        for name, result in results.items():
            assert same_recognitions(results["serial"], result), name
        for v, r in report(f"recognize_many {n}", medians, n).items():
            ratios[f"warm, {n} movements, {v}"] = r
    return ratios


def _variants(recognizer, subset, client, in_threads):
    return {
        "serial": lambda: recognizer.recognize_many(subset),
        "threads": lambda: map_chunks(in_threads, subset, shared=recognizer, n_jobs=-1),
        "processes": lambda: recognizer.recognize_many(subset, n_jobs=-1),
        "cluster": lambda: recognizer.recognize_many(subset, client=client),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="sizes 60 and 200, fewer repeats")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of each timing")
    args = parser.parse_args(argv)
    sizes = SIZES[:2] if args.quick else SIZES
    repeats = 1 if args.quick else args.repeats
    print(f"{os.cpu_count()} cores, {_load()} at the start")

    train = paper_protocol(seed=0)["train"]
    models = {k: ph.ParametricHMM().fit(train.select(label=k)) for k in ("point", "grasp")}
    recognizer = ph.MovementRecognizer(models)
    n_max = max(sizes)
    test = MovementSet.concat([paper_protocol(seed=s)["test"] for s in range(-(-n_max // 280))])
    movements = list(test.sequences)[:n_max]
    print(f"{len(movements)} test movements, {np.mean([len(X) for X in movements]):.0f} frames")

    ratios = {}
    with tempfile.TemporaryDirectory() as folder:
        files = []
        for kind, model in models.items():
            files.append(os.path.join(folder, f"{kind}.phmm"))
            ph.save(model, files[-1])
        data = os.path.join(folder, "movements.npz")
        MovementSet(
            movements, list(test.labels)[:n_max], test.settings[:n_max], 60.0,
            point_names=test.point_names,
        ).save(data)  # fmt: skip
        ratios |= first_calls(folder, sizes, repeats)

        with connect("local:2") as client:
            client.wait_for_workers(2)
            ratios |= warm_calls(recognizer, movements, client, sizes, repeats)

            point = train.select(label="point")
            medians, results = interleaved(
                {"serial": lambda: ph.ParametricHMM().fit(point),
                 "n_jobs=-1": lambda: ph.ParametricHMM().fit(point, n_jobs=-1)},
                3 * repeats,
            )  # fmt: skip
            a, b = results["serial"].exemplar_models_, results["n_jobs=-1"].exemplar_models_
            assert all(np.array_equal(x.covars_, y.covars_) for x, y in zip(a, b, strict=True))
            print("\nParametricHMM.fit of one type (3x3 exemplars):")
            ratios["fit"] = report("fit", medians, 1, unit="fit")["n_jobs=-1"]

            model = models["point"].model_at([0.10, 0.25])
            scored = [ph.resample(X, 100) for X in movements[:400]]
            medians, results = interleaved(
                {"serial": lambda: model.score_many(scored),
                 "n_jobs=-1": lambda: model.score_many(scored, n_jobs=-1)},
                5 * repeats,
            )  # fmt: skip
            assert np.array_equal(results["serial"], results["n_jobs=-1"])
            print("\nLeftRightHMM.score_many (threads):")
            report("score_many", medians, len(scored))

            command = ["recognize", *files, data, "--json", "--no-progress"]
            medians, outputs = interleaved(
                {"serial": lambda: quiet_phmm(command),
                 "--jobs -1": lambda: quiet_phmm([*command, "--jobs", "-1"]),
                 "cluster": lambda: quiet_phmm(
                     [*command, "--scheduler", client.scheduler.address])},
                repeats,
            )  # fmt: skip
            assert outputs["serial"] == outputs["--jobs -1"] == outputs["cluster"]
            print(f"\nphmm recognize of {len(movements)} movements:")
            report("phmm recognize", medians, len(movements))

            overheads(client, recognizer, movements, repeats)
    print("\ntargets (ratio to serial):")
    for name, target in TARGETS.items():
        if name in ratios:
            mark = "ok" if ratios[name] >= target else "MISSED"
            print(f"  {name:<40} x{ratios[name]:4.2f} (target >= {target}) {mark}")


def overheads(client, recognizer, movements, repeats):
    """The inputs of the scaling model: costs per movement and per task, and bytes."""
    n_tasks = 200
    medians, _ = interleaved(
        {"serial": lambda: recognizer.recognize_many(movements[:200]),
         "cluster": lambda: map_chunks_on_cluster(client, _nothing, range(n_tasks), chunk_size=1),
         "processes": lambda: map_chunks(
            _nothing, range(n_tasks), n_jobs=2, prefer="processes", chunk_size=1)},
        repeats,
    )  # fmt: skip
    print("\nscaling model inputs (medians):")
    print(f"  one movement, serial:          {medians['serial'][0] / 200 * 1e3:6.2f} ms")
    for name in ("cluster", "processes"):
        print(f"  a task that does nothing, {name:<10} {medians[name][0] / n_tasks * 1e3:6.2f} ms")
    print(f"  the models, pickled:           {len(pickle.dumps(recognizer)) / 1e6:6.2f} MB")
    sizes = [len(pickle.dumps(X)) for X in movements]
    print(f"  a movement, pickled:           {np.mean(sizes) / 1e3:6.1f} kB")
    result = pickle.dumps(recognizer.recognize(movements[0]))
    print(f"  a recognition, pickled:        {len(result) / 1e3:6.1f} kB")


if __name__ == "__main__":
    main()
