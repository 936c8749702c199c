"""Access control of the dashboard server: a token on every request and a checked Host header.

The dashboard shows (and, with ``--allow-run``, starts) what a study computes, so it
answers only the person who started it, the way Jupyter does:

* a random token (:func:`new_token`, 256 bits) is printed in the URL; a request
  carries it once in the query string (``?token=...``), the answer sets an HttpOnly,
  SameSite=Strict cookie and redirects to the same address without the token;
  later requests (the page, its scripts, Dash's ``_dash-update-component`` calls)
  carry the cookie; scripts may send ``Authorization: token ...`` instead;
* the Host header must name the address the server is bound to (a DNS-rebinding
  page cannot reach a server on 127.0.0.1 under a foreign name);
* a state-changing request (POST) whose Origin header names another site is
  refused (the SameSite cookie already keeps a foreign page's POST from being
  authenticated; the Origin check refuses it before any callback runs).

Every refusal is a plain-text 403 naming the reason, before the request reaches
the application.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
import socket
from collections.abc import Callable, Iterable
from http.cookies import SimpleCookie
from urllib.parse import parse_qsl, urlencode, urlsplit

__all__ = ["new_token", "allowed_hosts", "local_addresses", "TokenGuard", "is_loopback"]

#: the cookie carrying the token after the first request (the port is added: two dashboards on one
#: machine keep apart)
COOKIE_PREFIX = "chassisopt_dashboard_"


def new_token() -> str:
    """A random URL-safe token of 32 bytes (256 bits), from :mod:`secrets`."""
    return secrets.token_urlsafe(32)


def is_loopback(host: str) -> bool:
    """Whether *host* (an address or ``localhost``) is on the loopback interface."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _with_port(name: str, port: int) -> str:
    name = name.lower()
    if ":" in name and not name.startswith("["):  # a bare IPv6 address
        name = f"[{name}]"
    return f"{name}:{port}"


def local_addresses() -> list[str]:
    """The addresses of this machine's network interfaces, loopback ones included, best first.

    On Linux the IPv4 address of every interface (``SIOCGIFADDR``) and the IPv6 ones of
    ``/proc/net/if_inet6``; everywhere, the addresses the machine's names resolve to.
    Non-loopback IPv4 addresses come first: the one to print in a URL for another machine.
    """
    found: list[str] = []
    try:
        import fcntl
        import struct

        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            for _, name in socket.if_nameindex():
                try:
                    packed = fcntl.ioctl(sock.fileno(), 0x8915, struct.pack("256s", name.encode()[:15]))  # SIOCGIFADDR
                except OSError:  # an interface without an IPv4 address
                    continue
                found.append(socket.inet_ntoa(packed[20:24]))
    except (ImportError, OSError, AttributeError):  # not Linux: the names below still resolve
        pass
    try:
        with open("/proc/net/if_inet6", encoding="ascii") as fh:
            for line in fh:
                digits = line.split()[0]
                found.append(str(ipaddress.IPv6Address(int(digits, 16))))
    except (OSError, ValueError, IndexError):
        pass
    for name in (socket.gethostname(), socket.getfqdn()):
        try:
            found += [str(info[4][0]) for info in socket.getaddrinfo(name, None)]
        except OSError:  # a name that does not resolve adds nothing
            continue
    unique = [a for a in dict.fromkeys(found) if not ipaddress.ip_address(a.split("%")[0]).is_link_local]

    def rank(address: str) -> tuple[int, int]:
        ip = ipaddress.ip_address(address)
        return (int(ip.is_loopback), int(ip.version == 6))

    return sorted(unique, key=rank)


def allowed_hosts(host: str, port: int, *, extra: Iterable[str] = ()) -> frozenset[str]:
    """Host header values the server answers, for a server bound to *host*:*port*.

    Bound to a loopback address: that address, ``localhost`` and ``127.0.0.1``.
    Bound to one other address: that address. Bound to every interface
    (``0.0.0.0`` or ``::``): every address of the machine (:func:`local_addresses`),
    its name and its fully qualified name, and the loopback names. *extra* adds names
    (``--allow-host``: the name a colleague's browser uses, a DNS alias); the token is
    still needed on every request.
    """
    names = {host}
    if is_loopback(host):
        names |= {"localhost", "127.0.0.1", "::1"}
    elif host in ("0.0.0.0", "::", ""):
        names = {"localhost", socket.gethostname(), socket.getfqdn(), *local_addresses()}
    names |= {str(n).strip() for n in extra}
    return frozenset(_with_port(n, port) for n in names if n)


def _cookie_header(name: str, value: str) -> str:
    return f"{name}={value}; Path=/; HttpOnly; SameSite=Strict"


class TokenGuard:
    """WSGI middleware: answers only requests with the token and an allowed Host header.

    Parameters
    ----------
    app : WSGI application
        The dashboard (the Flask server of the Dash app).
    token : str
        The secret every request must carry (query string once, then the cookie).
    hosts : iterable of str
        Allowed Host header values, ``name:port`` (see :func:`allowed_hosts`).
    port : int
        The port, for the cookie's name.
    """

    def __init__(self, app: Callable, token: str, hosts: Iterable[str], *, port: int) -> None:
        if not token or len(token) < 16:
            raise ValueError("dashboard token: must be at least 16 characters")
        self.app = app
        self.token = token
        self.hosts = frozenset(h.lower() for h in hosts)
        self.cookie = f"{COOKIE_PREFIX}{port}"

    # -- checks ------------------------------------------------------------------------
    def _matches(self, value: str | None) -> bool:
        return value is not None and hmac.compare_digest(value.encode(), self.token.encode())

    def _cookie_token(self, environ: dict) -> str | None:
        raw = environ.get("HTTP_COOKIE")
        if not raw:
            return None
        jar = SimpleCookie()
        try:
            jar.load(raw)
        except Exception:  # noqa: BLE001 - a malformed cookie header is the same as none
            return None
        morsel = jar.get(self.cookie)
        return morsel.value if morsel is not None else None

    def _header_token(self, environ: dict) -> str | None:
        auth = environ.get("HTTP_AUTHORIZATION", "")
        scheme, _, value = auth.partition(" ")
        return value.strip() if scheme.lower() == "token" and value else None

    def _origin_ok(self, environ: dict) -> bool:
        origin = environ.get("HTTP_ORIGIN")
        if origin is None or environ.get("REQUEST_METHOD", "GET") in ("GET", "HEAD", "OPTIONS"):
            return True
        netloc = urlsplit(origin).netloc.lower()
        return netloc in self.hosts

    # -- WSGI ----------------------------------------------------------------------------
    def __call__(self, environ: dict, start_response: Callable):
        host = environ.get("HTTP_HOST", "").lower()
        if host not in self.hosts:
            return _refuse(start_response, f"Host header {host or '(none)'!r} is not this dashboard's address")
        if not self._origin_ok(environ):
            return _refuse(start_response, "cross-origin request refused")
        query = parse_qsl(environ.get("QUERY_STRING", ""), keep_blank_values=True)
        from_query = next((v for k, v in query if k == "token"), None)
        if from_query is not None:
            if not self._matches(from_query):
                return _refuse(start_response, "wrong token")
            # set the cookie and drop the token from the address (and from later Referer headers)
            rest = urlencode([(k, v) for k, v in query if k != "token"])
            location = environ.get("SCRIPT_NAME", "") + environ.get("PATH_INFO", "/") + (f"?{rest}" if rest else "")
            start_response("303 See Other", [("Location", location), ("Set-Cookie", _cookie_header(self.cookie,
                           self.token)), ("Cache-Control", "no-store"), ("Content-Length", "0")])
            return [b""]
        if not (self._matches(self._cookie_token(environ)) or self._matches(self._header_token(environ))):
            return _refuse(start_response, "this dashboard needs its token: open the URL it printed "
                                           "(…/?token=...)")

        def guarded_start(status, headers, exc_info=None):
            headers = list(headers) + [("X-Frame-Options", "DENY"), ("X-Content-Type-Options", "nosniff"),
                                       ("Referrer-Policy", "no-referrer"),
                                       ("Content-Security-Policy", "frame-ancestors 'none'")]
            return start_response(status, headers, exc_info) if exc_info else start_response(status, headers)

        return self.app(environ, guarded_start)


def _refuse(start_response: Callable, why: str):
    body = f"403 Forbidden: {why}\n".encode()
    start_response("403 Forbidden", [("Content-Type", "text/plain; charset=utf-8"),
                                     ("Content-Length", str(len(body))), ("Cache-Control", "no-store")])
    return [body]
