"""`TcpArm`: the Arm protocol spoken to a robot bridge over TCP (hardware/protocol.py).

A command is sent with an id of its own and resent with the same id after a timeout, a
lost link or a malformed answer; the bridge answers a known id from its record instead
of moving again. When the bridge restarted in between (its hello says another ``boot``),
its record is gone and a motion may or may not have happened: the arm then reads the
poses back and returns them with a note saying so, rather than move twice.

Every wait is bounded: connection attempts by count and backoff, a command by attempts
times its timeout, a silent bridge by a few missed heartbeats. What happened on the link
(reconnects, resends, malformed lines) is kept in ``events`` until ``take_events``.
"""

from __future__ import annotations

import itertools
import os
import socket
import threading
import time
from dataclasses import dataclass

from .arm import ArmResult
from .bodies import BodySpec, Placement, Pose, WorldSettings
from .errors import ArmError, Collision, NotFound, NotHeld, NotMovable, Unreachable
from .payloads import poses_from, result_from, scene_payload
from .protocol import (PROTOCOL_CODES, VERSION, BadAnswer, LinkError, ProtocolError, encode,
                       printable)
from .wire import Channel, LinkDown

ARM_ERRORS = {cls.code: cls for cls in (Unreachable, Collision, NotFound, NotMovable, NotHeld)}
IDEMPOTENT = ("poses", "home", "scene")     # safe to send again after a bridge restart
WITH_BODY = ("pick", "put", "store")        # commands whose result names their body
UNREACHABLE_HINT = ("is the bridge running and is this its address? `ipu bridge --port P` "
                    "starts a simulated one")


@dataclass(frozen=True)
class LinkSettings:
    connect_timeout: float = 2.0     # s for one TCP connect plus the hello exchange
    command_timeout: float = 30.0    # s for one attempt at a command to be answered
    attempts: int = 4                # tries of one command, the first send included
    reconnects: int = 6              # connection attempts before the link is given up
    backoff: float = 0.05            # s before the second attempt, doubling ...
    backoff_cap: float = 1.0         # ... up to this
    heartbeat: float = 0.5           # s between the arm's heartbeats
    missed_heartbeats: int = 4       # the bridge's intervals of silence that end a link
    token: str | None = None         # shared secret the bridge may require


class TcpArm:
    """The Arm on a robot bridge at host:port. LinkError when it cannot be reached."""

    def __init__(self, host: str, port: int, settings: LinkSettings = LinkSettings(),
                 client: str = "ipu"):
        self.address, self.settings, self.client = (host, int(port)), settings, client
        self.events: list[dict] = []
        self.boot: str | None = None
        self.capabilities: tuple[str, ...] = ()
        self.bridge_heartbeat = settings.heartbeat
        self._channel: Channel | None = None
        self._channel_count = 0
        self._ids = itertools.count(1)
        self._prefix = f"{os.getpid():x}-{time.time_ns() & 0xFFFFFFFFFF:x}"
        self._stop = threading.Event()
        self._connect()
        self._beat = threading.Thread(target=self._heartbeats, name="ipu-link-heartbeat",
                                      daemon=True)
        self._beat.start()

    # ---- the Arm protocol ----------------------------------------------------------------

    def pick(self, body: str) -> ArmResult:
        return self._motion("pick", body=body)

    def put(self, body: str, x: float) -> ArmResult:
        return self._motion("put", body=body, x=float(x))

    def store(self, body: str) -> ArmResult:
        return self._motion("store", body=body)

    def home(self) -> ArmResult:
        return self._motion("home")

    def poses(self) -> dict[str, Pose]:
        return poses_from(self._call("poses")["poses"])

    # ---- beyond the protocol -----------------------------------------------------------

    def scene(self, bodies: list[BodySpec], placements: list[Placement],
              settings: WorldSettings | None = None) -> dict[str, Pose]:
        """Lay out a simulated bridge's world (only bridges with the "scene" capability)."""
        reply = self._call("scene", scene=scene_payload(bodies, placements, settings))
        return poses_from(reply["poses"])

    def halt(self, why: str = "interrupted", timeout: float = 2.0) -> bool:
        """After an interruption (or answers that cannot be believed): one home command
        on a fresh connection, waited for at most `timeout` seconds. True when the bridge
        confirmed it; never raises."""
        self._drop(why)
        command_id = f"{self._prefix}-{next(self._ids)}"
        try:
            channel = self._connect()
            channel.send({"type": "command", "id": command_id, "command": "home"})
            self._answer(channel, command_id, timeout)
        except (ArmError, LinkDown, _Silent):
            return False
        return True

    def take_events(self) -> list[dict]:
        events, self.events = self.events, []
        return events

    def close(self) -> None:
        self._stop.set()
        if self._channel is not None:
            try:
                self._channel.send({"type": "bye", "reason": "done"})
            except (LinkDown, ProtocolError):
                pass
            self._channel.close()
            self._channel = None

    # ---- commands ----------------------------------------------------------------------

    def _motion(self, command: str, **fields) -> ArmResult:
        reply = self._call(command, **fields)
        return reply if isinstance(reply, ArmResult) else result_from(reply)

    def _call(self, command: str, **fields):
        """The bridge's result for one command, sent and resent under one id."""
        message = {"type": "command", "id": f"{self._prefix}-{next(self._ids)}",
                   "command": command, **fields}
        line = encode(message)             # a command too long to send is refused here
        sent, boot, last, garbled = False, self.boot, "no attempt", False
        for attempt in range(self.settings.attempts):
            try:
                channel = self._channel or self._connect()
                if sent and self.boot != boot and command not in IDEMPOTENT:
                    return self._read_back(command, fields.get("body"), boot)
                channel.send_raw(line)
                if sent:
                    self._event("resent", message["id"], command=command)
                sent = True
                return self._answer(channel, message["id"], expect=message)
            except (LinkDown, _Silent) as exc:
                last, garbled = str(exc), False
                self._drop(f"{command}: {exc}")
            except ProtocolError as exc:       # a malformed answer; the id is resent
                last, garbled = f"{exc.code}: {exc}", True
                self._event("malformed", message["id"], detail=str(exc))
        if garbled:
            raise BadAnswer(f"the robot bridge at {self._where} answered {command} "
                            f"{self.settings.attempts} times with a message that breaks the "
                            f"protocol (last: {last})", "the bridge (or something on the "
                            "link) sends answers ipu cannot believe: check the bridge "
                            "against docs/hardware.md")
        raise LinkError(f"the robot bridge at {self._where} did not answer {command} after "
                        f"{self.settings.attempts} attempts (last: {last})", UNREACHABLE_HINT)

    def _answer(self, channel: Channel, command_id: str, timeout: float | None = None,
                expect: dict | None = None) -> dict:
        """The answer to ``command_id``; ProtocolError for a result that answers another
        command than ``expect`` (a replay of an old answer under a new id)."""
        timeout = self.settings.command_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        silence = self.bridge_heartbeat * self.settings.missed_heartbeats
        while True:
            now = time.monotonic()
            if now >= deadline:
                raise _Silent(f"no answer within {timeout:g} s")
            if now - channel.last_heard > silence:
                raise _Silent(f"no heartbeat from the bridge for {silence:g} s")
            reply = channel.receive(min(deadline - now, self.bridge_heartbeat))
            if reply is None or reply.get("id") != command_id:
                continue                            # heartbeats, acks of old ids
            if reply["type"] == "result":
                if expect is not None:
                    _check_answers(reply, expect)
                return reply
            if reply["type"] == "error":
                raise _bridge_error(reply)

    def _read_back(self, command: str, body: str | None, old_boot: str | None) -> ArmResult:
        """After a bridge restart with a motion in flight: the poses as they are now."""
        self._event("restarted", None, old_boot=old_boot, boot=self.boot)
        poses = self.poses()
        note = (f"the robot bridge restarted during {command} {body or ''}".rstrip()
                + "; the poses were read back and what fell is not known")
        return ArmResult(command, body, poses, {}, (), True, 0.0, note)

    # ---- the connection ----------------------------------------------------------------

    def _connect(self) -> Channel:
        s, delay, last = self.settings, self.settings.backoff, "no attempt"
        for attempt in range(s.reconnects):
            if attempt:
                if self._stop.wait(delay):
                    break
                delay = min(2 * delay, s.backoff_cap)
            try:
                channel = self._hello(socket.create_connection(self.address,
                                                               s.connect_timeout))
            except (OSError, LinkDown, _Silent, ProtocolError) as exc:
                last = str(exc) or type(exc).__name__
                self._event("connect_failed", None, detail=last)
                continue
            if self._channel_count:
                self._event("reconnected", None, attempts=attempt + 1)
            self._channel_count += 1
            self._channel = channel
            return channel
        raise LinkError(f"cannot reach the robot bridge at {self._where}: {last} "
                        f"({s.reconnects} attempts)", UNREACHABLE_HINT)

    def _hello(self, sock: socket.socket) -> Channel:
        channel = Channel(sock)
        channel.send({"type": "hello", "protocol": VERSION, "token": self.settings.token,
                      "client": self.client, "heartbeat": self.settings.heartbeat})
        deadline = time.monotonic() + self.settings.connect_timeout
        while time.monotonic() < deadline:
            try:
                reply = channel.receive(deadline - time.monotonic())
            except ProtocolError as exc:
                channel.close()
                raise LinkError(f"the robot bridge at {self._where} answered the hello with "
                                f"a message that breaks the protocol: {exc.code}: {exc}",
                                "the bridge does not speak protocol 1 as docs/hardware.md "
                                "says ('The handshake'): fix the bridge") from None
            if reply is None:
                break
            if reply["type"] == "error":
                channel.close()
                raise _refusal(reply, self._where)
            if reply["type"] == "hello":
                if reply["protocol"] != VERSION:
                    channel.close()
                    raise LinkError(f"the robot bridge at {self._where} speaks protocol "
                                    f"{reply['protocol']}, ipu speaks {VERSION}",
                                    "use a bridge and an ipu that speak the same protocol "
                                    "version (update the older one)")
                self.boot = reply.get("boot", "")
                self.capabilities = tuple(reply.get("capabilities", ()))
                self.bridge_heartbeat = float(reply.get("heartbeat", self.bridge_heartbeat))
                return channel
        channel.close()
        raise _Silent("no hello from the bridge")

    def _drop(self, why: str) -> None:
        self._event("link_lost", None, detail=why)
        if self._channel is not None:
            self._channel.close()
            self._channel = None

    def _heartbeats(self) -> None:
        while not self._stop.wait(self.settings.heartbeat):
            channel = self._channel
            if channel is not None and not channel.closed:
                try:
                    channel.send({"type": "heartbeat", "t": round(time.time(), 3)})
                except LinkDown:
                    pass

    def _event(self, kind: str, command_id: str | None, **detail) -> None:
        self.events.append({"event": kind, **({"id": command_id} if command_id else {}),
                            **detail})
        del self.events[:-100]                   # a flapping link keeps the last 100

    @property
    def _where(self) -> str:
        return f"{self.address[0]}:{self.address[1]}"


class _Silent(Exception):
    """The bridge did not answer in time (the link may still be up)."""


def _check_answers(reply: dict, sent: dict) -> None:
    """A result must answer the command sent: its command, and its body for a motion."""
    got = (reply["command"], reply.get("body") if sent["command"] in WITH_BODY else None)
    want = (sent["command"], sent.get("body") if sent["command"] in WITH_BODY else None)
    if got != want:
        raise ProtocolError(f"the answer to {' '.join(filter(None, want))} is a result of "
                            f"{printable(' '.join(map(str, filter(None, got))), 80)}",
                            code="bad_answer")


def _refusal(reply: dict, where: str) -> LinkError:
    """The bridge's error answer to the hello, with what to do about it."""
    code, message = printable(reply["code"], 40), printable(reply["message"])
    hints = {"token": "give the bridge's token with --token or $IPU_BRIDGE_TOKEN",
             "version": "use a bridge and an ipu that speak the same protocol version",
             "busy": "the bridge has as many clients as it takes; try again later"}
    return LinkError(f"the robot bridge at {where} refused the link: {code}: {message}",
                     hints.get(code, "the bridge's own message says why"))


def _bridge_error(reply: dict) -> ArmError:
    code, message = printable(reply["code"], 40), printable(reply["message"])
    if code in ARM_ERRORS:
        return ARM_ERRORS[code](message)
    if code in PROTOCOL_CODES:          # the bridge refused the command itself: not resent
        return ArmError(f"the robot bridge refused the command: {code}: {message}",
                        code=code)
    return ArmError(f"the robot bridge reports {code}: {message}", code=code)
