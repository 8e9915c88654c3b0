"""The benchmark tables of the manual and the README, made from ``docs/results/*.json``.

The JSON files are what the benchmark commands wrote (``make results`` runs them and
records their output here with :func:`record`). Every results table in the docs sits
between two markers, ``<!-- results: NAME -->`` and ``<!-- /results -->``; ``write``
replaces each block with what :data:`TABLES` makes of the JSON, and the tests check
that every block equals it, so no number in a table is typed by hand.

Usage::

    python docs/results_tables.py record NAME path/to/results.json --command "phmm ..."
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


def _pointing_recognition(name: str) -> str:
    results = load(name)
    lines = [
        "| method | accuracy | mean error (cm) | median error (cm) | ms per trial |",
        "|---|---:|---:|---:|---:|",
    ]
    for method, scores in results["methods"].items():
        lines.append(
            f"| {method} | {_pct(scores['accuracy'])} | {scores['error_mean_cm']:.1f} | "
            f"{scores['error_median_cm']:.1f} | {scores['predict_ms']:.2f} |"
        )
    thesis = results["reference"]["thesis"]
    lines.append(
        f"| thesis (quoted, not rerun) | {_pct(thesis['accuracy'], 2)} | "
        f"{thesis['error_mean_cm']:.2f} | | |"
    )
    return "\n".join([*lines, "", _provenance_line(name)])


def _pointing_participants(name: str) -> str:
    results = load(name)
    methods = list(results["methods"])
    people = list(next(iter(results["methods"].values()))["per_participant"])
    lines = ["| participant | " + " | ".join(methods) + " |", "|---:|" + "---:|" * len(methods)]
    for person in people:
        cells = [
            f"{100 * results['methods'][m]['per_participant'][person]['accuracy']:.0f} %"
            for m in methods
        ]
        lines.append(f"| {person} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _pointing_early(name: str) -> str:
    results = load(name)
    early = {m: s["early"] for m, s in results["methods"].items() if "early" in s}
    fractions = list(next(iter(early.values())))
    lines = [
        "| method | " + " | ".join(f"{float(f):.0%} of the frames" for f in fractions) + " |",
        "|---|" + "---:|" * len(fractions),
    ]
    for method, scores in early.items():
        cells = [
            f"{_pct(scores[f]['accuracy'])} ({scores[f]['error_median_cm']:.1f} cm)"
            for f in fractions
        ]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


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
    lasa, paper = load("lasa"), load("reproduce")

    def best_baseline(results: dict, ours: tuple[str, ...]) -> tuple[str, float]:
        others = {m: s["accuracy"] for m, s in results["methods"].items() if m not in ours}
        name = max(others, key=others.get)
        return name, others[name]

    phmm_names = ("phmm_pipeline", "phmm_personal", "phmm_defaults")
    rows = []
    for results, title, ours in (
        (lopo, "new people (leave one out)", "phmm_pipeline"),
        (mixed, "people mixed, calibrated per person", "phmm_personal"),
    ):
        name, accuracy = best_baseline(results, phmm_names)
        rows.append(
            f"| [People pointing](docs/benchmarks/pointing.md), {title} | target accuracy | "
            f"**{_pct(results['methods'][ours]['accuracy'])}** | {_pct(accuracy)} ({name}) |"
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
    results = load("robot")
    lines = [
        "| movement | method | reach error, mean / max (cm) | grasp success "
        "| within joint limits | peak jerk, median (rad/s³) |",
        "|---|---|---|---|---|---|",
    ]
    for kind, methods in results["summary"].items():
        for name, entry in methods.items():
            success = f"{entry['grasp_success']:.0%}" if "grasp_success" in entry else "-"
            lines.append(
                f"| {kind} | {results['methods'][name]} | "
                f"{entry['reach_error_cm_mean']:.2f} / {entry['reach_error_cm_max']:.2f} | "
                f"{success} | {entry['within_limits']:.0%} | {entry['peak_jerk_median']:.0f} |"
            )
    return "\n".join([*lines, "", _provenance_line("robot")])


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


TABLES: dict[str, Callable[[], str]] = {
    "readme-headline": _readme_headline,
    "pointing-lopo": lambda: _pointing_recognition("pointing"),
    "pointing-lopo-participants": lambda: _pointing_participants("pointing"),
    "pointing-lopo-early": lambda: _pointing_early("pointing"),
    "pointing-lopo-synthesis": lambda: _pointing_synthesis("pointing"),
    "pointing-thesis": lambda: _pointing_recognition("pointing-thesis"),
    "lasa-synthesis": _lasa_synthesis,
    "lasa-recognition": _lasa_recognition,
    "reproduce-summary": _reproduce_summary,
    "reproduce-noise": _reproduce_noise,
    "robot-methods": _robot_methods,
    "robot-session": _robot_session,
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


def record(name: str, source: Path, command: str) -> Path:
    """Copy a benchmark's ``results.json`` to ``docs/results/NAME.json`` with its provenance.

    Parameters
    ----------
    name : str
        The benchmark's name, the stem of the recorded file.
    source : Path
        The ``results.json`` the benchmark command wrote.
    command : str
        The command that wrote it, as a reader would type it.

    Returns
    -------
    Path
        The recorded file.
    """
    results = json.loads(Path(source).read_text())
    for key in HEAVY.get(name, []):
        results.pop(key, None)
    seconds = results.get("seconds", results.get("runtime_seconds"))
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
        "versions": {**_versions(), **results.get("versions", {})},
        "seconds": float(seconds),
        "quick": bool(results.get("quick") or results.get("mode") == "quick"),
    }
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
    commands.add_parser("write", help="rewrite every results block from the JSON")
    commands.add_parser("check", help="fail if a results block differs from its JSON")
    args = parser.parse_args(argv)
    if args.command == "record":
        print(record(args.name, args.source, args.run_command))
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
