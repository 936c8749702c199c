"""Serving the dashboard: loopback by default, a token in the printed URL, the Host header checked.

``chassisopt dashboard STUDY`` calls :func:`serve`. Binding an address other than
a loopback one needs ``--host`` (an explicit choice) and prints a warning: anyone
who can reach that address and learns the URL sees the study.

The server is waitress: connections are read by one event loop and a request
reaches one of :data:`THREADS` worker threads only once it has arrived whole, so
an idle or slow client holds no thread and blocks nobody; a connection silent
for :data:`CHANNEL_TIMEOUT` seconds is closed. Bound to every interface
(``--host 0.0.0.0``), the printed URL names the machine's first non-loopback
address, the one another machine reaches.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from .security import TokenGuard, allowed_hosts, is_loopback, local_addresses, new_token
from .state import DashboardState

__all__ = ["Dashboard", "Server", "build", "listen", "serve", "bind_warning", "CHANNEL_TIMEOUT", "THREADS"]

#: worker threads answering requests (the Explore page asks several figures at once)
THREADS = 8
#: s: a connection without any traffic for this long is closed (an idle or stalled client)
CHANNEL_TIMEOUT = 60


@dataclass
class Dashboard:
    """A dashboard ready to serve: the guarded WSGI application, its state, the Dash app and the token."""

    wsgi: Callable
    state: DashboardState
    dash: object
    token: str
    host: str
    port: int

    @property
    def url(self) -> str:
        """The address to open; bound to every interface, through the address another machine reaches."""
        host = self.host
        if host in ("0.0.0.0", "::", ""):
            reachable = [a for a in local_addresses() if not is_loopback(a)]
            host = reachable[0] if reachable else "127.0.0.1"
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port}/?token={self.token}"


def build(study: str | Path, *, host: str = "127.0.0.1", port: int = 8050, allow_run: bool = False,
          token: str | None = None, sample_only: bool = False, allow_hosts: Sequence[str] = ()) -> Dashboard:
    """The dashboard of *study* behind the token guard (nothing is bound yet).

    Parameters
    ----------
    study : path
        Study folder or study file (may not exist yet: Set up writes it).
    host, port : str, int
        The address the server will bind; the Host header must name it.
    allow_run : bool
        Let Set up start ``chassisopt run``.
    token : str, optional
        Default: a new random token (:func:`~chassisopt.dashboard.security.new_token`).
    allow_hosts : sequence of str
        More names the Host header may give (``--allow-host``), besides the bound addresses.
    """
    from .app import create_app

    state = DashboardState(study, allow_run=allow_run, sample_only=sample_only)
    app = create_app(state)
    token = token or new_token()
    guard = TokenGuard(app.server.wsgi_app, token, allowed_hosts(host, port, extra=allow_hosts), port=port)
    app.server.wsgi_app = guard  # the Flask app itself now answers only through the guard
    return Dashboard(app.server, state, app, token, host, port)


def bind_warning(host: str, port: int, *, allow_run: bool = False) -> str | None:
    """The warning printed when the dashboard listens on an address other than loopback (None otherwise)."""
    if is_loopback(host):
        return None
    return (f"warning: the dashboard listens on {host}, not only on this machine: anyone who can reach "
            f"{host}:{port} and learns the URL (its token) can see this study" + (" and start runs" if allow_run
                                                                                 else ""))


class Server:
    """The dashboard's HTTP server (waitress), bound on construction.

    Parameters
    ----------
    app : WSGI application
    host : str
    port : int
        0: a free port (:attr:`server_port` tells which).
    threads : int
    channel_timeout : int, s
        A connection silent this long is closed.
    """

    def __init__(self, app: Callable, host: str, port: int, *, threads: int = THREADS,
                 channel_timeout: int = CHANNEL_TIMEOUT) -> None:
        from waitress.server import create_server

        self._channels: dict = {}  # the serving loop's sockets: the listening one and every connection
        self._server = create_server(app, map=self._channels, host=host, port=port, threads=threads,
                                     channel_timeout=channel_timeout,
                                     cleanup_interval=max(1, min(30, channel_timeout // 2)), ident="chassisopt",
                                     expose_tracebacks=False, clear_untrusted_proxy_headers=True)

    @property
    def server_port(self) -> int:
        return int(self._server.effective_port)

    def serve_forever(self) -> None:
        """Serve until :meth:`shutdown` (from another thread) or an interrupt."""
        self._server.run()

    def shutdown(self) -> None:
        """Stop :meth:`serve_forever`: every connection and the listening socket close in the serving loop."""
        from waitress import wasyncore

        channels = self._channels
        self._server.trigger.pull_trigger(lambda: wasyncore.close_all(channels))

    def server_close(self) -> None:
        """Stop the worker threads and close what is still open."""
        from waitress import wasyncore

        self._server.task_dispatcher.shutdown()
        wasyncore.close_all(self._channels)


def listen(study: str | Path, *, host: str = "127.0.0.1", port: int = 8050, allow_run: bool = False,
           sample_only: bool = False, allow_hosts: Sequence[str] = ()) -> tuple[Dashboard, Server]:
    """Bind *host*:*port* (0: a free port) and build the dashboard for the bound port.

    Returns
    -------
    (Dashboard, Server)
        ``server.serve_forever()`` serves it (threaded, debug off).
    """
    holder: list[Callable] = []
    server = Server(lambda environ, start: holder[0](environ, start), host, port)
    board = build(study, host=host, port=server.server_port, allow_run=allow_run, sample_only=sample_only,
                  allow_hosts=allow_hosts)
    holder.append(board.wsgi)
    return board, server


def serve(study: str | Path, *, host: str = "127.0.0.1", port: int = 8050, allow_run: bool = False,
          allow_hosts: Sequence[str] = (), echo: Callable[[str], None] = print) -> None:
    """Serve the dashboard until interrupted (threaded, debug off)."""
    warning = bind_warning(host, port, allow_run=allow_run)
    if warning:
        echo(warning)
    board, server = listen(study, host=host, port=port, allow_run=allow_run, allow_hosts=allow_hosts)
    # the candidate set of a finished search is prepared before the first page asks for it
    board.state.candidates()
    echo(f"chassisopt dashboard of {board.state.file}")
    echo(f"open {board.url}")
    sys.stdout.flush()
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        echo("dashboard stopped")
    finally:
        server.server_close()
