"""`start:` conditions: the initial belief is the product of the priors conditioned on
them, a joint prior ("exactly one cup hides the ball", "uniform over 9 of the 12 cells").
The same in the kernels, the reference interpreter, the exact solver, the flat model
and `ipu test`; an impossible one is refused where ipu can prove it."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from ipu.cli.main import main
from ipu.compiler import check_task, compile_task
from ipu.compiler.export import initial_states
from ipu.compiler.interpret import Interpreter
from ipu.compiler.reference import ReferenceModel
from ipu.compiler.start import uniforms
from ipu.dsl import load_task_file, load_task_text

HERE = Path(__file__).resolve().parent
CUPS = HERE / "tasks" / "cups_one_ball.yaml"
GRID = HERE / "grid_start.yaml"


def compiled(path, cache):
    task = check_task(load_task_file(path))
    return compile_task(task, path.read_text(), cache_dir=cache)


@pytest.fixture(scope="module")
def cups(shared_cache):
    return compiled(CUPS, shared_cache)


@pytest.fixture(scope="module")
def grid(shared_cache):
    return compiled(GRID, shared_cache)


def balls(model, states):
    slots = [model.layout.names.index(f"cup_{i}.has_ball") for i in (1, 2, 3)]
    return states[:, slots]


def test_exactly_one_cup_hides_the_ball(cups):
    states = cups.sample_initial(3000, seed=5)
    under = balls(cups, states)
    assert (under.sum(axis=1) == 1).all()
    share = under.mean(axis=0)
    assert np.all(np.abs(share - 1 / 3) < 0.04), share     # each cup alike: 1/3 each
    assert (cups.sample_initial(3000, seed=5) == states).all()        # reproducible
    assert not (cups.sample_initial(3000, seed=6) == states).all()


def test_kernels_and_interpreter_sample_and_judge_alike(cups):
    reference = ReferenceModel(cups.task)
    assert (reference.sample_initial(200, 11) == cups.sample_initial(200, 11)).all()
    interp = Interpreter(cups.task)
    for state in initial_states(interp, conditioned=False):
        assert cups.starts(np.array(state, np.int32)) == interp.starts(list(state))


def test_a_task_without_start_draws_as_before(shared_cache):
    from ipu.compiler.reference import ReferenceModel as Ref
    task = check_task(load_task_file(HERE.parents[1] / "tasks" / "tiger.yaml"))
    model = Ref(task)
    width = len(model.layout.slots)
    plain = np.array([model.interp.sample_initial(row) for row in uniforms(3, 0, 50, width)])
    assert (model.sample_initial(50, 3) == plain).all()


def test_the_exact_optimum_is_that_of_the_joint_prior(cups, tmp_path, capsys):
    # Lift cup 0: the ball (1/3) is pointed at after 2 actions, 0.9 * 10; else lift cup
    # 1 and point at the right one after 3: 0.81 * 10. 1/3 * 9 + 2/3 * 8.1 = 8.4.
    from ipu.runtime.exact import solve_exact
    assert solve_exact(cups).value == pytest.approx(8.4)
    free = cups.task.__class__(**{**cups.task.__dict__, "start": ()})
    assert solve_exact(ReferenceModel(free)).value != pytest.approx(8.4)


def test_a_joint_start_over_two_properties(grid):
    interp = Interpreter(grid.task)
    support = initial_states(interp)
    x, y = (grid.layout.names.index(n) for n in ("me.x", "me.y"))
    cells = {(s[x], s[y]) for s in support}
    assert len(cells) == 9 and (1, 1) not in cells and (3, 2) not in cells
    assert list(support.values()) == pytest.approx([1 / 9] * 9)
    drawn = Counter(map(tuple, grid.sample_initial(9000, 1)[:, [x, y]]))
    assert set(drawn) == cells and min(drawn.values()) > 850
    assert grid.task.stats["start_configs"] == 9 and grid.task.stats["hidden_configs"] == 12


def test_ipu_test_walks_only_the_states_the_start_allows(capsys):
    import json
    assert main(["test", str(CUPS), "--exhaustive", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["states"] == 96      # 3 places of the ball, 32 each


def test_check_says_how_many_configurations_remain(capsys):
    assert main(["check", str(CUPS)]) == 0
    assert "hidden configs   8 (3 meet the start condition)" in capsys.readouterr().out


def test_a_start_condition_is_checked_like_any_formula():
    text = CUPS.read_text().replace("start: count(c.has_ball for c in cup) == 1",
                                    "start: count(c.has_ball for c in cup) == nothing")
    with pytest.raises(Exception, match="nothing"):
        check_task(load_task_text(text, str(CUPS)))


def test_a_condition_that_faults_is_not_met_in_both_engines(tmp_path, shared_cache):
    text = CUPS.read_text().replace(
        "start: count(c.has_ball for c in cup) == 1",
        "start: 6 // count(c.has_ball for c in cup) == 6")        # 0 balls: 6 // 0
    path = tmp_path / "faulting.yaml"
    path.write_text(text)
    task = check_task(load_task_file(path))
    assert task.stats["start_configs"] == 3
    model = compile_task(task, text, cache_dir=shared_cache)
    interp = Interpreter(task)
    for state in initial_states(interp, conditioned=False):
        assert model.starts(np.array(state, np.int32)) == interp.starts(list(state))


def test_knowledge_cannot_carry_a_joint_prior_over(cups):
    from ipu.runtime.knowledge import KnowledgeError, apply_knowledge
    with pytest.raises(KnowledgeError, match="start conditions"):
        apply_knowledge(cups, {cups.layout.slot(0, "has_ball"): {1: 0.6, 0: 0.4}})


def test_uniform_is_not_a_distribution_name():
    text = (HERE / "tasks" / "maze_restart.yaml").read_text().replace(
        "  restart: {0: 0.25,", "  uniform: {0: 1.0}\n  restart: {0: 0.25,")
    with pytest.raises(Exception, match="cannot be called 'uniform'"):
        check_task(load_task_text(text, "maze.yaml"))
