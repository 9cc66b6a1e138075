"""The preferences page's form as a preference file: the choices a task offers
(objects chosen by a static property, a relation over a dynamic one, a time scope), the
file text a form's rows make, the rows in plain words, and the checker's verdict on the
text with each error placed at the row and field it came from.

A row is the thesis' constraint form (§4.2.4): "all (or some) objects of a type with a
static property's value must satisfy a relation on a dynamic property, at every step, at
the end, or at step t". The text is checked by the same loader and checker as a file
given to ``ipu plan --prefs``, so the page can accept nothing the command line refuses.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ipu.compiler.check import CheckOptions, check_task
from ipu.dsl import TaskError, TaskErrors, load_prefs_text

# The relations a row offers, as the file writes them and as people read them.
RELATIONS = {"==": "is", "!=": "is not", "<": "is below", "<=": "is at most",
             ">": "is above", ">=": "is at least"}
SCOPE_WORDS = {"always": "at every step", "end": "when the task ends"}
# A value in a row is a name or a number: nothing that could change the file's shape.
WORD = re.compile(r"^-?[A-Za-z0-9_.]{1,64}$")
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,63}$")
MAX_ROWS = 20
MAX_STEP = 100_000


class Row(BaseModel):
    """One constraint as the page sends it; every field checked here before any text
    is made of it (strictly: a value of the wrong JSON type is refused, not converted)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    name: str = ""
    quantifier: Literal["all", "exists"] = "all"
    type: str
    select_prop: str = ""          # "": every object of the type
    select_value: str = ""
    prop: str
    relation: Literal["==", "!=", "<", "<=", ">", ">="]
    value: str
    scope: Literal["always", "end", "step"] = "always"
    step: int | None = Field(default=None, ge=0, le=MAX_STEP)

    @field_validator("name")
    @classmethod
    def _name(cls, value):
        if value and not NAME.match(value):
            raise ValueError("a name is letters, digits and _, starting with a letter")
        return value

    @field_validator("type", "prop", "select_prop")
    @classmethod
    def _identifier(cls, value, info):
        if value == "" and info.field_name == "select_prop":
            return value                      # no selection: every object of the type
        if not NAME.match(value):
            raise ValueError("choose one from the list")
        return value

    @field_validator("value", "select_value")
    @classmethod
    def _word(cls, value):
        if value and not WORD.match(value):
            raise ValueError("a value is a name or a number")
        return value


class PrefsForm(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    rows: list[Row] = Field(default_factory=list, max_length=MAX_ROWS)


@dataclass
class FieldError:
    """A message for the page: the row and field it belongs beside (None: the whole
    file), where the checker found it, and its hint."""

    message: str
    row: int | None = None
    field: str | None = None
    where: str | None = None
    hint: str | None = None

    def as_dict(self) -> dict:
        return {"message": self.message, "row": self.row, "field": self.field,
                "where": self.where, "hint": self.hint}


@dataclass
class PrefsText:
    """A preference file's text and, per line, the (row, field) that wrote it."""

    text: str
    origin: dict[int, tuple[int, str]] = field(default_factory=dict)


@dataclass
class Verdict:
    text: str
    words: list[str]
    errors: list[FieldError]
    warnings: list[str]

    @property
    def ok(self) -> bool:
        return not self.errors

    def as_dict(self) -> dict:
        return {"ok": self.ok, "text": self.text, "words": self.words,
                "errors": [e.as_dict() for e in self.errors], "warnings": self.warnings}


# ---------------------------------------------------------------- what a task offers


def choices(task) -> dict:
    """Per object type, the static properties that select objects (with the values its
    objects have) and the dynamic properties a relation may be about (with their
    domains): what the page's drop-downs list."""
    types = []
    for decl in task.types.values():
        objects = task.objects_of(decl.name)
        if not objects:
            continue
        select, relate = [], []
        for prop in decl.props:
            if prop.observability != "observable":
                continue       # a person cannot choose by, or ask about, what nobody sees
            if prop.dynamic:
                lo = min(o.domains[prop.name][0] for o in objects)
                hi = max(o.domains[prop.name][1] for o in objects)
                relate.append({"prop": prop.name, "doc": prop.doc,
                               "values": [value_text(task, prop.ty, v)
                                          for v in range(lo, hi + 1)],
                               "ordered": prop.ty.kind == "int"})
            else:
                seen = sorted({o.values[prop.name] for o in objects if prop.name in o.values})
                select.append({"prop": prop.name, "doc": prop.doc,
                               "values": [value_text(task, prop.ty, v) for v in seen]})
        if relate:
            types.append({"name": decl.name, "doc": decl.doc, "objects": len(objects),
                          "select": select, "relate": relate})
    return {"task": task.name, "doc": getattr(task, "doc", ""), "types": types,
            "relations": RELATIONS, "horizon": task.horizon}


def value_text(task, ty, value) -> str:
    """A value as the task file writes it: an enum value's name, true/false, a number."""
    if ty.kind == "enum":
        return task.enums[ty.name][int(value)]
    if ty.kind == "bool":
        return "true" if value else "false"
    return str(value)


# ---------------------------------------------------------------- rows as a file


def row_name(row: Row, index: int) -> str:
    """The row's own name, or one made of its choices: all_box_yellow_level_ne_1."""
    if row.name:
        return row.name
    relation = {"==": "eq", "!=": "ne", "<": "lt", "<=": "le", ">": "gt", ">=": "ge"}
    parts = [row.quantifier, row.type, row.select_value, row.prop, relation[row.relation],
             row.value, row.scope if row.scope != "step" else f"step_{row.step}"]
    made = "_".join(p for p in parts if p).replace("-", "minus_").replace(".", "_")
    return made if NAME.match(made) else f"preference_{index + 1}"


def prefs_text(task_name: str, params: list[tuple[str, str]], rows: list[Row]) -> PrefsText:
    """The preference file of ``rows``, each line remembered with the field it holds.
    ``params``: the scene's parameters (name, text), written so that the file plans the
    same scene on the command line (a -p there still wins)."""
    lines = ["# Preferences made on the ipu preferences page.", "ipu-prefs: 1",
             f"task: {task_name}"]
    origin: dict[int, tuple[int, str]] = {}
    if params:
        lines.append("params:")
        lines += [f"  {name}: {text}" for name, text in params]
    lines.append("constraints:" if rows else "constraints: []")
    for i, row in enumerate(rows):
        where = f"{{{row.select_prop}: {row.select_value}}}" if row.select_prop else "{}"
        scope = row.scope if row.scope != "step" else f"t in {row.step}..{row.step}"
        entries = [("", f"  # {plain_words(row)}"),
                   ("name", f"  - name: {row_name(row, i)}"),
                   ("quantifier", f"    for: {row.quantifier}"),
                   ("type", f"    type: {row.type}"),
                   ("select_value", f"    where: {where}"),
                   ("value", f"    require: {row.prop} {row.relation} {row.value}"),
                   ("scope", f"    scope: {scope}")]
        for name, line in entries:
            lines.append(line)
            if name:
                origin[len(lines)] = (i, name)
    return PrefsText("\n".join(lines) + "\n", origin)


def plain_words(row: Row) -> str:
    """'Every box with color yellow: its level is not 1, at every step.'"""
    who = f"{'Every' if row.quantifier == 'all' else 'Some'} {row.type}"
    if row.select_prop:
        who += f" with {row.select_prop} {row.select_value}"
    when = SCOPE_WORDS.get(row.scope) or f"at step {row.step}"
    return f"{who}: its {row.prop} {RELATIONS[row.relation]} {row.value}, {when}."


# ---------------------------------------------------------------- the checker's verdict


def check_rows(spec, overrides: dict, params: list[tuple[str, str]], rows: list[Row],
               filename: str) -> Verdict:
    """Load and check the file of ``rows`` as ``ipu plan --prefs`` would, against the
    task ``spec`` with the scene's parameter ``overrides``."""
    made = prefs_text(str(spec.task), params, rows)
    words = [plain_words(r) for r in rows]
    errors = [FieldError("choose a time step for 'at step'", i, "step")
              for i, r in enumerate(rows) if r.scope == "step" and r.step is None]
    errors += [FieldError("choose a value for the property that selects objects", i,
                          "select_value")
               for i, r in enumerate(rows) if r.select_prop and not r.select_value]
    if errors:
        return Verdict(made.text, words, errors, [])
    try:
        prefs = load_prefs_text(made.text, filename)
        task = check_task(spec, CheckOptions(overrides=overrides, prefs=prefs))
    except (TaskError, TaskErrors) as exc:
        found = exc.errors if isinstance(exc, TaskErrors) else [exc]
        return Verdict(made.text, words, [_placed(e, made, filename) for e in found], [])
    return Verdict(made.text, words, [], [w.headline() for w in task.warnings])


def _placed(error: TaskError, made: PrefsText, filename: str) -> FieldError:
    span = error.span
    row, name = None, None
    if span is not None and span.file == filename:
        row, name = made.origin.get(span.line, (None, None))
    return FieldError(error.message, row, name, str(span) if span else None, error.hint)
