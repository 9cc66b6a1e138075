"""The task-file schema: what it accepts, what it keeps located, how it refuses."""

import json
import re

import pytest

from ipu.dsl import (
    DslError,
    PrefsSpec,
    Span,
    TaskErrors,
    TaskSpec,
    load_prefs_file,
    load_task_file,
    load_task_text,
    task_json_schema,
)
from ipu.dsl.errors import SchemaError
from ipu.dsl.schema import (
    ActionSpec,
    DistributionObservation,
    EveryEffect,
    ForConstraint,
    HoldsConstraint,
    IfEffect,
    NoisyObservation,
    OneOfEffect,
    ParamSpec,
    PropertySpec,
    load_prefs_text,
)
from ipu.dsl.yamlpos import LocFloat, LocInt, LocStr, load_yaml

F = "t.yaml"
HEAD = "ipu: 1\ntask: t\n"

BOX = """\
ipu: 1
task: box_stacking
doc: Build one tower.
params:
  height_limit: {type: int, default: 99, range: 0..99, doc: A falling box breaks.}
  discount: 0.9
  layout: {type: enum, values: [a, b], default: a}
enums: {color: [yellow, blue], answer: [yes, no]}
derived:
  top: max(b.level for b in box)
  "x_at(k: int)": sum(b.x for b in box if b.level == k)
types:
  box:
    static: {length: int in 1..8, color: color, mass: {type: float, default: 1.0}}
    hidden: {coin: int in 0..length-1}
    unobservable: {author: [ann, bob]}
    dynamic: {x: int in -8..8, level: int in -1..8}
objects:
  base: {type: box, length: 1, color: yellow, fixed: true, coin: 0}
  blue: {type: box, count: boxes - 1, if: boxes > 1, coin: {0: 0.7, 1: 0.3}}
actions:
  "place(b: box, x: int in -8..8)":
    when: not b.fixed
    do: [b.level = top + 1, b.x = x]
    cost: 1
  "store(b: box)":
    do:
      - every u in box if u.level >= b.level: u.level = -1
      - if: b.level > 3
        then: b.x = 0
        else: [b.x = 1]
      - one of:
          - {p: 0.5, do: [b.x = 2]}
          - {p: 0.5, do: []}
      - {every: u in box, do: u.x = 0}
    observe:
      fallen: count(b for b in box if b.level == -1)
      seen: {value: b.x, accuracy: 0.9}
      coin: {distribution: {heads: 0.5, tails: 0.5}}
  "ask(b: box)":
    oracle: b.coin
    reliability: 0.9
settle:
  max_rounds: 2
  rules:
    - name: topple
      after: place
      for: k in 0..top - 1
      unless: stable(k)
      do: [every u in box if u.level > k: u.level = -1]
      then: stop
observe:
  fallen: count(b for b in box if b.level == -1)
goal: all(b.level >= 0 for b in box)
risk: any(b.level > height_limit for b in box)
reward: {goal: 100, step: -1}
discount: 0.9
horizon: max_actions
questions: 2
constraints:
  - name: no_yellow_on_1
    holds: all(b.level != 1 for b in box if b.color == yellow)
  - for: all
    type: box
    where: {color: yellow}
    require: level != 1
    scope: end
requires:
  - {check: boxes >= 2, message: at least two boxes}
"""


def refused(text) -> SchemaError:
    with pytest.raises(SchemaError) as info:
        load_task_text(text, F)
    return info.value


def refused_all(text) -> list:
    with pytest.raises(TaskErrors) as info:
        load_task_text(text, F)
    return info.value.errors


@pytest.fixture(scope="module")
def box() -> TaskSpec:
    return load_task_text(BOX, F)


# --- what a valid file becomes ----------------------------------------------------------


def test_top_level_fields(box):
    assert box.ipu == 1 and box.task == "box_stacking"
    assert box.span == Span(F, 1, 1, 69, 53)
    assert box.goal == "all(b.level >= 0 for b in box)" and type(box.goal) is LocStr
    assert box.goal.span == Span(F, 54, 7, 54, 37)
    assert box.discount == 0.9 and type(box.discount) is LocFloat
    assert box.horizon == "max_actions" and type(box.questions) is LocInt
    assert box.risk == ["any(b.level > height_limit for b in box)"]  # one item, as a list


def test_params(box):
    limit = box.params["height_limit"]
    assert isinstance(limit, ParamSpec) and limit.span == Span(F, 5, 17, 5, 83)
    assert limit.default == 99 and limit.range == "0..99" and limit.type == "int"
    assert box.params["discount"] == 0.9 and box.params["discount"].span == Span(F, 6, 13, 6, 16)
    assert box.params["layout"].values == ["a", "b"]


def test_enums_keep_yes_and_no_as_names(box):
    assert box.enums == {"color": ["yellow", "blue"], "answer": ["yes", "no"]}


def test_derived_keys_are_located_heads(box):
    key = next(k for k in box.derived if k.startswith("x_at"))
    assert type(key) is LocStr and key == "x_at(k: int)"
    assert key.span == Span(F, 11, 3, 11, 17)
    assert key.origin.span(0, 4) == Span(F, 11, 4, 11, 8)


def test_types(box):
    t = box.types["box"]
    assert t.static["length"] == "int in 1..8"
    assert isinstance(t.static["mass"], PropertySpec) and t.static["mass"].default == 1.0
    assert t.unobservable["author"] == ["ann", "bob"]
    assert t.hidden["coin"].span == Span(F, 15, 20, 15, 38)
    assert t.dynamic == {"x": "int in -8..8", "level": "int in -1..8"}


def test_objects_gather_property_values(box):
    base, blue = box.objects["base"], box.objects["blue"]
    assert base.type == "box" and base.count is None
    assert base.properties == {"length": 1, "color": "yellow", "fixed": True, "coin": 0}
    assert blue.count == "boxes - 1" and blue.if_ == "boxes > 1"
    assert blue.properties["coin"] == {"0": 0.7, "1": 0.3}
    assert blue.span == Span(F, 20, 9, 20, 77)


def test_action_heads_are_located_keys(box):
    head = next(iter(box.actions))
    assert head == "place(b: box, x: int in -8..8)" and type(head) is LocStr
    place = box.actions[head]
    assert isinstance(place, ActionSpec) and place.do == ["b.level = top + 1", "b.x = x"]
    assert all(type(s) is LocStr for s in place.do)
    assert place.cost == 1 and place.observe is None


def test_effect_forms(box):
    store = box.actions["store(b: box)"]
    every_stmt, if_eff, one_of, every = store.do
    assert isinstance(if_eff, IfEffect)
    assert if_eff.then == ["b.x = 0"] and if_eff.else_ == ["b.x = 1"]
    assert if_eff.span == Span(F, 29, 9, 31, 24)
    assert isinstance(one_of, OneOfEffect) and [b.p for b in one_of.one_of] == [0.5, 0.5]
    assert one_of.one_of[1].do == []
    assert isinstance(every, EveryEffect) and every.every == "u in box" and every.do == ["u.x = 0"]


def test_statement_split_by_yaml_is_joined_with_its_positions(box):
    stmt = box.actions["store(b: box)"].do[0]
    assert stmt == "every u in box if u.level >= b.level: u.level = -1"
    assert stmt.span == Span(F, 28, 9, 28, 59)
    colon = stmt.index(":")
    assert stmt.origin.locate(colon) == (28, 45)
    assert stmt.origin.span(colon + 2, len(stmt)) == Span(F, 28, 47, 28, 59)


def test_observations(box):
    obs = box.actions["store(b: box)"].observe
    assert obs["fallen"] == "count(b for b in box if b.level == -1)"
    assert isinstance(obs["seen"], NoisyObservation) and obs["seen"].accuracy == 0.9
    assert isinstance(obs["coin"], DistributionObservation)
    assert obs["coin"].distribution == {"heads": 0.5, "tails": 0.5}
    assert box.actions["ask(b: box)"].oracle == "b.coin"


def test_settle(box):
    rule = box.settle.rules[0]
    assert box.settle.max_rounds == 2
    assert rule.after == ["place"] and rule.for_ == "k in 0..top - 1"
    assert rule.unless == "stable(k)" and rule.when is None and rule.stops
    assert rule.span == Span(F, 46, 7, 51, 17)


def test_constraints(box):
    holds, quantified = box.constraints
    assert isinstance(holds, HoldsConstraint) and holds.scope == "always"
    assert isinstance(quantified, ForConstraint) and quantified.for_ == "all"
    assert quantified.where == {"color": "yellow"} and quantified.scope == "end"
    assert quantified.span == Span(F, 63, 5, 67, 15)
    assert box.requires[0].message == "at least two boxes"


def test_empty_optional_keys_count_as_absent():
    spec = load_task_text(HEAD + "goal:\nparams:\nobjects:\n", F)
    assert spec.goal is None and spec.params == {} and spec.objects == {}


def test_a_single_statement_stands_for_a_list():
    spec = load_task_text(HEAD + "actions:\n  go:\n    do: b.x = 1\n", F)
    assert spec.actions["go"].do == ["b.x = 1"]


# --- refusals ---------------------------------------------------------------------------


def test_unknown_key_with_suggestion():
    err = refused(HEAD + "objectz: {}\n")
    assert err.message == "unknown key 'objectz' in task file"
    assert err.span == Span(F, 3, 1, 3, 8)
    assert err.hint.startswith("did you mean 'objects'? allowed keys: ipu, task, doc, params,")


def test_unknown_nested_key():
    err = refused(HEAD + "actions:\n  move(b):\n    whn: x\n")
    assert err.message == "unknown key 'whn' in action 'move(b)'"
    assert err.span == Span(F, 5, 5, 5, 8)
    assert err.hint.startswith("did you mean 'when'?")


def test_a_typo_of_a_required_key_is_not_also_reported_missing():
    err = refused("ipu: 1\ntsk: t\n")
    assert err.message == "unknown key 'tsk' in task file"
    assert err.hint.startswith("did you mean 'task'?")


def test_several_errors_are_reported_together_in_file_order():
    errors = refused_all(HEAD + "types:\n  box:\n    dinamic: {}\n    statc: {}\nobjectz: 1\n")
    assert [e.message for e in errors] == [
        "unknown key 'dinamic' in type 'box'",
        "unknown key 'statc' in type 'box'",
        "unknown key 'objectz' in task file",
    ]
    assert [e.span.line for e in errors] == [5, 6, 7]


def test_missing_required_key():
    err = refused("ipu: 1\n")
    assert err.message == "missing required key 'task'"
    assert err.span == Span(F, 1, 1, 1, 7)
    assert err.hint == "name the task, e.g. 'task: box_stacking'"


def test_missing_nested_key_points_at_the_mapping():
    err = refused(HEAD + "objects:\n  blue: {count: 3}\n")
    assert err.message == "missing required key 'type' in object 'blue'"
    assert err.span == Span(F, 4, 9, 4, 19)


def test_version():
    err = refused("ipu: 2\ntask: t\n")
    assert err.message == "unsupported task format version 2; this ipu reads version 1"
    assert err.span == Span(F, 1, 6, 1, 7)


def test_wrong_kinds():
    cases = {
        "objects:\n  blue: {type: box, count: [1, 2]}\n":
            ("'count' must be an integer or an expression, not a list", Span(F, 4, 28, 4, 34)),
        "objects:\n  blue: 3\n":
            ("object 'blue' must be a mapping, not a number", Span(F, 4, 9, 4, 10)),
        "goal: [a]\n":
            ("'goal' must be a condition (an expression), not a list", Span(F, 3, 7, 3, 10)),
        "enums: {color: [red, true]}\n":
            ("item 2 of 'color' must be a name, not true/false", Span(F, 3, 22, 3, 26)),
        "doc: 12\n": ("'doc' must be text, not a number", Span(F, 3, 6, 3, 8)),
        "settle: [a]\n": ("'settle' must be a mapping, not a list", Span(F, 3, 9, 3, 12)),
    }
    for text, (message, span) in cases.items():
        err = refused(HEAD + text)
        assert (err.message, err.span) == (message, span), text


def test_ipu_must_be_an_integer():
    assert refused("ipu: one\ntask: t\n").message == "'ipu' must be an integer, not text"


def test_empty_required_value():
    err = refused("ipu: 1\ntask:\n")
    assert err.message == "'task' is empty; it must be a name"
    assert err.span == Span(F, 2, 1, 2, 5)


def test_names_must_be_identifiers():
    err = refused(HEAD + "params:\n  'bad name': 1\n")
    assert err.message == "'bad name' is not a valid name"
    assert err.span == Span(F, 4, 3, 4, 13)
    assert refused("ipu: 1\ntask: 1st\n").message == "'1st' is not a valid name"


def test_effect_of_the_wrong_shape():
    err = refused(HEAD + "actions:\n  go:\n    do:\n      - {when: x, do: y}\n")
    assert err.message == (
        "item 1 of 'do' must be a statement, or a mapping with 'if', 'every' or 'one of', "
        "not a mapping with 'when', 'do'"
    )
    assert err.span == Span(F, 6, 9, 6, 25)
    err = refused(HEAD + "actions:\n  go:\n    do:\n      - if: x\n")
    assert err.message == "missing required key 'then' in item 1 of 'do' of action 'go'"


def test_a_number_is_not_a_property_type():
    err = refused(HEAD + "types:\n  box:\n    static: {mass: 1.0}\n")
    assert err.message.startswith("'mass' must be a type such as 'int in 0..3', a list of values")
    assert err.hint == "a constant is a typed property with a default, e.g. 'mass: float = 1.0'"


def test_constraint_forms():
    err = refused(HEAD + "constraints:\n  - {name: x, scope: end}\n")
    assert err.message.startswith("constraint 1 must be a mapping with 'holds', or with 'for'")
    err = refused(HEAD + "constraints:\n  - {for: any, type: box, require: x}\n")
    assert err.message == "'for' must be 'all' or 'exists', not 'any'"
    assert err.span == Span(F, 4, 11, 4, 14)


def test_settle_rule_checks():
    err = refused(HEAD + "settle:\n  rules:\n    - {do: [x = 1], when: a, unless: b}\n")
    assert err.message == "a settle rule has 'when' or 'unless', not both"
    assert err.span == Span(F, 5, 30, 5, 36)
    err = refused(HEAD + "settle:\n  rules:\n    - {do: [x = 1], then: halt}\n")
    assert err.message == "'then' must be 'stop' or 'continue', not 'halt'"


def test_observation_typo():
    err = refused(HEAD + "observe:\n  x: {valu: b, accuracy: 1}\n")
    assert err.message == "unknown key 'valu' in observation 'x'"
    assert err.hint.startswith("did you mean 'value'?")


def test_messages_never_leak_pydantic():
    texts = [HEAD + "objects: {a: {type: box, count: {x: 1}}}\n", HEAD + "actions: [1]\n",
             HEAD + "reward: {goal: [1]}\n", HEAD + "risk: {a: 1}\n", HEAD + "params: {a: [1]}\n"]
    for text in texts:
        with pytest.raises((SchemaError, TaskErrors)) as info:
            load_task_text(text, F)
        errors = getattr(info.value, "errors", [info.value])
        for err in errors:
            assert "Input should" not in err.message and "validation error" not in err.message
            assert err.span is not None


# --- preference files -----------------------------------------------------------------


def test_prefs_file(tmp_path):
    path = tmp_path / "prefs.yaml"
    path.write_text("ipu-prefs: 1\ntask: box_stacking\nparams: {height_limit: 1}\n"
                    "constraints:\n"
                    "  - {for: all, type: box, where: {color: yellow}, require: level != 1}\n")
    prefs = load_prefs_file(path)
    assert isinstance(prefs, PrefsSpec) and prefs.params == {"height_limit": 1}
    assert prefs.constraints[0].require == "level != 1"
    assert prefs.span.file == str(path)


def test_prefs_errors():
    with pytest.raises(SchemaError) as info:
        load_prefs_text("ipu-prefs: 1\ntask: x\nparms: {}\n", "p.yaml")
    assert info.value.message == "unknown key 'parms' in preference file"
    with pytest.raises(SchemaError) as info:
        load_prefs_text("ipu-prefs: 3\ntask: x\n", "p.yaml")
    assert info.value.message.startswith("unsupported preference file format version 3")


# --- reading files ----------------------------------------------------------------------


def test_load_task_file(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(HEAD)
    spec = load_task_file(path)
    assert spec.task == "t" and spec.span.file == str(path)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(DslError) as info:
        load_task_file(tmp_path / "nope.yaml")
    assert info.value.message.startswith("no such file: ") and info.value.hint
    with pytest.raises(DslError) as info:
        load_task_file(tmp_path)
    assert info.value.message.endswith("is a directory, not a file")


def test_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"ipu: 1\ntask: caf\xe9\n")
    with pytest.raises(DslError) as info:
        load_task_file(path)
    assert info.value.message.endswith("is not UTF-8 text (byte 0xe9)")
    assert (info.value.span.line, info.value.span.col) == (2, 10)
    assert info.value.hint == "save the file as UTF-8"


# --- JSON Schema ------------------------------------------------------------------------


def test_json_schema_header():
    schema = task_json_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["title"] == "ipu task file" and schema["description"]
    assert schema["required"] == ["ipu", "task"] and schema["additionalProperties"] is False
    assert set(schema["properties"]) == {f.alias or n for n, f in TaskSpec.model_fields.items()}
    json.dumps(schema)


def test_json_schema_uses_plain_types_and_resolvable_refs():
    schema = task_json_schema()
    text = json.dumps(schema)
    assert "LocStr" not in text and "Loc" not in text
    for ref in re.findall(r'"\$ref": "#/\$defs/([^"]+)"', text):
        assert ref in schema["$defs"]
    assert schema["properties"]["ipu"]["type"] == "integer"
    assert schema["properties"]["task"]["type"] == "string"
    assert {"type": "number"} in schema["properties"]["discount"]["anyOf"]


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def test_json_schema_accepts_the_example_and_rejects_a_typo():
    schema = task_json_schema()
    good = _plain(load_yaml(BOX, F))
    bad = dict(good, objectz={})
    jsonschema = pytest.importorskip("jsonschema") if _has_jsonschema() else None
    if jsonschema:
        jsonschema.Draft202012Validator.check_schema(schema)
        assert jsonschema.Draft202012Validator(schema).is_valid(good)
        assert not jsonschema.Draft202012Validator(schema).is_valid(bad)
    else:
        assert _valid(good, schema, schema) and not _valid(bad, schema, schema)


def _has_jsonschema() -> bool:
    try:
        import jsonschema  # noqa: F401
    except ImportError:
        return False
    return True


_TYPES = {"string": str, "integer": int, "number": (int, float), "boolean": bool,
          "object": dict, "array": list, "null": type(None)}


def _valid(value, schema: dict, root: dict) -> bool:
    """A small JSON Schema checker for the keywords pydantic emits (no jsonschema here)."""
    if "$ref" in schema:
        return _valid(value, root["$defs"][schema["$ref"].split("/")[-1]], root)
    if "anyOf" in schema and not any(_valid(value, s, root) for s in schema["anyOf"]):
        return False
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if isinstance(value, bool) and "boolean" not in types:
            return False
        if not any(isinstance(value, _TYPES[t]) for t in types):
            return False
    if "pattern" in schema and isinstance(value, str) and not re.search(schema["pattern"], value):
        return False
    if isinstance(value, list) and "items" in schema:
        return all(_valid(v, schema["items"], root) for v in value)
    if isinstance(value, dict):
        return _valid_object(value, schema, root)
    return True


def _valid_object(value: dict, schema: dict, root: dict) -> bool:
    if any(key not in value for key in schema.get("required", [])):
        return False
    if not schema.get("minProperties", 0) <= len(value) <= schema.get("maxProperties", len(value)):
        return False
    for key, item in value.items():
        if key in schema.get("properties", {}):
            sub = schema["properties"][key]
        else:
            patterns = schema.get("patternProperties", {})
            match = next((p for p in patterns if re.search(p, key)), None)
            sub = patterns[match] if match else schema.get("additionalProperties", True)
        if sub is False or (isinstance(sub, dict) and not _valid(item, sub, root)):
            return False
    return True
