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

* the machine's own ceiling: the same serial batch in one process, and in
  two independent processes at once (what two cores give this work when
  nothing is shared), and the global model's emission kernel in one thread
  and in two (what two cores give the compiled kernels ``fit`` runs in
  threads).

Every parallel result is checked to equal the serial one exactly. The load
average of the machine and the cores each variant got (CPU seconds of this
process and its worker processes per wall second) are printed beside every
figure: on a shared machine the ratios only mean something beside them.
Run: ``.venv/bin/python benchmarks/bench_parallel.py [--quick] [--repeats R] [--out FILE]``;
``--out`` writes every figure as JSON (the manual's tables are made from it).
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
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import parametric_hmm as ph
from _results import write_results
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

LOAD_MODELS = """
import sys, time
import parametric_hmm as ph
from parametric_hmm.datasets import MovementSet
folder, n = sys.argv[1], int(sys.argv[2])
models = {k: ph.load(f"{folder}/{k}.phmm") for k in ("point", "grasp")}
recognizer = ph.MovementRecognizer(models)
movements = list(MovementSet.load(f"{folder}/movements.npz").sequences)[:n]
"""

FIRST_CALL = (
    LOAD_MODELS
    + """
import contextlib
from parametric_hmm.execution.cluster import connect
from parametric_hmm.execution.local import Each, map_chunks
variant = sys.argv[3]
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
)

# One serial batch, started at an agreed wall-clock time so that two copies run at once.
SERIAL_AT = (
    LOAD_MODELS
    + """
recognizer.recognize_many(movements[:5])
time.sleep(max(0.0, float(sys.argv[3]) - time.time()))
start = time.perf_counter()
recognizer.recognize_many(movements)
print(time.perf_counter() - start)
"""
)

VARIANTS = ("serial", "threads", "processes", "cluster")
PEERS = ("numba", "joblib", "distributed")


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
    """Print one line per variant (wall time, throughput, CPU per item, ratio to serial).

    Returns ``{variant: {"seconds", "cpu_seconds", "ratio"}}``, the ratio to the
    first variant.
    """
    serial = next(iter(medians.values()))[0]
    figures = {}
    for name, (seconds, cpu) in medians.items():
        figures[name] = {"seconds": seconds, "cpu_seconds": cpu, "ratio": serial / seconds}
        line = f"  {what:<26} {name:<10} {seconds * 1e3:9.1f} ms"
        if unit_count:
            line += f"  {unit_count / seconds:7.1f} {unit}s/s"
            if cpu:
                line += f"  CPU {cpu / unit_count * 1e3:6.2f} ms"
        line += f"  x{serial / seconds:4.2f}"
        if cpu:
            line += f"  cores used {cpu / seconds:4.2f}"
        print(line + f"  ({_load()})")
    return figures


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


def _python(script, *args):
    done = subprocess.run(
        [sys.executable, "-c", script, *map(str, args)], check=True, capture_output=True, text=True
    )
    return [float(x) for x in done.stdout.split()]


def first_calls(folder, sizes, repeats):
    """Median seconds of the first call of each variant and size, each in a fresh process."""
    times = {(n, v): [] for n in sizes for v in VARIANTS}
    starts = []
    _python(FIRST_CALL, folder, 2, "serial")  # untimed: fills the compiled kernels' disk cache
    for _ in range(repeats):
        for n in sizes:
            for variant in VARIANTS:
                seconds, started = _python(FIRST_CALL, folder, n, variant)
                times[n, variant].append(seconds)
                if variant == "cluster":
                    starts.append(started)
    print(f"\nfirst call of a fresh process (medians of {repeats}; the cluster's start, "
          f"{np.median(starts):.1f} s, not included):")  # fmt: skip
    figures = {}
    for n in sizes:
        medians = {v: (float(np.median(times[n, v])), 0.0) for v in VARIANTS}
        figures[str(n)] = report(f"recognize_many {n}", medians, n)
    return figures, float(np.median(starts))


def capacity(folder, recognizer, movements, repeats):
    """What two cores of this machine give, with nothing shared between the two.

    Processes: one serial batch of 400 movements alone, and two copies at once
    in separate processes (the ratio is 2 x alone / the slower of the two).
    Threads: the global model's emission kernel (the bulk of ``fit``'s E-step)
    on all frames in one thread, and on each half in two threads.
    """
    alone, together = [], []
    for _ in range(repeats):
        alone += _python(SERIAL_AT, folder, 400, time.time() + 4)
        at = time.time() + 6
        runs = [
            subprocess.Popen([sys.executable, "-c", SERIAL_AT, folder, "400", str(at)],
                             stdout=subprocess.PIPE, text=True)
            for _ in range(2)
        ]  # fmt: skip
        together.append(max(float(run.communicate()[0]) for run in runs))
    processes = 2 * float(np.median(alone)) / float(np.median(together))

    from parametric_hmm._core import gaussian

    model = recognizer.models["point"].global_model_
    frames = np.concatenate([ph.resample(X, 100) for X in movements[:200]])
    factors = model._inference_args()[0]
    half = len(frames) // 2
    with ThreadPoolExecutor(2) as pool:
        medians, _ = interleaved(
            {"one thread": lambda: gaussian.log_densities(frames, factors),
             "two threads": lambda: list(pool.map(
                 lambda part: gaussian.log_densities(part, factors),
                 [frames[:half], frames[half:]]))},
            10 * repeats,
        )  # fmt: skip
    threads = medians["one thread"][0] / medians["two threads"][0]
    print(
        f"\nthis machine's two cores: x{processes:4.2f} for two processes of recognition, "
        f"x{threads:4.2f} for the emission kernel in two threads ({_load()})"
    )
    return {"two_processes": processes, "two_threads_kernel": threads}


def warm_calls(recognizer, movements, client, sizes, repeats):
    in_threads = Each(ph.MovementRecognizer.recognize)
    # Start and warm the workers (chunk_size: they are certain to be used).
    recognizer.recognize_many(movements[:400], n_jobs=-1, chunk_size=20)
    recognizer.recognize_many(movements[:400], client=client)
    print(f"\nwarm calls (medians of {repeats} or more, interleaved):")
    figures = {}
    for n in sizes:
        medians, results = interleaved(
            _variants(recognizer, movements[:n], client, in_threads),
            repeats if n >= 1000 else 3 * repeats,
        )
        for name, result in results.items():
            assert same_recognitions(results["serial"], result), name
        figures[str(n)] = report(f"recognize_many {n}", medians, n)
    return figures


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
    parser.add_argument("--out", help="write every figure to this JSON file")
    args = parser.parse_args(argv)
    sizes = SIZES[:2] if args.quick else SIZES
    repeats = 1 if args.quick else args.repeats
    record = {"settings": {"cores": os.cpu_count(), "repeats": repeats, "sizes": list(sizes)}}
    print(f"{os.cpu_count()} cores, {_load()} at the start")

    train = paper_protocol(seed=0)["train"]
    models = {k: ph.ParametricHMM().fit(train.select(label=k)) for k in ("point", "grasp")}
    recognizer = ph.MovementRecognizer(models)
    n_max = max(sizes)
    test = MovementSet.concat([paper_protocol(seed=s)["test"] for s in range(-(-n_max // 280))])
    movements = list(test.sequences)[:n_max]
    record["mean_frames"] = float(np.mean([len(X) for X in movements]))
    print(f"{len(movements)} test movements, {record['mean_frames']:.0f} frames")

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
        record["capacity"] = capacity(folder, recognizer, movements, repeats)
        record["first_call"], record["cluster_start_seconds"] = first_calls(folder, sizes, repeats)

        with connect("local:2") as client:
            client.wait_for_workers(2)
            record["warm"] = warm_calls(recognizer, movements, client, sizes, repeats)

            point = train.select(label="point")
            medians, results = interleaved(
                {"serial": lambda: ph.ParametricHMM().fit(point),
                 "n_jobs=-1": lambda: ph.ParametricHMM(n_jobs=-1).fit(point)},
                3 * repeats,
            )  # fmt: skip
            a, b = results["serial"].exemplar_models_, results["n_jobs=-1"].exemplar_models_
            assert all(np.array_equal(x.covars_, y.covars_) for x, y in zip(a, b, strict=True))
            print("\nParametricHMM.fit of one type (3x3 exemplars):")
            record["fit"] = report("fit", medians, 1, unit="fit")

            model = models["point"].model_at([0.10, 0.25])
            scored = [ph.resample(X, 100) for X in movements[:400]]
            medians, results = interleaved(
                {"serial": lambda: model.score_many(scored),
                 "n_jobs=-1": lambda: model.score_many(scored, n_jobs=-1)},
                5 * repeats,
            )  # fmt: skip
            assert np.array_equal(results["serial"], results["n_jobs=-1"])
            print("\nLeftRightHMM.score_many (threads):")
            record["score_many"] = report("score_many", medians, len(scored))
            record["score_many_movements"] = len(scored)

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
            record["phmm_recognize"] = report("phmm recognize", medians, len(movements))
            record["phmm_recognize_movements"] = len(movements)

            record["scaling_inputs"] = overheads(client, recognizer, movements, repeats)
    ratios = {
        f"{when}, {n} movements, {v}": record[key][n][v]["ratio"]
        for when, key in (("first call", "first_call"), ("warm", "warm"))
        for n in record[key]
        for v in record[key][n]
    }
    ratios["fit"] = record["fit"]["n_jobs=-1"]["ratio"]
    record["targets"] = {
        name: {"target": target, "ratio": ratios[name], "met": bool(ratios[name] >= target)}
        for name, target in TARGETS.items()
        if name in ratios
    }
    print("\ntargets (ratio to serial):")
    for name, target in record["targets"].items():
        mark = "ok" if target["met"] else "MISSED"
        print(f"  {name:<40} x{target['ratio']:4.2f} (target >= {target['target']}) {mark}")
    if args.out:
        print(f"wrote {write_results(args.out, record, quick=args.quick, packages=PEERS)}")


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
    inputs = {
        "movement_ms": medians["serial"][0] / 200 * 1e3,
        "task_ms": {name: medians[name][0] / n_tasks * 1e3 for name in ("cluster", "processes")},
        "models_mb": len(pickle.dumps(recognizer)) / 1e6,
        "movement_kb": float(np.mean([len(pickle.dumps(X)) for X in movements])) / 1e3,
        "result_kb": len(pickle.dumps(recognizer.recognize(movements[0]))) / 1e3,
    }
    print("\nscaling model inputs (medians):")
    print(f"  one movement, serial:          {inputs['movement_ms']:6.2f} ms")
    for name, ms in inputs["task_ms"].items():
        print(f"  a task that does nothing, {name:<10} {ms:6.2f} ms")
    print(f"  the models, pickled:           {inputs['models_mb']:6.2f} MB")
    print(f"  a movement, pickled:           {inputs['movement_kb']:6.1f} kB")
    print(f"  a recognition, pickled:        {inputs['result_kb']:6.1f} kB")
    return inputs


if __name__ == "__main__":
    main()
