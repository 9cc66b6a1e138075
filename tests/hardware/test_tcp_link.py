"""TcpArm against the fake bridge on 127.0.0.1: the same world as a local SimArm, and
every fault ending in a retry, a read-back with a note, or a LinkError, within bounds."""

import dataclasses
import socket
import threading
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ipu.hardware import BodySpec, BoxWorld, Placement, SimArm, WorldSettings
from ipu.hardware.faults import Faults, parse_fault
from ipu.hardware.protocol import LinkError, decode, encode
from ipu.hardware.tcp_arm import LinkSettings, TcpArm

SPECS = [BodySpec("base", 0.1, 0.05, 0.01, 0.0, 0.05, 0.025, fixed=True),
         BodySpec("b1", 0.1, 0.05, 0.01, 0.01, 0.025, 0.025),
         BodySpec("b2", 0.05, 0.05, 0.01, 0.01, 0.0375, 0.025)]
PLACES = [Placement("base", 0, 0.0)]
WORLD = WorldSettings(reach=(-0.3, 0.4), storage_x=-0.35)
FAST = LinkSettings(connect_timeout=2.0, command_timeout=1.0, attempts=3, reconnects=5,
                    backoff=0.02, backoff_cap=0.2, heartbeat=0.1)
MOVES = [("put", "b1", 0.0), ("put", "b2", 0.05), ("store", "b2", None), ("put", "b2", 0.02)]


def faults(*words):
    f = Faults()
    for w in words:
        parse_fault(w, f)
    return f


def laid_out(bridge, settings=FAST):
    arm = TcpArm("127.0.0.1", bridge.port, settings)
    arm.scene(SPECS, PLACES, WORLD)
    return arm


def run_moves(arm):
    out = []
    for command, body, x in MOVES:
        out.append(arm.put(body, x) if command == "put" else arm.store(body))
    return out


def motions(bridge):
    return [e for e in bridge.executed if e[1] != "scene"]


def test_over_the_link_the_world_is_the_local_simulation(bridge_with):
    # no link events are expected, so a heartbeat that a loaded machine can keep: at
    # 0.1 s a busy test worker once went 0.4 s without one, and the link was "lost"
    bridge = bridge_with()
    arm = laid_out(bridge, dataclasses.replace(FAST, heartbeat=1.0))
    remote = run_moves(arm)
    local = run_moves(SimArm(BoxWorld(SPECS, PLACES, WORLD)))
    assert [r.poses for r in remote] == [r.poses for r in local]      # bit-identical
    assert [(r.fell, r.brushed, r.at_rest) for r in remote] == \
        [(r.fell, r.brushed, r.at_rest) for r in local]
    assert arm.poses() == local[-1].poses and arm.take_events() == []
    arm.close()


def test_an_arm_error_comes_back_typed_and_moves_nothing(bridge_with):
    from ipu.hardware import NotFound, NotMovable, Unreachable
    arm = laid_out(bridge_with())
    before = arm.poses()
    for call, error in ((lambda: arm.put("b1", 5.0), Unreachable),
                        (lambda: arm.pick("nobody"), NotFound),
                        (lambda: arm.store("base"), NotMovable)):
        with pytest.raises(error):
            call()
    assert arm.poses() == before
    arm.close()


@pytest.mark.parametrize("fault, event", [("drop:2", "resent"), ("delay:2:1.5", "resent"),
                                          ("malformed:2", "malformed")])
def test_a_lost_answer_is_resent_and_never_moved_twice(bridge_with, fault, event):
    bridge = bridge_with(fault)
    arm = laid_out(bridge)
    clean = run_moves(SimArm(BoxWorld(SPECS, PLACES, WORLD)))
    results = run_moves(arm)
    assert [r.poses for r in results] == [r.poses for r in clean]
    assert len(motions(bridge)) == len(MOVES)              # each id carried out once
    assert len({e[0] for e in motions(bridge)}) == len(MOVES)
    assert bridge.received > len(MOVES) + 1                # the resend reached it
    assert event in [e["event"] for e in arm.take_events()]
    arm.close()


def test_a_bridge_that_dies_mid_command_is_read_back_not_moved_again(bridge_with):
    bridge = bridge_with("die:2:0.05")     # back well within the arm's reconnect budget
    arm = laid_out(bridge)
    results = run_moves(arm)
    assert bridge.restarts == 1 and len(motions(bridge)) == len(MOVES)
    assert results[1].note and "restarted" in results[1].note
    assert results[1].poses["b2"].level == 2              # it was put: the world shows it
    assert [e["event"] for e in arm.take_events()].count("restarted") == 1
    arm.close()


def test_a_bridge_that_stays_dead_is_a_link_error_in_bounded_time(bridge_with):
    bridge = bridge_with("die:1:600")
    arm = laid_out(bridge)
    began = time.monotonic()
    with pytest.raises(LinkError, match="cannot reach"):
        arm.put("b1", 0.0)
    assert time.monotonic() - began < 10
    arm.close()


def test_refused_connections_are_retried_with_backoff(bridge_with):
    arm = laid_out(bridge_with("refuse:2"))
    assert [e["event"] for e in arm.take_events()] == ["connect_failed"] * 2
    assert arm.put("b1", 0.0).poses["b1"].level == 1
    arm.close()


def test_a_bridge_that_refuses_every_connection_is_given_up(bridge_with):
    bridge = bridge_with("refuse:all")
    began = time.monotonic()
    with pytest.raises(LinkError, match="5 attempts"):
        TcpArm("127.0.0.1", bridge.port, FAST)
    assert time.monotonic() - began < 10


def test_a_contradicting_pose_is_reported_as_the_world_shows_it(bridge_with):
    arm = laid_out(bridge_with("contradict:1:0.02"))
    assert arm.put("b1", 0.0).poses["b1"].left == pytest.approx(0.02, abs=1e-3)
    arm.close()


def test_a_wrong_token_or_protocol_is_refused_with_the_reason(bridge_with):
    bridge = bridge_with(token="s3cret")
    with pytest.raises(LinkError, match="token"):
        TcpArm("127.0.0.1", bridge.port, FAST)
    arm = TcpArm("127.0.0.1", bridge.port, LinkSettings(**{**FAST.__dict__,
                                                          "token": "s3cret"}))
    arm.close()
    with socket.create_connection(("127.0.0.1", bridge.port), 2) as s:
        s.sendall(encode({"type": "hello", "protocol": 99}))
        reply = decode(s.makefile("rb").readline().rstrip(b"\n"))
    assert reply["type"] == "error" and reply["code"] == "version"


def test_garbage_from_a_client_gets_typed_errors_and_the_bridge_stays_up(bridge_with):
    bridge = bridge_with()
    with socket.create_connection(("127.0.0.1", bridge.port), 2) as s:
        lines = s.makefile("rb")
        s.sendall(encode({"type": "hello", "protocol": 1, "heartbeat": 5.0}))
        assert decode(lines.readline().rstrip(b"\n"))["type"] == "hello"
        s.sendall(b"{oops\n" + b"z" * 70_000 + b"\n" +
                  b'{"type": "command", "id": "c", "command": "put", "x": "left"}\n' +
                  b'{"type": "command", "id": "d", "command": "poses"}\n')
        codes = []
        while len(codes) < 4:
            reply = decode(lines.readline().rstrip(b"\n"))
            if reply["type"] in ("error", "result"):
                codes.append(reply.get("code", reply["type"]))
    assert codes == ["not_json", "line_too_long", "bad_field", "no_scene"]
    arm = laid_out(bridge)                                 # still serving
    arm.close()


def test_a_silent_bridge_is_noticed_by_its_missing_heartbeats():
    """A server that says hello and then nothing: the arm gives up after its missed
    heartbeats and attempts, well before the command timeout."""
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]
    stop = threading.Event()

    def mute():
        server.settimeout(0.2)
        kept = []
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except socket.timeout:
                continue
            conn.makefile("rb").readline()
            conn.sendall(encode({"type": "hello", "protocol": 1, "boot": "m",
                                 "heartbeat": 0.05}))
            kept.append(conn)
        for c in kept:
            c.close()
    threading.Thread(target=mute, daemon=True).start()
    try:
        settings = LinkSettings(**{**FAST.__dict__, "command_timeout": 60.0})
        arm = TcpArm("127.0.0.1", port, settings)
        began = time.monotonic()
        with pytest.raises(LinkError, match="no heartbeat"):
            arm.poses()
        assert time.monotonic() - began < 5
        arm.close()
    finally:
        stop.set()
        server.close()


def test_the_bridge_drops_a_client_that_falls_silent(bridge_with):
    bridge = bridge_with()
    with socket.create_connection(("127.0.0.1", bridge.port), 2) as s:
        s.sendall(encode({"type": "hello", "protocol": 1, "heartbeat": 0.05}))
        s.settimeout(5)
        data, began = b"", time.monotonic()
        while True:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
        assert time.monotonic() - began < 5 and b'"hello"' in data


def test_fault_words_are_checked():
    for bad in ("explode:1", "drop", "drop:0", "delay:1", "delay:1:soon", "die:1:1e9",
                "contradict:x:1"):
        with pytest.raises(ValueError):
            parse_fault(bad, Faults())
    f = faults("drop:all", "delay:3:2.5", "die:4", "refuse:2")
    assert f.at("drop", 7) and f.at("delay", 3) == 2.5 and f.at("die", 4) == 0.3
    assert f.at("delay", 2) is None and f.refuse == 2


@pytest.fixture(scope="module")
def one_bridge():
    from ipu.hardware.bridge import FakeBridge
    bridge = FakeBridge("127.0.0.1", 0, heartbeat=0.1)
    bridge.start()
    arm = TcpArm("127.0.0.1", bridge.port, FAST)
    arm.scene(SPECS, PLACES, WORLD)
    arm.close()
    yield bridge
    bridge.stop()


FIELDS = st.fixed_dictionaries({"type": st.just("command"),
                                "id": st.text(min_size=1, max_size=8),
                                "command": st.sampled_from(["pick", "put", "store", "home",
                                                            "poses", "scene"])},
                               optional={"body": st.sampled_from(["b1", "b2", "base", "",
                                                                  "zz"]),
                                         "x": st.floats(-5, 5) | st.integers(-10**6, 10**6),
                                         "scene": st.dictionaries(st.text(max_size=5),
                                                                  st.integers(), max_size=2)})


@settings(max_examples=40, deadline=None)
@given(st.lists(FIELDS | st.binary(max_size=40), min_size=1, max_size=5))
def test_any_lines_get_one_answer_each_and_the_bridge_stays_up(one_bridge, lines):
    # the reader closed too: a socket's file keeps the connection open after the socket
    # is closed, and the bridge serves a bounded number of connections
    with socket.create_connection(("127.0.0.1", one_bridge.port), 2) as s, \
            s.makefile("rb") as reader:
        s.settimeout(10)
        s.sendall(encode({"type": "hello", "protocol": 1, "heartbeat": 5.0}))
        assert decode(reader.readline().rstrip(b"\n"))["type"] == "hello"
        expected = 0
        for line in lines:
            data = encode(line) if isinstance(line, dict) else line.replace(b"\n", b" ") + b"\n"
            s.sendall(data)
            expected += 1
        answers = 0
        while answers < expected:
            reply = decode(reader.readline().rstrip(b"\n"))
            answers += reply["type"] in ("result", "error")
    arm = TcpArm("127.0.0.1", one_bridge.port, FAST)
    assert arm.poses()                                            # still serving
    arm.close()


def test_a_command_whose_client_left_before_the_ack_is_still_answered_on_resend(
        bridge_with):
    bridge = bridge_with()
    laid_out(bridge).close()
    command = {"type": "command", "id": "gone-1", "command": "put", "body": "b1", "x": 0.0}
    hello = encode({"type": "hello", "protocol": 1, "heartbeat": 5.0})
    with socket.create_connection(("127.0.0.1", bridge.port), 2) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
        s.sendall(hello + encode(command))                 # and leave at once (a reset)
    with socket.create_connection(("127.0.0.1", bridge.port), 2) as s:
        s.settimeout(10)
        reader = s.makefile("rb")
        s.sendall(hello)
        s.sendall(encode(command))
        while True:
            reply = decode(reader.readline().rstrip(b"\n"))
            if reply["type"] == "result" and reply["id"] == "gone-1":
                break
    assert reply["poses"]["b1"]["level"] == 1
    assert [e for e in bridge.executed if e[0] == "gone-1"] == [("gone-1", "put", "b1")]
