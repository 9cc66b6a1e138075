"""The robot link's wire protocol: newline-delimited JSON messages over TCP.

One table (`MESSAGES`, `RECORDS`) says which messages exist and what their fields are;
`check` validates a decoded message against it, `json_schema` writes it as a JSON Schema,
and docs/hardware.md shows that schema. Both sides use `decode`, so a line that is too
long, not JSON, of an unknown type or with a field of the wrong type is a `ProtocolError`
with a stable code, never a crash.

Fields whose name starts with ``x_`` are extensions: ignored by every check, so a bridge
may add its own (``x_joint_angles``) without breaking ipu. Any other unknown field is an
error: a misspelt field is a bug on the other side, and silence would hide it.
"""

from __future__ import annotations

import json
import math

from .errors import ArmError

VERSION = 1
MAX_LINE = 64 * 1024               # bytes of one message, newline excluded
MAX_ID = 128                       # characters of a command id

COMMANDS = ("pick", "put", "store", "home", "poses", "scene")
MOTIONS = ("pick", "put", "store", "home")

# Field types: "string", "number" (finite), "integer", "boolean", "id", or
# ("nullable", t), ("enum", values), ("array", t), ("map", t) (an object from names to t),
# ("record", name). A field is (type, required).
RECORDS: dict[str, dict[str, tuple]] = {
    "pose": {"x": ("number", True), "y": ("number", True), "angle": ("number", True),
             "level": ("integer", True), "stored": ("boolean", True),
             "width": ("number", True), "height": ("number", True),
             "held": ("boolean", False)},
    "body": {"name": ("string", True), "width": ("number", True), "height": ("number", True),
             "shell_mass": ("number", True), "point_mass": ("number", True),
             "point_x": ("number", True), "point_y": ("number", True),
             "fixed": ("boolean", False)},
    "placement": {"name": ("string", True), "level": ("integer", True),
                  "x": ("number", False)},
    "settings": {**{name: ("number", False) for name in (
        "gravity", "friction", "elasticity", "dt", "rest_speed", "rest_spin", "hold_time",
        "settle_budget", "storage_x", "storage_gap", "level_tolerance", "upright_tolerance",
        "lower_speed", "approach_gap", "carry_height")},
        "reach": (("array", "number"), False), "iterations": ("integer", False)},
    "scene": {"bodies": (("array", ("record", "body")), True),
              "placements": (("array", ("record", "placement")), False),
              "settings": (("record", "settings"), False)},
}

MESSAGES: dict[str, dict[str, tuple]] = {
    # client -> bridge first; the bridge answers with its own hello
    "hello": {"protocol": ("integer", True), "token": (("nullable", "string"), False),
              "client": ("string", False), "bridge": ("string", False),
              "boot": ("string", False), "heartbeat": ("number", False),
              "capabilities": (("array", "string"), False)},
    "command": {"id": ("id", True), "command": (("enum", COMMANDS), True),
                "body": ("string", False), "x": ("number", False),
                "scene": (("record", "scene"), False)},
    "ack": {"id": ("id", True)},
    "result": {"id": ("id", True), "command": (("enum", COMMANDS), True),
               "body": (("nullable", "string"), False),
               "poses": (("map", ("record", "pose")), True),
               "fell": (("map", "integer"), False),
               "brushed": (("array", "string"), False),
               "at_rest": ("boolean", False), "sim_time": ("number", False),
               "replayed": ("boolean", False)},
    "error": {"id": (("nullable", "id"), False), "code": ("string", True),
              "message": ("string", True), "replayed": ("boolean", False)},
    "heartbeat": {"t": ("number", False)},
    "bye": {"reason": ("string", False)},
}

# Error codes a bridge sends (`error.code`). The arm's own: unreachable, collision,
# not_found, not_movable, not_held (hardware/errors.py); the link's:
PROTOCOL_CODES = ("line_too_long", "not_json", "bad_message", "unknown_type",
                  "unknown_field", "bad_field", "version", "token", "no_scene",
                  "bad_scene", "unsupported")


class ProtocolError(ArmError):
    """A message that breaks the protocol (the code says how); the link stays usable."""

    code = "protocol"


class LinkError(ArmError):
    """The link to the robot is gone and could not be restored within its budget."""

    code = "link"


def encode(message: dict) -> bytes:
    line = json.dumps(message, separators=(",", ":"), allow_nan=False).encode("utf-8")
    if len(line) > MAX_LINE:
        raise ProtocolError(f"a {message.get('type')} message of {len(line)} bytes is over "
                            f"the {MAX_LINE}-byte line limit", code="line_too_long")
    return line + b"\n"


def decode(line: bytes) -> dict:
    """One line (newline stripped) as a checked message; ProtocolError otherwise."""
    if len(line) > MAX_LINE:
        raise ProtocolError(f"a line of {len(line)} bytes is over the {MAX_LINE}-byte "
                            "limit", code="line_too_long")
    try:
        message = json.loads(line.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError) as exc:
        raise ProtocolError(f"not a JSON line: {_short(exc)}", code="not_json") from None
    check(message)
    return message


def check(message) -> None:
    if not isinstance(message, dict):
        raise ProtocolError("a message is a JSON object", code="bad_message")
    kind = message.get("type")
    if not isinstance(kind, str):
        raise ProtocolError("a message needs a string field 'type'", code="bad_message")
    if kind not in MESSAGES:
        raise ProtocolError(f"unknown message type {_short(kind)!r}; known: "
                            + ", ".join(MESSAGES), code="unknown_type")
    _check_fields(message, MESSAGES[kind], kind, skip=("type",))


def _check_fields(obj: dict, fields: dict, where: str, skip=()) -> None:
    for name in obj:
        if name not in fields and name not in skip and not name.startswith("x_"):
            raise ProtocolError(f"{where}: unknown field {_short(name)!r} (extensions "
                                "start with x_)", code="unknown_field")
    for name, (ty, required) in fields.items():
        if name in obj:
            _check_value(obj[name], ty, f"{where}.{name}")
        elif required:
            raise ProtocolError(f"{where}: missing field {name!r}", code="bad_field")


def _check_value(value, ty, where: str) -> None:
    if isinstance(ty, tuple):
        kind, arg = ty
        if kind == "nullable":
            if value is not None:
                _check_value(value, arg, where)
        elif kind == "enum":
            if value not in arg:
                raise ProtocolError(f"{where}: {_short(value)!r} is not one of "
                                    + ", ".join(arg), code="bad_field")
        elif kind == "array":
            _expect(isinstance(value, list), where, "an array")
            for i, item in enumerate(value):
                _check_value(item, arg, f"{where}[{i}]")
        elif kind == "map":
            _expect(isinstance(value, dict), where, "an object")
            for key, item in value.items():
                _check_value(item, arg, f"{where}[{_short(key)!r}]")
        else:                                          # record
            _expect(isinstance(value, dict), where, "an object")
            _check_fields(value, RECORDS[arg], where)
        return
    if ty == "number":
        _expect(isinstance(value, (int, float)) and not isinstance(value, bool)
                and math.isfinite(value), where, "a finite number")
    elif ty == "integer":
        _expect(isinstance(value, int) and not isinstance(value, bool), where, "an integer")
    elif ty == "boolean":
        _expect(isinstance(value, bool), where, "true or false")
    elif ty == "id":
        _expect(isinstance(value, str) and 0 < len(value) <= MAX_ID, where,
                f"a string of 1 to {MAX_ID} characters")
    else:
        _expect(isinstance(value, str), where, "a string")


def _expect(ok: bool, where: str, what: str) -> None:
    if not ok:
        raise ProtocolError(f"{where} must be {what}", code="bad_field")


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _short(value, limit: int = 80) -> str:
    text = str(value)
    return text if len(text) <= limit else text[:limit] + "..."


# ---- the same table as a JSON Schema -------------------------------------------------

def json_schema() -> dict:
    """The messages as a JSON Schema (draft 2020-12), one ``oneOf`` branch per type."""
    defs = {name: _object(fields) for name, fields in RECORDS.items()}
    branches = []
    for kind, fields in MESSAGES.items():
        branch = _object(fields)
        branch["properties"] = {"type": {"const": kind}, **branch["properties"]}
        branch["required"] = ["type", *branch["required"]]
        branches.append(branch)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": f"ipu robot link, protocol {VERSION}",
            "description": f"One message per line, at most {MAX_LINE} bytes.",
            "oneOf": branches, "$defs": defs}


def _object(fields: dict) -> dict:
    return {"type": "object",
            "properties": {name: _schema_of(ty) for name, (ty, _) in fields.items()},
            "required": [name for name, (_, required) in fields.items() if required],
            "patternProperties": {"^x_": {}}, "additionalProperties": False}


def _schema_of(ty) -> dict:
    if isinstance(ty, tuple):
        kind, arg = ty
        if kind == "nullable":
            return {"anyOf": [_schema_of(arg), {"type": "null"}]}
        if kind == "enum":
            return {"enum": list(arg)}
        if kind == "array":
            return {"type": "array", "items": _schema_of(arg)}
        if kind == "map":
            return {"type": "object", "additionalProperties": _schema_of(arg)}
        return {"$ref": f"#/$defs/{arg}"}
    if ty == "id":
        return {"type": "string", "minLength": 1, "maxLength": MAX_ID}
    return {"type": ty}
