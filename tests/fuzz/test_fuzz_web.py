"""Fuzzing the web API of `ipu serve`: bodies of any JSON shape (deeply nested, values of
every type where the routes expect others, strings with control characters) and bytes
that are not JSON, posted to every route that takes a body. Every answer is a 2xx or a
4xx with one message; never a 500. Plans and trials are not started (a stub takes a
request that passes validation), so the fuzzing measures the validation alone."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("starlette")
from starlette.testclient import TestClient  # noqa: E402

from ipu.web.app import create_app  # noqa: E402
from ipu.web.jobs import Session  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "tasks" / "box_stacking.yaml"
ROUTES = ["/api/prefs/check", "/api/prefs/save", "/api/plans", "/api/trials",
          "/api/trials/1/answer"]
ROW_KEYS = ["name", "quantifier", "type", "select_prop", "select_value", "prop",
            "relation", "value", "scope", "step"]
KEYS = ["rows", "filename", "prefs", "settings", "length", "width", "particles",
        "iterations", "seed", "plan", "world", "question", "answer", *ROW_KEYS]

scalars = (st.none() | st.booleans() | st.integers(-2**70, 2**70)
           | st.floats(allow_nan=False, allow_infinity=False)
           | st.text(alphabet=st.characters(codec="utf-8"), max_size=20)
           | st.sampled_from(["box", "level", "color", "yellow", "1", "10", "always",
                              "step", "==", "all", "model", "pymunk", "\x1b[2J"]))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=5), inner,
                                        max_size=5), max_leaves=20)
bodies = st.dictionaries(st.sampled_from(KEYS), values, max_size=6)


class Stub:
    id = 1

    def as_dict(self):
        return {"id": 1, "state": "stub"}


@pytest.fixture(scope="module")
def client(tmp_path_factory, shared_cache):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("IPU_CACHE_DIR", str(shared_cache))
        session = Session(str(TASK), ["boxes=3", "questions=2"],
                          tmp_path_factory.mktemp("web-fuzz"))
        session.start_plan = lambda *args: Stub()
        session.start_trial = lambda *args: Stub()
        yield TestClient(create_app(session, {"testserver"}), raise_server_exceptions=False)


def no_500(response):
    assert response.status_code < 500, response.text
    if response.status_code >= 400:
        assert response.json()["error"]["message"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                    HealthCheck.function_scoped_fixture])
@given(route=st.sampled_from(ROUTES), body=bodies | values)
def test_any_json_body_gets_a_2xx_or_a_4xx(client, route, body):
    no_500(client.post(route, json=body))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(route=st.sampled_from(ROUTES), depth=st.integers(17, 120_000),
       opener=st.sampled_from(["[", '{"a":']), key=st.sampled_from(["rows", "settings"]))
def test_deep_bodies_get_a_4xx(client, route, depth, opener, key):
    closer = "]" if opener == "[" else "}"
    inner = opener * depth + ("1" if opener != "[" else "") + closer * depth
    body = f'{{"{key}":{inner}}}'.encode()
    if len(body) > 256 * 1024:
        body = body[:256 * 1024]
    response = client.post(route, content=body, headers={"content-type": "application/json"})
    assert 400 <= response.status_code < 500, response.text


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(route=st.sampled_from(ROUTES), raw=st.binary(max_size=200))
def test_bytes_that_are_not_json_get_a_4xx(client, route, raw):
    no_500(client.post(route, content=raw, headers={"content-type": "application/json"}))
