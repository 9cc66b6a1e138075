"""The exact search's branch and bound (runtime/exact_search.py): the bound is the
value were the hidden values known, which is never below a belief's true value, and
pruning with it changes which beliefs are searched, never the optimum or the policy's
value."""

import numpy as np
import pytest

from ipu.runtime import exact_search
from ipu.runtime.exact import CompiledExactSolver, ExactSolver, TooBig, exact_graph

# models the other planner tests compile too, where they cover the setting
SETTINGS = [dict(boxes=n) for n in (2, 3, 4, 5, 6)] + [
    dict(boxes=4, height_limit=0, questions=5), dict(boxes=4, height_limit=1, questions=0),
    dict(boxes=4, height_limit=2, questions=5), dict(boxes=5, height_limit=1, questions=5),
    dict(boxes=3, questions=2, height_limit=0)] + [
    dict(boxes=4, setting="weights", cells=k) for k in (2, 3)]


# one of each family by default (plain, height limit with questions, weights); the
# rest with the slow checks: each setting is a model of its own to compile
DEFAULT = (dict(boxes=5), dict(boxes=4, height_limit=2, questions=5),
           dict(boxes=4, setting="weights", cells=2))


@pytest.mark.parametrize("params", [p if p in DEFAULT else pytest.param(
    p, marks=pytest.mark.slow) for p in SETTINGS], ids=lambda p: ",".join(
    f"{k}={v}" for k, v in p.items()))
def test_the_pruned_search_finds_the_unpruned_optimum(box_model, params):
    model = box_model(**params)
    pruned = CompiledExactSolver(model).solve()
    plain = CompiledExactSolver(model, prune=False).solve()
    assert pruned.value == pytest.approx(plain.value, abs=1e-9)
    assert pruned.beliefs <= plain.beliefs
    graph = exact_graph(pruned, model)
    assert graph.value[0, 0] == pytest.approx(plain.value, abs=1e-9)


def test_pruning_searches_far_fewer_beliefs(box_model):
    model = box_model(boxes=6)
    pruned = CompiledExactSolver(model).solve()
    plain = CompiledExactSolver(model, prune=False).solve()
    assert pruned.beliefs * 3 < plain.beliefs


def _walk_beliefs(model, solver, seed, steps=6):
    """Beliefs (ids, states) along a random walk from the prior: a random action legal
    in every state, then a random observation's states that go on."""
    rng = np.random.default_rng(seed)
    ids, states = solver.root_ids, solver.root_states
    beliefs = [(ids, states)]
    u = np.zeros((len(states), 1))
    for _ in range(steps):
        legal = [a for a in range(model.n_actions) if solver.planner._legal_all(states, a)]
        if not legal:
            break
        a = int(rng.choice(legal))
        nxt, obs, _, status = model.step_batch(states, a, u[:len(states)])
        o = rng.choice(np.unique(obs))
        run = (obs == o) & (status == 0)
        if not run.any():
            break
        ids, states = ids[run], np.ascontiguousarray(nxt[run])
        beliefs.append((ids, states))
    return beliefs


@pytest.mark.parametrize("params", [
    pytest.param(dict(boxes=4), marks=pytest.mark.slow), dict(boxes=5),
    pytest.param(dict(boxes=4, height_limit=0, questions=5), marks=pytest.mark.slow),
    pytest.param(dict(boxes=4, setting="weights", cells=3), marks=pytest.mark.slow),
    dict(boxes=4, setting="weights", cells=2)],
                         ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
def test_the_bound_is_never_below_an_actions_exact_value(box_model, params):
    model = box_model(**params)
    exact = CompiledExactSolver(model, prune=False)
    exact.solve()
    exact.root_ids = np.arange(len(exact.weights))
    exact.root_states = _prior_states(model)
    bounding = CompiledExactSolver(model)
    checked = 0
    for seed in range(6):
        for ids, states in _walk_beliefs(model, exact, seed):
            w = np.ascontiguousarray(exact.weights[ids])
            bound = exact_search.action_bounds(
                bounding.planner.kernel_table, states, w, float(model.discount),
                model.n_actions, bounding.max_beliefs, bounding.depth, bounding.known,
                *bounding.reading)
            for a in range(model.n_actions):
                if exact.planner._legal_all(states, a):
                    q = exact._q(ids, states, a)[0]
                    assert bound[a] >= q - 1e-9, (ids, a)
                    checked += 1
                else:
                    assert bound[a] == -np.inf
    assert checked > 50


def _prior_states(model):
    from ipu.runtime.prior import initial_support
    support = initial_support(*model.prior_tables(), model.sample_initial(1, 0)[0],
                              model.starts)
    return np.ascontiguousarray([s for s, _ in support], np.int32)


@pytest.mark.parametrize("params", [dict(boxes=4), pytest.param(
    dict(boxes=3, questions=2, height_limit=0), marks=pytest.mark.slow)],
                         ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
def test_the_full_information_value_is_the_reference_value_of_one_state(box_model, params):
    model = box_model(**params)
    solver = CompiledExactSolver(model)
    reference = ExactSolver(model)
    for state in _prior_states(model):
        value, status = exact_search.full_information_value(
            solver.planner.kernel_table, state, float(model.discount), model.n_actions,
            solver.max_beliefs, solver.depth, solver.known, *solver.reading)
        assert status == exact_search.RUNNING
        assert value == pytest.approx(reference.value(((state.tobytes(), 1.0),)), abs=1e-9)


def test_the_size_limit_holds_for_the_bound_search_too(box_model):
    # four boxes: 244 states for the bounds; past the limit the bounds become infinite
    # (nothing is pruned) and the belief search stops at the same limit
    model = box_model(boxes=4)
    small = CompiledExactSolver(model, max_beliefs=60)
    with pytest.raises(TooBig, match="more than 60 beliefs"):
        small.solve()
    # a frame stores its value when it finishes: at most one per depth past the limit
    assert 60 <= len(small.known) <= 60 + small.depth


def test_the_pruned_search_is_deterministic(box_model):
    model = box_model(boxes=4, height_limit=2, questions=5)
    first = CompiledExactSolver(model).solve()
    again = CompiledExactSolver(model).solve()
    assert first.beliefs == again.beliefs
    assert {k: a for k, (a, _) in first.policy.items()} == \
        {k: a for k, (a, _) in again.policy.items()}


@pytest.mark.parametrize("params", [dict(boxes=5), pytest.param(
    dict(boxes=4, height_limit=0, questions=5), marks=pytest.mark.slow)],
                         ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
def test_rows_shared_by_swapped_states_give_each_state_its_own_bounds(box_model, params):
    # the search steps each state once, sorted, and reads a belief's bounds from the
    # sorted rows through where each member went; they must be the bounds of the states
    # as they are (action_bounds steps every state itself)
    from numba import types
    from numba.typed import Dict
    model = box_model(**params)
    exact = CompiledExactSolver(model, prune=False)
    exact.solve()
    exact.root_ids = np.arange(len(exact.weights))
    exact.root_states = _prior_states(model)
    solver = CompiledExactSolver(model)
    free, members, cls_start, act_member, swap_to = solver.reading
    assert exact_search.rows_follow_swaps(act_member, swap_to, cls_start)
    kernels, gamma, A = solver.planner.kernel_table, float(model.discount), model.n_actions
    row_of = Dict.empty(types.UniTuple(types.int64, 2), types.int64)
    qstar, n_rows, seen = np.empty((4, A)), 0, 0
    for seed in range(4):
        for ids, states in _walk_beliefs(model, exact, seed):
            k = len(states)
            seen += k
            w = np.ascontiguousarray(exact.weights[ids])
            row_idx, place = np.zeros(k, np.int64), np.zeros((k, len(members)), np.int64)
            qstar, n_rows = exact_search._rows_of(
                kernels, states, k, gamma, A, solver.max_beliefs, solver.depth,
                solver.known, free, members, cls_start, act_member, swap_to, row_of, qstar,
                n_rows, row_idx, place, True, np.zeros(states.shape[1], np.int32),
                np.zeros(1))
            no_mirrors = np.arange(len(members))
            bound, ranked = np.full(A, -np.inf), np.zeros(A, np.int64)
            n = exact_search._rank_by_bound(qstar, row_idx, place, True, np.arange(k), k, w,
                                            w.sum(), A, act_member, swap_to, no_mirrors,
                                            bound, ranked)
            direct = exact_search.action_bounds(kernels, states, w, gamma, A,
                                                solver.max_beliefs, solver.depth,
                                                solver.known, *solver.reading)
            assert sorted(ranked[:n]) == list(np.flatnonzero(np.isfinite(direct)))
            assert np.allclose(bound[ranked[:n]], direct[ranked[:n]], rtol=0, atol=1e-9)
    assert n_rows < seen / 2                 # swapped and repeated states share rows
