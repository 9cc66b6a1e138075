"""`ipu export tasks/tiger.yaml` is the classic tiger.pomdp (Kaelbling, Littman &
Cassandra 1998, as distributed by Cassandra), up to the names of states, actions and
observations."""

import itertools
import os
from pathlib import Path

import numpy as np
import pytest

from ipu.cli import main as cli
from ipu.compiler.export import parse_pomdp, pomdp_text, read_pomdp

TASKS = Path(__file__).resolve().parents[2] / "tasks"


def _arrays(m):
    return m.transitions(), m.O, m.R, m.start


def equivalence(ours, theirs, tol=1e-9):
    """(mapping, None) if the models are equal up to a renaming of states, actions and
    observations, else (None, what differs under the closest renaming)."""
    if ours.shape != theirs.shape:
        return None, f"shapes (states, actions, observations) {ours.shape} != {theirs.shape}"
    if abs(ours.discount - theirs.discount) > tol:
        return None, f"discount {ours.discount} != {theirs.discount}"
    T1, O1, R1, b1 = _arrays(ours)
    T2, O2, R2, b2 = _arrays(theirs)
    S, A, n_obs = ours.shape
    best = None
    for ps in itertools.permutations(range(S)):
        ps = list(ps)
        for pa in itertools.permutations(range(A)):
            pa = list(pa)
            for po in itertools.permutations(range(n_obs)):
                po = list(po)
                diffs = {
                    "T": np.abs(T1[np.ix_(pa, ps, ps)] - T2).max(),
                    "O": np.abs(O1[np.ix_(pa, ps, po)] - O2).max(),
                    "R": np.abs(R1[np.ix_(pa, ps)] - R2).max(),
                    "start": np.abs(b1[ps] - b2).max(),
                }
                total = sum(diffs.values())
                if best is None or total < best[0]:
                    best = (total, (ps, pa, po), diffs)
    total, (ps, pa, po), diffs = best
    if total <= tol:
        return {"states": [ours.states[i] for i in ps], "actions": [ours.actions[i] for i in pa],
                "observations": [ours.observations[i] for i in po]}, None
    where = ", ".join(f"{k} off by {v:g}" for k, v in diffs.items() if v > tol)
    return None, (f"closest renaming {[ours.actions[i] for i in pa]} / "
                  f"{[ours.states[i] for i in ps]} / {[ours.observations[i] for i in po]}: "
                  f"{where}")


@pytest.fixture(scope="module")
def classic(classic_tiger_text):
    return parse_pomdp(classic_tiger_text)


def test_the_classic_text_reads_as_published(classic):
    T, O, R, start = _arrays(classic)
    assert classic.shape == (2, 3, 2) and classic.discount == 0.95
    assert np.array_equal(T[0], np.eye(2)) and np.allclose(T[1:], 0.5)
    assert np.allclose(O[0], [[0.85, 0.15], [0.15, 0.85]]) and np.allclose(O[1:], 0.5)
    assert np.allclose(R, [[-1, -1], [-100, 10], [10, -100]])
    assert np.allclose(start, 0.5)


def test_tiger_task_is_the_classic_model(flat_of, classic):
    mapping, why = equivalence(flat_of("tiger.yaml"), classic)
    assert mapping is not None, f"tasks/tiger.yaml is not the classic tiger.pomdp: {why}"


def _cli(argv):
    return cli.main(argv)


def test_cli_export_file_is_the_classic_model(tmp_path, classic, capsys):
    out = tmp_path / "tiger.pomdp"
    assert _cli(["export", str(TASKS / "tiger.yaml"), "--format", "pomdp", "-o", str(out)]) == 0
    assert "2 states, 3 actions, 2 observations" in capsys.readouterr().out
    assert sorted(os.listdir(tmp_path)) == ["tiger.pomdp"]          # no temporary left
    mapping, why = equivalence(read_pomdp(out), classic)
    assert mapping is not None, f"`ipu export tasks/tiger.yaml` is not tiger.pomdp: {why}"


def test_cli_export_to_stdout(capsys, flat_of):
    assert _cli(["export", str(TASKS / "tiger.yaml"), "--format", "pomdp"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# Exported by ipu")
    back = parse_pomdp(text)
    assert equivalence(back, flat_of("tiger.yaml"))[0] is not None


def test_write_then_read_gives_the_same_model(classic):
    back = parse_pomdp(pomdp_text(classic))
    assert back.states == classic.states and back.actions == classic.actions
    for x, y in zip(_arrays(back), _arrays(classic)):
        assert np.allclose(x, y, atol=1e-15)


def test_cli_refuses_an_unknown_format_and_too_many_states(capsys):
    assert _cli(["export", str(TASKS / "tiger.yaml"), "--format", "json"]) == 2
    assert "invalid choice" in capsys.readouterr().err
    assert _cli(["export", str(TASKS / "rock_sample.yaml"), "--max-states", "10"]) == 2
    err = capsys.readouterr().err
    assert "more than 10 states" in err and "--max-states" in err
