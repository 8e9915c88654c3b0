"""The results as a summary table, ``report.md``, figures and JSON."""

from __future__ import annotations

import inspect
import json
import platform
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np

from parametric_hmm import ParametricHMM
from parametric_hmm.experiments.paper.protocol import MODELS, PAPER
from parametric_hmm.experiments.paper.raster import Raster, inner_mask


class SummaryRow(NamedTuple):
    """One line of the summary table: a number of the paper beside ours."""

    quantity: str
    paper: str
    ours: float
    unit: str


def _noise_effect(rows, below_cm):
    """The worst noise level below ``below_cm`` for classification and for position error.

    Returns
    -------
    drop : float
        Largest loss of classification rate against sigma = 0, percentage points.
    drop_p : float
        McNemar p-value at that level.
    growth : float
        Largest growth of the mean position error against sigma = 0, cm.
    growth_p : float
        Wilcoxon p-value at that level.
    """
    base = rows[0]
    tested = [row for row in rows[1:] if row["sigma_cm"] < below_cm]
    if not tested:
        return 0.0, 1.0, 0.0, 1.0
    dropped = max(tested, key=lambda row: base["classification_rate"] - row["classification_rate"])
    grown = max(tested, key=lambda row: row["position_error_cm"])
    return (
        100.0 * (base["classification_rate"] - dropped["classification_rate"]),
        dropped["mcnemar_p"],
        grown["position_error_cm"] - base["position_error_cm"],
        grown["wilcoxon_p"],
    )


def summary_rows(results: Mapping) -> list[SummaryRow]:
    """The paper's numbers (docs/design.md §1.6) beside ours, from a results dict.

    Parameters
    ----------
    results : mapping
        As returned by :func:`run_reproduction` (``grids``, ``synthesis``,
        ``recognition`` and ``noise`` entries).
    """
    names = results["grids"]
    rows = []
    for name in ("full", "corners"):
        for kind, values in results["synthesis"][name].items():
            paper = f"≈ {PAPER['synthesis_inner_cm']:g}" if name == "full" else "—"
            rows.append(
                SummaryRow(
                    f"synthesis error, inner region, {names[name]}, {kind}",
                    paper,
                    values["inner_cm"],
                    "cm",
                )
            )
    for name in ("full", "corners"):
        for kind, values in results["synthesis"][name].items():
            rows.append(
                SummaryRow(
                    f"synthesis error, all positions, {names[name]}, {kind}",
                    "larger at the border",
                    values["all_cm"],
                    "cm",
                )
            )
    for name in ("corners", "full"):
        recognition = results["recognition"][name]
        rows.append(
            SummaryRow(
                f"classification rate, {names[name]}",
                f"{100 * PAPER['classification'][name]:g}",
                100.0 * recognition["classification_rate"],
                "%",
            )
        )
        rows.append(
            SummaryRow(
                f"position error (true type), {names[name]}",
                f"≈ {PAPER['position_error_cm']:g}",
                recognition["position_error_cm"],
                "cm",
            )
        )
    below = PAPER["noise_free_below_cm"]
    drop, drop_p, growth, growth_p = _noise_effect(results["noise"], below)
    full = names["full"]
    rows += [
        SummaryRow(
            f"noise sigma < {below:g} cm: largest classification drop, {full}",
            "not significant",
            drop,
            "points",
        ),
        SummaryRow("  McNemar p of that drop", "not significant", drop_p, ""),
        SummaryRow(
            f"noise sigma < {below:g} cm: largest position error growth, {full}",
            "not significant",
            growth,
            "cm",
        ),
        SummaryRow("  Wilcoxon p of that growth", "not significant", growth_p, ""),
    ]
    return rows


def format_summary(results: Mapping) -> str:
    """The summary table as plain text for a terminal."""
    rows = summary_rows(results)
    width = max(len(row.quantity) for row in rows)
    paper_width = max(len("paper"), *(len(row.paper) for row in rows))
    lines = [
        f"{'quantity':<{width}}  {'paper':>{paper_width}}  ours",
        "-" * (width + paper_width + 16),
    ]
    lines += [
        f"{row.quantity:<{width}}  {row.paper:>{paper_width}}  {row.ours:8.3g} {row.unit}"
        for row in rows
    ]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------


FIGURES = {
    "synthesis_error": "synthesis_error.png",
    "recognition_error": "recognition_error.png",
    "loglik_surface": "loglik_surface.png",
    "noise": "noise.png",
    "movements": "movements.png",
}
"""File name of every figure in the output folder."""


def markdown_report(results: Mapping) -> str:
    """``report.md``: the summary table, details, timings and the figures."""
    names = results["grids"]
    protocol = results["protocol"]
    lines = [
        "# Reproduction of Herzog, Krüger & Grest (BMVC 2008), section 5",
        "",
        f"Data: {results['data']['source']}; {results['data']['n_train']} training and "
        f"{results['data']['n_test']} test movements; seed {results['seed']}; "
        f"{results['mode']} protocol.",
        "",
        "| quantity | paper | ours |",
        "|---|---:|---:|",
    ]
    lines += [
        f"| {r.quantity} | {r.paper} | {r.ours:.3g} {r.unit} |" for r in summary_rows(results)
    ]
    lines += [
        "",
        "## Synthesis",
        "",
        "Error of eq. 3 per test position (cm): the synthesis at the true position "
        "against the 80-state HMM average of that position's test repetitions, "
        "first and last 10 % of the reference ignored. Inner region: the test "
        "positions not on the raster's border.",
        "",
        f"![synthesis error]({FIGURES['synthesis_error']})",
        "",
        f"![synthesized vs recorded]({FIGURES['movements']})",
        "",
        "## Recognition",
        "",
    ]
    for name in ("full", "corners"):
        r = results["recognition"][name]
        matrix = r["confusion"]
        lines += [
            f"**{names[name]} PHMM**: classification {100 * r['classification_rate']:.1f} %, "
            f"position error of the true type's estimate {r['position_error_cm']:.2f} cm "
            f"(median {r['position_error_median_cm']:.2f}, inner region "
            f"{r['position_error_inner_cm']:.2f}), of the recognized type's estimate "
            f"{r['recognized_position_error_cm']:.2f} cm; "
            f"{r['recognition_ms_median']:.0f} ms per movement (median).",
            "",
            "| true \\ recognized | " + " | ".join(matrix["labels"]) + " |",
            "|---|" + "---:|" * len(matrix["labels"]),
        ]
        lines += [
            f"| {label} | " + " | ".join(str(int(v)) for v in row) + " |"
            for label, row in zip(matrix["labels"], matrix["matrix"], strict=True)
            if label != "None"
        ]
        lines.append("")
    lines += [
        f"![recognition error]({FIGURES['recognition_error']})",
        "",
        f"![log-likelihood surface]({FIGURES['loglik_surface']})",
        "",
        "## Noise",
        "",
        "| sigma (cm) | classification | McNemar p vs sigma = 0 | position error (cm) "
        "| Wilcoxon p vs sigma = 0 |",
        "|---:|---:|---:|---:|---:|",
    ]
    lines += [
        f"| {row['sigma_cm']:g} | {100 * row['classification_rate']:.1f} % | "
        f"{row['mcnemar_p']:.3g} | {row['position_error_cm']:.2f} | {row['wilcoxon_p']:.3g} |"
        for row in results["noise"]
    ]
    lines += ["", f"![noise]({FIGURES['noise']})", "", "## Timings", ""]
    timings = results["timings"]
    for name in ("full", "corners"):
        for kind, seconds in timings["train_s"][name].items():
            lines.append(f"- training {names[name]} {kind}: {seconds:.1f} s")
    lines += [f"- {stage}: {seconds:.1f} s" for stage, seconds in timings["stages_s"].items()]
    lines += ["", "## Protocol", "", "```json", json.dumps(protocol, indent=2), "```", ""]
    if results["warnings"]:
        lines += ["## Warnings", ""]
        lines += [f"- {w['stage']}: {w['message']}" for w in results["warnings"]]
        lines.append("")
    return "\n".join(lines)


def _jsonable(value):
    """Arrays to lists, NaN to None, numpy scalars to Python numbers."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _versions() -> dict:
    import scipy

    import parametric_hmm

    versions = {
        "parametric_hmm": parametric_hmm.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        "machine": platform.platform(),
    }
    try:
        import numba

        versions["numba"] = numba.__version__
    except ImportError:
        versions["numba"] = None
    return versions


def _hyperparameters(model: ParametricHMM) -> dict:
    names = list(inspect.signature(ParametricHMM.__init__).parameters)[1:]
    return {name: getattr(model, name) for name in names}


def _write_figures(out: Path, results, raster: Raster, surface, movements) -> None:
    """Every figure of :data:`FIGURES` as PNG in ``out``."""
    from parametric_hmm import plots

    names = results["grids"]
    per_model = {
        "synthesis_error": {name: results["synthesis"][name] for name in MODELS},
        "recognition_error": {name: results["recognition"][name]["per_type"] for name in MODELS},
    }
    titles = {
        "synthesis_error": "synthesis error per test position (cm); inner region dashed",
        "recognition_error": "position error of the true type's estimate per test position (cm)",
    }
    inner = inner_mask(raster.shape)
    noise = results["noise"]
    figures = {
        key: plots.plot_raster_maps(
            {
                f"{names[name]} PHMM": {kind: v["map_cm"] for kind, v in per_type.items()}
                for name, per_type in per_model[key].items()
            },
            raster.xs,
            raster.ys,
            inner=inner,
            title=title,
        )
        for key, title in titles.items()
    }
    figures |= {
        "loglik_surface": plots.plot_loglik_surface(**surface),
        "noise": plots.plot_noise_curves(
            [row["sigma_cm"] for row in noise],
            [row["classification_rate"] for row in noise],
            [row["position_error_cm"] for row in noise],
            paper_limit_cm=PAPER["noise_free_below_cm"],
        ),
        "movements": plots.plot_synthesized_vs_recorded(**movements),
    }
    for key, figure in figures.items():
        figure.savefig(out / FIGURES[key], dpi=110)


def _movement_examples(models, test, raster: Raster, points) -> dict:
    """Synthesized and recorded movements at the central and the far-right test position."""
    cells = [
        (raster.shape[0] // 2, raster.shape[1] // 2),
        (raster.shape[0] - 1, raster.shape[1] - 1),
    ]
    labels = np.array(test.labels)
    synthesized, recorded, titles = [], [], []
    for kind, model in models.items():
        for cell in cells:
            rows = np.flatnonzero((labels == kind) & np.all(raster.cells == cell, axis=1))
            if not len(rows):
                continue
            p = test.settings[rows].mean(axis=0)
            synthesized.append(model.synthesize(p))
            recorded.append([test[k] for k in rows])
            titles.append(f"{kind} at ({100 * p[0]:.0f}, {100 * p[1]:.0f}) cm")
    names = test.point_names
    return {
        "synthesized": synthesized,
        "recorded": recorded,
        "point_names": names,
        "points": [n for n in points if n in names] or names[-3:],
        "titles": titles,
    }


def demo_message(results: Mapping, out: str | Path) -> str:
    """What ``phmm demo`` prints: the summary table and where the report is."""
    return (
        "Quick reproduction of the paper's evaluation on simulated pointing and grasping\n"
        "(fewer repetitions than the paper; run `phmm reproduce` for the full protocol).\n\n"
        + format_summary(results)
        + f"\nReport with figures: {Path(out) / 'report.md'}\n"
    )
