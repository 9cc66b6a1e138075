"""How much of a policy's belief reaches each of its nodes, and how far ahead a
discounted task is worth simulating: shared by PGI, HSVI and the flat-model planners."""

from __future__ import annotations

import numpy as np

from .graph import PolicyGraph
from .bound_passes import passes_for


def measure_reach(model, graph: PolicyGraph, S0, W0, seed: int, periods: int = 0) -> None:
    """Set ``graph.reach``: the discounted share of the particles (S0, W0) that visit each
    node. The executor replans where an observation leads to a node of reach 0."""
    if not periods:
        periods = periods_for(float(model.discount), graph.length) if graph.periodic else 1
    _, node, weight, count = passes_for(model).forward(
        S0, W0, graph.action, graph.next, graph.periodic, periods, float(model.discount),
        seed, model.n_uniforms)
    graph.reach[:] = 0.0
    for layer in range(graph.length):
        np.add.at(graph.reach[layer], node[layer, :count[layer]], weight[layer, :count[layer]])


def horizon_for(gamma: float, weight: float = 1e-2) -> int:
    """Steps after which the discount weighs less than ``weight`` (at most 1000)."""
    if gamma >= 1:
        return 1000
    return int(min(np.ceil(np.log(weight) / np.log(gamma)), 1000))


def periods_for(gamma: float, length: int) -> int:
    """Forward periods covering the evaluation horizon of a periodic graph."""
    return max(1, int(np.ceil(horizon_for(gamma) / length)))
