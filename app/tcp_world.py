"""Wiring of `--world tcp://HOST:PORT`: the task's bodies on a robot bridge reached over
the link protocol. A simulating bridge (capability "scene") is laid out as the pymunk
world would be; a real robot's bodies must carry the task's names."""

from __future__ import annotations

from ipu.hardware.protocol import LinkError
from ipu.hardware.tcp_arm import LinkSettings, TcpArm

from .pymunk_world import scene_of


class BadAddress(ValueError):
    """(message, hint)."""


def parse_address(text: str) -> tuple[str, int]:
    """'tcp://HOST:PORT' -> (host, port); BadAddress otherwise."""
    hint = "e.g. --world tcp://127.0.0.1:7700 (start a simulated robot with ipu bridge)"
    rest = text[len("tcp://"):] if text.startswith("tcp://") else None
    host, sep, port = (rest or "").rpartition(":")
    host = host.strip("[]")
    if rest is None or not sep or not host or not port.isdigit() \
            or not 0 < int(port) < 65536 or any(c.isspace() for c in host):
        raise BadAddress(f"--world {text}: expected model, pymunk or tcp://HOST:PORT with "
                         "a port in 1..65535", hint)
    return host, int(port)


def tcp_arm_factory(binding, host: str, port: int, settings: LinkSettings):
    """``make_arm(bodies, unit)`` for runtime.physical.PhysicalWorld over the link."""

    def make_arm(bodies, unit: float) -> TcpArm:
        arm = TcpArm(host, port, settings, client="ipu run")
        try:
            specs, places, world = scene_of(binding, bodies, unit)
            if "scene" in arm.capabilities:
                arm.scene(specs, places, world)
            else:
                _check_start(arm, bodies, f"{host}:{port}")
        except BaseException:
            arm.close()
            raise
        return arm
    return make_arm


def _check_start(arm: TcpArm, bodies, where: str) -> None:
    """A real robot's world must be the task's initial state: every body there, each in
    the tower at its level or out of it."""
    have = arm.poses()
    missing = [b.name for b in bodies if b.name not in have]
    if missing:
        raise LinkError(f"the robot at {where} has no bodies named {', '.join(missing)} "
                        f"(it has {', '.join(have) or 'none'})")
    wrong = [f"{b.name} is at level {have[b.name].level}, the task starts it at "
             f"{max(b.level, -1)}" for b in bodies
             if max(have[b.name].level, -1) != max(b.level, -1)]
    if wrong:
        raise LinkError(f"the robot's world at {where} is not the task's initial state: "
                        + "; ".join(wrong))
