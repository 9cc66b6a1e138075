"""Evaluating a task's world binding on states, for a physical world's executor.

``WorldMap`` answers three questions in task units: which bodies a state has (sizes,
masses, where they stand), which arm motion an action is, and which state the settled
world shows (the read-back). It knows nothing of pymunk: metres and poses are the
hardware's business, and the runtime converts between the two with ``unit``.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import ir
from .evaluate import EvalError, evaluate
from .interpret import Interpreter


@dataclass(frozen=True)
class Body:
    """One body as the binding gives it, in task units and kilograms."""

    name: str
    obj: int
    width: float
    height: float
    shell_mass: float
    point_mass: float
    point_x: float
    point_y: float
    fixed: bool
    level: int
    x: float


@dataclass(frozen=True)
class Motion:
    primitive: str                     # "put" | "store" | "none"
    body: str | None
    x: float | None                    # task units, for put


@dataclass(frozen=True)
class Facts:
    """What the settled world shows of one body (left_edge rounded to whole units)."""

    tower_level: int
    left_edge: int
    fell_from: int = -1


class ReadBackError(Exception):
    """The settled world shows something no state of the task can say."""


class WorldMap:
    def __init__(self, task: ir.TaskIR):
        if task.world is None:
            raise ValueError(f"task {task.name} has no world: section")
        self.task, self.binding = task, task.world
        self.interp = Interpreter(task)
        self.unit = self.binding.unit

    def _members(self, b: ir.BodyBinding, env):
        for o in self.task.objects_of(b.type_name):
            e = env.bind(b.var, o.index)
            if b.cond is None or evaluate(b.cond, e):
                yield o, e

    def bodies(self, state) -> list[Body]:
        """Every body of the state, in object order."""
        env, out = self.interp.env(list(state)), []
        for b in self.binding.bodies:
            for o, e in self._members(b, env):
                width, height = float(evaluate(b.width, e)), float(evaluate(b.height, e))
                px = width / 2 if b.point_x is None else float(evaluate(b.point_x, e))
                py = height / 2 if b.point_y is None else float(evaluate(b.point_y, e))
                out.append(Body(o.name, o.index, width, height, float(evaluate(b.shell_mass, e)),
                                float(evaluate(b.point_mass, e)), px, py,
                                bool(evaluate(b.fixed, e)), int(evaluate(b.level, e)),
                                float(evaluate(b.x, e))))
        return sorted(out, key=lambda body: body.obj)

    def motion(self, action: int, state) -> Motion:
        ground = self.task.ground_actions[int(action)]
        m = self.binding.motions.get(ground.schema)
        if m is None or m.primitive == "none":
            return Motion("none", None, None)
        env = self.interp.bind_args(self.interp.env(list(state)), ground)
        body = self.task.objects[int(evaluate(m.body, env))].name
        x = float(evaluate(m.x, env)) if m.x is not None else None
        return Motion(m.primitive, body, x)

    def read_back(self, pre_state, base_state, facts: dict[str, Facts]) -> list[int]:
        """``base_state`` with every read property replaced by its value from the world.

        Read-back expressions see the body's properties before the action (``pre_state``)
        and its facts. Raises ReadBackError for a body the world did not report or a
        value outside the property's domain."""
        state = list(base_state)
        env = self.interp.env(list(pre_state))
        for b in self.binding.bodies:
            for o, e in self._members(b, env):
                if o.name not in facts:
                    raise ReadBackError(f"the world did not report body {o.name}")
                f = facts[o.name]
                for var, value in zip(b.facts, (f.tower_level, f.left_edge, f.fell_from)):
                    e = e.bind(var, value)
                for prop, expr in b.read:
                    state[self.interp.layout.slot(o.index, prop)] = self._value(o, prop, expr, e)
        return state

    def _value(self, o: ir.ObjectDecl, prop: str, expr, env) -> int:
        try:
            v = int(evaluate(expr, env))
        except EvalError as err:
            raise ReadBackError(f"reading {o.name}.{prop} from the world: {err.message}")
        lo, hi = o.domains[prop]
        if not lo <= v <= hi:
            raise ReadBackError(f"the world shows {o.name}.{prop} = {v}, outside the values "
                                f"{lo}..{hi} the task gives it")
        return v
