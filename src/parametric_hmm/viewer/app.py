"""The viewer's ASGI application (Starlette): the page, its static files and the JSON API.

Every refused request is answered with a 4xx status and ``{"error": "..."}``;
an unexpected failure with 500 and a message that points to the server's log,
never a traceback.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from .service import RequestError, ViewerService, parse_json

__all__ = ["MAX_BODY_BYTES", "create_app"]

STATIC = Path(__file__).parent / "static"

MAX_BODY_BYTES = 16 * 2**20
"""Largest request body accepted: 16 MiB, about 40,000 frames of 21 coordinates as JSON."""

_ROUTES_HINT = (
    "the API is GET /api/models, GET /api/synthesize?model=NAME&p=X,Y, POST /api/recognize, "
    "GET /api/recordings and GET /api/recordings/INDEX"
)


def _array_json(array: np.ndarray) -> str:
    """A 2-D float array as JSON with 12 significant digits.

    A relative error of at most 5e-13 (below 1e-11 m for anything within
    20 m), written much faster than the 17 digits of ``json.dumps``, whose
    encoding would otherwise dominate a synthesis request.
    """
    if not np.all(np.isfinite(array)):
        raise ValueError("a synthesized array holds NaN or infinite values.")
    row = "[" + ",".join(["%.12g"] * array.shape[1]) + "]"
    return "[" + ",".join([row % tuple(values) for values in array.tolist()]) + "]"


def _json(payload, status=200, started=None) -> Response:
    """A JSON response; NumPy arrays among the payload's values go through :func:`_array_json`."""
    arrays = {key: value for key, value in payload.items() if isinstance(value, np.ndarray)}
    rest = {key: value for key, value in payload.items() if key not in arrays}
    text = json.dumps(rest, allow_nan=False, separators=(",", ":"))
    if arrays:
        members = ",".join(
            f"{json.dumps(key)}:{_array_json(value)}" for key, value in arrays.items()
        )
        text = text[:-1] + ("," if rest else "") + members + "}"
    headers = {"Cache-Control": "no-store"}
    if started is not None:
        # Server-side time of this request: parsing, computing and encoding.
        headers["Server-Timing"] = f"app;dur={1e3 * (time.perf_counter() - started):.3f}"
    return Response(text.encode(), status, headers=headers, media_type="application/json")


def _error(message: str, status: int) -> Response:
    return _json({"error": message}, status)


async def _read_body(request: Request, limit: int) -> bytes:
    """The request body, refused with 413 once it exceeds ``limit`` bytes.

    An oversized body is still read (and dropped) up to four times the limit,
    so that a client which sends all of it before reading the answer gets the
    413 message rather than a reset connection; beyond that the connection is
    closed.
    """
    too_large = RequestError(
        f"the request body is larger than {limit} bytes; send one movement per request, "
        "or resample long recordings first.",
        413,
    )
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > 4 * limit:
        raise too_large
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > 4 * limit:
            break
        if size <= limit:
            chunks.append(chunk)
    if size > limit:
        raise too_large
    return b"".join(chunks)


def create_app(
    models,
    recordings=None,
    *,
    observation_noise: float = 0.0,
    max_body_bytes: int = MAX_BODY_BYTES,
) -> Starlette:
    """The viewer application for some trained models.

    Parameters
    ----------
    models : dict of str -> ParametricHMM
        One model per movement type (the name is the type), all of one frame
        dimension; see :func:`load_models` for model files.
    recordings : MovementSet, optional
        Movements the page lists and can recognize.
    observation_noise : float
        Tracker noise per coordinate assumed when recognizing (data units).
    max_body_bytes : int
        Larger request bodies are refused with 413.

    Returns
    -------
    starlette.applications.Starlette
        Serve it with :func:`parametric_hmm.viewer.serve` or any ASGI server.
    """
    service = ViewerService(models, recordings, observation_noise=observation_noise)

    async def index(request: Request) -> Response:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    def api_models(request: Request) -> Response:
        started = time.perf_counter()
        return _json(service.describe(), started=started)

    def api_synthesize(request: Request) -> Response:
        started = time.perf_counter()
        query = request.query_params
        clip = query.get("clip", "0")
        if clip not in ("0", "1", "false", "true"):
            raise RequestError(f"clip must be 0 or 1, got {clip!r}.")
        payload = service.synthesize(
            query.get("model"),
            query.get("p"),
            start=query.get("start"),
            goal=query.get("goal"),
            clip=clip in ("1", "true"),
        )
        return _json(payload, started=started)

    def api_recordings(request: Request) -> Response:
        return _json(service.list_recordings())

    def api_recording(request: Request) -> Response:
        return _json(service.recording(request.path_params["index"]))

    async def api_recognize(request: Request) -> Response:
        started = time.perf_counter()
        body = parse_json(await _read_body(request, max_body_bytes))
        # The search takes tens of milliseconds: off the event loop.
        payload = await run_in_threadpool(service.recognize, body)
        return _json(payload, started=started)

    async def request_error(request: Request, error: RequestError) -> Response:
        return _error(str(error), error.status)

    async def http_error(request: Request, error: HTTPException) -> Response:
        if error.status_code == 404:
            message = f"no such page or API route: {request.url.path}; {_ROUTES_HINT}."
        elif error.status_code == 405:
            message = f"{request.method} is not allowed on {request.url.path}; {_ROUTES_HINT}."
        else:
            message = str(error.detail)
        return _error(message, error.status_code)

    async def server_error(request: Request, error: Exception) -> Response:
        return _error(
            f"internal error ({type(error).__name__}) while answering {request.url.path}; "
            "the server's log has the details, please report it.",
            500,
        )

    routes = [
        Route("/", index),
        Route("/api/models", api_models),
        Route("/api/synthesize", api_synthesize),
        Route("/api/recognize", api_recognize, methods=["POST"]),
        Route("/api/recordings", api_recordings),
        Route("/api/recordings/{index}", api_recording),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    app = Starlette(
        routes=routes,
        exception_handlers={
            RequestError: request_error,
            HTTPException: http_error,
            Exception: server_error,
        },
    )
    app.state.service = service
    return app
