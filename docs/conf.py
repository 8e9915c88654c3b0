"""Sphinx configuration of the parametric-hmm manual (``make docs``)."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(DOCS))

import parametric_hmm  # noqa: E402

project = "parametric-hmm"
author = "parametric-hmm developers"
copyright = "parametric-hmm developers"
release = parametric_hmm.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "Thumbs.db",
    ".DS_Store",
    "auto_examples/*.ipynb",
    "auto_examples/*.py",
    "auto_examples/*.zip",
    "auto_examples/*.md5",
    "auto_examples/*.json",
    "sg_execution_times.rst",
]
# The API pages (docs/api) are written by api_pages.py on every build.
templates_path = ["_templates"]


myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# -- API reference ---------------------------------------------------------------------------

autosummary_generate = True
autosummary_imported_members = True
# The class pages (_templates/autosummary/class.rst) document the members inherited from
# the library's own bases (e.g. ParametricHMM.fit), not those of Python's bases (tuple,
# object, exceptions) or of the parameter mixin.
autodoc_default_options = {"members": True}
autodoc_typehints = "none"
autoclass_content = "class"

numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
# Every public docstring is checked when its page is built; a failure is a build warning
# and `make docs` turns warnings into errors. Checked: every parameter documented (PR01)
# and none unknown (PR02), in the signature's order (PR03), a colon after each name (PR10),
# known sections (GL06) in order (GL07), a docstring (GL08), a summary (SS01), return
# types (RT02).
numpydoc_validation_checks = set("PR01 PR02 PR03 PR10 GL06 GL07 GL08 SS01 RT02".split())
numpydoc_validation_exclude = {
    r"\.__init__$",
    r"\.__call__$",
    r"\.__getattr__$",
    r"\._[a-z]",
    # Constants: documented by a comment at their definition, not a numpydoc docstring.
    r"\.[A-Z][A-Z0-9_]+$",
}

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable/", None),
}
# The build must not depend on the network: intersphinx only when asked for.
if not os.environ.get("PHMM_DOCS_INTERSPHINX"):
    intersphinx_mapping = {}

HAS_FEATURES = importlib.util.find_spec("parametric_hmm.features") is not None

# -- Example gallery -------------------------------------------------------------------------

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "min_reported_time": 1000,
    "write_computation_times": False,
    # The library's plotting functions return figures pyplot does not manage.
    "image_scrapers": ("phmm_gallery_scraper", "matplotlib"),
}

# -- HTML ------------------------------------------------------------------------------------

html_theme = "pydata_sphinx_theme"
html_title = f"parametric-hmm {release}"
html_static_path = ["_static"]
html_favicon = "_static/favicon.png"
# An explicit colour mode: without one the theme logs an error in the browser console.
html_context = {"default_mode": "light"}
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
    "header_links_before_dropdown": 7,
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"changelog": [], "index": []}
html_show_sourcelink = False
html_copy_source = False


def setup(app):
    """Write the API pages of the optional subpackages that are present at build time."""
    import api_pages

    api_pages.write(DOCS / "api", has_features=HAS_FEATURES)
