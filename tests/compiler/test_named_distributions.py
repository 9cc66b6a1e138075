"""`distributions:` names a {value: probability} table once; `x ~ NAME` draws from it
wherever it is written, exactly as the table written there would (kernels and
interpreter alike); a name it lacks or a value outside the target's domain is refused
at its place."""

from pathlib import Path

import numpy as np
import pytest

from ipu.compiler import check_task, compile_task
from ipu.compiler import ir
from ipu.compiler.export import initial_states
from ipu.compiler.interpret import Interpreter
from ipu.dsl import TaskError, load_task_file, load_task_text

TASK = Path(__file__).resolve().parent / "tasks" / "maze_restart.yaml"


@pytest.fixture(scope="module")
def model(shared_cache):
    task = check_task(load_task_file(TASK))
    return compile_task(task, TASK.read_text(), cache_dir=shared_cache)


def draws(stmts):
    for st in stmts:
        if isinstance(st, ir.Resample):
            yield st
        for part in ("then", "other", "body"):
            yield from draws(getattr(st, part, ()))


def test_a_name_stands_for_its_table_wherever_it_is_drawn(model):
    found = [st for schema in model.task.actions.values() for st in draws(schema.effects)]
    assert len(found) == 2
    inline = load_task_text(TASK.read_text().replace(
        '"me.cell ~ restart"]\n        else:\n          - if: xs',
        '"me.cell ~ {0: 0.25, 1: 0.25, 2: 0.25, 3: 0.25}"]\n        else:\n          - if: xs'),
        str(TASK))
    written = [st for schema in check_task(inline).actions.values()
               for st in draws(schema.effects)]
    values = [[(v, p.value) for v, p in st.dist] for st in (*found, *written)]
    assert values[0] == values[1] == values[2] == [(0, 0.25), (1, 0.25), (2, 0.25), (3, 0.25)]


def test_kernels_and_interpreter_draw_alike(model):
    interp = Interpreter(model.task)
    cell = model.layout.names.index("me.cell")
    seen = set()
    for state in initial_states(interp):
        for start in (5, 1):                      # the exit (east restarts), below the pit
            s = np.array(state, np.int32)
            s[cell] = start
            for a in range(model.n_actions):
                for u in np.linspace(0.01, 0.99, 9):
                    out = np.empty_like(s)
                    obs, _, _ = model.kernels.step(s, a, out, np.full(model.n_uniforms, u))
                    ref = interp.step(list(map(int, s)), a, [u] * model.n_uniforms)
                    assert (obs, list(out)) == (ref.obs, list(ref.state))
                    if out[cell] != s[cell]:
                        seen.add(int(out[cell]))
    assert {0, 1, 2, 3} <= seen                    # every restart cell was drawn


def test_an_unknown_name_is_refused_with_a_suggestion():
    text = TASK.read_text().replace('then: ["me.cell ~ restart"]', 'then: ["me.cell ~ restrat"]')
    with pytest.raises(TaskError, match="no distribution named 'restrat'") as err:
        check_task(load_task_text(text, str(TASK)))
    assert "did you mean 'restart'" in err.value.hint


def test_a_value_outside_the_targets_domain_is_refused():
    text = TASK.read_text().replace("restart: {0: 0.25,", "restart: {9: 0.25,")
    with pytest.raises(TaskError, match="cell = 9 is outside its domain 0..5") as err:
        check_task(load_task_text(text, str(TASK)))
    assert (err.value.span.line, err.value.span.col) == (16, 13)     # in the table


def test_probabilities_must_sum_to_one():
    text = TASK.read_text().replace("restart: {0: 0.25,", "restart: {0: 0.5,")
    with pytest.raises(TaskError, match="distribution 'restart' add up to 1.25") as err:
        check_task(load_task_text(text, str(TASK)))     # once, at the table, for both uses
    assert err.value.span.line == 16
