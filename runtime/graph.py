"""The policy graph: plain arrays, as PGI improves them and policy files store them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class PolicyGraph:
    """``action[l, m]``: action of node m of layer l; ``next[l, m, o]``: node of layer
    l+1 (layer 0 when periodic and l is the last) after observation o; ``value[l, m]``:
    estimated value of the node's belief; ``reach[l, m]``: share of particles there.
    Layer 0 holds the start node 0."""

    action: np.ndarray
    next: np.ndarray
    value: np.ndarray
    reach: np.ndarray
    periodic: bool = False

    @property
    def length(self) -> int:
        return self.action.shape[0]

    @property
    def width(self) -> int:
        return self.action.shape[1]

    def copy(self) -> "PolicyGraph":
        return PolicyGraph(self.action.copy(), self.next.copy(), self.value.copy(),
                           self.reach.copy(), self.periodic)

    def successor_layer(self, layer: int) -> int | None:
        if layer + 1 < self.length:
            return layer + 1
        return 0 if self.periodic else None
