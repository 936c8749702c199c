"""Serving the dashboard: loopback by default, a token in the printed URL, the Host header checked.

``chassisopt dashboard STUDY`` calls :func:`serve`. Binding an address other than
a loopback one needs ``--host`` (an explicit choice) and prints a warning: anyone
who can reach that address and learns the URL sees the study.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .security import TokenGuard, allowed_hosts, is_loopback, new_token
from .state import DashboardState

__all__ = ["Dashboard", "build", "listen", "serve", "bind_warning"]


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
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/?token={self.token}"


def build(study: str | Path, *, host: str = "127.0.0.1", port: int = 8050, allow_run: bool = False,
          token: str | None = None, sample_only: bool = False) -> Dashboard:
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
    """
    from .app import create_app

    state = DashboardState(study, allow_run=allow_run, sample_only=sample_only)
    app = create_app(state)
    token = token or new_token()
    guard = TokenGuard(app.server.wsgi_app, token, allowed_hosts(host, port), port=port)
    app.server.wsgi_app = guard  # the Flask app itself now answers only through the guard
    return Dashboard(app.server, state, app, token, host, port)


def bind_warning(host: str, port: int, *, allow_run: bool = False) -> str | None:
    """The warning printed when the dashboard listens on an address other than loopback (None otherwise)."""
    if is_loopback(host):
        return None
    return (f"warning: the dashboard listens on {host}, not only on this machine: anyone who can reach "
            f"{host}:{port} and learns the URL (its token) can see this study" + (" and start runs" if allow_run
                                                                                 else ""))


def listen(study: str | Path, *, host: str = "127.0.0.1", port: int = 8050, allow_run: bool = False,
           sample_only: bool = False):
    """Bind *host*:*port* (0: a free port) and build the dashboard for the bound port.

    Returns
    -------
    (Dashboard, server)
        ``server.serve_forever()`` serves it, one request at a time (werkzeug, debug off).
    """
    from werkzeug.serving import make_server

    holder: list[Callable] = []
    server = make_server(host, port, lambda environ, start: holder[0](environ, start), threaded=False)
    board = build(study, host=host, port=server.server_port, allow_run=allow_run, sample_only=sample_only)
    holder.append(board.wsgi)
    return board, server


def serve(study: str | Path, *, host: str = "127.0.0.1", port: int = 8050, allow_run: bool = False,
          echo: Callable[[str], None] = print) -> None:
    """Serve the dashboard until interrupted (one request at a time, debug off)."""
    warning = bind_warning(host, port, allow_run=allow_run)
    if warning:
        echo(warning)
    board, server = listen(study, host=host, port=port, allow_run=allow_run)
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
