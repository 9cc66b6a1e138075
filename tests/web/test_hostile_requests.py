"""Requests no page sends: bodies nested deep enough to break a recursive parser, values
of the wrong JSON type, and clients that send half a request. Each gets a 4xx with one
message (or its connection closed), never a 500 or a connection held for ever."""

import socket
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("starlette")
from starlette.testclient import TestClient  # noqa: E402

from ipu.web.app import create_app  # noqa: E402
from ipu.web.jobs import Session  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "tasks" / "box_stacking.yaml"
ROW = dict(type="box", select_prop="color", select_value="yellow", prop="level",
           relation="!=", value="1")
HEADERS = {"content-type": "application/json"}


@pytest.fixture
def client(tmp_path, shared_cache, monkeypatch):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    app = create_app(Session(str(TASK), ["boxes=3", "questions=2"], tmp_path), {"testserver"})
    return TestClient(app, raise_server_exceptions=False)


@pytest.mark.parametrize("route", ["/api/prefs/check", "/api/plans", "/api/trials"])
def test_a_body_nested_100000_deep_is_a_400(client, route):
    body = b'{"rows":' + b"[" * 100_000 + b"]" * 100_000 + b"}"
    assert len(body) < 256 * 1024
    response = client.post(route, content=body, headers=HEADERS)
    assert response.status_code == 400
    assert "nested deeper than" in response.json()["error"]["message"]


def test_a_body_nested_within_the_limit_is_read(client):
    response = client.post("/api/prefs/check", json={"rows": [ROW]})
    assert response.status_code == 200 and response.json()["ok"]


@pytest.mark.parametrize("route, body, field", [
    ("/api/prefs/check", {"rows": [ROW | {"scope": "step", "step": True}]}, "step"),
    ("/api/prefs/check", {"rows": [ROW | {"scope": "step", "step": "3"}]}, "step"),
    ("/api/prefs/check", {"rows": [ROW | {"value": 1}]}, "value"),
    ("/api/plans", {"settings": {"particles": "10"}}, "particles"),
    ("/api/plans", {"settings": {"seed": True}}, "seed"),
    ("/api/plans", {"settings": {"length": 5.0}}, "length"),
    ("/api/trials", {"plan": "1"}, "plan"),
    ("/api/trials", {"plan": 1, "seed": False}, "seed"),
])
def test_a_value_of_the_wrong_type_is_refused_not_converted(client, route, body, field):
    response = client.post(route, json=body)
    assert response.status_code == 400, response.text
    assert field in response.json()["error"]["message"]
    assert client.get("/api/plans/1").status_code == 400          # no plan started


def test_nan_in_a_body_is_refused(client):
    response = client.post("/api/plans", content=b'{"settings": {"particles": NaN}}',
                           headers=HEADERS)
    assert response.status_code == 400


def test_half_sent_headers_do_not_hold_a_connection(monkeypatch):
    import uvicorn
    from starlette.applications import Starlette

    from ipu.web.server import HeaderTimeoutProtocol, config
    monkeypatch.setattr(HeaderTimeoutProtocol, "header_timeout", 0.5)
    sock = socket.create_server(("127.0.0.1", 0))
    server = uvicorn.Server(config(Starlette()))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    try:
        port = sock.getsockname()[1]
        deadline = time.monotonic() + 10
        while not server.started and time.monotonic() < deadline:
            time.sleep(0.05)
        with socket.create_connection(("127.0.0.1", port), 2) as c:
            c.settimeout(5)
            c.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            started = time.monotonic()
            assert c.recv(1024) == b""                     # closed, not waiting
            assert time.monotonic() - started < 3
        with socket.create_connection(("127.0.0.1", port), 2) as c:   # still serving
            c.settimeout(5)
            c.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            assert c.recv(1024).startswith(b"HTTP/1.1 404")
    finally:
        server.should_exit = True
        thread.join(10)
