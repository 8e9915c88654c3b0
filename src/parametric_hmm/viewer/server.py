"""Running the viewer: a uvicorn server in a background thread, and the blocking ``serve``."""

from __future__ import annotations

import ipaddress
import threading
import time
import webbrowser

import uvicorn

from .app import create_app

__all__ = ["RunningServer", "serve", "start_server"]


class RunningServer:
    """A uvicorn server answering in a background thread; ``stop()`` ends it.

    Use :func:`start_server` to make one; it is also a context manager.
    """

    def __init__(self, server: uvicorn.Server, thread: threading.Thread, host: str, port: int):
        self._server = server
        self._thread = thread
        self.host = host
        """The address listened on, e.g. ``127.0.0.1``."""
        self.port = port
        """The TCP port listened on."""

    @property
    def url(self) -> str:
        """Address of the page, e.g. ``http://127.0.0.1:8050/``."""
        shown = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{shown}:{self.port}/"

    def stop(self, timeout: float = 10.0) -> None:
        """Ask the server to finish its open requests and wait for its thread."""
        self._server.should_exit = True
        self._thread.join(timeout)

    def wait(self) -> None:
        """Block until the server stops (Ctrl-C raises KeyboardInterrupt here)."""
        while self._thread.is_alive():
            self._thread.join(0.5)

    def __enter__(self) -> RunningServer:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def start_server(
    app, *, host: str = "127.0.0.1", port: int = 8050, timeout: float = 30.0
) -> RunningServer:
    """Serve an ASGI app from a background thread once it listens.

    Parameters
    ----------
    app : ASGI application, e.g. from :func:`create_app`
    host : str
        Address to bind. The default answers this computer only; any other
        address lets other machines reach the models.
    port : int
        TCP port; 0 picks a free one (read it from ``url``).
    timeout : float
        Seconds to wait for the server to listen.

    Raises
    ------
    OSError
        If the server could not listen (for example, the port is taken).
    """
    config = uvicorn.Config(app, host=host, port=port, log_level="warning", lifespan="off")
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, name="phmm-view", daemon=True)
    thread.start()
    deadline = time.monotonic() + timeout
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            server.should_exit = True
            raise OSError(f"the viewer could not listen on {host}:{port} (is the port taken?).")
        time.sleep(0.01)
    bound_host, bound_port = server.servers[0].sockets[0].getsockname()[:2]
    return RunningServer(server, thread, bound_host, bound_port)


def serve(
    models,
    recordings=None,
    *,
    host: str = "127.0.0.1",
    port: int = 8050,
    open_browser: bool = True,
    observation_noise: float = 0.0,
) -> None:
    """Serve the viewer for some models until interrupted (Ctrl-C).

    Prints the page's address and opens it in the default browser unless
    ``open_browser`` is False. Parameters as for :func:`create_app` and
    :func:`start_server`; binding to anything but the loopback address
    (127.0.0.1) is the caller's explicit choice.
    """
    app = create_app(models, recordings, observation_noise=observation_noise)
    running = start_server(app, host=host, port=port)
    names = ", ".join(models)
    print(f"phmm view: {names} at {running.url}  (Ctrl-C stops)", flush=True)
    if not ipaddress.ip_address(running.host).is_loopback:
        print(
            f"phmm view: listening on {running.host}: other machines on the network can "
            "reach these models (the default, 127.0.0.1, is this computer only)",
            flush=True,
        )
    if open_browser:
        webbrowser.open(running.url)
    try:
        running.wait()
    except KeyboardInterrupt:
        pass
    finally:
        running.stop()
