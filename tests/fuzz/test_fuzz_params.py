"""Fuzzing parameters: any `-p NAME=VALUE` on a shipped task checks, or is refused with
exit 2 in our words; planning with an accepted value never ends in an internal error.

Values are drawn from the numbers that broke planning before (inf, 1e308, subnormals,
huge integers, negative zero), from text, and from ordinary values near the defaults.
The default run is bounded; `-m slow` runs more examples.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ipu.cli.main import main
from ipu.dsl import load_task_file

ROOT = Path(__file__).resolve().parents[2]
TASKS = sorted(str(p.relative_to(ROOT)) for p in ROOT.glob("tasks/*.yaml"))
ODD = ["inf", "-inf", "nan", "1e308", "-1e308", "1e309", "1e-320", "1e-300", "5e-324",
       "-0", "-0.0", "0", "1", "-1", "2", "0.5", "1.5", "99999999999999999999999", "2**63",
       "1e12", "1e13", "true", "false", "yes", "", "x", "basic", "[1]", "0x10", "1_0"]
PLANNABLE = ["tasks/tiger.yaml", "tasks/box_stacking.yaml"]
TINY = ["--length", "2", "--width", "2", "--particles", "20", "--iterations", "1", "--quiet"]


def param_names(task: str) -> list[str]:
    return [str(n) for n in (load_task_file(ROOT / task).params or {})]


NAMES = {t: param_names(t) for t in TASKS}
values = st.one_of(st.sampled_from(ODD),
                   st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.integers(min_value=-10**30, max_value=10**30).map(str))


@pytest.fixture(autouse=True)
def _at_root(monkeypatch, shared_cache):
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_parameter_value_checks_or_is_refused(data, capsys):
    task = data.draw(st.sampled_from([t for t in TASKS if NAMES[t]]))
    name = data.draw(st.sampled_from(NAMES[task]))
    value = data.draw(values)
    status = main(["check", task, "-p", f"{name}={value}"])
    err = capsys.readouterr().err
    assert status in (0, 2), err
    assert "internal error" not in err


def _plan_with_an_accepted_value(data, capsys, tmp_path):
    task = data.draw(st.sampled_from(PLANNABLE))
    name = data.draw(st.sampled_from(NAMES[task]))
    value = data.draw(st.sampled_from(ODD))
    if main(["check", task, "-p", f"{name}={value}"]) != 0:
        return
    capsys.readouterr()
    status = main(["plan", task, "-p", f"{name}={value}", *TINY, "-o",
                   str(tmp_path / "p.json")])
    err = capsys.readouterr().err
    assert status in (0, 2), err
    assert "internal error" not in err


# Each accepted value is a task compiled of its own (up to half a minute): few examples
# by default, more with the slow checks.
@settings(max_examples=6, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_planning_with_an_accepted_value_never_fails_inside(data, capsys, tmp_path):
    _plan_with_an_accepted_value(data, capsys, tmp_path)


@pytest.mark.slow
@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_planning_with_more_accepted_values_never_fails_inside(data, capsys, tmp_path):
    _plan_with_an_accepted_value(data, capsys, tmp_path)
