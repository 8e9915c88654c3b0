"""The tables of the manual's parallel page, made from ``docs/results/parallel.json``.

That file is what ``benchmarks/bench_parallel.py --out`` wrote, recorded with
``python docs/results_tables.py record parallel FILE --command ...``; the
tables are registered in :data:`results_tables.TABLES` under the names below.
"""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
VARIANTS = {
    "serial": "serial",
    "threads": "threads",
    "processes": "processes (`n_jobs=-1`)",
    "cluster": "2-worker cluster",
}
TIMES = "\N{MULTIPLICATION SIGN}"
ARCHIVE = 1_000_000
"""Movements in the archive of the scaling model."""
WORKERS = (1, 2, 8, 64, 512)


def _load() -> dict:
    return json.loads((RESULTS / "parallel.json").read_text())


def _time(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms" if seconds < 1 else f"{seconds:.2f} s"


def _provenance(run: dict) -> str:
    where = run["provenance"]
    quick = " (quick mode: not a full measurement)" if where.get("quick") else ""
    return (
        f"*From `{where['command']}`{quick}, run {where['date'][:10]} on {where['hardware']}; "
        f"medians of {run['repeats']} or more; {where['seconds']:.0f} s; data in "
        f"`docs/results/parallel.json`.*"
    )


def _calls(key: str, with_cpu: bool) -> str:
    run = _load()
    lines = [
        "| movements | " + " | ".join(VARIANTS.values()) + " |",
        "|---|" + "---:|" * len(VARIANTS),
    ]
    for n, figures in run[key].items():
        cells = []
        for variant in VARIANTS:
            f = figures[variant]
            cell = _time(f["seconds"])
            if variant != "serial":
                cell += f" {TIMES}{f['ratio']:.2f}"
            if with_cpu:
                cell += f" ({f['cpu_seconds'] / int(n) * 1e3:.2f} ms)"
            cells.append(cell)
        lines.append(f"| {int(n):,} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n\n" + _provenance(run)


def first_calls() -> str:
    """The first call of a fresh process, each variant and size."""
    return _calls("first_call", with_cpu=False)


def warm_calls() -> str:
    """Warm calls, with the CPU seconds per movement of all processes of the run."""
    return _calls("warm", with_cpu=True)


def other_work() -> str:
    """fit, score_many and ``phmm recognize``: serial against all cores."""
    run = _load()

    def cell(f: dict) -> str:
        return f"{_time(f['seconds'])} {TIMES}{f['ratio']:.2f}"

    recognize = run["phmm_recognize"]
    return "\n".join(
        [
            "| work | serial | `n_jobs=-1` | on the cluster |",
            "|---|---:|---:|---:|",
            f"| `ParametricHMM.fit`, one type, 3x3 exemplars "
            f"| {_time(run['fit']['serial']['seconds'])} | {cell(run['fit']['n_jobs=-1'])} | |",
            f"| `LeftRightHMM.score_many`, {run['score_many_movements']} movements "
            f"| {_time(run['score_many']['serial']['seconds'])} "
            f"| {cell(run['score_many']['n_jobs=-1'])} | |",
            f"| `phmm recognize`, {run['phmm_recognize_movements']:,} movements "
            f"| {_time(recognize['serial']['seconds'])} | {cell(recognize['--jobs -1'])} "
            f"| {cell(recognize['cluster'])} |",
        ]
    )


def targets() -> str:
    """Each speed target beside the ratio measured, and the machine's own ceiling."""
    run = _load()
    lines = ["| target | measured | met |", "|---|---:|---|"]
    for name, t in run["targets"].items():
        met = "yes" if t["met"] else "no"
        lines.append(f"| {name}: ≥ {TIMES}{t['target']} | {TIMES}{t['ratio']:.2f} | {met} |")
    ceiling = run["capacity"]
    return (
        "\n".join(lines)
        + "\n\nThe ceiling of the same run: two independent processes, each recognizing the "
        f"same 400 movements serially, ran {TIMES}{ceiling['two_processes']:.2f} of one alone; "
        f"the emission kernel ran {TIMES}{ceiling['two_threads_kernel']:.2f} in two threads."
    )


def scaling_inputs() -> str:
    """The measured inputs of the scaling model."""
    inputs = _load()["scaling_inputs"]
    return "\n".join(
        [
            "| input | measured |",
            "|---|---:|",
            f"| c, one movement, serially | {inputs['movement_ms']:.2f} ms |",
            f"| o, a task that does nothing, on the cluster "
            f"| {inputs['task_ms']['cluster']:.2f} ms |",
            f"| a chunk that does nothing, local processes "
            f"| {inputs['task_ms']['processes']:.2f} ms |",
            f"| the two models, pickled | {inputs['models_mb']:.2f} MB |",
            f"| s_in, a movement, pickled | {inputs['movement_kb']:.1f} kB |",
            f"| s_out, a recognition, pickled | {inputs['result_kb']:.1f} kB |",
        ]
    )


def scaling() -> str:
    """The throughput the model predicts for N workers, from the measured inputs."""
    inputs = _load()["scaling_inputs"]
    c, o = inputs["movement_ms"] / 1e3, inputs["task_ms"]["cluster"] / 1e3
    lines = [
        "| workers N | movements per task b | throughput T(N) | 10⁶ movements | tasks/s "
        "| bytes/s |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for n in WORKERS:
        b = ARCHIVE // (4 * n)
        rate = n * b / (b * c + o)
        lines.append(
            f"| {n} | {b:,} | {rate:,.0f}/s | {ARCHIVE / rate:,.1f} s | {rate / b:,.1f} "
            f"| {_bytes(rate * inputs['movement_kb'] * 1e3)}/s |"
        )
    return "\n".join(lines)


def _bytes(n: float) -> str:
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n:.0f} B"


TABLES = {
    "parallel-first": first_calls,
    "parallel-warm": warm_calls,
    "parallel-other": other_work,
    "parallel-targets": targets,
    "parallel-inputs": scaling_inputs,
    "parallel-scaling": scaling,
}
