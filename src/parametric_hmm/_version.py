"""The installed version of parametric-hmm (``0.0.0+unknown`` in a source tree)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]

try:
    __version__ = version("parametric-hmm")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"
