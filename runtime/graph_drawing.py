"""Drawing a policy graph as Graphviz DOT, like the thesis' appendix figures.

A node shows its action and what its particles say about the hidden properties; an
edge shows the observation and how likely it is from that node. Only nodes the
particles reach are drawn; a node whose particles all finish is a double circle.
"""

from __future__ import annotations

import shutil
import subprocess


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def to_dot(doc: dict, max_belief_lines: int = 8) -> str:
    g = doc["graph"]
    actions, observations = doc["actions"], doc["observations"]
    nodes = {(n["layer"], n["node"]): n for n in g["nodes"]}
    lines = ["digraph policy {", "  rankdir=TB;", '  node [shape=box, fontname="Helvetica"];',
             '  edge [fontname="Helvetica", fontsize=10];']
    # The nodes the particles reach: those with statistics and those with a reach (a
    # file may carry statistics for some of them only, an older one for none).
    shown = [key for key, n in nodes.items() if "terminal" in n or n.get("reach", 0) > 0]
    visible = set(shown)
    for key in shown:
        n = nodes[key]
        label = [f"t={key[0]}: {actions[n['action']]}"]
        for name, dist in list((n.get("belief") or {}).items())[:max_belief_lines]:
            label.append(f"{name}: " + " ".join(f"{v}:{p:.2f}" for v, p in dist.items()))
        shape = "doublecircle" if n.get("terminal", 0) >= 1.0 - 1e-9 else "box"
        lines.append(f"  n{key[0]}_{key[1]} [label={_quote(chr(10).join(label))}, "
                     f"shape={shape}];")
    for key in shown:
        for target, label in _edges(key, nodes[key], g, observations):
            if target in visible:
                lines.append(f"  n{key[0]}_{key[1]} -> n{target[0]}_{target[1]} "
                             f"[label={_quote(label)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _edges(key, n: dict, g: dict, observations) -> list:
    """(target, label) of a node's edges: each observation its particles produce with
    its probability, or, for a node without statistics, every edge of the graph, the
    observations that share a target in one label."""
    layer = _succ(key[0], g)
    if layer is None:
        return []
    if "obs" in n:
        return [((layer, n["next"][int(obs)]), f"{observations[int(obs)]} ({prob:.2f})")
                for obs, prob in n["obs"].items()]
    by_target: dict = {}
    for obs, q in enumerate(n["next"]):
        by_target.setdefault((layer, q), []).append(observations[obs])
    return [(target, _listed(names)) for target, names in by_target.items()]


def _listed(names: list, most: int = 3) -> str:
    return ", ".join(names[:most]) + (f" and {len(names) - most} more" if len(names) > most
                                      else "")


def _succ(layer: int, g: dict):
    if layer + 1 < g["length"]:
        return layer + 1
    return 0 if g["periodic"] else None


class NoGraphviz(Exception):
    """Graphviz's `dot` is not on the PATH."""


def render_image(dot_text: str, fmt: str) -> bytes:
    """SVG or PNG through Graphviz's `dot`, when it is installed (else NoGraphviz)."""
    exe = shutil.which("dot")
    if exe is None:
        raise NoGraphviz("Graphviz's `dot` is not installed")
    done = subprocess.run([exe, f"-T{fmt}"], input=dot_text.encode(), capture_output=True,
                          check=False, timeout=120)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.decode(errors="replace").strip())
    return done.stdout
