"""Golden files for the messages of `ipu check`: the exact text a person reads.

Each case is a small broken task, ``cases/NAME.yaml``, derived from one of the valid
bases in ``base/`` (a tiny box-stacking task and a tiny tiger). Next to it:

- ``NAME.expected``: the exact stderr of ``ipu check cases/NAME.yaml [args]``: headline
  ``file:line:col: error: ...``, the source line, the caret run, the hint;
- ``NAME.args`` (optional): more command-line arguments, e.g. ``-p boxes=three``;
- ``NAME.prefs.yaml`` (optional): a preference file the args name with ``--prefs``.

A case whose expected text is a warning must check with exit status 0; every other
case must be refused with exit status 2. Paths in the messages are relative to the
repository root, where the test runs.

To regenerate the .expected files after a deliberate change of wording, run

    IPU_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/golden

and review the diff: every changed line is a message a user will see.
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path

import pytest

from ipu.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
CASES = HERE / "cases"
UPDATE = os.environ.get("IPU_UPDATE_GOLDEN") == "1"


def case_names() -> list[str]:
    return sorted(p.name[: -len(".yaml")] for p in CASES.glob("*.yaml")
                  if not p.name.endswith(".prefs.yaml"))


def run_check(name: str, capsys) -> tuple[int, str, str]:
    args_file = CASES / f"{name}.args"
    extra = shlex.split(args_file.read_text()) if args_file.exists() else []
    path = (CASES / f"{name}.yaml").relative_to(ROOT).as_posix()
    capsys.readouterr()
    status = main(["check", path, *extra])
    out = capsys.readouterr()
    return status, out.out, out.err


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch):
    monkeypatch.chdir(ROOT)


@pytest.mark.parametrize("name", case_names())
def test_golden(name, capsys):
    status, _, err = run_check(name, capsys)
    expected_file = CASES / f"{name}.expected"
    if UPDATE:
        expected_file.write_text(err)
    assert expected_file.exists(), f"no {expected_file.name}; run with IPU_UPDATE_GOLDEN=1"
    expected = expected_file.read_text()
    assert "Traceback" not in err and "internal error" not in err
    assert err == expected
    warning_case = ": warning: " in expected.splitlines()[0]
    assert status == (0 if warning_case else 2), err


def test_enough_cases():
    assert len(case_names()) >= 35


@pytest.mark.parametrize("base", sorted(p.name for p in (HERE / "base").glob("*.yaml")))
def test_bases_are_valid(base, capsys):
    capsys.readouterr()
    assert main(["check", f"tests/golden/base/{base}"]) == 0
    assert capsys.readouterr().err == ""


def test_every_expected_file_has_its_case():
    for expected in CASES.glob("*.expected"):
        assert (CASES / f"{expected.stem}.yaml").exists(), expected.name
