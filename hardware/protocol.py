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
from .strict_json import loads

VERSION = 1
MAX_LINE = 64 * 1024               # bytes of one message, newline excluded
MAX_ID = 128                       # characters of a command id
MAX_DEPTH = 32                     # nesting of a message (the protocol's own needs 4)

# Bounds of the numbers on the link, so that a number from the other side is refused by
# the protocol before any arithmetic meets it (a pose at x = 1e308 is finite, but turning
# it into a grid position overflows). Each is far beyond any robot's world.
MAX_METRES = 1000.0                # |x|, |y| and sizes, m
MAX_KG = 10_000.0                  # masses, kg
MAX_LEVEL = 10_000                 # tower levels
MAX_SIM_TIME = 1e6                 # s a command's simulation may report
HEARTBEAT = (0.01, 60.0)           # s between heartbeats, as a hello may ask
MAX_ITERATIONS = 1000              # contact solver passes per physics step

COMMANDS = ("pick", "put", "store", "home", "poses", "scene")
MOTIONS = ("pick", "put", "store", "home")



def number(low: float, high: float) -> tuple:
    """A finite number in low..high."""
    return ("range", ("number", low, high))


def integer(low: int, high: int) -> tuple:
    """An integer in low..high."""
    return ("range", ("integer", low, high))


METRES = number(-MAX_METRES, MAX_METRES)
SIZE = number(0.0, MAX_METRES)
LEVEL = integer(-1, MAX_LEVEL)

# Field types: "string", "number" (finite), "integer", "boolean", "id", or
# ("range", (kind, low, high)) (a number or integer in low..high), ("nullable", t),
# ("enum", values), ("array", t), ("map", t) (an object from names to t),
# ("record", name). A field is (type, required).
RECORDS: dict[str, dict[str, tuple]] = {
    "pose": {"x": (METRES, True), "y": (METRES, True),
             "angle": (number(-math.tau, math.tau), True),
             "level": (LEVEL, True), "stored": ("boolean", True),
             "width": (SIZE, True), "height": (SIZE, True),
             "held": ("boolean", False)},
    "body": {"name": ("string", True), "width": (SIZE, True), "height": (SIZE, True),
             "shell_mass": (number(0.0, MAX_KG), True),
             "point_mass": (number(0.0, MAX_KG), True),
             "point_x": (SIZE, True), "point_y": (SIZE, True),
             "fixed": ("boolean", False)},
    "placement": {"name": ("string", True), "level": (LEVEL, True),
                  "x": (METRES, False)},
    "settings": {"gravity": (number(-1000.0, 1000.0), False),
                 "friction": (number(0.0, 100.0), False),
                 "elasticity": (number(0.0, 1.0), False),
                 "dt": (number(1e-5, 0.1), False),
                 "rest_speed": (number(0.0, 100.0), False),
                 "rest_spin": (number(0.0, 100.0), False),
                 "hold_time": (number(0.0, 60.0), False),
                 "settle_budget": (number(0.0, 600.0), False),
                 **{name: (METRES, False) for name in (
                     "storage_x", "storage_gap", "approach_gap", "carry_height")},
                 "level_tolerance": (number(0.0, 1.0), False),
                 "upright_tolerance": (number(0.0, math.pi), False),
                 "lower_speed": (number(1e-4, 100.0), False),
                 "reach": (("array", METRES), False),
                 "iterations": (integer(1, MAX_ITERATIONS), False)},
    "scene": {"bodies": (("array", ("record", "body")), True),
              "placements": (("array", ("record", "placement")), False),
              "settings": (("record", "settings"), False)},
}

MESSAGES: dict[str, dict[str, tuple]] = {
    # client -> bridge first; the bridge answers with its own hello
    "hello": {"protocol": ("integer", True), "token": (("nullable", "string"), False),
              "client": ("string", False), "bridge": ("string", False),
              "boot": ("string", False), "heartbeat": (number(*HEARTBEAT), False),
              "capabilities": (("array", "string"), False)},
    "command": {"id": ("id", True), "command": (("enum", COMMANDS), True),
                "body": ("string", False), "x": (METRES, False),
                "scene": (("record", "scene"), False)},
    "ack": {"id": ("id", True)},
    "result": {"id": ("id", True), "command": (("enum", COMMANDS), True),
               "body": (("nullable", "string"), False),
               "poses": (("map", ("record", "pose")), True),
               "fell": (("map", LEVEL), False),
               "brushed": (("array", "string"), False),
               "at_rest": ("boolean", False),
               "sim_time": (number(0.0, MAX_SIM_TIME), False),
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
                  "bad_scene", "unsupported", "busy")


class ProtocolError(ArmError):
    """A message that breaks the protocol (the code says how); the link stays usable."""

    code = "protocol"


class LinkError(ArmError):
    """The link to the robot is gone and could not be restored within its budget, or the
    bridge refused it; ``hint`` says what to do about it."""

    code = "link"

    def __init__(self, message: str, hint: str | None = None, code: str | None = None):
        super().__init__(message, code=code)
        self.hint = hint


class BadAnswer(LinkError):
    """The bridge kept answering a command with messages that break the protocol, or
    with the answer to another command: what it says cannot be believed."""

    code = "bad_answer"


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
        message = loads(line.decode("utf-8"), MAX_DEPTH, parse_constant=_no_constant)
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
        if kind == "range":
            _check_range(value, *arg, where)
        elif kind == "nullable":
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


def _check_range(value, kind: str, low, high, where: str) -> None:
    _check_value(value, kind, where)
    _expect(low <= value <= high, where, f"{'a number' if kind == 'number' else 'an integer'}"
            f" in {low:g}..{high:g}")


def _expect(ok: bool, where: str, what: str) -> None:
    if not ok:
        raise ProtocolError(f"{where} must be {what}", code="bad_field")


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _short(value, limit: int = 80) -> str:
    return printable(str(value), limit)


def printable(text: str, limit: int = 300) -> str:
    """Text from the other side made safe to print: control characters (an ESC that
    would drive the terminal) escaped, at most ``limit`` characters kept."""
    text = text if len(text) <= limit else text[:limit] + "..."
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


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
            "description": f"One message per line, at most {MAX_LINE} bytes, nested at "
                           f"most {MAX_DEPTH} levels deep.",
            "oneOf": branches, "$defs": defs}


def _object(fields: dict) -> dict:
    return {"type": "object",
            "properties": {name: _schema_of(ty) for name, (ty, _) in fields.items()},
            "required": [name for name, (_, required) in fields.items() if required],
            "patternProperties": {"^x_": {}}, "additionalProperties": False}


def _schema_of(ty) -> dict:
    if isinstance(ty, tuple):
        kind, arg = ty
        if kind == "range":
            base, low, high = arg
            return {"type": base, "minimum": low, "maximum": high}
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
