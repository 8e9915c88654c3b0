"""The benchmark tables of the manual and the README, made from ``docs/results/*.json``.

The JSON files are what the benchmark commands wrote (``make results`` runs them and
records their output here with :func:`record`; ``make speed-results`` does the same for
the speed scripts of ``benchmarks/``, whose tables :mod:`results_speed` makes). Every
results table in the docs sits between two markers, ``<!-- results: NAME -->`` and
``<!-- /results -->``; ``write`` replaces each block with what :data:`TABLES` makes of
the JSON, and the tests check that every block equals it, so no number in a table is
typed by hand.

Usage::

    python docs/results_tables.py record NAME path/to/results.json --command "phmm ..."
        [--attach KEY other/results.json "phmm ..."]
    python docs/results_tables.py write     # rewrite every table block from the JSON
    python docs/results_tables.py check     # exit 1 if a block differs from its JSON
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import results_speed

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
RESULTS = DOCS / "results"
BLOCK = re.compile(r"(<!-- results: ([a-z0-9-]+) -->\n)(.*?)(<!-- /results -->)", re.S)

# Keys left out of the recorded JSON: per-fold and per-trial detail that the benchmark's
# own output folder keeps (results.json there) and no docs table reads.
HEAVY = {
    "lasa": ["folds"],
    "pointing": ["dropped_trials"],
    "pointing-thesis": ["dropped_trials"],
    "reproduce": ["loglik_surface"],
    "robot": ["trials"],
}
PACKAGES = ["parametric-hmm", "numpy", "scipy", "numba", "scikit-learn", "movement_primitives"]


def load(name: str) -> dict:
    """The recorded results of benchmark `name` (``docs/results/NAME.json``)."""
    return json.loads((RESULTS / f"{name}.json").read_text())


# --------------------------------------------------------------------------- tables


def _pct(x: float, digits: int = 1) -> str:
    return f"{100 * x:.{digits}f} %"


def _provenance_line(name: str) -> str:
    run = load(name)["provenance"]
    quick = " (quick mode: not a full measurement)" if run.get("quick") else ""
    return (
        f"*From `{run['command']}`{quick}, run {run['date'][:10]} on {run['hardware']}; "
        f"{run['seconds']:.0f} s; data in `docs/results/{name}.json`.*"
    )


def _mark(name: str, results: dict) -> str:
    """A method's name as a table shows it: in code, bold with a note if recommended."""
    return f"**`{name}`** (recommended)" if name == results.get("recommended") else f"`{name}`"


def _pointing_recognition(name: str) -> str:
    results = load(name)
    lines = [
        "| method | accuracy | mean error (cm) | median error (cm) | ms per trial |",
        "|---|---:|---:|---:|---:|",
    ]
    for method, scores in results["methods"].items():
        lines.append(
            f"| {_mark(method, results)} | {_pct(scores['accuracy'])} | "
            f"{scores['error_mean_cm']:.1f} | {scores['error_median_cm']:.1f} | "
            f"{scores['predict_ms']:.2f} |"
        )
    thesis = results["reference"]["thesis"]
    lines.append(
        f"| thesis (quoted, not rerun; people mixed) | {_pct(thesis['accuracy'], 2)} | "
        f"{thesis['error_mean_cm']:.2f} | | |"
    )
    return "\n".join([*lines, "", _provenance_line(name)])


def _pointing_participants(name: str) -> str:
    results = load(name)
    level = results.get("recommended_adapt")
    people = list(results["trials"]["participants"])
    lines = [
        "| method | " + " | ".join(f"P{p}" for p in people) + " |",
        "|---|" + "---:|" * len(people),
    ]
    for method, scores in results["methods"].items():
        adapted = scores.get("adapted", {}).get(level, {}).get("per_participant", {})
        cells = []
        for person in people:
            cell = f"{100 * scores['per_participant'][str(person)]['accuracy']:.0f}"
            if str(person) in adapted:
                cell += f" → {100 * adapted[str(person)]['accuracy']:.0f}"
            cells.append(cell)
        lines.append(f"| {_mark(method, results)} | " + " | ".join(cells) + " |")
    note = (
        f"Accuracy (%) per held-out participant; `a → b`: not adapted → adapted on {level} "
        "unlabelled trials (scored on the others)."
    )
    return "\n".join([*lines, "", note])


def _fraction(f: str) -> str:
    return "end" if float(f) == 1.0 else f"{float(f):.0%}".replace("%", " %")


def _pointing_early(name: str) -> str:
    results = load(name)
    rows = [(m, _mark(m, results), s["early_movement"]) for m, s in results["methods"].items()]
    recommended, level = results.get("recommended"), results.get("recommended_adapt")
    if recommended and level in results["methods"][recommended].get("adapted", {}):
        adapted = results["methods"][recommended]["adapted"][level]["early_movement"]
        rows.append((recommended, f"{_mark(recommended, results)}, adapted on {level}", adapted))
    fractions = list(rows[0][2])
    lines = [
        "| method | " + " | ".join(_fraction(f) for f in fractions) + " |",
        "|---|" + "---:|" * len(fractions),
    ]
    for _, shown, early in rows:
        cells = [
            f"{early[f]['angle_median_deg']:.1f}° / {early[f]['angle_mean_deg']:.1f}° "
            f"({100 * early[f]['accuracy']:.0f} %)"
            for f in fractions
        ]
        lines.append(f"| {shown} | " + " | ".join(cells) + " |")
    note = (
        "Median / mean angle at the eye between the predicted and the true target (degrees), "
        "and accuracy over the 27 targets, at fractions of the movement's clock; the adapted "
        "row is scored on the trials not adapted on."
    )
    return "\n".join([*lines, "", note])


def _pointing_adaptation(name: str) -> str:
    results = load(name)
    levels = list(results["adaptation_trials"])
    best = results.get("recommended"), results.get("recommended_adapt")

    def cell(scores: dict, method: str, level: str | None) -> str:
        shown = f"{_pct(scores['accuracy'])} / {scores['error_mean_cm']:.0f} cm"
        return f"**{shown}**" if (method, level) == best else shown

    def title(level: str) -> str:
        return "adapted on all (transductive)" if level == "all" else f"adapted on {level}"

    lines = [
        "| method | not adapted | "
        + " | ".join(title(k) for k in levels)
        + f" | adapting on {best[1]} (s) |",
        "|---|---:|" + "---:|" * len(levels) + "---:|",
    ]
    for method, scores in results["methods"].items():
        adapted = scores.get("adapted", {})
        cells = [cell(adapted[k], method, k) if k in adapted else "" for k in levels]
        seconds = f"{adapted[best[1]]['adapt_seconds']:.2f}" if best[1] in adapted else ""
        lines.append(
            f"| {_mark(method, results)} | {cell(scores, method, None)} | "
            + " | ".join(cells)
            + f" | {seconds} |"
        )
    note = (
        "Accuracy over the 27 targets / mean distance from the true target; each test person "
        "adapted on their first k unlabelled trials and scored on the others."
    )
    return "\n".join([*lines, "", note])


def _pointing_synthesis(name: str) -> str:
    results = load(name)
    lines = [
        "| model | targets scored | PHMM (cm) | trilinear blend of means (cm) | "
        "nearest exemplar mean (cm) |",
        "|---|---:|---:|---:|---:|",
    ]
    for model, scores in results["synthesis"].items():
        lines.append(
            f"| {model} | {scores['n_targets']} | {scores['phmm_cm']:.1f} | "
            f"{scores['blend_cm']:.1f} | {scores['nearest_cm']:.1f} |"
        )
    return "\n".join(lines)


# Labels of the grasp benchmark's variants of its recommended PHMM (the ablation).
GRASP_VARIANTS = {
    "phmm": "`phmm` (10 apertures + 3 ratios + wrist, per person)",
    "phmm_no_ratios": "no aperture ratios",
    "phmm_3_apertures": "3 published apertures + wrist, no ratios",
    "phmm_no_wrist": "no wrist",
    "phmm_no_person": "no per-person standardisation",
}


def _grasp_name(method: str, results: dict, scores: dict) -> str:
    told = " (told f)" if scores.get("told_fraction") else ""
    return _mark(method, results) + told


def _grasp_accuracies(early: dict, fractions: list) -> list[str]:
    return [f"{100 * early[f]['accuracy']:.1f}" for f in fractions]


def _grasp_lopo() -> str:
    results = load("grasp")
    fractions = [str(f) for f in results["fractions"]]
    lines = [
        "| method | "
        + " | ".join(f"{float(f):.0%}".replace("%", " %") for f in fractions)
        + " | edge error (mm) | predict (ms) |",
        "|---|" + "---:|" * (len(fractions) + 2),
    ]
    for method, scores in results["methods"].items():
        error = scores.get("size_error_mean_mm")
        lines.append(
            f"| {_grasp_name(method, results, scores)} | "
            + " | ".join(_grasp_accuracies(scores["early_movement"], fractions))
            + f" | {'' if error is None else f'{error:.1f}'} | {scores['predict_ms']:.2f} |"
        )
        if method in GRASP_VARIANTS and method != results.get("recommended"):
            continue  # its adapted scores are in the ablation table
        for level, adapted in scores.get("adapted", {}).items():
            how = "all the person's trials (transductive)" if level == "all" else f"{level} trials"
            lines.append(
                f"| {_mark(method, results)}, adapted on {how} | "
                + " | ".join(_grasp_accuracies(adapted["early_movement"], fractions))
                + " | | |"
            )
    note = (
        "Accuracy (%) over the 3 sizes at fractions of the reach (chance: 33 %); "
        "adapted on 10: scored on the person's other trials."
    )
    return "\n".join([*lines, "", note, "", _provenance_line("grasp")])


def _grasp_participants() -> str:
    results = load("grasp")
    people = list(next(iter(results["methods"].values()))["per_participant"])
    lines = ["| method | " + " | ".join(people) + " |", "|---|" + "---:|" * len(people)]
    for method, scores in results["methods"].items():
        cells = [f"{100 * scores['per_participant'][p]['accuracy']:.1f}" for p in people]
        lines.append(f"| {_grasp_name(method, results, scores)} | " + " | ".join(cells) + " |")
    return "\n".join([*lines, "", "Accuracy (%) at 100 % of the reach, not adapted."])


def _grasp_ablation() -> str:
    results = load("grasp")
    lines = [
        "| variant | not adapted | adapted (all) | adapted (10) |",
        "|---|---:|---:|---:|",
    ]
    for method, label in GRASP_VARIANTS.items():
        scores = results["methods"].get(method)
        if scores is None:
            continue
        adapted = scores.get("adapted", {})
        cells = [
            f"{100 * adapted[k]['accuracy']:.1f}" if k in adapted else "—" for k in ("all", "10")
        ]
        lines.append(f"| {label} | {100 * scores['accuracy']:.1f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _grasp_mixed() -> str:
    results = load("grasp")
    mixed = results["mixed_run"]
    fractions = [str(f) for f in results["fractions"]]
    lines = [
        "| method | "
        + " | ".join(f"{float(f):.0%}".replace("%", " %") for f in fractions)
        + " | edge error (mm) |",
        "|---|" + "---:|" * (len(fractions) + 1),
    ]
    for method, scores in mixed["methods"].items():
        error = scores.get("size_error_mean_mm")
        told = results["methods"].get(method, {})
        lines.append(
            f"| {_grasp_name(method, results, told)} | "
            + " | ".join(_grasp_accuracies(scores["early_movement"], fractions))
            + f" | {'' if error is None else f'{error:.1f}'} |"
        )
    source = f"*From `{mixed['command']}`; data in `docs/results/grasp.json`.*"
    return "\n".join([*lines, "", source])


def _grasp_published() -> str:
    results = load("grasp")
    fractions = results["fractions"]
    lines = [
        "| split | " + " | ".join(f"{float(f):.0%}".replace("%", " %") for f in fractions) + " |",
        "|---|" + "---:|" * len(fractions),
    ]
    for split, values in results["published"].items():
        lines.append(f"| {split} | " + " | ".join(f"{v:.1f}" for v in values) + " |")
    return "\n".join(lines)


def _grasp_synthesis() -> str:
    synthesis = load("grasp")["synthesis"]
    lines = [
        "| held-out person | PHMM | average of S and L | nearest exemplar (L) |",
        "|---|---:|---:|---:|",
    ]
    rows = [*synthesis["per_participant"].items(), ("mean", synthesis["mean"])]
    for person, scores in rows:
        lines.append(
            f"| {person} | {scores['phmm']:.3f} | {scores['average_s_l']:.3f} | "
            f"{scores['nearest_exemplar']:.3f} |"
        )
    return "\n".join([*lines, "", f"Eq. 3 error, {synthesis['units']}."])


def _lasa_synthesis() -> str:
    results = load("lasa")
    methods = [m for m in results if isinstance(results[m], dict) and "rmse_mean" in results[m]]
    lines = [
        "| method | RMSE mean (mm) | RMSE median (mm) | DTW error mean (mm) | "
        "DTW error median (mm) | shapes won |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    shapes = list(results[methods[0]]["per_shape"])
    won = dict.fromkeys(methods, 0)
    for shape in shapes:
        best = min(methods, key=lambda m: results[m]["per_shape"][shape]["rmse_mean"])
        won[best] += 1
    best_mean = min(methods, key=lambda m: results[m]["rmse_mean"])
    for method in methods:
        entry = results[method]
        mean = f"{entry['rmse_mean']:.2f}"
        mean = f"**{mean}**" if method == best_mean else mean
        lines.append(
            f"| {method} | {mean} | {entry['rmse_median']:.2f} | {entry['dtw_mean']:.2f} | "
            f"{entry['dtw_median']:.2f} | {won[method]} |"
        )
    return "\n".join([*lines, "", _provenance_line("lasa")])


def _lasa_recognition() -> str:
    classification = load("lasa")["classification"]
    lines = [
        "| classifier | accuracy | start error mean (mm) | start error median (mm) |",
        "|---|---:|---:|---:|",
    ]
    for entry in classification.values():
        if not isinstance(entry, dict) or "observation_noise" not in entry:
            continue
        lines.append(
            f"| MovementRecognizer, observation_noise={entry['observation_noise']:g} mm "
            f"| {_pct(entry['accuracy'])} | {entry['start_error_mean']:.2f} "
            f"| {entry['start_error_median']:.2f} |"
        )
    lines.append(f"| 1-NN DTW | {_pct(classification['nn_dtw']['accuracy'])} | | |")
    n = classification["n_classes"]
    return "\n".join([*lines, "", f"{n} classes, {classification['n_folds']} folds."])


def _reproduce_summary() -> str:
    results = load("reproduce")
    lines = ["| quantity | paper | this library |", "|---|---:|---:|"]
    for row in results["summary"]:
        value, unit = row["ours"], row["unit"]
        if unit == "" and value < 1e-3:
            shown = f"{value:.1e}"
        elif unit == "%":
            shown = f"{value:.1f} %"
        elif unit in ("", "points"):
            shown = f"{value:.2f}" + (" points" if unit == "points" else "")
        else:
            shown = f"{value:.2f} {unit}"
        paper = row["paper"] + (f" {unit}" if row["paper"][-1:].isdigit() else "")
        lines.append(f"| {row['quantity'].strip()} | {paper} | {shown} |")
    timings = results["timings"]["recognition_ms_median"]
    lines.append(
        f"| recognition time per movement, both types (median) | real time | "
        f"{timings['full']:.1f} ms (3x3), {timings['corners']:.1f} ms (2x2) |"
    )
    return "\n".join([*lines, "", _provenance_line("reproduce")])


def _reproduce_noise() -> str:
    results = load("reproduce")
    lines = [
        "| tracker noise sigma (cm) | classification, 3x3 | position error (cm) | McNemar p | "
        "Wilcoxon p |",
        "|---:|---:|---:|---:|---:|",
    ]
    for row in results["noise"]:
        mcnemar = "" if row["sigma_cm"] == 0 else f"{row['mcnemar_p']:.2g}"
        wilcoxon = "" if row["sigma_cm"] == 0 else f"{row['wilcoxon_p']:.1e}"
        lines.append(
            f"| {row['sigma_cm']:g} | {_pct(row['classification_rate'])} | "
            f"{row['position_error_cm']:.2f} | {mcnemar} | {wilcoxon} |"
        )
    return "\n".join(lines)


def _readme_headline() -> str:
    lopo, mixed = load("pointing"), load("pointing-thesis")
    lasa, paper, grasp = load("lasa"), load("reproduce"), load("grasp")

    def best_peer(methods: dict, score, ours: str, lower: bool = False) -> tuple[str, float]:
        """The best method that is not ours nor a PHMM of ours, by ``score(scores)``."""
        others = {
            m: score(s)
            for m, s in methods.items()
            if m != ours and not m.startswith("phmm") and score(s) is not None
        }
        name = (min if lower else max)(others, key=others.get)
        return name, others[name]

    def row(page: str, title: str, measure: str, ours, peer, shown, lower=False) -> str:
        better = ours[1] < peer[1] if lower else ours[1] > peer[1]
        value = f"**{shown(ours[1])}**" if better else shown(ours[1])
        return (
            f"| [{page}](docs/benchmarks/{page.split()[-1]}.md), {title} | {measure} | "
            f"{value} ({ours[0]}) | {shown(peer[1])} ({peer[0]}) |"
        )

    def accuracy(scores: dict) -> float:
        return scores["accuracy"]

    def adapted(scores: dict) -> float | None:
        return scores.get("adapted", {}).get(level, {}).get("accuracy")

    def early(scores: dict) -> float:
        return scores["early_movement"]["0.5"]["angle_median_deg"]

    ours, level = lopo["recommended"], lopo["recommended_adapt"]
    methods, page = lopo["methods"], "People pointing"
    rows = [
        row(
            page,
            "new people (leave one out)",
            "target accuracy",
            (ours, accuracy(methods[ours])),
            best_peer(methods, accuracy, ours),
            _pct,
        ),
        row(
            page,
            f"new people, adapted on {level} unlabelled trials",
            "target accuracy",
            (ours, adapted(methods[ours])),
            best_peer(methods, adapted, ours),
            _pct,
        ),
        row(
            page,
            "new people, early: at 50 % of the movement",
            "median angle",
            (ours, early(methods[ours])),
            best_peer(methods, early, ours, lower=True),
            lambda x: f"{x:.1f}°",
            lower=True,
        ),
        row(
            page,
            "people mixed, calibrated per person",
            "target accuracy",
            ("phmm_personal", accuracy(mixed["methods"]["phmm_personal"])),
            best_peer(mixed["methods"], accuracy, mixed.get("recommended") or ""),
            _pct,
        ),
    ]
    ours, methods = grasp["recommended"], grasp["methods"]
    peer = best_peer(methods, accuracy, ours)
    shown = f"{_pct(accuracy(methods[ours]))} / {_pct(methods[ours]['adapted']['10']['accuracy'])}"
    shown = f"**{shown}**" if methods[ours]["accuracy"] > peer[1] else shown
    rows.append(
        "| [People grasping](docs/benchmarks/grasping.md), new people (leave one out), 3 sizes "
        "| size accuracy, whole reach: not adapted / adapted on 10 unlabelled trials | "
        f"{shown} ({ours}) | {_pct(peer[1])} ({peer[0]}; no adaptation) |"
    )
    methods = [m for m in lasa if isinstance(lasa[m], dict) and "rmse_mean" in lasa[m]]
    ours = min((m for m in methods if m.startswith("phmm")), key=lambda m: lasa[m]["rmse_mean"])
    peer = min((m for m in methods if not m.startswith("phmm")), key=lambda m: lasa[m]["rmse_mean"])
    rows.append(
        f"| [LASA handwriting](docs/benchmarks/lasa.md), new starts | synthesis RMSE mean | "
        f"**{lasa[ours]['rmse_mean']:.2f} mm** ({ours}) | {lasa[peer]['rmse_mean']:.2f} mm "
        f"({peer}) |"
    )
    classification = lasa["classification"]
    recognizers = [
        e for e in classification.values() if isinstance(e, dict) and "start_error_mean" in e
    ]
    best = max(e["accuracy"] for e in recognizers)
    shown = f"**{_pct(best)}**" if best > classification["nn_dtw"]["accuracy"] else _pct(best)
    rows.append(
        f"| [LASA handwriting](docs/benchmarks/lasa.md), {classification['n_classes']} shapes | "
        f"recognition accuracy | {shown} | "
        f"{_pct(classification['nn_dtw']['accuracy'])} (1-NN DTW) |"
    )
    full = paper["recognition"]["full"]
    rows.append(
        "| [Paper reproduction](docs/benchmarks/reproduce.md) (simulated) | classification / "
        f"position error | **{_pct(full['classification_rate'], 0)} / "
        f"{full['position_error_cm']:.2f} cm** | paper: 93 % / ≈ 2 cm |"
    )
    header = [
        "| benchmark | measure | parametric-hmm | best baseline |",
        "|---|---|---:|---:|",
    ]
    return "\n".join(header + rows)


def _robot_methods() -> str:
    from parametric_hmm.experiments.robot.demo import methods_table

    return "\n".join([*methods_table(load("robot")), "", _provenance_line("robot")])


def _robot_session() -> str:
    session = load("robot")["session"]
    lines = [
        "| object | recognized as | position error (cm) | lifted | in box |",
        "|---|---|---:|---|---|",
    ]
    for pick in session["picks"]:
        error = pick["position_error"]
        shown = "-" if error is None or error != error else f"{100 * error:.1f}"
        lines.append(
            f"| {pick['target']} | {pick['label']} | {shown} | "
            f"{'yes' if pick['lifted'] else 'no'} | {'yes' if pick['in_box'] else 'no'} |"
        )
    boxed = sum(bool(pick["in_box"]) for pick in session["picks"])
    lines += [
        "",
        f"{boxed} of {len(session['picks'])} objects in the box; tracker noise "
        f"{100 * session['noise']:.0f} cm per coordinate.",
    ]
    return "\n".join(lines)


def _speed_table(name: str) -> str:
    results_name, table = results_speed.TABLES[name]
    lines = table(load(results_name))
    return "\n".join([*lines, "", _provenance_line(name)] if name == results_name else lines)


TABLES: dict[str, Callable[[], str]] = {
    "readme-headline": _readme_headline,
    "pointing-lopo": lambda: _pointing_recognition("pointing"),
    "pointing-lopo-participants": lambda: _pointing_participants("pointing"),
    "pointing-lopo-early": lambda: _pointing_early("pointing"),
    "pointing-lopo-adaptation": lambda: _pointing_adaptation("pointing"),
    "pointing-lopo-synthesis": lambda: _pointing_synthesis("pointing"),
    "pointing-thesis": lambda: _pointing_recognition("pointing-thesis"),
    "grasp-lopo": _grasp_lopo,
    "grasp-lopo-participants": _grasp_participants,
    "grasp-lopo-ablation": _grasp_ablation,
    "grasp-mixed": _grasp_mixed,
    "grasp-published": _grasp_published,
    "grasp-synthesis": _grasp_synthesis,
    "lasa-synthesis": _lasa_synthesis,
    "lasa-recognition": _lasa_recognition,
    "reproduce-summary": _reproduce_summary,
    "reproduce-noise": _reproduce_noise,
    "robot-methods": _robot_methods,
    "robot-session": _robot_session,
    **{name: lambda name=name: _speed_table(name) for name in results_speed.TABLES},
}


# ---------------------------------------------------------------------------- pages


def pages() -> list[Path]:
    """The files that may hold result blocks: the README and the manual's Markdown."""
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


def blocks(text: str) -> list[tuple[str, str]]:
    """The ``(name, content)`` of every result block in `text`, content without markers."""
    return [(m.group(2), m.group(3).strip("\n")) for m in BLOCK.finditer(text)]


def render(text: str) -> str:
    """`text` with every result block replaced by its table."""

    def replace(match: re.Match) -> str:
        try:
            table = TABLES[match.group(2)]()
        except FileNotFoundError as error:
            print(f"left {match.group(2)!r} as it is: {error.filename} is missing", file=sys.stderr)
            return match.group(0)
        return f"{match.group(1)}{table}\n{match.group(4)}"

    return BLOCK.sub(replace, text)


def mismatches() -> list[str]:
    """One message per result block that differs from what its JSON makes."""
    problems = []
    for path in pages():
        for name, content in blocks(path.read_text()):
            if name not in TABLES:
                problems.append(f"{path.relative_to(ROOT)}: unknown results block {name!r}")
            elif content != TABLES[name]().strip("\n"):
                problems.append(f"{path.relative_to(ROOT)}: block {name!r} differs from its JSON")
    return problems


# ---------------------------------------------------------------------------- record


def _hardware() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}"


def _versions() -> dict:
    versions = {"python": platform.python_version()}
    for package in PACKAGES:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            pass
    return versions


def record(name: str, source: Path, command: str, attach: list[tuple[str, Path, str]] = ()) -> Path:
    """Copy a benchmark's ``results.json`` to ``docs/results/NAME.json`` with its provenance.

    Parameters
    ----------
    name : str
        The benchmark's name, the stem of the recorded file.
    source : Path
        The ``results.json`` the benchmark command wrote.
    command : str
        The command that wrote it, as a reader would type it.
    attach : list of (key, path, command)
        Other runs of the same benchmark (another protocol) whose ``methods`` are kept
        under ``key`` with the command that wrote them.

    Returns
    -------
    Path
        The recorded file.
    """
    results = json.loads(Path(source).read_text())
    for key in HEAVY.get(name, []):
        results.pop(key, None)
    run = results.get("run", {})  # when, where and how long, if the benchmark says
    seconds = results.get("seconds", results.get("runtime_seconds", run.get("seconds")))
    if seconds is None:
        timings = results.get("timings", {})
        stages = timings.get("stages_s", timings)
        seconds = sum(v for v in stages.values() if isinstance(v, int | float))
    stamp = datetime.datetime.fromtimestamp(Path(source).stat().st_mtime, datetime.UTC)
    results["provenance"] = {
        "command": command,
        "date": stamp.isoformat(timespec="seconds"),
        "hardware": _hardware(),
        # The versions the benchmark itself recorded win over those seen now.
        "versions": {
            name: version
            for name, version in {
                **_versions(),
                **results.get("versions", {}),
                **run.get("versions", {}),
            }.items()
            if version is not None
        },
        "seconds": float(seconds),
        "quick": bool(results.get("quick") or results.get("mode") == "quick"),
    }
    for key, path, other in attach:
        results[key] = {"command": other, "methods": json.loads(Path(path).read_text())["methods"]}
    RESULTS.mkdir(exist_ok=True)
    out = RESULTS / f"{name}.json"
    out.write_text(json.dumps(results, indent=1) + "\n")
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line: ``record``, ``write`` or ``check``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    recording = commands.add_parser("record", help="record a benchmark's results.json")
    recording.add_argument("name")
    recording.add_argument("source", type=Path)
    recording.add_argument("--command", required=True, dest="run_command")
    recording.add_argument(
        "--attach", nargs=3, action="append", default=[], metavar=("KEY", "SOURCE", "COMMAND"),
        help="keep another run's methods under KEY (e.g. the same benchmark's other protocol)",
    )  # fmt: skip
    commands.add_parser("write", help="rewrite every results block from the JSON")
    commands.add_parser("check", help="fail if a results block differs from its JSON")
    args = parser.parse_args(argv)
    if args.command == "record":
        print(record(args.name, args.source, args.run_command, args.attach))
    elif args.command == "write":
        for path in pages():
            text = path.read_text()
            new = render(text)
            if new != text:
                path.write_text(new)
                print(f"rewrote {path.relative_to(ROOT)}")
    else:
        problems = mismatches()
        print("\n".join(problems) or "every results block equals its JSON")
        return 1 if problems else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
