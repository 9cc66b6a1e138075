"""compile_task and the Model's Python helpers."""

from dataclasses import replace

import numpy as np
import pytest

from ipu.compiler import ModelFault
from ipu.compiler.codegen import generate
from ipu.compiler.errors import CheckError
from ipu.compiler.observations import symbol_names
from ipu.runtime.model_checks import check_model

from kernel_diff import CONFIG_IDS, check_config


@pytest.mark.parametrize("cid", CONFIG_IDS)
def test_check_model_on_every_task(pairs, cid):
    problems = check_model(pairs(cid).model)
    if cid == "arithmetic":              # faults on purpose (division by zero, domains)
        problems = [p for p in problems if "model fault" not in p]
    assert problems == []


def test_model_fields(pairs):
    m = pairs("box6").model
    assert (m.state_size, m.n_actions, m.n_obs) == (27, 65, m.alphabet.size)
    assert m.layout.size == m.state_size and len(m.action_names) == m.n_actions
    assert len(m.obs_names) == m.n_obs and m.n_uniforms == 0
    assert (m.discount, m.horizon, m.questions) == (0.9, 15, 0)
    assert len(m.task_hash) == 64 and m.source_path.endswith("kernels.py")
    assert m.compile_s > 0 and m.has_goal and not m.is_oracle[:60].any()
    assert pairs("tiger").model.n_uniforms == 2


def test_descriptions(pairs):
    m = pairs("tiger").model
    s = m.sample_initial(1, seed=0)[0]
    assert m.describe_state(s).startswith("tiger.door=")
    assert "status=running" in m.describe_state(s)
    assert m.describe_action(1) == "open(left)"
    names = [m.describe_obs(o) for o in range(m.n_obs)]
    assert names == symbol_names(m.task, m.alphabet) and "heard=left" in names


def test_with_knowledge_replaces_the_prior(pairs):
    m = pairs("box6").model
    coin = m.layout.slot(1, "coin")
    known = m.with_knowledge({("unknown_1", "coin"): {1: 1.0}})
    assert (known.sample_initial(200, seed=1)[:, coin] == 1).all()
    assert set(m.sample_initial(200, seed=1)[:, coin]) == {0, 1}
    values, cum, length = known.prior_tables()
    assert length[coin] == 1 and values[coin, 0] == 1 and cum[coin, 0] == 1.0
    assert check_model(known) == []
    tilted = m.with_knowledge({("unknown_2", "coin"): {0: 0.9, 1: 0.1}})
    share = (tilted.sample_initial(4000, seed=2)[:, m.layout.slot(2, "coin")] == 0).mean()
    assert 0.87 < share < 0.93
    for bad in ({("nobody", "coin"): {0: 1.0}}, {("unknown_1", "coin"): {5: 1.0}},
                {("unknown_1", "coin"): {0: 0.5}}, {("unknown_1", "coin"): {0: -1.0, 1: 2.0}}):
        with pytest.raises(ValueError):
            m.with_knowledge(bad)


def test_with_knowledge_takes_enum_names(pairs):
    m = pairs("bookshelf").model
    slot = m.layout.slot(3, "size")
    known = m.with_knowledge({("atlas", "size"): {"tall": 1.0}})
    assert (known.sample_initial(50, seed=0)[:, slot] == 1).all()


def test_faults_are_decoded(pairs):
    pair = pairs("arithmetic")
    m = pair.model
    s = m.sample_initial(1, seed=0)[0]
    s[m.layout.slot(0, "y")] = 0
    out = np.zeros_like(s)
    divide = m.action_names.index("divide")
    _, _, status = m.kernels.step(s, divide, out, np.zeros(m.n_uniforms))
    assert status < 0
    assert m.fault(status).message == "division by zero"
    assert m.fault(status).span.line == 57
    assert "division by zero" in m.explain_fault(s, divide, np.zeros(m.n_uniforms))
    few = m.kernels.step(s, 0, out, np.zeros(max(m.n_uniforms - 1, 0)))
    assert few[2] == -1 and "fewer random numbers" in m.fault_message(few[2])


def test_a_faulting_precondition_is_reported(tmp_path, kernel_cache):
    from ipu.compiler import check_task, compile_task
    from ipu.dsl import load_task_text
    text = ("ipu: 1\ntask: t\ntypes:\n  c:\n    dynamic:\n"
            "      x: {type: int in 0..3, default: 0}\n"
            "objects:\n  c1: {type: c}\nactions:\n  go:\n    when: 6 // c1.x > 1\n"
            "    do: [c1.x = 1]\n  wait: {}\n")
    task = check_task(load_task_text(text, "t.yaml"))
    m = compile_task(task, text, cache_dir=kernel_cache)
    s = m.sample_initial(1, seed=0)[0]
    with pytest.raises(ModelFault, match="division by zero"):
        m.legal_mask(s)
    assert not m.kernels.legal(s, 0) and m.kernels.legal(s, 1)
    s[0] = 2
    assert m.legal_mask(s).tolist() == [True, True]


def _first_agg(task):
    from ipu.compiler import ir
    for name, d in task.derived.items():
        if isinstance(d.body, ir.Agg):
            return name, d
    raise AssertionError("no aggregate")


def test_an_unbounded_loop_is_a_check_error_with_its_span():
    task = check_config("arithmetic")
    name, d = _first_agg(task)
    var, src = d.body.gens[0]
    body = replace(d.body, gens=((var, replace(src, bound=None)),))
    task.derived = {**task.derived, name: replace(d, body=body)}
    with pytest.raises(CheckError, match="no bounds") as err:
        generate(task)
    assert err.value.span == d.body.span


def test_a_domain_beyond_int32_is_a_check_error():
    task = check_config("tiger")
    o = task.objects[0]
    task.objects = [replace(o, domains={**o.domains, "door": (0, 2 ** 40)})]
    with pytest.raises(CheckError, match="32-bit"):
        generate(task)
