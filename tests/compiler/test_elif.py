"""`elif:` in an if effect: the first branch whose condition holds runs, in the compiled
kernels and the reference interpreter alike; its condition is checked like `if`'s."""

from pathlib import Path

import numpy as np
import pytest

from ipu.compiler import check_task, compile_task
from ipu.compiler.interpret import Interpreter
from ipu.dsl import load_task_file, load_task_text

TASK = Path(__file__).with_name("elif_dial.yaml")


@pytest.fixture(scope="module")
def model(shared_cache):
    task = check_task(load_task_file(TASK))
    return compile_task(task, TASK.read_text(), cache_dir=shared_cache)


def test_each_branch_runs_for_its_value_in_both_engines(model):
    interp = Interpreter(model.task)
    mode = model.layout.names.index("d.mode")
    s = model.sample_initial(1, 0)[0]
    seen = []
    for _ in range(4):
        out = np.empty_like(s)
        model.kernels.step(s, 0, out, np.zeros(1))
        ref = interp.step([int(v) for v in s], 0, [0.0])
        assert list(out[:len(ref.state)]) == list(ref.state)
        seen.append(int(out[mode]))
        s = out
    assert seen == [1, 2, 3, 0]                 # if, elif, elif, else


def test_an_elif_condition_must_be_a_condition():
    text = TASK.read_text().replace("{if: d.value == 1,", "{if: d.value + 1,")
    with pytest.raises(Exception, match="the condition of 'elif' must be true or false"):
        check_task(load_task_text(text, str(TASK)))
