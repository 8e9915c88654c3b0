"""``phmm view``: a local web page to explore trained models and recognitions.

The page (static files in ``static/``, no internet needed) drags a setting
over the plane of the exemplar settings and animates the synthesized
movement, and recognizes recordings; the JSON API it uses is open to scripts
too. Needs the ``viewer`` extra: ``pip install "parametric-hmm[viewer]"``.

>>> from parametric_hmm.viewer import load_models, serve          # doctest: +SKIP
>>> serve(load_models(["point.phmm", "grasp.phmm"]))              # doctest: +SKIP
"""

from __future__ import annotations

try:
    import starlette  # noqa: F401
    import uvicorn  # noqa: F401
except ImportError as error:  # pragma: no cover - depends on the installed extras
    raise ImportError(
        'the viewer needs the extra "viewer": pip install "parametric-hmm[viewer]" '
        f"({error.name} is missing)."
    ) from error

from .app import MAX_BODY_BYTES, create_app
from .server import RunningServer, serve, start_server
from .service import RequestError, ViewerService, load_models

__all__ = [
    "MAX_BODY_BYTES",
    "RequestError",
    "RunningServer",
    "ViewerService",
    "create_app",
    "load_models",
    "serve",
    "start_server",
]
