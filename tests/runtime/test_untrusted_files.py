"""Files and sizes ipu does not trust: damaged or made-up policy and knowledge files,
outputs that cannot be written, unusable cache folders, huge inputs and options, and
text that would play tricks on a terminal. Each ends in one clear refusal (exit 2)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ipu.cli.main import main

TASK = "tasks/box_stacking.yaml"
QUICK = ["--length", "6", "--width", "6", "--particles", "200", "--iterations", "5",
         "--quiet"]
ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.usefixtures("isolated_cache")


@pytest.fixture(scope="module")
def planned(tmp_path_factory, cache_dir):
    """The text of one small box-stacking policy, planned once for the module."""
    out = tmp_path_factory.mktemp("planned") / "p.json"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("IPU_CACHE_DIR", str(cache_dir))
        assert main(["plan", TASK, "-p", "boxes=3", *QUICK, "-o", str(out)]) == 0
    return out.read_text()


@pytest.fixture
def policy(planned, tmp_path):
    """A copy of the policy each test may damage."""
    out = tmp_path / "p.json"
    out.write_text(planned)
    return out


def edited(path, change):
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    return path


def refused(argv, capsys, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "internal error" not in err
    for word in words:
        assert word in err, err
    return err


# ---------------------------------------------------------------- policy files


def test_a_policy_naming_actions_the_task_lacks_is_refused_before_any_kernel(
        policy, capsys):
    def more_actions(doc):
        doc["actions"] += [f"made_up_{i}" for i in range(5000)]
        doc["graph"]["nodes"][0]["action"] = len(doc["actions"]) - 1
    edited(policy, more_actions)
    for command in (["simulate", str(policy), "--episodes", "50"],
                    ["run", str(policy), "--seed", "1"]):
        refused(command, capsys, "actions", "not planned for this task")


def test_a_policy_with_observations_cut_short_is_refused(policy, capsys):
    def fewer_observations(doc):
        doc["observations"] = doc["observations"][:-1]
        for node in doc["graph"]["nodes"]:
            node["next"] = node["next"][:-1]
            node.pop("obs", None)
    edited(policy, fewer_observations)
    for command in (["simulate", str(policy)], ["run", str(policy)]):
        refused(command, capsys, "observations")


@pytest.mark.parametrize("change, words", [
    (lambda d: d.pop("solver"), ["solver: Field required"]),
    (lambda d: d.update(version=True), ["policy format version True"]),     # true == 1
    (lambda d: d.update(version=1.0), ["policy format version 1.0"]),
    (lambda d: d["graph"].update(nodes=[]), ["graph.nodes"]),
    (lambda d: d["graph"].update(nodes=d["graph"]["nodes"][:7]), ["graph.nodes", "7 nodes"]),
    (lambda d: d["graph"]["nodes"][3].update(action="2"), ["graph.nodes[3].action"]),
    (lambda d: d["graph"]["nodes"][3].update(next=[10**30]), ["graph.nodes[3].next"]),
    (lambda d: d["graph"].update(length=10**12), ["graph.length"]),
    (lambda d: d["solver"]["settings"].update(particles="x"), ["solver.settings.particles"]),
    (lambda d: d["solver"]["settings"].update(particles=10**15),
     ["solver.settings.particles"]),
    (lambda d: d["graph"]["nodes"][5].update(layer=0, node=0), ["appears twice"]),
])
def test_a_damaged_policy_names_the_field(policy, capsys, change, words):
    edited(policy, change)
    refused(["simulate", str(policy), "--episodes", "10"], capsys, *words)
    refused(["graph", str(policy), "-o", str(policy.with_suffix(".dot"))], capsys, *words)


def test_parameters_restored_from_a_policy_say_where_they_came_from(policy, capsys):
    edited(policy, lambda d: d["task"]["params"].update(boxes="99"))
    err = refused(["simulate", str(policy)], capsys, "boxes")
    assert f"the parameters recorded in {policy}" in err and "<command line>" not in err


# ---------------------------------------------------------------- knowledge files


@pytest.mark.parametrize("change, words", [
    (lambda d: d.update(version=True), ["not an ipu knowledge file"]),
    (lambda d: d.update(trials="x"), ["trials"]),
    (lambda d: d.update(marginals={"unknown_1.coin": {"0": 0.7, "1": 0.7}}), ["sum to 1.4"]),
    (lambda d: d.update(marginals={"unknown_1.coin": {"9": 1.0}}), ["'9' is not a value"]),
    (lambda d: d.update(marginals={"unknown_1.coin": {"0": "half"}}), ["marginals"]),
])
def test_run_refuses_a_damaged_knowledge_file_and_keeps_it(policy, tmp_path, capsys, change,
                                                           words):
    knowledge = tmp_path / "k.json"
    assert main(["run", str(policy), "--seed", "1", "--knowledge", str(knowledge)]) == 0
    edited(knowledge, change)
    before = knowledge.read_bytes()
    refused(["run", str(policy), "--seed", "2", "--knowledge", str(knowledge)], capsys,
            *words)
    assert knowledge.read_bytes() == before


# ---------------------------------------------------------------- outputs, checked first


def test_plan_checks_its_output_before_planning(tmp_path, capsys, monkeypatch):
    cache = tmp_path / "fresh-cache"
    monkeypatch.setenv("IPU_CACHE_DIR", str(cache))
    refused(["plan", TASK, "-p", "boxes=3", "-o", str(tmp_path / "no_dir" / "p.json")],
            capsys, "does not exist")
    refused(["plan", TASK, "-p", "boxes=3", "-o", str(tmp_path)], capsys, "a folder")
    assert not cache.exists()                       # nothing was compiled


def test_graph_export_and_run_check_their_outputs(policy, tmp_path, capsys):
    missing = tmp_path / "no_dir"
    refused(["graph", str(policy), "-o", str(tmp_path)], capsys, "a folder")
    refused(["export", "tasks/tiger.yaml", "-o", str(missing / "t.pomdp")], capsys,
            "does not exist")
    for option in ("--log", "--knowledge"):
        refused(["run", str(policy), option, str(missing / "x.json")], capsys,
                option, "does not exist")


# ---------------------------------------------------------------- the cache folder


def test_a_cache_path_that_is_a_file_compiles_into_a_temporary_folder(
        tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("IPU_CACHE_DIR", str(blocker))
    assert main(["compile", "tasks/tiger.yaml"]) == 0
    err = capsys.readouterr().err
    assert "cannot be used" in err and "temporary folder" in err
    assert blocker.read_text() == "not a folder"


def test_a_complete_cache_whose_lock_cannot_be_opened_still_serves_hits(tmp_path):
    from ipu.compiler import check_task, compile_task
    from ipu.dsl import load_task_file
    task = check_task(load_task_file("tasks/tiger.yaml"))
    first = compile_task(task, cache_dir=tmp_path)
    lock = Path(first.source_path).parent / ".lock"
    lock.unlink()
    lock.mkdir()                  # opening it for writing now fails, even for root
    again = compile_task(task, cache_dir=tmp_path)
    assert again.cache_hit and again.cache_note is None


# ---------------------------------------------------------------- sizes and options


def test_thousands_of_errors_show_the_first_fifty_and_a_count(tmp_path, capsys):
    lines = ["ipu: 1", "task: many", "params:"]
    lines += [f"  p{i}: {{type: int, default: x{i}}}" for i in range(300)]
    lines += ["goal: true"]
    path = tmp_path / "many.yaml"
    path.write_text("\n".join(lines) + "\n")
    err = refused(["check", str(path)], capsys, "... and ")
    assert err.count(": error: ") == 50


def test_a_huge_value_is_refused_before_it_fills_the_memory(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text("ipu: 1\ntask: big\ndoc: |\n" + "  " + "x" * 70 + "\n" * 1
                    + ("  " + "x" * 70 + "\n") * 2000 + "goal: true\n")
    refused(["check", str(path)], capsys, "characters; at most")


@pytest.mark.parametrize("option", [["--particles", "1000000000000"], ["--width", "5000"],
                                    ["--particles", "1000000", "--width", "1000"]])
def test_options_that_would_exhaust_the_memory_are_refused(tmp_path, capsys, option):
    refused(["plan", "tasks/tiger.yaml", *option, "--quiet", "-o", str(tmp_path / "p.json")],
            capsys)
    assert not (tmp_path / "p.json").exists()


def test_terminal_escapes_in_a_name_are_shown_escaped(tmp_path, capsys):
    path = tmp_path / "esc.yaml"
    path.write_text('ipu: 1\ntask: "evil\\x1b[2J\\nname"\ngoal: true\n')
    err = refused(["check", str(path)], capsys)
    assert "\x1b" not in err and "\\x1b[2J" in err and "\\nname" in err


INTERRUPTED_IMPORT = """
import sys
class CtrlC:                      # Ctrl-C arrives while numpy is being imported
    def find_spec(self, name, path=None, target=None):
        if name == "numpy":
            raise KeyboardInterrupt
sys.meta_path.insert(0, CtrlC())
from ipu.cli.main import main
sys.exit(main(["check", "tasks/tiger.yaml"]))
"""


def test_ctrl_c_during_the_imports_ends_without_a_traceback():
    proc = subprocess.run([sys.executable, "-c", INTERRUPTED_IMPORT], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 130, proc.stderr
    assert "Traceback" not in proc.stderr and "interrupted" in proc.stderr


# ---------------------------------------------------------------- values the checker accepts


def test_a_task_that_never_ends_needs_a_discount_below_one(tmp_path, capsys):
    refused(["plan", "tasks/tiger.yaml", "-p", "discount=1", "--quiet", "-o",
             str(tmp_path / "p.json")], capsys, "discount", "unbounded")


SENSOR = """ipu: 1
task: sensor
params:
  gain: {type: float, default: 0.5}
types:
  lamp:
    dynamic:
      on: {type: bool, default: false}
objects:
  lamp: {type: lamp}
actions:
  switch:
    do: [lamp.on = not lamp.on]
    observe:
      bright: {value: lamp.on, accuracy: "0.5 + gain * (2 if lamp.on else 1)"}
goal: lamp.on
horizon: 3
"""


def test_a_probability_computed_outside_0_1_is_a_model_fault_with_its_line(tmp_path):
    # The accuracy reads the state: with gain 0.5 it is 1.5 once the lamp is on. Kernels
    # and interpreter both stop there, at the accuracy's position.
    from ipu.compiler import check_task, compile_task
    from ipu.compiler.check import CheckOptions
    from ipu.dsl import load_task_text
    task = check_task(load_task_text(SENSOR, "sensor.yaml"), CheckOptions())
    model = compile_task(task, SENSOR, cache_dir=tmp_path)
    s, u = model.sample_initial(1, 0)[0], np.full(max(model.n_uniforms, 1), 0.5)
    _, _, status = model.kernels.step(s, 0, np.empty_like(s), u)
    assert status < 0
    where = "sensor.yaml:15:"
    assert model.fault_message(status).startswith(where)
    assert model.fault_message(status).endswith("a probability outside 0..1")
    assert model.explain_fault(s, 0, u).startswith(where)
    assert model.explain_fault(s, 0, u).endswith("a probability outside 0..1 (1.5)")


FAULTING = """ipu: 1
task: faulting
types:
  counter:
    dynamic:
      v: {type: int in 0..3, default: 0}
objects:
  c: {type: counter}
actions:
  go:
    do: [c.v = c.v + 2]
goal: c.v == 3
horizon: 4
"""


def test_a_value_outside_its_domain_stops_plan_and_run_with_its_line(tmp_path, capsys):
    task = tmp_path / "faulting.yaml"
    task.write_text(FAULTING)
    refused(["plan", str(task), "--quiet", "-o", str(tmp_path / "p.json")], capsys,
            "faulting.yaml:11:", "outside the domain of counter.v")


EMPTY_TYPE = """ipu: 1
task: empty_type
types:
  a:
    dynamic:
      v: {type: int in 0..3, default: 0}
  b:
    dynamic:
      w: {type: int in 0..3, default: 0}
objects:
  x: {type: a}
actions:
  go:
    do:
      - "every u in b: u.w = 1"
      - x.v = 1
goal: x.v == 1
horizon: 2
"""


def test_every_over_a_type_without_objects_compiles_and_does_nothing(tmp_path, capsys):
    task = tmp_path / "empty.yaml"
    task.write_text(EMPTY_TYPE)
    assert main(["compile", str(task)]) == 0
    assert "internal error" not in capsys.readouterr().err


def test_an_integer_of_thousands_of_digits_is_refused(tmp_path, capsys):
    task = tmp_path / "big.yaml"
    task.write_text("ipu: 1\ntask: big\nparams:\n  n: {type: int, default: " + "9" * 5000
                    + "}\ngoal: true\n")
    refused(["check", str(task)], capsys, "digits")


def test_a_device_is_not_read_as_a_task_file(capsys):
    refused(["check", "/dev/zero"], capsys, "not a regular file")
