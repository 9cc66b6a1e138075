"""Wiring of `--world pymunk`: the task's bodies (task units) as a pymunk world with a
simulated arm (metres), and its pictures. The runtime and the hardware never meet but here.
"""

from __future__ import annotations

from ipu.hardware import BodySpec, BoxWorld, Placement, SimArm, WorldSettings


def world_settings(binding, **overrides) -> WorldSettings:
    """The hardware's defaults, with the task's friction and elasticity where it sets them."""
    given = {"friction": binding.friction, "elasticity": binding.elasticity, **overrides}
    return WorldSettings(**{k: v for k, v in given.items() if v is not None})


def arm_factory(binding, **overrides):
    """``make_arm(bodies, unit)`` for runtime.physical.PhysicalWorld."""
    settings = world_settings(binding, **overrides)

    def make_arm(bodies, unit: float) -> SimArm:
        specs = [BodySpec(b.name, b.width * unit, b.height * unit, b.shell_mass, b.point_mass,
                          b.point_x * unit, b.point_y * unit, b.fixed) for b in bodies]
        places = [Placement(b.name, b.level, b.x * unit) for b in bodies if b.level >= 0]
        return SimArm(BoxWorld(specs, places, settings))
    return make_arm


class Frames:
    """Pictures of the world: one at the start, one after every step."""

    def __init__(self, world):
        from ipu.hardware import draw
        self.world, self._draw, self.images = world, draw, []
        self.add("start")

    def add(self, caption: str) -> None:
        self.images.append(self._draw(self.world.arm.world.snapshot(), caption))

    def on_step(self, record) -> None:
        fell = record.get("world", {}).get("fell") or {}
        extra = f"  (fell: {', '.join(fell)})" if fell else ""
        self.add(f"{record['t'] + 1}. {record['action']} -> {record['observation']}{extra}")

    def save(self, path) -> None:
        from ipu.hardware import save
        save(self.images, path)
