"""The dashboard answers only with its token and its own Host header; debug is off (Flask test client)."""

import json

import pytest

from conftest import require
require("dash", "dashboard")

from chassisopt.dashboard import build  # noqa: E402
from chassisopt.dashboard.security import TokenGuard, allowed_hosts, new_token  # noqa: E402
from chassisopt.dashboard.server import bind_warning  # noqa: E402

TOKEN = "t0ken-" + "a" * 40
BASE = "http://127.0.0.1:8050"
#: every kind of route the page uses: the page, its layout and callbacks, Dash's scripts, assets
ROUTES = ["/", "/_dash-layout", "/_dash-dependencies", "/_reload-hash", "/assets/none.css",
          "/_dash-component-suites/dash/dcc/dash_core_components.js"]


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    # a study folder without a study file: the security does not depend on the study
    return build(tmp_path_factory.mktemp("empty"), host="127.0.0.1", port=8050, token=TOKEN)


def _client(board):
    return board.wsgi.test_client()


def _callback_body() -> str:
    """The Monitor's poll, as the page sends it."""
    return json.dumps({"output": "..monitor.children...monitor-history.data..",
                       "outputs": [{"id": "monitor", "property": "children"},
                                   {"id": "monitor-history", "property": "data"}],
                       "inputs": [{"id": "monitor-poll", "property": "n_intervals", "value": 1}],
                       "changedPropIds": ["monitor-poll.n_intervals"],
                       "state": [{"id": "monitor-history", "property": "data", "value": []}]})


@pytest.mark.parametrize("route", ROUTES)
def test_requests_without_the_token_are_refused(board, route):
    r = _client(board).get(route, base_url=BASE)
    assert r.status_code == 403 and b"token" in r.data


def test_a_callback_without_the_token_is_refused(board):
    r = _client(board).post("/_dash-update-component", data=_callback_body(), content_type="application/json",
                            base_url=BASE)
    assert r.status_code == 403


def test_the_token_once_in_the_url_then_the_cookie(board):
    c = _client(board)
    r = c.get(f"/?token={TOKEN}", base_url=BASE)
    assert r.status_code == 303 and r.headers["Location"] == "/"
    cookie = r.headers["Set-Cookie"]
    assert f"={TOKEN}" in cookie and "HttpOnly" in cookie and "SameSite=Strict" in cookie
    page = c.get("/", base_url=BASE)
    assert page.status_code == 200 and (b"_dash-renderer" in page.data or b"dash_renderer" in page.data)
    assert page.headers["X-Frame-Options"] == "DENY"
    assert c.get("/_dash-layout", base_url=BASE).status_code == 200
    r = c.post("/_dash-update-component", data=_callback_body(), content_type="application/json", base_url=BASE)
    assert r.status_code == 200 and b"no study file" in r.data
    assert c.get("/_dash-component-suites/dash/dcc/dash_core_components.js", base_url=BASE).status_code in (200, 304)


def test_a_wrong_token_is_refused_in_any_form(board):
    c = _client(board)
    assert c.get("/?token=wrong", base_url=BASE).status_code == 403
    c.set_cookie("chassisopt_dashboard_8050", "wrong", domain="127.0.0.1")
    assert c.get("/", base_url=BASE).status_code == 403
    assert c.get("/", base_url=BASE, headers={"Authorization": "token wrong"}).status_code == 403
    assert c.get("/", base_url=BASE, headers={"Authorization": f"token {TOKEN}"}).status_code == 200


@pytest.mark.parametrize("host", ["evil.example:8050", "127.0.0.1:9999", "localhost.evil.example:8050", ""])
def test_a_foreign_host_header_is_refused_even_with_the_token(board, host):
    c = _client(board)
    r = c.get("/", headers={"Host": host, "Authorization": f"token {TOKEN}"})
    assert r.status_code == 403 and b"Host header" in r.data
    r = c.get(f"/?token={TOKEN}", headers={"Host": host})
    assert r.status_code == 403 and "Set-Cookie" not in r.headers


def test_the_loopback_names_are_accepted(board):
    for host in ("127.0.0.1:8050", "localhost:8050"):
        r = _client(board).get("/", headers={"Host": host, "Authorization": f"token {TOKEN}"})
        assert r.status_code == 200


def test_a_cross_origin_post_is_refused(board):
    r = _client(board).post("/_dash-update-component", data=_callback_body(), content_type="application/json",
                            base_url=BASE, headers={"Authorization": f"token {TOKEN}",
                                                    "Origin": "http://evil.example"})
    assert r.status_code == 403 and b"cross-origin" in r.data


def test_debug_is_off_and_errors_carry_no_traceback(board):
    dash_app = board.dash
    assert board.wsgi.debug is False and dash_app.config.get("suppress_callback_exceptions") is True
    assert not dash_app._dev_tools.ui and not dash_app._dev_tools.hot_reload
    c = _client(board)
    bad = json.dumps({"output": "nothing.children", "outputs": {"id": "nothing", "property": "children"},
                      "inputs": [], "changedPropIds": [], "state": []})
    r = c.post("/_dash-update-component", data=bad, content_type="application/json", base_url=BASE,
               headers={"Authorization": f"token {TOKEN}"})
    assert r.status_code >= 400 and b"Traceback" not in r.data


def test_tokens_are_random_and_long():
    tokens = {new_token() for _ in range(50)}
    assert len(tokens) == 50 and all(len(t) >= 43 for t in tokens)
    with pytest.raises(ValueError):
        TokenGuard(lambda e, s: [], "short", ["127.0.0.1:1"], port=1)


def test_only_a_loopback_address_goes_without_a_warning():
    assert bind_warning("127.0.0.1", 8050) is None and bind_warning("::1", 8050) is None
    warning = bind_warning("0.0.0.0", 8050, allow_run=True)
    assert warning.startswith("warning:") and "0.0.0.0:8050" in warning and "start runs" in warning
    assert allowed_hosts("192.0.2.10", 8050) == frozenset({"192.0.2.10:8050"})
    assert "localhost:8050" in allowed_hosts("0.0.0.0", 8050)
    assert allowed_hosts("::1", 8) >= {"[::1]:8", "localhost:8", "127.0.0.1:8"}


def test_the_command_binds_loopback_unless_told(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from chassisopt import cli

    seen = {}
    monkeypatch.setattr("chassisopt.dashboard.serve", lambda study, **kw: seen.update(kw, study=study))
    assert CliRunner().invoke(cli.app, ["dashboard", str(tmp_path)]).exit_code == 0
    assert seen["host"] == "127.0.0.1" and seen["allow_run"] is False
    CliRunner().invoke(cli.app, ["dashboard", str(tmp_path), "--host", "0.0.0.0", "--allow-run"])
    assert seen["host"] == "0.0.0.0" and seen["allow_run"] is True
