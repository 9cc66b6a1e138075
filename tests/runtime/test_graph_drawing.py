"""`ipu graph` draws every node the particles reach, also of a periodic controller of
one layer (HSVI's): the statistics of a policy file cover every period, and a file
whose statistics cover only some nodes still has all its reached nodes drawn."""

import json
import re
from pathlib import Path

import pytest

from ipu.cli.main import main
from ipu.runtime.graph_drawing import to_dot

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.usefixtures("isolated_cache")


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch):
    monkeypatch.chdir(ROOT)


def drawn(dot: str) -> set[str]:
    return set(re.findall(r"^  (n\d+_\d+) \[label=", dot, re.M))


def test_an_hsvi_controller_is_drawn_beyond_its_first_node(tmp_path, capsys):
    policy, picture = tmp_path / "t.json", tmp_path / "t.dot"
    assert main(["plan", "tasks/tiger.yaml", "--solver", "hsvi", "--trials", "200",
                 "--quiet", "-o", str(policy)]) == 0
    doc = json.loads(policy.read_text())
    reached = [n for n in doc["graph"]["nodes"] if n["reach"] > 0]
    assert len(reached) > 100                   # Tiger's controller: hundreds of nodes
    assert all("belief" in n and "obs" in n for n in reached)
    capsys.readouterr()
    assert main(["graph", str(policy), "-o", str(picture)]) == 0
    assert f"{len(reached)} nodes drawn" in capsys.readouterr().out
    dot = picture.read_text()
    assert len(drawn(dot)) == len(reached)
    assert dot.count(" -> ") > len(reached)     # listen leads on by both observations


def one_layer_doc(stats_for_root_only: bool) -> dict:
    """A periodic one-layer graph of three nodes, the third never reached."""
    nodes = [{"layer": 0, "node": q, "action": 0, "value": 0.0, "reach": r,
              "next": nxt} for q, (r, nxt) in enumerate([(1.0, [1, 0]), (0.5, [0, 0]),
                                                          (0.0, [2, 2])])]
    nodes[0].update(belief={"tiger.door": {"0": 0.5, "1": 0.5}},
                    obs={"0": 0.5, "1": 0.5}, terminal=0.0)
    if not stats_for_root_only:
        nodes[1].update(belief={}, obs={"1": 1.0}, terminal=0.0)
    return {"graph": {"length": 1, "width": 3, "periodic": True, "nodes": nodes},
            "actions": ["listen"], "observations": ["heard=left", "heard=right"]}


def test_a_file_with_statistics_for_its_first_node_only_is_drawn_whole():
    dot = to_dot(one_layer_doc(stats_for_root_only=True))
    assert drawn(dot) == {"n0_0", "n0_1"}          # the unreached node is left out
    assert 'n0_0 -> n0_1 [label="heard=left (0.50)"]' in dot
    assert 'n0_1 -> n0_0 [label="heard=left, heard=right"]' in dot


def test_edges_of_nodes_with_statistics_carry_their_probabilities():
    dot = to_dot(one_layer_doc(stats_for_root_only=False))
    assert 'n0_1 -> n0_0 [label="heard=right (1.00)"]' in dot
    assert dot.count(" -> ") == 3
