"""What the particles at each node of a graph say: hidden-property marginals, the
observations that follow the node's action, and how often the node ends the task."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from .bound_passes import passes_for
from .reach import periods_for
from .rng import uniform


def hidden_slots(model) -> list[int]:
    return list(getattr(model, "hidden_slots", []))


# The statistics of a periodic graph follow the particles round the graph as long as
# the discount weighs (as its reach is measured), but keep at most this many node visits
# per layer: they are for the picture, and the forward pass stores every visit.
MAX_VISITS = 200_000


def node_statistics(model, graph, S0, seed: int) -> dict:
    """Per (layer, node) the particles' hidden marginals, the observations that follow
    the node's action and the share that ends there. Every period of a periodic graph
    counts (an HSVI controller is one layer: its nodes after the first are all reached
    in later periods)."""
    k = model.kernels
    periods = _periods(model, graph, S0.shape[0])
    states, node, weight, count = passes_for(model).forward(
        S0, np.full(S0.shape[0], 1.0 / S0.shape[0]), graph.action, graph.next,
        graph.periodic, periods, float(model.discount), seed, model.n_uniforms)
    names = list(model.layout.names)
    hidden = hidden_slots(model)
    stats = {}
    out = np.empty(S0.shape[1], np.int32)
    u = np.empty(max(model.n_uniforms, 1))
    for layer in range(graph.length):
        n = int(count[layer])
        groups = defaultdict(list)
        for i in range(n):
            groups[int(node[layer, i])].append(i)
        for q, members in groups.items():
            w = weight[layer, members]
            total = float(w.sum())
            if total <= 0:
                continue
            belief = {}
            for slot in hidden:
                dist = defaultdict(float)
                for i, wi in zip(members, w):
                    dist[int(states[layer, i, slot])] += wi / total
                belief[names[slot]] = {str(v): round(p, 6) for v, p in sorted(dist.items())}
            obs, ended = defaultdict(float), 0.0
            a = int(graph.action[layer, q])
            for i, wi in zip(members, w):
                if not k.legal(states[layer, i], a):
                    continue
                for j in range(u.shape[0]):
                    u[j] = uniform(seed, i, layer, j)
                o, _, status = k.step(states[layer, i], a, out, u)
                if status != 0:
                    ended += wi / total
                else:
                    obs[int(o)] += wi / total
            stats[(layer, q)] = {"belief": belief,
                                 "obs": {str(o): round(p, 6) for o, p in sorted(obs.items())},
                                 "terminal": round(ended, 6)}
    return stats


def _periods(model, graph, particles: int) -> int:
    """Forward periods: one for a layered graph; for a periodic one enough to cover the
    steps after which the discount weighs less than 1%, within MAX_VISITS."""
    if not graph.periodic:
        return 1
    return max(1, min(periods_for(float(model.discount), graph.length),
                      MAX_VISITS // max(particles, 1)))
