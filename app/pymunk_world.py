"""Wiring of `--world pymunk`: the task's bodies (task units) as a pymunk world with a
simulated arm (metres), and its pictures. The runtime and the hardware never meet but here.
"""

from __future__ import annotations

from ipu.hardware import BodySpec, BoxWorld, Placement, SimArm, WorldSettings


def world_settings(binding, **overrides) -> WorldSettings:
    """The hardware's defaults, with the task's friction and elasticity where it sets them."""
    given = {"friction": binding.friction, "elasticity": binding.elasticity, **overrides}
    return WorldSettings(**{k: v for k, v in given.items() if v is not None})


def scene_of(binding, bodies, unit: float, **overrides):
    """(specs, placements, settings) in metres for the task's bodies (task units). Unless
    overridden, the arm reaches as far as the widest tower the bodies could build leans,
    and storage starts just beyond that, so pictures stay close to the tower."""
    specs = [BodySpec(b.name, b.width * unit, b.height * unit, b.shell_mass, b.point_mass,
                      b.point_x * unit, b.point_y * unit, b.fixed) for b in bodies]
    places = [Placement(b.name, b.level, b.x * unit) for b in bodies if b.level >= 0]
    total, widest = sum(s.width for s in specs), max(s.width for s in specs)
    near = {"reach": (-total, total + widest), "storage_x": -total - widest / 2}
    return specs, places, world_settings(binding, **{**near, **overrides})


def arm_factory(binding, **overrides):
    """``make_arm(bodies, unit)`` for runtime.physical.PhysicalWorld: a simulated arm on
    a pymunk world laid out as `scene_of` says."""

    def make_arm(bodies, unit: float) -> SimArm:
        specs, places, settings = scene_of(binding, bodies, unit, **overrides)
        return SimArm(BoxWorld(specs, places, settings))
    return make_arm


class Frames:
    """Pictures of the world: one at the start, one after every step, all drawn with
    one view so that the tower stays put from frame to frame."""

    def __init__(self, world):
        self.world, self.shots = world, []
        self.add("start")

    def add(self, caption: str) -> None:
        self.shots.append((self.world.arm.world.snapshot(), caption))

    @property
    def images(self):
        from ipu.hardware import draw
        from ipu.hardware.pictures import fit_view
        edge = self.world.arm.world.settings.storage_x
        view = fit_view([b for shot, _ in self.shots for b in shot], edge)
        return [draw(shot, caption, view=view, storage_x=edge) for shot, caption in self.shots]

    def on_step(self, record) -> None:
        fell = record.get("world", {}).get("fell") or {}
        extra = f"  (fell: {', '.join(fell)})" if fell else ""
        self.add(f"{record['t'] + 1}. {record['action']} -> {record['observation']}{extra}")

    def save(self, path) -> None:
        from ipu.hardware import save
        save(self.images, path)


def state_picture(model, state, caption: str = ""):
    """A picture (PIL image) of a model state as the task's world: section lays its
    bodies out, drawn without running the physics (the state says where each body
    rests), so that it shows what the model believes, not what a world made of it."""
    from ipu.compiler.world_state import WorldMap
    from ipu.hardware import draw
    world_map = WorldMap(model.task)
    specs, places, settings = scene_of(model.task.world, world_map.bodies(state),
                                       world_map.unit)
    snapshot = BoxWorld(specs, places, settings).snapshot()
    return draw(snapshot, caption, storage_x=settings.storage_x)
