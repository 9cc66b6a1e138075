"""The app of `ipu serve` through Starlette's test client: every route, what it writes
(in the output folder only), the requests it refuses (other hosts, other sites, bad
bodies) with one message each, and a plan and a trial in the pymunk world with the
questions answered through the routes the dialog uses."""

import time
from pathlib import Path

import pytest

pytest.importorskip("starlette")
from starlette.testclient import TestClient  # noqa: E402

from ipu.web.app import create_app  # noqa: E402
from ipu.web.jobs import Session  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "tasks" / "box_stacking.yaml"
SCENE = ["boxes=4", "yellow_boxes=2", "questions=5", "height_limit=1"]
NO_YELLOW_ON_1 = dict(type="box", select_prop="color", select_value="yellow", prop="level",
                      relation="!=", value="1")
SMALL = {"length": 10, "width": 8, "particles": 300, "iterations": 10, "seed": 0}


@pytest.fixture
def out(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    return folder


@pytest.fixture
def client(out, shared_cache, monkeypatch):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    app = create_app(Session(str(TASK), SCENE, out), {"testserver"})
    return TestClient(app, raise_server_exceptions=False)


def error_of(response):
    return response.json()["error"]


def test_the_pages_and_the_task(client):
    assert "Preferences" in client.get("/").text
    assert "Run a trial" in client.get("/run").text
    assert client.get("/static/prefs.js").status_code == 200
    task = client.get("/api/task").json()
    assert task["task"] == "box_stacking" and task["has_world"] and task["questions"] == 5
    assert task["params"]["yellow_boxes"] == "2" and task["saved"] == []


def test_check_places_errors(client):
    good = client.post("/api/prefs/check", json={"rows": [NO_YELLOW_ON_1]}).json()
    assert good["ok"] and "require: level != 1" in good["text"]
    bad = client.post("/api/prefs/check",
                      json={"rows": [NO_YELLOW_ON_1 | {"select_value": "purple"}]}).json()
    assert not bad["ok"] and (bad["errors"][0]["row"], bad["errors"][0]["field"]) == \
        (0, "select_value")


def test_save_writes_the_checked_file_in_the_output_folder(client, out):
    saved = client.post("/api/prefs/save", json={"rows": [NO_YELLOW_ON_1],
                                                 "filename": "no_yellow"})
    assert saved.status_code == 200 and saved.json()["saved"] == "no_yellow.yaml"
    assert (out / "no_yellow.yaml").read_text() == saved.json()["text"]
    assert client.get("/api/task").json()["saved"] == ["no_yellow.yaml"]
    refused = client.post("/api/prefs/save", json={"rows": [NO_YELLOW_ON_1 | {"value": "levelx"}],
                                                   "filename": "broken.yaml"})
    assert refused.status_code == 422 and not (out / "broken.yaml").exists()


@pytest.mark.parametrize("name", ["../escape.yaml", "sub/inner.yaml", ".hidden.yaml",
                                  "/etc/passwd", "..", "a\\b.yaml", "x" * 120])
def test_nothing_is_written_outside_the_output_folder(client, out, name):
    before = sorted(p.name for p in out.parent.rglob("*"))
    answer = client.post("/api/prefs/save", json={"rows": [], "filename": name})
    assert answer.status_code == 400 and error_of(answer)["field"] in ("filename", None)
    assert sorted(p.name for p in out.parent.rglob("*")) == before


@pytest.mark.parametrize("headers, status, words", [
    ({"host": "evil.example:80"}, 403, "answers requests for testserver"),
    ({"origin": "http://evil.example"}, 403, "other sites"),
    ({"sec-fetch-site": "cross-site"}, 403, "other sites"),
    ({"content-type": "text/plain"}, 415, "send JSON"),
])
def test_requests_from_elsewhere_are_refused(client, out, headers, status, words):
    answer = client.post("/api/prefs/save", content=b'{"rows": [], "filename": "x.yaml"}',
                         headers={"content-type": "application/json", **headers})
    assert answer.status_code == status and words in error_of(answer)["message"]
    assert not (out / "x.yaml").exists()


def test_a_foreign_host_cannot_even_read(client):
    answer = client.get("/api/task", headers={"host": "rebound.example:8765"})
    assert answer.status_code == 403


@pytest.mark.parametrize("body, words", [
    (b"{not json", "not JSON"),
    (b'{"rows": [], "filename": "x.yaml", "extra": 1}', "extra"),
    (b'{"rows": [{"type": "box"}], "filename": "x.yaml"}', "rows.0.prop"),
    (b'{"rows": "all", "filename": "x.yaml"}', "rows"),
    (b'[1, 2]', "request"),
])
def test_a_malformed_body_gets_one_message(client, body, words):
    answer = client.post("/api/prefs/save", content=body,
                         headers={"content-type": "application/json"})
    assert answer.status_code == 400 and words in error_of(answer)["message"]
    assert "Traceback" not in answer.text


def test_an_oversized_body_is_refused(client):
    answer = client.post("/api/prefs/check", content=b" " * 300_000,
                         headers={"content-type": "application/json"})
    assert answer.status_code == 413


def test_unknown_addresses_and_methods(client):
    assert client.get("/api/nothing").status_code == 404
    assert error_of(client.get("/api/nothing"))["message"] == "no such page"
    assert client.get("/api/prefs/save").status_code == 405
    assert client.get("/api/plans/99").status_code == 400
    assert client.get("/api/trials/99").status_code == 400


def test_bad_plan_and_trial_requests(client):
    answer = client.post("/api/plans", json={"settings": SMALL | {"particles": 0}})
    assert answer.status_code == 400 and error_of(answer)["field"] == "settings.particles"
    answer = client.post("/api/plans", json={"prefs": "missing.yaml", "settings": SMALL})
    assert answer.status_code == 400 and "save the preferences" in error_of(answer)["hint"]
    answer = client.post("/api/trials", json={"plan": 1, "world": "model"})
    assert answer.status_code == 400 and "plan first" in error_of(answer)["message"]
    answer = client.post("/api/trials/1/answer", json={"question": 1, "answer": 1})
    assert answer.status_code == 400


def test_an_internal_error_is_a_message_not_a_traceback(client, monkeypatch):
    import ipu.web.app as app

    def broken(task):
        raise RuntimeError("secret detail")
    monkeypatch.setattr(app, "choices", broken)
    answer = client.get("/api/task")
    assert answer.status_code == 500
    assert error_of(answer)["message"] == "internal error: RuntimeError"
    assert "secret" not in answer.text and "Traceback" not in answer.text


def wait(client, url, until, timeout=600):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = client.get(url).json()
        if until(job):
            return job
        time.sleep(0.1)
    raise AssertionError(f"{url} did not finish: {job}")


def test_plan_then_a_pymunk_trial_answering_every_question(client, out):
    client.post("/api/prefs/save", json={"rows": [NO_YELLOW_ON_1], "filename": "p.yaml"})
    started = client.post("/api/plans", json={"prefs": "p.yaml", "settings": SMALL})
    assert started.status_code == 202
    plan = wait(client, "/api/plans/1", lambda j: j["state"] != "running")
    assert plan["state"] == "done", plan["error"]
    # a small deterministic task with constraints: auto plans the constrained optimum
    assert plan["result"]["solver"] == "cexact" and plan["result"]["constraint_rate"] == 1.0
    assert plan["progress"] == []               # one exhaustive search: no iterations
    assert (out / plan["result"]["policy"]).is_file()
    trial = client.post("/api/trials", json={"plan": 1, "world": "pymunk", "seed": 1}).json()
    url, answered = f"/api/trials/{trial['id']}", 0
    while True:
        job = wait(client, url, lambda j: j["state"] not in ("running",))
        if job["state"] != "asking":
            break
        question = job["question"]
        assert [c["place"] for c in question["choices"]] == [0.25, 0.75]   # two coin cells
        reply = client.post(f"{url}/answer", json={"question": question["id"], "answer": 9})
        assert reply.status_code == 400                    # not one of the answers
        first = answered == 0                  # "don't know" first: the plan replans
        assert client.post(f"{url}/answer", json={"question": question["id"],
                                                  "answer": None if first else 1}
                           ).json() == {"ok": True}
        answered += 1
    assert job["state"] == "done", job["error"]
    assert answered >= 1 and job["summary"]["questions"] == answered
    assert job["summary"]["unanswered"] == 1
    unanswered = [s for s in job["steps"] if s["question"] and not s["answered"]]
    assert len(unanswered) == 1 and unanswered[0]["observation"] == "no answer"
    assert len(job["scenes"]) == len(job["steps"]) + 1           # drawn after every step
    assert all(len(s["bodies"]) == 4 for s in job["scenes"])
    assert (out / f"trial-{trial['id']}.json").is_file()
    lines = (out / f"trial-{trial['id']}.jsonl").read_text().splitlines()
    assert len(lines) == len(job["steps"])
    assert {p.name for p in out.iterdir()} == {"p.yaml", "policy-1.json",
                                               f"trial-{trial['id']}.json",
                                               f"trial-{trial['id']}.jsonl"}


def test_a_task_without_a_world_plans_and_runs(tmp_path, shared_cache, monkeypatch):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    session = Session(str(ROOT / "tasks" / "tiger.yaml"), ["horizon=4"], tmp_path)
    client = TestClient(create_app(session, {"testserver"}), raise_server_exceptions=False)
    assert client.get("/api/task").json()["has_world"] is False
    answer = client.post("/api/trials", json={"plan": 1, "world": "pymunk"})
    assert answer.status_code == 400
    client.post("/api/plans", json={"settings": SMALL | {"length": 4}})
    plan = wait(client, "/api/plans/1", lambda j: j["state"] != "running")
    # the web app plans as `ipu plan` does by default: Tiger with a horizon exactly
    assert plan["state"] == "done" and plan["result"]["solver"] == "exact", plan["error"]
    refused = client.post("/api/trials", json={"plan": 1, "world": "pymunk"})
    assert "no world: section" in error_of(refused)["message"]
    trial = client.post("/api/trials", json={"plan": 1, "world": "model", "seed": 3}).json()
    job = wait(client, f"/api/trials/{trial['id']}", lambda j: j["state"] != "running")
    assert job["state"] == "done" and job["summary"]["actions"] == 4
    assert job["scenes"] == [None] * 5


@pytest.mark.parametrize("body", [b"\x80abc", b"1" * 5000])
def test_a_body_json_cannot_read_is_a_message(client, body):
    answer = client.post("/api/prefs/check", content=body,
                         headers={"content-type": "application/json"})
    assert answer.status_code == 400 and "not JSON" in error_of(answer)["message"]


def test_a_chunked_body_is_counted_as_it_comes(client):
    def chunks():
        for _ in range(40):
            yield b" " * 10_000
    answer = client.post("/api/prefs/check", content=chunks(),
                         headers={"content-type": "application/json"})
    assert answer.status_code == 400 and "at most 256 KiB" in error_of(answer)["message"]


@pytest.mark.parametrize("name", ["ü名.yaml", "１２.yaml", "x" * 96])
def test_only_plain_ascii_names_are_saved(client, out, name):
    answer = client.post("/api/prefs/save", json={"rows": [], "filename": name})
    assert answer.status_code == 400 and list(out.iterdir()) == []


def test_an_answer_must_be_a_number_not_true(client):
    from ipu.web.jobs import BadRequest  # noqa: F401 - the route validates first
    answer = client.post("/api/trials/1/answer", json={"question": 1, "answer": True})
    assert answer.status_code == 400


def test_a_second_session_in_the_same_folder_keeps_the_first_ones_files(out):
    (out / "policy-3.json").write_text("{}")
    (out / "trial-4.jsonl").write_text("")
    assert Session(str(TASK), SCENE, out).next_id() == 5
