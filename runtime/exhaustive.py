"""Every reachable state of a small task, every property decided (`ipu test
--exhaustive`): the task's flat model walked breadth first from its initial states, so
a counterexample is a shortest path."""

from __future__ import annotations

import numpy as np

from .property_search import OUTCOME_KINDS, Outcome, Report, Step, Trace, broken_at


def exhaust(model, limit: int) -> Report:
    """Every reachable state of a small task (its flat model), every property decided;
    a counterexample is a shortest path to a state that breaks the property."""
    from ipu.compiler.export import enumerate_model
    flat = enumerate_model(model.task, limit)
    graph = ReachableStates(model, flat)
    outcomes = []
    for n, prop in enumerate(model.task.properties):
        if prop.kind in OUTCOME_KINDS:
            outcomes.append(graph.outcomes_of(prop))
            continue
        hit = next(((edge, o) for edge in graph.edges for o in graph.observations(edge)
                    if broken_at(model, n, *graph.visit(edge), o)), None)
        holds = hit is not None if prop.kind == "reachable" else hit is None
        trace = None if hit is None else graph.path_to(*hit)
        note = "" if holds or prop.kind != "reachable" else "no reachable state satisfies it"
        outcomes.append(Outcome(prop.name, prop.kind, holds, prop.span, trace, note))
    return Report(outcomes, graph.count, 0, True)


class ReachableStates:
    """The states of a flat model as interpreter states, the legal transitions between
    them in breadth-first order from the initial ones, and shortest paths."""

    def __init__(self, model, flat):
        self.model, self.flat = model, flat
        self.states = [np.asarray(src, np.int32) for src in flat.sources]
        self.count = len({s.tobytes() for s in self.states})
        starts = [int(i) for i in np.flatnonzero(flat.start > 0)]
        self.parent: dict[int, tuple[int, int] | None] = {i: None for i in starts}
        by_source: dict[int, list[tuple[int, int]]] = {}
        for (a, i, j), p in zip(flat.T_index, flat.T_prob):
            if p > 0 and model.kernels.legal(self.states[i], int(a)):
                by_source.setdefault(int(i), []).append((int(a), int(j)))
        self.edges = [(None, i, i) for i in starts]        # (action, from, to)
        frontier = starts
        while frontier:
            following = []
            for i in frontier:
                for a, j in by_source.get(i, ()):
                    self.edges.append((a, i, j))
                    if j not in self.parent:
                        self.parent[j] = (i, a)
                        following.append(j)
            frontier = following

    def outcomes_of(self, prop) -> Outcome:
        """A deterministic or stochastic property decided on every legal step of the
        action from every reachable state: its outcomes are the (next state,
        observation) pairs of positive probability."""
        seen: dict[tuple[int, int], set] = {}
        for a, i, j in self.edges:
            if a is None or self.model.task.ground_actions[a].schema != prop.action:
                continue
            symbols = np.flatnonzero(self.flat.O[a, j] > 0)
            seen.setdefault((a, i), set()).update((self.states[j].tobytes(), int(o))
                                                  for o in symbols)
        split = next(((a, i) for (a, i), outs in seen.items() if len(outs) > 1), None)
        if prop.kind == "stochastic":
            note = "" if split else f"every step of {prop.action} has one outcome"
            return Outcome(prop.name, prop.kind, split is not None, prop.span, None, note)
        if split is None:
            return Outcome(prop.name, prop.kind, True, prop.span)
        a, i = split
        return Outcome(prop.name, prop.kind, False, prop.span, self._path_to_state(i),
                       f"{self.model.describe_action(a)} here has "
                       f"{len(seen[split])} outcomes")

    def _path_to_state(self, i: int) -> Trace:
        before = self.parent[i]
        return self.path_to((None, i, i) if before is None else (before[1], before[0], i))

    def visit(self, edge):
        """(state, pre, action) of a transition's end (action -1 for an initial state)."""
        a, i, j = edge
        return self.states[j], self.states[i], -1 if a is None else a

    def observations(self, edge) -> list[int]:
        """The model's observation symbols a transition can give (-1 alone for an
        initial state)."""
        a, _, j = edge
        return [-1] if a is None else [self._symbol(a, int(o))
                                       for o in np.flatnonzero(self.flat.O[a, j] > 0)]

    def _symbol(self, a: int, flat_obs: int) -> int:
        """Action a's own symbol for an observation of the flat model, which keeps one
        observation per name where actions share names (export.enumerate_model)."""
        model = self.model
        sig = model.alphabet.signature_of(model.task.ground_actions[a].schema)
        merged = list(dict.fromkeys(model.obs_names))
        return next(s for s in range(sig.offset, sig.offset + sig.size)
                    if merged.index(model.obs_names[s]) == flat_obs)

    def path_to(self, edge, seen: int | None = None) -> Trace:
        """A shortest walk from an initial state through ``edge`` (observing ``seen`` on
        it, when given; else its likeliest observation)."""
        action, i, j = edge
        hops = [] if action is None else [(action, j)]
        node = i
        while self.parent[node] is not None:
            before, a = self.parent[node]
            hops.append((a, node))
            node = before
        hops.reverse()
        steps = [Step(a, self._likeliest_obs(a, to), self.states[to]) for a, to in hops]
        if steps and seen is not None and seen >= 0:
            steps[-1] = Step(steps[-1].action, seen, steps[-1].state)
        return Trace(self.states[node], steps)

    def _likeliest_obs(self, a: int, to: int) -> int:
        return self._symbol(a, int(np.argmax(self.flat.O[a, to])))
