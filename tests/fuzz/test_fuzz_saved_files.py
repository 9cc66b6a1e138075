"""Fuzzing the files ipu reads back: a damaged policy or knowledge file (a field
deleted, a value of another type, an index out of range, a huge number, a list cut
short) is refused with exit 2 in our words, never an internal error or a signal, and
`ipu run --knowledge` leaves a damaged knowledge file as it was.

One small policy of the parcel-sorting task (one parcel of hidden weight) is planned
once, and one trial keeps what it learnt; every example (100 a run) mutates a copy.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ipu.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
TASK = "tasks/parcel_sorting.yaml"
PARAMS = ["-p", "parcels=1", "-p", "max_actions=4"]
ODD_VALUES = [None, True, -1, 0, 2**31, 2**63, 10**30, -(10**30), 1e308, float("inf"),
              float("nan"), "x", "", [], [0] * 5, {}, {"a": 1}, [[[[]]]], "9" * 400]


@pytest.fixture(scope="module")
def saved(tmp_path_factory, shared_cache):
    """(policy document, knowledge document) of a plan and a trial."""
    folder = tmp_path_factory.mktemp("saved")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(ROOT)
        mp.setenv("IPU_CACHE_DIR", str(shared_cache))
        policy, knowledge = folder / "p.json", folder / "k.json"
        assert main(["plan", TASK, *PARAMS, "--length", "4", "--width", "3", "--quiet",
                     "-o", str(policy)]) == 0
        assert main(["run", str(policy), "--seed", "1", "--json",
                     "--knowledge", str(knowledge)]) == 0
    return json.loads(policy.read_text()), json.loads(knowledge.read_text())


@pytest.fixture(autouse=True)
def _at_root(monkeypatch, shared_cache):
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))


def paths_of(doc, prefix=()):
    """Every path into a JSON document (dict keys and list indices)."""
    yield prefix
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from paths_of(value, prefix + (key,))
    elif isinstance(doc, list):
        for i, value in enumerate(doc[:4]):          # the first few items stand for all
            yield from paths_of(value, prefix + (i,))


@st.composite
def mutated(draw, doc):
    doc = copy.deepcopy(doc)
    paths = [p for p in paths_of(doc) if p]
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(paths))
        parent = doc
        try:
            for key in path[:-1]:
                parent = parent[key]
            key = path[-1]
            how = draw(st.sampled_from(["delete", "replace", "bump", "truncate"]))
            if how == "delete":
                del parent[key]
            elif how == "replace":
                parent[key] = draw(st.sampled_from(ODD_VALUES))
            elif how == "bump" and isinstance(parent[key], int) and not isinstance(
                    parent[key], bool):
                parent[key] += draw(st.sampled_from([1, 7, 1000, 2**40, -1]))
            elif how == "truncate" and isinstance(parent[key], list):
                parent[key] = parent[key][:draw(st.integers(0, max(len(parent[key]) - 1, 0)))]
        except (KeyError, IndexError, TypeError):
            pass                                      # an earlier mutation moved it
    return doc


def _run(argv, capsys) -> tuple[int, str]:
    status = main(argv)
    return status, capsys.readouterr().err


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_damaged_policy_is_refused_or_works(data, saved, tmp_path, capsys):
    doc = data.draw(mutated(saved[0]))
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc))
    command = data.draw(st.sampled_from([
        ["simulate", str(path), "--episodes", "20"],
        ["graph", str(path), "-o", str(tmp_path / "g.dot")],
        ["run", str(path), "--seed", "2", "--json"]]))
    status, err = _run(command, capsys)
    assert status in (0, 2), err
    assert "internal error" not in err


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_damaged_knowledge_file_is_refused_and_kept(data, saved, tmp_path, capsys):
    policy = tmp_path / "p.json"
    policy.write_text(json.dumps(saved[0]))
    doc = data.draw(mutated(saved[1]))
    path = tmp_path / "k.json"
    text = json.dumps(doc)
    path.write_text(text)
    command = data.draw(st.sampled_from([
        ["run", str(policy), "--seed", "3", "--json", "--knowledge", str(path)],
        ["plan", TASK, *PARAMS, "--length", "2", "--width", "2", "--quiet",
         "--knowledge", str(path), "-o", str(tmp_path / "q.json")]]))
    status, err = _run(command, capsys)
    assert status in (0, 2), err
    assert "internal error" not in err
    if status == 2:
        assert path.read_text() == text
