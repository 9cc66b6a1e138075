"""Shared fixtures of the export and Perseus tests: checked tasks and their flat models,
built once per session."""

from pathlib import Path

import pytest

from ipu.compiler.check import CheckOptions, check_task
from ipu.compiler.export import enumerate_model
from ipu.dsl import load_task_file

TASKS = Path(__file__).resolve().parents[2] / "tasks"


def _key(name, params):
    return name, tuple(sorted(params.items()))


@pytest.fixture(scope="session")
def load_task():
    """load_task("tiger.yaml", n=4) -> the checked TaskIR of a shipped task (memoised)."""
    made = {}

    def load(name, **params):
        key = _key(name, params)
        if key not in made:
            overrides = {k: (str(v), None) for k, v in params.items()}
            made[key] = check_task(load_task_file(str(TASKS / name)),
                                   CheckOptions(overrides=overrides))
        return made[key]

    return load


@pytest.fixture(scope="session")
def flat_of(load_task):
    """flat_of("tiger.yaml", **params) -> enumerate_model of that task (memoised)."""
    made = {}

    def build(name, **params):
        key = _key(name, params)
        if key not in made:
            made[key] = enumerate_model(load_task(name, **params))
        return made[key]

    return build


# The published file, written out from its definition: listening is right with
# probability 0.85 and costs 1; opening the tiger's door costs 100, the other pays 10;
# opening resets the tiger uniformly and tells nothing; discount 0.95; uniform start.
CLASSIC_TIGER = """\
discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: tiger-left tiger-right

start: uniform

T: listen
identity

T: open-left
uniform

T: open-right
uniform

O: listen
0.85 0.15
0.15 0.85

O: open-left
uniform

O: open-right
uniform

R: listen : * : * : * -1

R: open-left : tiger-left : * : * -100

R: open-left : tiger-right : * : * 10

R: open-right : tiger-left : * : * 10

R: open-right : tiger-right : * : * -100
"""



@pytest.fixture(scope="session")
def classic_tiger_text():
    return CLASSIC_TIGER


# Small enough to enumerate in a few seconds each: the shipped tasks the tests export.
SMALL_TASKS = [
    ("tiger.yaml", {}),
    ("rock_sample.yaml", {"n": 4, "k": 4}),
    ("box_stacking.yaml", {"boxes": 3}),
    ("bookshelf.yaml", {"max_actions": 3}),
]
