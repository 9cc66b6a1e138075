"""The fake bridge and TcpArm against clients and bridges that break the rules on
purpose: lines nested deep enough to break a recursive parser, scenes that would hold
the world for days, heartbeats that switch off a timeout, a flood of connections, and
a bridge whose hello or errors carry what they should not. Each gets one typed error
and the link (or the bridge) stays usable."""

import socket
import subprocess
import sys
import threading

import pytest

from ipu.hardware import BodySpec, Placement, WorldSettings
from ipu.hardware.bridge import FakeBridge
from ipu.hardware.payloads import scene_payload
from ipu.hardware.protocol import LinkError, decode, encode
from ipu.hardware.tcp_arm import UNREACHABLE_HINT, LinkSettings, TcpArm

SPECS = [BodySpec("base", 0.1, 0.05, 0.01, 0.0, 0.05, 0.025, fixed=True),
         BodySpec("b1", 0.1, 0.05, 0.01, 0.01, 0.025, 0.025)]
PLACES = [Placement("base", 0, 0.0)]
WORLD = WorldSettings(reach=(-0.3, 0.4), storage_x=-0.35)
FAST = LinkSettings(connect_timeout=2.0, command_timeout=2.0, attempts=2, reconnects=2,
                    backoff=0.02, backoff_cap=0.1, heartbeat=0.1)


class Client:
    """A raw connection to a bridge, past its hello."""

    def __init__(self, port, hello=None):
        self.sock = socket.create_connection(("127.0.0.1", port), 2)
        self.sock.settimeout(10)
        self.reader = self.sock.makefile("rb")
        self.send(hello or {"type": "hello", "protocol": 1, "heartbeat": 5.0})
        self.hello = self.receive()

    def send(self, message):
        self.sock.sendall(encode(message) if isinstance(message, dict) else message + b"\n")

    def receive(self):
        """The next message that is not a heartbeat (None when the bridge closed)."""
        while True:
            line = self.reader.readline()
            if not line:
                return None
            message = decode(line.rstrip(b"\n"))
            if message["type"] != "heartbeat":
                return message

    def answer(self, message):
        self.send(message)
        while (reply := self.receive())["type"] == "ack":
            pass
        return reply

    def close(self):
        self.reader.close()
        self.sock.close()


@pytest.fixture
def bridge():
    started = FakeBridge("127.0.0.1", 0, heartbeat=0.1, max_connections=4)
    started.start()
    yield started
    started.stop()


def scene(settings=None, **changes):
    payload = scene_payload(SPECS, PLACES, WORLD)
    payload["settings"].update(settings or {})
    payload.update(changes)
    return {"type": "command", "id": "s1", "command": "scene", "scene": payload}


def test_a_line_nested_30000_deep_is_answered_and_the_link_stays_usable(bridge):
    client = Client(bridge.port)
    client.send(b'{"type":"command","id":"d","command":"poses","x_deep":'
                + b"[" * 30_000 + b"]" * 30_000 + b"}")
    reply = client.receive()
    assert reply["type"] == "error" and reply["code"] == "not_json"
    assert "nested deeper than" in reply["message"]
    assert client.answer(scene())["type"] == "result"          # the same link, still read
    client.close()


@pytest.mark.parametrize("settings, says", [({"iterations": 10**8}, "iterations"),
                                            ({"dt": 0.0}, "dt"),
                                            ({"settle_budget": 1e9}, "settle_budget")])
def test_scene_settings_beyond_their_bounds_get_an_error(bridge, settings, says):
    client = Client(bridge.port)
    reply = client.answer(scene(settings))
    assert reply["type"] == "error" and reply["code"] == "bad_field" and says in reply["message"]
    assert client.answer(scene())["type"] == "result"
    client.close()


def test_settings_that_ask_too_much_work_together_are_a_bad_scene(bridge):
    client = Client(bridge.port)
    reply = client.answer(scene({"iterations": 1000, "settle_budget": 600.0, "dt": 1e-4}))
    assert reply["type"] == "error" and reply["code"] == "bad_scene"
    assert "contact-solver passes" in reply["message"]
    client.close()


def test_a_scene_the_physics_cannot_build_is_bad_scene_not_internal(bridge):
    huge = scene_payload(SPECS, PLACES, WORLD)
    huge["bodies"][1].update(width=1e300, point_x=1.0)
    assert bridge._scene("h", huge)["code"] == "bad_scene"         # behind the protocol
    client = Client(bridge.port)
    reply = client.answer({"type": "command", "id": "h", "command": "scene", "scene": huge})
    assert reply["code"] == "bad_field" and "width" in reply["message"]
    client.close()


@pytest.mark.parametrize("beat", [1e300, -1.0, 0.0])
def test_a_hello_heartbeat_out_of_bounds_is_refused_with_an_error(bridge, beat):
    client = Client(bridge.port, {"type": "hello", "protocol": 1, "heartbeat": beat})
    assert client.hello["type"] == "error" and client.hello["code"] == "bad_field"
    assert "heartbeat" in client.hello["message"]
    assert client.receive() is None                                 # and closed
    client.close()


def test_connections_over_the_cap_are_told_busy_and_the_bridge_recovers(bridge):
    clients = [Client(bridge.port) for _ in range(4)]
    assert all(c.hello["type"] == "hello" for c in clients)
    extra = Client(bridge.port)
    assert extra.hello["type"] == "error" and extra.hello["code"] == "busy"
    extra.close()
    with pytest.raises(LinkError) as refused:
        TcpArm("127.0.0.1", bridge.port, FAST)
    assert "busy" in str(refused.value) and refused.value.hint != UNREACHABLE_HINT
    clients.pop().close()
    for _ in range(100):
        late = Client(bridge.port)
        if late.hello["type"] == "hello":
            break
        late.close()
    assert late.hello["type"] == "hello"
    for c in [*clients, late]:
        c.close()


def one_shot_bridge(answer: bytes):
    """A server that answers one hello with ``answer`` and closes; its port."""
    listener = socket.create_server(("127.0.0.1", 0))

    def serve():
        with listener:
            while True:
                try:
                    conn, _ = listener.accept()
                except OSError:
                    return
                with conn:
                    conn.makefile("rb").readline()
                    conn.sendall(answer + b"\n")
    threading.Thread(target=serve, daemon=True).start()
    return listener, listener.getsockname()[1]


@pytest.mark.parametrize("answer, says, hint", [
    (b'{"type":"hello","protocol":2,"boot":"b"}', "speaks protocol 2", "same protocol"),
    (b'{"type":"hello","protocol":1,"boot":"b","heartbeat":0}', "heartbeat",
     "fix the bridge"),
    (b'{"type":"error","id":null,"code":"token","message":"wrong"}', "token",
     "--token"),
])
def test_a_bridge_that_refuses_or_breaks_the_hello_gets_the_right_hint(answer, says, hint):
    listener, port = one_shot_bridge(answer)
    try:
        with pytest.raises(LinkError) as caught:
            TcpArm("127.0.0.1", port, FAST)
    finally:
        listener.close()
    assert says in str(caught.value) and hint in caught.value.hint
    assert "is the bridge running" not in caught.value.hint


def test_an_unreachable_bridge_gets_the_is_it_running_hint():
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
    with pytest.raises(LinkError) as caught:
        TcpArm("127.0.0.1", port, FAST)
    assert caught.value.hint == UNREACHABLE_HINT


def test_escape_sequences_in_a_bridge_error_are_escaped():
    from ipu.hardware.tcp_arm import _bridge_error
    error = _bridge_error({"code": "jam\x1b[2J", "message": "stuck \x1b]0;x\x07"})
    assert "\x1b" not in str(error) and "\x07" not in str(error)
    assert "\\x1b[2J" in str(error)


def test_beyond_loopback_the_bridge_makes_up_a_token_and_requires_it():
    proc = subprocess.Popen([sys.executable, "-m", "ipu.cli.main", "bridge", "--host",
                             "127.0.0.2", "--port", "0", "--heartbeat", "0.1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        warning = proc.stderr.readline()
        port = int(proc.stdout.readline().rsplit(":", 1)[1])
        assert "--token " in warning
        token = warning.split("--token ", 1)[1].split()[0]
        with pytest.raises(LinkError) as refused:
            TcpArm("127.0.0.2", port, FAST)
        assert "token" in str(refused.value)
        arm = TcpArm("127.0.0.2", port, LinkSettings(token=token, heartbeat=0.1))
        arm.scene(SPECS, PLACES, WORLD)
        arm.close()
    finally:
        proc.terminate()
        proc.communicate(timeout=10)
