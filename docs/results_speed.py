"""The speed tables of the manual, made from what ``benchmarks/bench_*.py --out`` writes.

Each function takes the JSON one speed benchmark wrote and returns the lines of
its table; :data:`TABLES` names the results block each fills and the recorded
results it reads (``docs/results/speed-NAME.json``). ``results_tables.py`` adds
the provenance line under the first table of each benchmark and writes them.
"""

from __future__ import annotations

from collections.abc import Callable


def _ms(value: float) -> str:
    """A time with three significant figures (whole numbers from 100 on)."""
    return f"{value:.0f}" if value >= 100 else f"{value:#.3g}"


def _ratio(value: float) -> str:
    return f"{value:.0f}" if value >= 10 else f"{value:.2f}"


def _met(met: bool) -> str:
    return "yes" if met else "**no**"


def hmm(results: dict) -> list[str]:
    """``LeftRightHMM`` against hmmlearn per call, and a fresh process's first score."""
    lines = [
        "| call | parametric-hmm (ms) | hmmlearn (ms) | hmmlearn / ours | target (ms) | met |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for name, row in results["operations"].items():
        lines.append(
            f"| `{name}` | {_ms(row['ours_ms'])} | {_ms(row['peer_ms'])} | "
            f"{_ratio(row['peer_over_ours'])} | {row['target_ms']:g} | {_met(row['met'])} |"
        )
    first = results["first_score"]
    settings = results["settings"]
    repeats = ", ".join(f"{name} {a} / {b}" for name, (a, b) in settings["repeats"].items())
    return [
        *lines,
        "",
        f"Medians of repeated calls (ours / hmmlearn: {repeats}); hmmlearn holds the same "
        f"model as {settings['peer_states']} pseudo-states. A fresh process's "
        f"`import parametric_hmm` and first `score`: {first['warm_s']:.2f} s with numba's "
        f"cache warm (target {first['target_s']:g} s: {_met(first['met'])}), "
        f"{first['cold_s']:.1f} s with an empty cache (every kernel `score` needs compiled).",
    ]


def parametric(results: dict) -> list[str]:
    """``ParametricHMM.fit`` and ``model_at`` + ``synthesize`` against their targets."""
    settings = results["settings"]
    labels = {
        "fit": f"`ParametricHMM.fit`, {settings['n_sequences']} sequences, "
        f"{settings['n_settings']} exemplars",
        "model_at + synthesize": "`model_at` + `synthesize`",
    }
    lines = [
        "| step | median | range | target | median / target | met |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for name, row in results["steps"].items():
        scale, unit = (1.0, "s") if row["target_s"] >= 1 else (1e3, "ms")
        low, high = (scale * v for v in row["range_s"])
        lines.append(
            f"| {labels[name]} | {_ms(scale * row['median_s'])} {unit} | "
            f"{_ms(low)} to {_ms(high)} {unit} | < {scale * row['target_s']:g} {unit} | "
            f"{row['median_s'] / row['target_s']:.2f} | {_met(row['met'])} |"
        )
    return [
        *lines,
        "",
        f"Fit: median of {settings['repeat']} fits after a warm-up one; synthesis: median over "
        f"{settings['synthesis_settings']} random settings of the table region.",
    ]


def synthesis(results: dict) -> list[str]:
    """Every synthesis call, wall and CPU time."""
    lines = ["| call (100 frames, 21-D) | wall (ms) | CPU (ms) | repeats |", "|---|---:|---:|---:|"]
    for name, row in results["cases"].items():
        lines.append(
            f"| {name} | {_ms(row['wall_ms'])} | {_ms(row['cpu_ms'])} | {row['repeats']} |"
        )
    target = results["target"]
    shown = _ms(results["cases"][target["case"]]["cpu_ms"])
    return [
        *lines,
        "",
        f"Target: {target['case']} in at most {target['cpu_ms']:g} ms of CPU time: {shown} ms, "
        f"{'met' if target['met'] else '**not met**'}.",
    ]


def synthesis_ratios(results: dict) -> list[str]:
    """Our synthesis against the spline and the ProMP doing the same work (CPU time)."""
    cases = results["cases"]
    lines = [
        "| ratio of CPU times | ours (ms) | against (ms) | ours / against |",
        "|---|---:|---:|---:|",
    ]
    for label, ratio in results["ratios"].items():
        lines.append(
            f"| {label} | {_ms(cases[ratio['ours']]['cpu_ms'])} | "
            f"{_ms(cases[ratio['against']]['cpu_ms'])} | {ratio['cpu']:.2f} |"
        )
    return lines


def recognition(results: dict) -> list[str]:
    """``recognize`` with each setting search, and the dense grid of the same accuracy."""
    lines = [
        "| setting search | wall (ms) | / default | CPU (ms) | / default | passes, own type | "
        "passes, other type | passes per recognition |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, row in results["recognize"].items():
        lines.append(
            f"| {name} | {_ms(row['wall_ms'])} | {row['wall_ratio']:.2f} | {_ms(row['cpu_ms'])} | "
            f"{row['cpu_ratio']:.2f} | {row['passes_own_type']:.1f} | "
            f"{row['passes_other_type']:.1f} | {row['passes_per_recognition']:.1f} |"
        )
    dense = results["dense_grid"]
    lines.append(
        f"| dense grid, 1 cm then 0.5 mm | {_ms(dense['wall_ms'])} | {_ratio(dense['over_ours'])} "
        "| | | | | |"
    )
    settings = results["settings"]
    return [
        *lines,
        "",
        f"`recognize` of one movement against both types (point, grasp), median over "
        f"{settings['test_movements']} test movements; / default: the time over that of the "
        f"default search (Gauss-Newton with pruning). The dense grid, on "
        f"{settings['dense_movements']} of them, "
        f"gives the same label on {100 * dense['same_label']:.0f} % with settings at most "
        f"{dense['largest_setting_difference_mm']:.2f} mm apart.",
    ]


RECOGNITION_CALLS = {
    "recognize": "`MovementRecognizer.recognize`, 2 types",
    "score": "`LeftRightHMM.score`, 100 frames",
    "update": "`StreamingRecognizer.update`, one frame",
    "current": "`StreamingRecognizer.current()`, one pass per type",
}


def recognition_targets(results: dict) -> list[str]:
    """The recognition calls against their real-time targets."""
    lines = [
        "| call | measured (ms) | clock | target (ms) | measured / target | met |",
        "|---|---:|---|---:|---:|---|",
    ]
    for name, row in results["targets"].items():
        lines.append(
            f"| {RECOGNITION_CALLS[name]} | {_ms(row['ms'])} | {row['clock']} | "
            f"{row['target_ms']:g} | {row['ms'] / row['target_ms']:.2f} | {_met(row['met'])} |"
        )
    stream = results["stream"]
    return [
        *lines,
        "",
        f"Stream: a simulated 60 Hz session of {stream['movements']} movements with 3 cm tracker "
        f"noise; `update` is the median over frames where no movement ends "
        f"({_ms(stream['update_mean_ms'])} ms on average with the recognitions), `current()` "
        f"with full searches takes {_ms(stream['current_ms, full searches'])} ms.",
    ]


def dtw(results: dict) -> list[str]:
    """``evaluation.dtw`` against dtaidistance's C implementation."""
    limit = results["target_ours_over_peer"]
    lines = [
        "| pair | parametric-hmm (ms) | NumPy fallback (ms) | dtaidistance (ms) | "
        f"ours / dtaidistance | met (≤ {limit:g}) |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for name, row in results["cases"].items():
        lines.append(
            f"| {name} | {_ms(row['ours_ms'])} | {_ms(row['numpy_ms'])} | {_ms(row['peer_ms'])} "
            f"| {row['ours_over_peer']:.2f} | {_met(row['met'])} |"
        )
    return lines


PARALLEL_VARIANTS = {
    "serial": "serial",
    "threads": "threads",
    "processes": "processes (`n_jobs=-1`)",
    "cluster": "2-worker cluster",
}
TIMES = "\N{MULTIPLICATION SIGN}"
ARCHIVE = 1_000_000
"""Movements in the archive of the scaling model."""
WORKERS = (1, 2, 8, 64, 512)


def _time(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms" if seconds < 1 else f"{seconds:.2f} s"


def _calls(run: dict, key: str, with_cpu: bool) -> list[str]:
    lines = [
        "| movements | " + " | ".join(PARALLEL_VARIANTS.values()) + " |",
        "|---|" + "---:|" * len(PARALLEL_VARIANTS),
    ]
    for n, figures in run[key].items():
        cells = []
        for variant in PARALLEL_VARIANTS:
            f = figures[variant]
            cell = _time(f["seconds"])
            if variant != "serial":
                cell += f" {TIMES}{f['ratio']:.2f}"
            if with_cpu:
                cell += f" ({f['cpu_seconds'] / int(n) * 1e3:.2f} ms)"
            cells.append(cell)
        lines.append(f"| {int(n):,} | " + " | ".join(cells) + " |")
    return lines


def parallel_first(run: dict) -> list[str]:
    """The first call of a fresh process, each variant and size."""
    return _calls(run, "first_call", with_cpu=False)


def parallel_warm(run: dict) -> list[str]:
    """Warm calls, with the CPU seconds per movement of all processes of the run."""
    return _calls(run, "warm", with_cpu=True)


def parallel_other(run: dict) -> list[str]:
    """fit, score_many and ``phmm recognize``: serial against all cores."""

    def cell(f: dict) -> str:
        return f"{_time(f['seconds'])} {TIMES}{f['ratio']:.2f}"

    recognize = run["phmm_recognize"]
    return [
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


def parallel_targets(run: dict) -> list[str]:
    """Each speed target beside the ratio measured, and the machine's own ceiling."""
    lines = ["| target | measured | met |", "|---|---:|---|"]
    for name, t in run["targets"].items():
        lines.append(
            f"| {name}: ≥ {TIMES}{t['target']} | {TIMES}{t['ratio']:.2f} | {_met(t['met'])} |"
        )
    ceiling = run["capacity"]
    return [
        *lines,
        "",
        "The ceiling of the same run: two independent processes, each recognizing the "
        f"same 400 movements serially, ran {TIMES}{ceiling['two_processes']:.2f} of one alone; "
        f"the emission kernel ran {TIMES}{ceiling['two_threads_kernel']:.2f} in two threads.",
    ]


def parallel_inputs(run: dict) -> list[str]:
    """The measured inputs of the scaling model."""
    inputs = run["scaling_inputs"]
    return [
        "| input | measured |",
        "|---|---:|",
        f"| c, one movement, serially | {inputs['movement_ms']:.2f} ms |",
        f"| o, a task that does nothing, on the cluster | {inputs['task_ms']['cluster']:.2f} ms |",
        f"| a chunk that does nothing, local processes | {inputs['task_ms']['processes']:.2f} ms |",
        f"| the two models, pickled | {inputs['models_mb']:.2f} MB |",
        f"| s_in, a movement, pickled | {inputs['movement_kb']:.1f} kB |",
        f"| s_out, a recognition, pickled | {inputs['result_kb']:.1f} kB |",
    ]


def parallel_scaling(run: dict) -> list[str]:
    """The throughput the model predicts for N workers, from the measured inputs."""
    inputs = run["scaling_inputs"]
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
    return lines


def _bytes(n: float) -> str:
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n:.0f} B"


# Block name: (the recorded results it reads, its table). The block named like its
# results is the benchmark's first table, the one the provenance line follows.
TABLES: dict[str, tuple[str, Callable[[dict], list[str]]]] = {
    "speed-hmm": ("speed-hmm", hmm),
    "speed-parametric": ("speed-parametric", parametric),
    "speed-synthesis": ("speed-synthesis", synthesis),
    "speed-synthesis-ratios": ("speed-synthesis", synthesis_ratios),
    "speed-recognition": ("speed-recognition", recognition),
    "speed-recognition-targets": ("speed-recognition", recognition_targets),
    "speed-dtw": ("speed-dtw", dtw),
    "speed-parallel": ("speed-parallel", parallel_first),
    "parallel-warm": ("speed-parallel", parallel_warm),
    "parallel-other": ("speed-parallel", parallel_other),
    "parallel-targets": ("speed-parallel", parallel_targets),
    "parallel-inputs": ("speed-parallel", parallel_inputs),
    "parallel-scaling": ("speed-parallel", parallel_scaling),
}
