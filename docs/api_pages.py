"""Write the API reference pages from the packages' ``__all__`` (run by ``conf.py``).

Every public name gets a page: the front door ``parametric_hmm.__all__`` and the public
subpackages below. The pages are generated on each build, so a name added to an
``__all__`` appears in the reference without editing the docs.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

# (module, title, introduction) in the order of the reference's table of contents.
MODULES = [
    (
        "parametric_hmm",
        "The front door: ``parametric_hmm``",
        "The names most programs need, importable as ``import parametric_hmm as ph``.",
    ),
    (
        "parametric_hmm.datasets",
        "Data: ``parametric_hmm.datasets``",
        "The data model, the built-in simulators and the readers and writers of capture formats.",
    ),
    (
        "parametric_hmm.features",
        "Features: ``parametric_hmm.features``",
        "Features computed from captured movements.",
    ),
    (
        "parametric_hmm.trajectory",
        "Trajectory distributions: ``parametric_hmm.trajectory``",
        "The Gaussian trajectory distribution behind synthesis, sampling and conditioning.",
    ),
    (
        "parametric_hmm.evaluation",
        "Evaluation: ``parametric_hmm.evaluation``",
        "The measures of the paper's evaluation: synthesis error, classification, DTW.",
    ),
    (
        "parametric_hmm.plots",
        "Figures: ``parametric_hmm.plots``",
        "Matplotlib figures of models, syntheses and recognitions.",
    ),
]

# Names documented on the page of another module (re-exported there).
SUBMODULES = {"datasets", "evaluation", "plots", "features", "trajectory"}


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "class"
    if callable(obj):
        return "function"
    return "data"


def _front_door() -> dict[int, str]:
    """``id(object) -> name`` of the callables the front door documents."""
    import parametric_hmm

    return {
        id(getattr(parametric_hmm, name)): name
        for name in parametric_hmm.__all__
        if name not in SUBMODULES and callable(getattr(parametric_hmm, name))
    }


def _page(module_name: str, title: str, intro: str) -> str:
    module = importlib.import_module(module_name)
    names = [n for n in module.__all__ if n not in SUBMODULES and not n.startswith("__")]
    # A name that is also on the front door has its page there; link to it instead.
    shared = []
    if module_name != "parametric_hmm":
        front = _front_door()
        shared = [n for n in names if id(getattr(module, n)) in front]
        names = [n for n in names if n not in shared]
    groups: dict[str, list[str]] = {"class": [], "function": [], "data": []}
    for name in names:
        groups[_kind(getattr(module, name))].append(name)
    lines = [
        title,
        "=" * len(title),
        "",
        f".. module:: {module_name}",
        "   :no-index:",
        "",
        intro,
        "",
    ]
    if shared:
        links = ", ".join(f":obj:`parametric_hmm.{n}`" for n in sorted(shared))
        lines += [f"Also here, documented on the front door: {links}.", ""]
    headings = {"class": "Classes", "function": "Functions", "data": "Constants"}
    for kind in ("class", "function"):
        if not groups[kind]:
            continue
        lines += [
            headings[kind],
            "-" * len(headings[kind]),
            "",
            f".. currentmodule:: {module_name}",
            "",
            ".. autosummary::",
            "   :toctree: generated/",
            "   :nosignatures:",
            "",
        ]
        lines += [f"   {name}" for name in sorted(groups[kind], key=str.lower)]
        lines.append("")
    if groups["data"]:
        lines += ["Constants", "---------", ""]
        for name in sorted(groups["data"], key=str.lower):
            lines += [f".. autodata:: {module_name}.{name}", "   :no-value:", ""]
    return "\n".join(lines)


def write(folder: Path, has_features: bool) -> None:
    """Write ``index.rst`` and one page per module into `folder`.

    Parameters
    ----------
    folder : Path
        The ``docs/api`` folder.
    has_features : bool
        Whether the optional ``parametric_hmm.features`` package is importable.
    """
    folder.mkdir(exist_ok=True)
    pages = []
    for module_name, title, intro in MODULES:
        if module_name == "parametric_hmm.features" and not has_features:
            continue
        stem = module_name.replace(".", "_")
        text = _page(module_name, title, intro)
        path = folder / f"{stem}.rst"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
        pages.append(stem)
    index = [
        "API reference",
        "=============",
        "",
        "Every public name of the package. The command line, the viewer and the experiments",
        "are documented in the :doc:`user guide <../guide/index>` instead.",
        "",
        ".. toctree::",
        "   :maxdepth: 2",
        "",
        *[f"   {page}" for page in pages],
        "",
    ]
    text = "\n".join(index)
    path = folder / "index.rst"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
