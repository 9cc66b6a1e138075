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
    # Nodes the final graph's particles reach carry statistics; older files only reach.
    with_stats = [key for key, n in nodes.items() if "terminal" in n]
    shown = with_stats or [key for key, n in nodes.items() if n.get("reach", 0) > 0]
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
        n = nodes[key]
        for obs, prob in (n.get("obs") or {}).items():
            target = (_succ(key[0], g), n["next"][int(obs)])
            if target[0] is None or target not in visible:
                continue
            lines.append(f"  n{key[0]}_{key[1]} -> n{target[0]}_{target[1]} "
                         f"[label={_quote(f'{observations[int(obs)]} ({prob:.2f})')}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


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
