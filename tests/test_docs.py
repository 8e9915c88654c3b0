"""The manual's own checks: its numbers equal their JSON, its API pages cover every public
name, its gallery draws figures, and no page mentions history, hashes or machine load.

None of these needs the docs to be built (``tests/test_docs_browser.py`` opens the built
pages).
"""

import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS))

import api_pages  # noqa: E402
import results_speed  # noqa: E402
import results_tables  # noqa: E402

# Pages whose every table holds results: each table must come from a results block.
RESULT_PAGES = [
    "README.md",
    *(
        f"docs/benchmarks/{p}.md"
        for p in ("grasping", "lasa", "pointing", "reproduce", "robot", "speed")
    ),
    "docs/guide/cluster.md",
]
# Tables that describe rather than report: the README's extras, a benchmark's methods,
# the speed scripts.
DESCRIPTIVE_TABLES = {
    "| extra | adds | for |",
    "| name | what it is |",
    "| script | measures | targets it checks |",
}


def test_every_results_block_equals_what_its_json_makes():
    assert results_tables.mismatches() == []


def test_every_results_block_has_a_table_and_every_table_is_known():
    names = [
        name
        for path in results_tables.pages()
        for name, _ in results_tables.blocks(path.read_text())
    ]
    assert set(names) == set(results_tables.TABLES), "a table is defined but never shown"
    for path in results_tables.pages():
        for name, content in results_tables.blocks(path.read_text()):
            assert content.startswith("|"), f"{path.name}: block {name!r} is empty"


@pytest.mark.parametrize("page", RESULT_PAGES)
def test_result_tables_are_generated_not_typed(page):
    text = (ROOT / page).read_text()
    outside = results_tables.BLOCK.sub("", text)
    tables, current = [], []
    for line in [*outside.splitlines(), ""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current)
            current = []
    typed = [table[0] for table in tables if table[0] not in DESCRIPTIVE_TABLES]
    assert typed == [], f"{page} has a table typed by hand: {typed}"


def test_recorded_results_say_how_they_were_made():
    files = sorted((DOCS / "results").glob("*.json"))
    assert {f.stem for f in files} >= {"grasp", "lasa", "pointing", "pointing-thesis", "reproduce"}
    for path in files:
        provenance = json.loads(path.read_text())["provenance"]
        needed = {"command", "date", "hardware", "versions", "seconds", "quick"}
        assert needed <= set(provenance), path.name
        assert provenance["command"].startswith(("phmm ", "python benchmarks/")), path.name
        assert not FORBIDDEN["machine load"].search(json.dumps(provenance)), path.name
        assert not FORBIDDEN["a folder outside the repository"].search(json.dumps(provenance))
        assert path.stat().st_size < 200_000, f"{path.name} is not small"


# Each speed script's smallest run (arguments) and the peer it times, if any.
SPEED_RUNS = {
    "hmm": (["--quick"], "hmmlearn"),
    "parametric": (["--repeat", "1", "--settings", "5"], None),
    "synthesis": (["--quick"], "movement_primitives"),
    "recognition": (["--quick"], None),
    "dtw": ([], "dtaidistance"),
    "parallel": (["--quick"], "distributed"),
}


def test_every_speed_table_comes_from_a_speed_script():
    sources = {source for source, _ in results_speed.TABLES.values()}
    assert sources == {f"speed-{name}" for name in SPEED_RUNS}


@pytest.mark.slow
@pytest.mark.parametrize("name", SPEED_RUNS)
def test_speed_tables_render_from_a_fresh_run_of_their_script(name, tmp_path):
    arguments, peer = SPEED_RUNS[name]
    if peer is not None:
        pytest.importorskip(peer)
    out = tmp_path / f"{name}.json"
    path = os.pathsep.join(filter(None, [str(ROOT / "src"), os.environ.get("PYTHONPATH")]))
    subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / f"bench_{name}.py"), *arguments, "--out", out],
        check=True,
        capture_output=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": path},
    )
    results = json.loads(out.read_text())
    assert {"seconds", "quick", "versions", "settings"} <= set(results)
    for source, table in results_speed.TABLES.values():
        if source == f"speed-{name}":
            lines = table(results)
            assert lines[0].startswith("|") and lines[1].startswith("|---")


def test_readme_is_a_front_door():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 300
    text = "\n".join(lines)
    for needed in ("make demo", "make test", "pip install", "import parametric_hmm", "phmm "):
        assert needed in text


def public_modules():
    modules = [name for name, *_ in api_pages.MODULES]
    return [m for m in modules if importlib.util.find_spec(m) is not None]


@pytest.mark.parametrize("module_name", public_modules())
def test_every_public_name_has_an_api_entry(module_name):
    module = importlib.import_module(module_name)
    title = next(t for m, t, _ in api_pages.MODULES if m == module_name)
    page = api_pages._page(module_name, title, "")
    for name in module.__all__:
        if name in api_pages.SUBMODULES or name.startswith("__"):
            continue
        entries = (
            f"   {name}\n",
            f".. autodata:: {module_name}.{name}\n",
            f":obj:`parametric_hmm.{name}`",
        )
        assert any(entry in page + "\n" for entry in entries), f"{module_name}.{name}"


def test_gallery_has_at_least_six_examples_that_draw():
    examples = sorted((ROOT / "examples").glob("plot_*.py"))
    assert len(examples) >= 6
    for path in examples:
        text = path.read_text()
        assert text.startswith('"""\n'), f"{path.name}: sphinx-gallery needs a title docstring"
        assert "ph.plots." in text or "plt.subplots" in text, f"{path.name} draws nothing"


# --------------------------------------------------------------------------- history

FORBIDDEN = {
    "an issue reference": re.compile(r"(?<![\w&/])#\d+\b"),
    "an issue number": re.compile(r"\bissues? \d", re.I),
    "a commit hash": re.compile(r"\b[0-9a-f]{40}\b"),
    "machine load": re.compile(
        r"load average|\bat load \d|shared machine|shared \d-core|shared cores|"
        r"other jobs? running|shared with other jobs",
        re.I,
    ),
    "a folder outside the repository": re.compile(r"\.\./shared\b|\bshared/data\b"),
}
SKIP_DIRS = {"_build", "api", "auto_examples", "__pycache__", "results", "figures"}


def checked_files():
    files = [ROOT / "README.md", ROOT / "DEVELOPERS.md", ROOT / "Makefile"]
    for folder in ("docs", "src", "examples"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix not in {".py", ".md", ".rst", ".js", ".html", ".css", ".txt"}:
                continue
            if SKIP_DIRS & set(path.relative_to(ROOT).parts):
                continue
            files.append(path)
    return files


def test_no_page_or_source_mentions_issues_hashes_or_machine_load():
    found = []
    for path in checked_files():
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            for what, pattern in FORBIDDEN.items():
                if what == "an issue reference" and path.suffix in {".js", ".css", ".html"}:
                    continue  # colours such as #555
                if pattern.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{number}: {what}: {line.strip()[:80]}")
    assert found == []
