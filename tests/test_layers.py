"""The package's layers: every module imports only from the layers below its own.

This is the contract of docs/design.md §2, read from the source: each import
statement of every module (function-level imports included) is resolved to
the package it names and checked against the layer table below. The
deprecated aliases of old module paths are exempt from nothing: no module
may import them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from parametric_hmm._aliases import ALIASES

SOURCE = Path(__file__).resolve().parents[1] / "src" / "parametric_hmm"

# Bottom to top; packages on one row are siblings and may not import each other.
LAYERS = [
    {"_version", "exceptions", "_validation", "base", "_aliases"},
    {"_core"},
    {"preprocessing"},
    {"features"},
    {"execution"},
    {"hmm", "layouts"},
    {"search", "trajectory"},
    {"parametric"},
    {"recognition"},
    {"io", "evaluation"},
    {"plots"},
    {"experiments"},
    {"viewer"},
    {"cli"},
]
RANK = {package: rank for rank, row in enumerate(LAYERS) for package in row}
# The data package sits beside the models: it may use what lies below them,
# and nothing from hmm up to io/evaluation may use it.
DATASETS_MAY_USE = set().union(*LAYERS[: RANK["preprocessing"] + 1])
DATASETS_RANK = RANK["plots"] - 0.5


def _package_of(module: str) -> str:
    """``parametric_hmm.hmm.model`` -> ``hmm``; a top-level module is its own package."""
    return module.split(".")[1] if "." in module else ""


def _modules():
    for path in sorted(SOURCE.rglob("*.py")):
        parts = path.relative_to(SOURCE.parent).with_suffix("").parts
        is_package = parts[-1] == "__init__"
        name = ".".join(parts[:-1] if is_package else parts)
        yield path, name, is_package


def _imports(path: Path, name: str, is_package: bool):
    """Absolute names of the package's modules that a module imports."""
    package = name.split(".") if is_package else name.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("parametric_hmm"):
                    yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "parametric_hmm":
                # ``from parametric_hmm import X``: X is a subpackage or a public name.
                for alias in node.names:
                    yield node.lineno, f"parametric_hmm.{alias.name}"
            elif target.startswith("parametric_hmm."):
                yield node.lineno, target


def _rank(package: str) -> float:
    return DATASETS_RANK if package == "datasets" else RANK[package]


def _violation(importer: str, imported: str) -> str | None:
    source = _package_of(importer)
    if importer == "parametric_hmm":
        return None  # the front door re-exports every layer
    parts = imported.split(".")
    if len(parts) > 1 and ".".join(parts[1:]) in ALIASES:
        return "imports a deprecated alias"
    if len(parts) == 1 or (parts[1] not in RANK and parts[1] != "datasets"):
        # ``import parametric_hmm`` or ``from parametric_hmm import ParametricHMM``:
        # the public API, for the shells and applications only.
        if _rank(source) >= RANK["plots"]:
            return None
        return "a library layer imports the package's front door (a cycle): import the module"
    target = parts[1]
    if source == target:
        return None
    if source == "datasets":
        return None if target in DATASETS_MAY_USE else "data may not use a model layer"
    if target == "datasets":
        return None if _rank(source) > DATASETS_RANK else "a model layer may not use data"
    if _rank(target) >= _rank(source):
        return f"layer {source!r} may not import layer {target!r} (not below it)"
    return None


def test_every_package_folder_is_in_the_layer_table():
    folders = {p.name for p in SOURCE.iterdir() if (p / "__init__.py").exists()}
    modules = {p.stem for p in SOURCE.glob("*.py")} - {"__init__"}
    assert folders | modules == set(RANK) | {"datasets"}


def test_no_module_imports_from_a_layer_above_its_own():
    problems = []
    for path, name, is_package in _modules():
        for line, imported in _imports(path, name, is_package):
            why = _violation(name, imported)
            if why:
                problems.append(f"{path.relative_to(SOURCE)}:{line} {imported}: {why}")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    ("importer", "imported", "allowed"),
    [
        ("parametric_hmm.parametric.model", "parametric_hmm.hmm.model", True),
        ("parametric_hmm.hmm.model", "parametric_hmm.parametric.model", False),
        ("parametric_hmm.hmm.model", "parametric_hmm.layouts.grid", False),
        ("parametric_hmm.recognition.streaming", "parametric_hmm.datasets", False),
        ("parametric_hmm.datasets.loaders", "parametric_hmm.preprocessing.gaps", True),
        ("parametric_hmm.datasets.loaders", "parametric_hmm.hmm.model", False),
        ("parametric_hmm.plots.data", "parametric_hmm.datasets", True),
        ("parametric_hmm.cli.train", "parametric_hmm.grid", False),
        ("parametric_hmm.cli.train", "parametric_hmm", True),
        ("parametric_hmm.recognition.streaming", "parametric_hmm", False),
    ],
)
def test_the_contract_refuses_what_the_design_forbids(importer, imported, allowed):
    assert (_violation(importer, imported) is None) is allowed


def test_at_most_eight_modules_at_the_top_level():
    assert len(list(SOURCE.glob("*.py"))) <= 8


@pytest.mark.parametrize(
    "path", sorted(SOURCE.rglob("*.py")), ids=lambda p: str(p.relative_to(SOURCE))
)
def test_no_module_is_over_500_lines(path):
    # A kernel module of _core may reach 700 lines for its loop bodies.
    limit = 700 if path.parent.name == "_core" else 500
    n_lines = len(path.read_text().splitlines())
    assert n_lines <= limit, f"{path.relative_to(SOURCE)} has {n_lines} lines (at most {limit})"
