"""Serving the dashboard: idle connections block nobody; another address gives a URL that works through it."""

import http.client
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from http.cookiejar import CookieJar
from pathlib import Path

import pytest

from conftest import require
require("dash", "dashboard")
require("waitress", "dashboard")

from chassisopt.dashboard.security import is_loopback, local_addresses  # noqa: E402
from chassisopt.dashboard.server import listen  # noqa: E402

SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.fixture
def served(tmp_path):
    # a study folder without a study file: serving does not depend on the study
    board, server = listen(tmp_path, host="127.0.0.1", port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield board, server
    server.shutdown()
    thread.join(10)
    server.server_close()
    assert not thread.is_alive()


def _get(port: int, token: str, path: str = "/_dash-layout", timeout: float = 30.0) -> tuple[int, float]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    start = time.perf_counter()
    conn.request("GET", path, headers={"Authorization": f"token {token}", "Host": f"127.0.0.1:{port}"})
    status = conn.getresponse().status
    conn.close()
    return status, time.perf_counter() - start


def test_twenty_idle_connections_block_no_authenticated_request(served):
    board, server = served
    port = server.server_port
    assert _get(port, board.token)[0] == 200  # warm: the layout is built once
    idle = []
    try:
        for k in range(20):
            sock = socket.create_connection(("127.0.0.1", port), timeout=5)
            if k % 2:  # half say nothing, half start a request and stall in its headers
                sock.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            idle.append(sock)
        # a server that one stalled client could block would not answer before the client's time-out
        # (how fast it answers is measured by benchmarks/bench_serving.py)
        status, _ = _get(port, board.token, timeout=10.0)
        assert status == 200
        # and without the token it is still refused, quickly
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        conn.request("GET", "/_dash-layout", headers={"Host": f"127.0.0.1:{port}"})
        assert conn.getresponse().status == 403
        conn.close()
    finally:
        for sock in idle:
            sock.close()


def test_allow_host_adds_a_name_and_the_token_is_still_needed(tmp_path):
    board, server = listen(tmp_path, host="127.0.0.1", port=0, allow_hosts=("dash.example",))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        port = server.server_port
        for host, token, expected in ((f"dash.example:{port}", board.token, 200),
                                      (f"dash.example:{port}", None, 403),
                                      (f"other.example:{port}", board.token, 403)):
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
            conn.request("GET", "/_dash-layout", headers={"Host": host, **(
                {"Authorization": f"token {token}"} if token else {})})
            assert conn.getresponse().status == expected, (host, token)
            conn.close()
    finally:
        server.shutdown()
        thread.join(10)
        server.server_close()


def _non_loopback_ipv4() -> str | None:
    return next((a for a in local_addresses() if ":" not in a and not is_loopback(a)), None)


@pytest.mark.parametrize("bind", ["address", "every interface"])
def test_host_with_another_address_prints_a_url_that_works_through_it(tmp_path, bind):
    address = _non_loopback_ipv4()
    if address is None:
        pytest.skip("this machine has no non-loopback IPv4 address")
    host = address if bind == "address" else "0.0.0.0"
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.Popen([sys.executable, "-c", "from chassisopt.cli import main; main()", "dashboard",
                             str(tmp_path), "--host", host, "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env)
    try:
        lines = []
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line.strip())
            if line.startswith("open "):
                break
        url = next((ln.removeprefix("open ") for ln in lines if ln.startswith("open ")), None)
        assert url is not None, lines
        assert re.match(rf"^http://{re.escape(address)}:\d+/\?token=[\w-]+$", url), url
        assert any(ln.startswith(f"warning: the dashboard listens on {host}") for ln in lines), lines
        # the printed URL, as a colleague's browser opens it: token -> cookie -> page
        opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(CookieJar()))
        with opener.open(url, timeout=30) as answer:
            assert answer.status == 200 and b"chassisopt dashboard" in answer.read()
        base = url.split("?")[0]
        with pytest.raises(urllib.error.HTTPError) as refused:  # without the token: refused
            urllib.request.urlopen(base, timeout=30)
        assert refused.value.code == 403
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
