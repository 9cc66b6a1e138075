"""Policy files: a planned graph with everything needed to trust and reuse it.

JSON, written atomically, byte-identical for the same task, parameters, settings and
seed (no clock time inside; timings go to the command's own output).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .graph import PolicyGraph

FORMAT = "ipu-policy"
VERSION = 1


class InputFileError(ValueError):
    """A file ipu wrote earlier that cannot be used now: a message and a hint."""

    def __init__(self, message: str, hint: str | None = None):
        super().__init__(message)
        self.message, self.hint = message, hint


class PolicyFileError(InputFileError):
    """A policy file that cannot be used (corrupt, other format, other task)."""


def policy_document(model, graph: PolicyGraph, *, task_path: str, params: dict,
                    solver: str, settings: dict, seed: int, value: float,
                    constraint_value: float | None, iterations: int, converged: bool,
                    notes: list[str], beliefs: dict | None = None) -> dict:
    """``beliefs``: per (layer, node) the statistics of runtime.beliefs."""
    return {
        "format": FORMAT, "version": VERSION,
        "task": {"path": task_path, "hash": model.task_hash, "params": params},
        "solver": {"name": solver, "settings": settings, "seed": seed,
                   "iterations": iterations, "converged": converged, "notes": notes},
        "value": value, "constraint_value": constraint_value,
        "actions": list(model.action_names), "observations": list(model.obs_names),
        "graph": _graph_json(graph, beliefs or {}),
    }


def _graph_json(graph: PolicyGraph, beliefs: dict) -> dict:
    nodes = []
    for layer in range(graph.length):
        for q in range(graph.width):
            node = {"layer": layer, "node": q, "action": int(graph.action[layer, q]),
                    "value": _round(graph.value[layer, q]),
                    "reach": _round(graph.reach[layer, q]),
                    "next": [int(x) for x in graph.next[layer, q]]}
            node.update(beliefs.get((layer, q), {}))    # belief, obs, terminal
            nodes.append(node)
    return {"length": graph.length, "width": graph.width, "periodic": graph.periodic,
            "nodes": nodes}


def _round(x: float) -> float:
    return float(f"{float(x):.12g}")


def write_policy(path: str | os.PathLike, document: dict) -> None:
    text = json.dumps(document, indent=1, sort_keys=True) + "\n"
    atomic_write_bytes(Path(path), text.encode("utf-8"))


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write atomically: a temporary file in the same folder, then a rename. The file
    gets the mode any tool gives a new file (0666 less the umask), not mkstemp's 0600."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=str(path.parent or "."))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, new_file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def new_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def read_policy(path: str | os.PathLike) -> dict:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PolicyFileError(f"{path}: no such policy file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PolicyFileError(f"{path}: not a readable policy file ({exc})",
                              "plan again with `ipu plan TASK -o FILE`") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PolicyFileError(f"{path}: not an ipu policy file")
    if doc.get("version") != VERSION:
        raise PolicyFileError(f"{path}: policy format version {doc.get('version')}; this ipu "
                              f"reads version {VERSION}", "plan again with this ipu")
    try:
        graph_from_document(doc)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise PolicyFileError(f"{path}: the policy graph is damaged ({exc})") from None
    return doc


def graph_from_document(doc: dict) -> PolicyGraph:
    g = doc["graph"]
    N, M = int(g["length"]), int(g["width"])
    n_obs = len(doc["observations"])
    action = np.zeros((N, M), np.int32)
    nxt = np.zeros((N, M, n_obs), np.int32)
    value, reach = np.zeros((N, M)), np.zeros((N, M))
    for node in g["nodes"]:
        layer, q = int(node["layer"]), int(node["node"])
        action[layer, q] = int(node["action"])
        nxt[layer, q] = np.asarray(node["next"], np.int32)
        value[layer, q], reach[layer, q] = float(node["value"]), float(node["reach"])
    if action.min() < 0 or action.max() >= len(doc["actions"]):
        raise ValueError("an action index is out of range")
    if nxt.min() < 0 or nxt.max() >= M:
        raise ValueError("an edge points outside the graph")
    return PolicyGraph(action, nxt, value, reach, bool(g["periodic"]))


def check_task_hash(doc: dict, model, path) -> None:
    if doc["task"]["hash"] != model.task_hash:
        raise PolicyFileError(
            f"{path}: this policy was planned for another version of the task or other "
            f"parameters (hash {doc['task']['hash'][:12]}…, the task now gives "
            f"{model.task_hash[:12]}…)", "plan again for this task")
