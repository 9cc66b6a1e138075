"""The link protocol: every bad line is a typed ProtocolError; the docs show its schema."""

import json
import re
import socket
import threading
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ipu.hardware.protocol import (MAX_LINE, MESSAGES, ProtocolError, check, decode, encode,
                                   json_schema)
from ipu.hardware.wire import Channel, LinkDown

POSE = {"x": 0.0, "y": 0.05, "angle": 0.0, "level": 1, "stored": False, "width": 0.1,
        "height": 0.05}
EXAMPLES = [
    {"type": "hello", "protocol": 1, "token": None, "client": "ipu run", "heartbeat": 0.5},
    {"type": "hello", "protocol": 1, "bridge": "kuka", "boot": "b1", "heartbeat": 0.5,
     "capabilities": []},
    {"type": "command", "id": "c-1", "command": "put", "body": "box_1", "x": 0.05},
    {"type": "command", "id": "c-2", "command": "scene", "scene": {
        "bodies": [{"name": "a", "width": 0.1, "height": 0.05, "shell_mass": 0.0,
                    "point_mass": 0.01, "point_x": 0.02, "point_y": 0.025}],
        "placements": [{"name": "a", "level": 0, "x": 0.0}], "settings": {"reach": [-1, 1]}}},
    {"type": "ack", "id": "c-1"},
    {"type": "result", "id": "c-1", "command": "put", "body": "box_1",
     "poses": {"box_1": POSE}, "fell": {}, "brushed": [], "at_rest": True, "sim_time": 0.3},
    {"type": "error", "id": None, "code": "not_json", "message": "..."},
    {"type": "heartbeat", "t": 1.5},
    {"type": "bye"},
]


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: m["type"])
def test_each_message_survives_encode_and_decode(message):
    line = encode(message)
    assert line.endswith(b"\n") and b"\n" not in line[:-1]
    assert decode(line[:-1]) == message


def test_every_message_type_has_an_example():
    assert {m["type"] for m in EXAMPLES} == set(MESSAGES)


@pytest.mark.parametrize("line, code", [
    (b"x" * (MAX_LINE + 1), "line_too_long"),
    (b"{not json", "not_json"),
    (b'{"type": "heartbeat", "t": NaN}', "not_json"),
    (b"\xff\xfe", "not_json"),
    (b"[1, 2]", "bad_message"),
    (b'{"id": "c-1"}', "bad_message"),
    (b'{"type": "launch"}', "unknown_type"),
    (b'{"type": "ack", "id": "c-1", "colour": "red"}', "unknown_field"),
    (b'{"type": "ack"}', "bad_field"),
    (b'{"type": "ack", "id": 7}', "bad_field"),
    (b'{"type": "ack", "id": ""}', "bad_field"),
    (b'{"type": "command", "id": "c", "command": "fly"}', "bad_field"),
    (b'{"type": "command", "id": "c", "command": "put", "x": true}', "bad_field"),
    (b'{"type": "command", "id": "c", "command": "put", "x": 1e999}', "bad_field"),
    (b'{"type": "result", "id": "c", "command": "put", "poses": {"a": {"x": 0}}}',
     "bad_field"),
    (b'{"type": "result", "id": "c", "command": "put", "poses": []}', "bad_field"),
])
def test_a_bad_line_is_a_typed_protocol_error(line, code):
    with pytest.raises(ProtocolError) as caught:
        decode(line)
    assert caught.value.code == code and str(caught.value)


def test_extension_fields_are_ignored_everywhere():
    check({"type": "result", "id": "c", "command": "poses", "x_robot": "kuka",
           "poses": {"a": {**POSE, "x_joint": [1, 2]}}})


@given(st.binary(max_size=300))
def test_no_bytes_break_the_decoder_but_with_a_protocol_error(data):
    try:
        decode(data)
    except ProtocolError:
        pass


@given(st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
                    | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.sampled_from(["type", "id", "command", "poses", "x",
                                                       "body", "scene", "code"]), inner,
                                      max_size=5), max_leaves=20))
def test_no_json_value_breaks_the_checker_but_with_a_protocol_error(value):
    try:
        check(value)
    except ProtocolError:
        pass


def test_a_long_line_is_reported_once_and_the_link_goes_on():
    left, right = socket.socketpair()
    try:
        sender, receiver = Channel(left), Channel(right)
        data = b"y" * (3 * MAX_LINE) + b"\n" + b'{"type":"heartbeat"}\n'
        writer = threading.Thread(target=sender.send_raw, args=(data,))
        writer.start()                       # more than a socket buffer: sent meanwhile
        with pytest.raises(ProtocolError) as caught:
            while True:
                receiver.receive(2.0)
        assert caught.value.code == "line_too_long"
        assert receiver.receive(2.0) == {"type": "heartbeat"}
        writer.join(5)
        sender.close()
        with pytest.raises(LinkDown):
            receiver.receive(2.0)
    finally:
        left.close()
        right.close()


def test_a_message_too_long_to_send_is_refused_before_it_leaves():
    with pytest.raises(ProtocolError) as caught:
        encode({"type": "bye", "reason": "z" * MAX_LINE})
    assert caught.value.code == "line_too_long"


def test_the_documented_schema_is_the_one_the_code_checks():
    text = Path("docs/hardware.md").read_text()
    block = re.search(r"<!-- schema -->\n```json\n(.*?)```", text, re.S)
    assert block, "docs/hardware.md lost its schema block"
    assert json.loads(block.group(1)) == json_schema()
