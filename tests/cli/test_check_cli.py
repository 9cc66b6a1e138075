"""`ipu check` and `ipu schema` on the shipped tasks, as the CLI contract says.

Exit 0 and a summary for every task in tasks/ and every preference file in
tasks/prefs/ (with the task it names); `--json` is exactly one JSON object with the
contract's fields; the settings in the header comment of box_stacking.yaml check; every
shipped file validates against `ipu schema`; help works and shows an example; a bad
option is refused with exit 2 and one message.
"""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from ipu.cli.main import main
from ipu.dsl import load_prefs_file, load_task_file, load_yaml

ROOT = Path(__file__).resolve().parents[2]
TASKS = sorted((ROOT / "tasks").glob("*.yaml"))
PREFS = sorted((ROOT / "tasks" / "prefs").glob("*.yaml"))
JSON_FIELDS = {"ok": bool, "task": str, "n_objects": int, "n_actions": int, "n_obs": int,
               "state_size": int, "hidden_configs": int, "warnings": list}


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch):
    monkeypatch.chdir(ROOT)


def ipu(capsys, *args) -> tuple[int, str, str]:
    capsys.readouterr()
    status = main([str(a) for a in args])
    out = capsys.readouterr()
    return status, out.out, out.err


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def task_named(name: str) -> Path:
    for path in TASKS:
        if str(load_task_file(path).task) == name:
            return path
    raise AssertionError(f"no task file in tasks/ is task '{name}'")


# ---------------------------------------------------------------- check


@pytest.mark.parametrize("path", TASKS, ids=lambda p: p.name)
def test_every_task_checks(path, capsys):
    status, out, err = ipu(capsys, "check", rel(path))
    assert status == 0, err
    name = str(load_task_file(path).task)
    assert out.startswith(f"{rel(path)}: ok — task {name}\n")
    for label in ("objects", "actions", "observations", "state", "hidden configs", "horizon"):
        assert re.search(rf"^  {label} +\S", out, re.M), f"no '{label}' line:\n{out}"
    assert "error" not in err


@pytest.mark.parametrize("path", PREFS, ids=lambda p: p.name)
def test_every_preference_file_checks_with_its_task(path, capsys):
    task = task_named(str(load_prefs_file(path).task))
    status, out, err = ipu(capsys, "check", rel(task), "--prefs", rel(path))
    assert status == 0, err
    assert ": ok — task " in out
    constraints = int(re.search(r"^  constraints +(\d+)", out, re.M).group(1))
    assert constraints >= len(load_prefs_file(path).constraints)


@pytest.mark.parametrize("path", TASKS, ids=lambda p: p.name)
def test_json_is_one_object_with_the_contract_fields(path, capsys):
    status, out, err = ipu(capsys, "check", rel(path), "--json")
    assert status == 0, err
    doc = json.loads(out)                   # fails on anything after the one object
    assert isinstance(doc, dict)
    for field, kind in JSON_FIELDS.items():
        assert isinstance(doc[field], kind), (field, doc.get(field))
    assert doc["ok"] is True and doc["task"] == str(load_task_file(path).task)
    assert doc["n_objects"] >= 1 and doc["n_actions"] >= 1 and doc["n_obs"] >= 1
    assert doc["state_size"] >= 3 and doc["hidden_configs"] >= 1
    assert all(isinstance(w, str) for w in doc["warnings"])


def box_stacking_settings() -> list[list[str]]:
    """The -p/--prefs arguments of each command in the header of box_stacking.yaml."""
    settings = []
    for line in (ROOT / "tasks" / "box_stacking.yaml").read_text().splitlines():
        if not line.startswith("#"):
            break
        m = re.match(r"#\s+ipu (?:check|plan)\s+tasks/box_stacking\.yaml(.*)", line)
        if not m:
            continue
        words, args = shlex.split(re.split(r"\s{2,}", m.group(1).strip())[0]), []
        for flag, value in zip(words, words[1:]):
            if flag in ("-p", "--prefs"):
                args += [flag, value]
        settings.append(args)
    return settings


def test_the_header_lists_settings():
    assert len(box_stacking_settings()) >= 8


@pytest.mark.parametrize("args", box_stacking_settings(), ids=lambda a: " ".join(a) or "defaults")
def test_box_stacking_header_settings_check(args, capsys):
    status, out, err = ipu(capsys, "check", "tasks/box_stacking.yaml", *args)
    assert status == 0, err
    assert "ok — task box_stacking" in out


# ---------------------------------------------------------------- schema


def validate(value, schema: dict, defs: dict, where: str = "$") -> None:
    """A minimal JSON Schema validator for the keywords `ipu schema` uses."""
    if "$ref" in schema:
        name = schema["$ref"].removeprefix("#/$defs/")
        validate(value, defs[name], defs, where)
    known = {"$ref", "$defs", "$schema", "type", "properties", "additionalProperties",
             "patternProperties", "required", "items", "anyOf", "oneOf", "allOf", "pattern",
             "minProperties", "maxProperties", "enum", "const", "title", "description",
             "default", "examples"}
    unknown = set(schema) - known
    assert not unknown, f"the test's validator does not know {unknown}"
    if "type" in schema:
        kinds = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        assert any(_is(value, k) for k in kinds), f"{where}: {value!r} is not {kinds}"
    for key in ("anyOf", "oneOf"):
        if key in schema:
            errors = []
            for option in schema[key]:
                try:
                    validate(value, option, defs, where)
                    break
                except AssertionError as err:
                    errors.append(str(err))
            else:
                raise AssertionError(f"{where}: no option of {key} fits: {errors}")
    for option in schema.get("allOf", []):
        validate(value, option, defs, where)
    if "enum" in schema:
        assert value in schema["enum"], f"{where}: {value!r} not in {schema['enum']}"
    if "const" in schema:
        assert value == schema["const"], where
    if "pattern" in schema and isinstance(value, str):
        assert re.search(schema["pattern"], value), f"{where}: {value!r} !~ {schema['pattern']}"
    if isinstance(value, dict):
        _validate_object(value, schema, defs, where)
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            validate(item, schema["items"], defs, f"{where}[{i}]")


def _validate_object(value: dict, schema: dict, defs: dict, where: str) -> None:
    props = schema.get("properties", {})
    for key in schema.get("required", []):
        assert key in value, f"{where}: missing '{key}'"
    assert len(value) >= schema.get("minProperties", 0), where
    assert len(value) <= schema.get("maxProperties", len(value)), where
    for key, item in value.items():
        at = f"{where}.{key}"
        if key in props:
            validate(item, props[key], defs, at)
            continue
        patterns = [s for p, s in schema.get("patternProperties", {}).items() if re.search(p, key)]
        for sub in patterns:
            validate(item, sub, defs, at)
        extra = schema.get("additionalProperties", True)
        if not patterns and extra is False:
            raise AssertionError(f"{where}: key '{key}' is not allowed")
        if not patterns and isinstance(extra, dict):
            validate(item, extra, defs, at)


def _is(value, kind: str) -> bool:
    if kind == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "number":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    return isinstance(value, {"string": str, "boolean": bool, "object": dict, "array": list,
                              "null": type(None)}[kind])


def schema_of(capsys, *args) -> dict:
    status, out, err = ipu(capsys, "schema", *args)
    assert status == 0, err
    doc = json.loads(out)
    assert doc["type"] == "object" and "properties" in doc
    return doc


def check_against(doc: dict, path: Path) -> None:
    data = load_yaml(path.read_text(encoding="utf-8"), str(path))
    try:
        import jsonschema
    except ImportError:
        validate(data, doc, doc.get("$defs", {}))
    else:
        jsonschema.validate(json.loads(json.dumps(data)), doc)


def test_schema_accepts_every_task(capsys):
    doc = schema_of(capsys)
    assert {"ipu", "task"} <= set(doc["required"])
    for path in TASKS:
        check_against(doc, path)


def test_schema_of_preference_files(capsys):
    doc = schema_of(capsys, "--prefs")
    for path in PREFS:
        check_against(doc, path)


def test_schema_refuses_what_the_loader_refuses(capsys):
    doc = schema_of(capsys)
    with pytest.raises(AssertionError):
        validate({"ipu": 1, "task": "t", "horizn": 3}, doc, doc["$defs"])
    with pytest.raises(AssertionError):
        validate({"ipu": 1}, doc, doc["$defs"])


# ---------------------------------------------------------------- help and usage


@pytest.mark.parametrize("args", [["--help"], ["check", "--help"], ["schema", "--help"]],
                         ids=" ".join)
def test_help_shows_an_example(args, capsys):
    status, out, _ = ipu(capsys, *args)
    assert status == 0
    assert "usage: ipu" in out and "example: ipu " in out


def test_unknown_option_is_one_message(capsys):
    status, out, err = ipu(capsys, "check", "tasks/tiger.yaml", "--frobnicate")
    assert status == 2 and out == ""
    lines = err.strip().splitlines()
    assert lines[0] == "ipu: error: unrecognized arguments: --frobnicate"
    assert sum("error" in line for line in lines) == 1 and "Traceback" not in err


def test_unknown_command_and_missing_task(capsys):
    assert ipu(capsys, "frobnicate")[0] == 2
    status, _, err = ipu(capsys, "check")
    assert status == 2 and "TASK" in err


def test_json_error_prints_nothing_on_stdout(capsys):
    status, out, err = ipu(capsys, "check", "tasks/tiger.yaml", "--json", "-p", "nope=1")
    assert status == 2 and out == ""
    assert "unknown parameter 'nope'" in err
