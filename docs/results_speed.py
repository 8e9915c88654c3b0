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
}
