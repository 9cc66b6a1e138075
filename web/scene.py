"""What the page draws of a world after a step: every body's corners in metres (y up),
its point mass, whether it is fixed, stored or held, and the static properties a person
knows it by (a colour among them is what the page fills it with).

The model world has no geometry of its own: its state is laid out as the pymunk world
would start from it (app.pymunk_world.scene_of), without simulating, so both worlds
are drawn alike.
"""

from __future__ import annotations

from ipu.compiler.world_state import WorldMap
from ipu.hardware import BoxWorld

from ipu.app.pymunk_world import scene_of
from .prefs_form import value_text


def scene(model, world) -> dict | None:
    """The drawing of ``world`` now; None for a task without a world: section."""
    if model.task.world is None:
        return None
    arm = getattr(world, "arm", None)
    if arm is not None and hasattr(arm, "world"):
        drawings, edge = arm.world.snapshot(), arm.world.settings.storage_x
    else:
        bodies = WorldMap(model.task).bodies(world.observed())
        specs, places, settings = scene_of(model.task.world, bodies, model.task.world.unit)
        drawings, edge = BoxWorld(specs, places, settings).snapshot(), settings.storage_x
    labels = object_labels(model.task)
    return {"storage_x": edge,
            "bodies": [{"name": d.name, "corners": [list(c) for c in d.corners],
                        "point": list(d.point) if d.point else None, "fixed": d.fixed,
                        "stored": d.stored, "held": d.held,
                        "labels": labels.get(d.name, {})} for d in drawings]}


def object_labels(task) -> dict[str, dict[str, str]]:
    """Per object, its static observable properties as the task file writes them."""
    out = {}
    for obj in task.objects:
        decl = task.types[obj.type_name]
        out[obj.name] = {p.name: value_text(task, p.ty, obj.values[p.name])
                         for p in decl.props
                         if not p.dynamic and p.observability == "observable"
                         and p.name in obj.values}
    return out
