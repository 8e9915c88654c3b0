"""A sphinx-gallery image scraper for the figures ``parametric_hmm.plots`` returns.

The plotting functions return :class:`matplotlib.figure.Figure` objects that pyplot does
not manage (so they never pop up a window), which sphinx-gallery's matplotlib scraper
cannot see. This scraper saves every such figure an example holds in a variable, once.
"""

from __future__ import annotations

_SAVED: dict[str, set[int]] = {}


def library_figures(block, block_vars, gallery_conf):
    """Save the example's unmanaged figures not saved yet; their reST for the page."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    saved = _SAVED.setdefault(str(block_vars["src_file"]), set())
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if isinstance(value, Figure) and value.canvas.manager is None and id(value) not in saved:
            saved.add(id(value))
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=100)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


def _get_sg_image_scraper():
    """The entry point sphinx-gallery calls for a scraper named by its module."""
    return library_figures
