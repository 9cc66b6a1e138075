"""A robot bridge that speaks the link protocol with the pymunk world behind it, and
misbehaves on request, so that the executor's handling of a real link can be tested.

`FakeBridge` listens on one port (127.0.0.1 unless told otherwise), one thread per
connection. Its world is laid out by a ``scene`` command; motions run one at a time on a
`SimArm`. It keeps a record of answered command ids, so a command sent again is answered
from the record and never moved twice, and it sends heartbeats while connected.

Faults (hardware/faults.py, the words of ``ipu bridge --fault``) make it misbehave on
request.
"""

from __future__ import annotations

import itertools
import socket
import threading
import time
import uuid
from collections import OrderedDict

from .arm import SimArm
from .errors import ArmError
from .faults import MAX_DELAY, Faults
from .payloads import pose_payload, result_payload, scene_from
from .protocol import MOTIONS, VERSION, ProtocolError, encode
from .box_world import BoxWorld
from .wire import Channel, LinkDown

RECORD_SIZE = 4096            # answered ids kept for resends
HELLO_TIMEOUT = 5.0           # s a new connection has to say hello
MAX_CONNECTIONS = 32          # clients served at once; more are answered "busy" and closed


class FakeBridge:
    def __init__(self, host: str = "127.0.0.1", port: int = 0, faults: Faults | None = None,
                 token: str | None = None, heartbeat: float = 0.5,
                 name: str = "ipu fake bridge", capabilities: tuple = ("scene",),
                 max_connections: int = MAX_CONNECTIONS):
        """``capabilities=()`` makes it pass for a real robot: the client then does not
        lay out the world (whoever starts the bridge sends the scene)."""
        self.host, self.port, self.faults = host, port, faults or Faults()
        self.capabilities = list(capabilities)
        self.token, self.heartbeat, self.name = token, heartbeat, name
        self.max_connections = max_connections
        self._serving = 0                      # connections with a thread of their own
        self.arm: SimArm | None = None
        self.executed: list[tuple[str, str, str | None]] = []   # (id, command, body), once each
        self.received = 0                                       # command messages, resends too
        self.restarts = 0
        self._motions = itertools.count(1)
        self._refused = 0
        self._lock = threading.Lock()          # record, running, channels
        self._world_lock = threading.Lock()    # one motion at a time
        self._stopping = threading.Event()
        self._listener: socket.socket | None = None
        self._channels: set[Channel] = set()
        self._forget()

    # ---- lifecycle ---------------------------------------------------------------------

    def start(self) -> int:
        """Listen (in a thread of its own) and return the port."""
        self._listen()
        return self.port

    def serve(self) -> None:
        """Listen (if not yet) until `stop`, from a signal handler or another thread."""
        if self._listener is None:
            self.start()
        while not self._stopping.wait(0.2):
            pass

    def stop(self) -> None:
        self._stopping.set()
        self._close_all()

    def _forget(self) -> None:
        self.boot = uuid.uuid4().hex[:12]
        self._record: OrderedDict[str, dict] = OrderedDict()
        self._running: dict[str, threading.Event] = {}
        self._held_until: dict[str, float] = {}      # delayed answers: id -> monotonic time

    def _listen(self) -> None:
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind((self.host, self.port))
        listener.listen(16)
        self.port = listener.getsockname()[1]
        self._listener = listener
        threading.Thread(target=self._accept, args=(listener,), name="ipu-bridge-accept",
                         daemon=True).start()

    def _accept(self, listener: socket.socket) -> None:
        while not self._stopping.is_set():
            try:
                conn, _ = listener.accept()
            except OSError:
                return                                  # closed: stop or die
            if self.faults.refuse == -1 or self._refused < self.faults.refuse:
                self._refused += 1
                conn.close()
                continue
            with self._lock:
                full = self._serving >= self.max_connections
                self._serving += not full
            if full:
                _turn_away(conn, self.max_connections)
                continue
            threading.Thread(target=self._serve, args=(conn,), name="ipu-bridge-link",
                             daemon=True).start()

    def _close_all(self) -> None:
        if self._listener is not None:
            try:            # wakes the accepting thread: close alone leaves it listening
                self._listener.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            self._listener.close()
            self._listener = None
        with self._lock:
            channels, self._channels = list(self._channels), set()
        for channel in channels:
            channel.close()

    def _die(self, seconds: float) -> None:
        """Fall silent for `seconds`, then come back with a new boot id and no record."""
        self._close_all()
        with self._lock:
            self._forget()
        self.restarts += 1
        if not self._stopping.wait(seconds):
            self._listen()

    # ---- one connection ----------------------------------------------------------------

    def _serve(self, conn: socket.socket) -> None:
        channel = Channel(conn)
        with self._lock:
            self._channels.add(channel)
        try:
            client_beat = self._greet(channel)
            if client_beat is None:
                return
            threading.Thread(target=self._heartbeats, args=(channel,), daemon=True).start()
            silence = 4 * client_beat
            while not channel.closed:
                try:
                    message = channel.receive(min(self.heartbeat, silence))
                except ProtocolError as exc:
                    channel.send({"type": "error", "id": None, "code": exc.code,
                                  "message": str(exc)})
                    continue
                if message is None:
                    if time.monotonic() - channel.last_heard > silence:
                        return                          # the client fell silent
                    continue
                if message["type"] == "bye":
                    return
                if message["type"] == "command":
                    self._command(channel, message)
                elif message["type"] != "heartbeat":
                    channel.send({"type": "error", "id": message.get("id"),
                                  "code": "bad_message",
                                  "message": f"a client does not send {message['type']}"})
        except LinkDown:
            return
        finally:
            channel.close()
            with self._lock:
                self._channels.discard(channel)
                self._serving -= 1

    def _greet(self, channel: Channel) -> float | None:
        """The client's heartbeat interval after a good hello; None when refused."""
        try:
            hello = channel.receive(HELLO_TIMEOUT)
        except ProtocolError as exc:
            channel.send({"type": "error", "id": None, "code": exc.code, "message": str(exc)})
            return None
        problem = None
        if hello is None or hello["type"] != "hello":
            problem = ("bad_message", "the first message must be a hello")
        elif hello["protocol"] != VERSION:
            problem = ("version", f"this bridge speaks protocol {VERSION}, "
                                  f"not {hello['protocol']}")
        elif self.token is not None and hello.get("token") != self.token:
            problem = ("token", "wrong or missing token")
        if problem:
            channel.send({"type": "error", "id": None, "code": problem[0],
                          "message": problem[1]})
            return None
        channel.send({"type": "hello", "protocol": VERSION, "bridge": self.name,
                      "boot": self.boot, "heartbeat": self.heartbeat,
                      "capabilities": self.capabilities})
        return float(hello.get("heartbeat", self.heartbeat))

    def _heartbeats(self, channel: Channel) -> None:
        while not channel.closed and not self._stopping.wait(self.heartbeat):
            try:
                channel.send({"type": "heartbeat", "t": round(time.time(), 3)})
            except LinkDown:
                return

    # ---- commands ----------------------------------------------------------------------

    def _command(self, channel: Channel, message: dict) -> None:
        cid, number = message["id"], None
        with self._lock:
            self.received += 1
            known, running = self._record.get(cid), self._running.get(cid)
            if known is None and running is None:
                self._running[cid] = running = threading.Event()
                number = next(self._motions) if message["command"] in MOTIONS else None
                fresh = True
            else:
                fresh = False
        try:
            channel.send({"type": "ack", "id": cid})
        except LinkDown:
            if not fresh:
                return
            # The client is gone, but the command arrived: it is carried out and kept,
            # so that its resend on a new connection is answered from the record (a
            # command marked running and then dropped would leave that resend waiting).
        if not fresh:
            if known is None:
                running.wait(MAX_DELAY)
                known = self._record.get(cid)
            if known is not None:
                self._stopping.wait(max(self._held_until.get(cid, 0.0) - time.monotonic(), 0))
                channel.send({**known, "replayed": True})
            return
        reply = self._carry_out(message, number)
        with self._lock:
            if number is not None and self.faults.at("delay", number) is not None:
                # a delayed answer is delayed on every connection it is asked for on
                self._held_until[cid] = time.monotonic() + self.faults.at("delay", number)
            self._record[cid] = reply
            while len(self._record) > RECORD_SIZE:
                self._record.popitem(last=False)
            self._running.pop(cid, None)
        running.set()
        self._answer(channel, reply, number)

    def _answer(self, channel: Channel, reply: dict, number: int | None) -> None:
        at = (lambda kind: None) if number is None else \
            (lambda kind: self.faults.at(kind, number))
        if at("die") is not None:
            self._die(at("die"))
        elif at("drop"):
            channel.close()
        elif at("malformed"):
            channel.send_raw(b'{"type": "result", "id": ' + reply["id"].encode()[:20] + b"\n")
        else:
            if at("delay") is not None:
                self._stopping.wait(max(self._held_until[reply["id"]] - time.monotonic(), 0))
            if not channel.closed:
                channel.send(reply)

    def _carry_out(self, message: dict, number: int | None) -> dict:
        cid, command = message["id"], message["command"]
        try:
            with self._world_lock:
                if command == "scene":
                    return self._scene(cid, message.get("scene"))
                if self.arm is None:
                    return _error(cid, "no_scene", "no world yet: send a scene command first")
                if command == "poses":
                    return _result(cid, "poses", None, self.arm.poses())
                result = self._move(message, number)
        except ArmError as exc:
            return _error(cid, exc.code, exc.message)
        except Exception as exc:     # noqa: BLE001 - a bridge answers, it does not crash
            return _error(cid, "internal", f"{type(exc).__name__}: {exc}")
        self.executed.append((cid, command, message.get("body")))
        return {"type": "result", "id": cid, **result_payload(result)}

    def _move(self, message: dict, number: int):
        command, body = message["command"], message.get("body")
        if command == "home":
            return self.arm.home()
        if body is None:
            raise ArmError(f"{command} needs a body", code="bad_field")
        if command == "pick":
            return self.arm.pick(body)
        if command == "store":
            return self.arm.store(body)
        if "x" not in message:
            raise ArmError("put needs x", code="bad_field")
        shift = self.faults.at("contradict", number) or 0.0
        return self.arm.put(body, message["x"] + shift)

    def _scene(self, cid: str, payload) -> dict:
        if payload is None:
            return _error(cid, "bad_field", "scene needs a scene field")
        try:
            bodies, placements, settings = scene_from(payload)
            self.arm = SimArm(BoxWorld(bodies, placements, settings))
        except Exception as exc:     # noqa: BLE001 - any scene the world cannot be is bad
            return _error(cid, "bad_scene", f"{exc}"[:300] or type(exc).__name__)
        self.executed.append((cid, "scene", None))
        return _result(cid, "scene", None, self.arm.poses())


def _turn_away(conn: socket.socket, limit: int) -> None:
    """Tell a client over the limit why it is refused, without waiting on it."""
    try:
        conn.settimeout(0.5)
        conn.sendall(encode({"type": "error", "id": None, "code": "busy",
                             "message": f"this bridge serves {limit} clients at once"}))
    except OSError:
        pass
    finally:
        conn.close()


def _error(cid: str, code: str, message: str) -> dict:
    return {"type": "error", "id": cid, "code": code, "message": message}


def _result(cid: str, command: str, body, poses) -> dict:
    return {"type": "result", "id": cid, "command": command, "body": body,
            "poses": {n: pose_payload(p) for n, p in poses.items()}}

