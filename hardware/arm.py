"""The arm: a protocol any arm (simulated or real) implements, its typed results and
errors, and `SimArm`, which drives a `BoxWorld`."""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

from .bodies import STORAGE_LEVEL, Pose
from .errors import ArmError, Collision, NotFound, NotHeld, NotMovable, Unreachable
from .box_world import BoxWorld

__all__ = ["Arm", "ArmResult", "SimArm", "ArmError", "Unreachable", "Collision", "NotFound",
           "NotMovable", "NotHeld"]


@dataclass(frozen=True)
class ArmResult:
    """What one arm command did, read from the world after it settled and fallen bodies
    were put back in storage.

    fell: bodies that left the tower during the command, not on purpose -> the level they
    stood at when the command started (brushed bodies included; a put body that did not
    stay -> the level it was released at: 1 + the level of what it landed on, 0 for the
    floor). brushed: bodies swept into storage because a lower body was picked, bottom-up.
    """

    command: str                     # "pick" | "put" | "store" | "home"
    body: str | None
    poses: dict[str, Pose]
    fell: dict[str, int]
    brushed: tuple[str, ...]
    at_rest: bool
    sim_time: float
    note: str | None = None          # what the arm could not vouch for (a robot link's doubt)


@typing.runtime_checkable
class Arm(typing.Protocol):
    """An arm that moves bodies between the tower and storage. Every command returns once
    the world is at rest (or its settle budget ran out), with fallen bodies back in storage.
    Errors (ArmError subclasses) are raised before anything moves."""

    def pick(self, body: str) -> ArmResult: ...

    def put(self, body: str, x: float) -> ArmResult: ...

    def store(self, body: str) -> ArmResult: ...

    def home(self) -> ArmResult: ...

    def poses(self) -> dict[str, Pose]: ...


class SimArm:
    """The Arm on a simulated BoxWorld.

    The arm holds one body at a time; commanding it to take another first sets the held
    one down in its storage slot (on purpose, so not in `fell`). Carrying is a teleport
    with collisions off, above everything; only the last approach of a put is simulated.
    Deterministic: the same commands on the same world give bit-identical results.
    """

    def __init__(self, world: BoxWorld):
        self.world = world

    # ---- the protocol ------------------------------------------------------------------

    def pick(self, body: str) -> ArmResult:
        """Take `body` out of the tower (or storage) and hold it above everything. Bodies
        above it are first swept into storage by hand (they count in `fell` and `brushed`).
        NotFound / NotMovable for unknown or fixed bodies."""
        start = self._begin(body)
        brushed = self._take(body)
        return self._finish("pick", body, start, brushed)

    def put(self, body: str, x: float) -> ArmResult:
        """Set `body` down with its left edge at x (m) on whatever is below, picking it first
        if not held; then settle and put fallen bodies back in storage.

        Unreachable when [x, x + width] leaves settings.reach; Collision when the landing
        spot is above settings.carry_height. Both are raised before anything moves."""
        start = self._begin(body)
        world, spec = self.world, self.world.specs[body]
        low, high = world.settings.reach
        if not (math.isfinite(x) and low <= x and x + spec.width <= high):
            raise Unreachable(f"cannot put {body!r} at x={x!r}: [x, x + {spec.width}] is "
                              f"outside the reach [{low}, {high}]", body=body)
        landing_y, support = world.landing_height(body, x, ignore=self._leaving(body))
        if landing_y > world.settings.carry_height:
            raise Collision(f"cannot lower {body!r} onto {support or 'the floor'} at "
                            f"x={x!r}: it is {landing_y:.3f} m high, above the arm's carry "
                            f"height {world.settings.carry_height} m", body=body)
        brushed = self._take(body)
        release_level = 0 if support is None else world.level_of(support) + 1
        world.carry_to(body, x, world.clear_height())
        world.carry_to(body, x, landing_y + world.settings.approach_gap)
        world.lower(body, landing_y)
        world.release(body)
        return self._finish("put", body, start, brushed, put_level=max(release_level, 0))

    def store(self, body: str) -> ArmResult:
        """Put `body` in its storage slot, picking it first if not held (brushing what is
        above it). A body stored on purpose is not in `fell`."""
        start = self._begin(body)
        brushed = self._take(body)
        self.world.move_to_storage(body)
        return self._finish("store", body, start, brushed)

    def home(self) -> ArmResult:
        """No motion: the poses as they are."""
        self.world.mark()
        return ArmResult("home", None, self.world.poses(), {}, (), True, 0.0)

    def poses(self) -> dict[str, Pose]:
        return self.world.poses()

    # ---- steps of a command ------------------------------------------------------------

    def _begin(self, body: str) -> int:
        """Check the body can be moved and mark the levels; returns the world's step count."""
        specs = self.world.specs
        if body not in specs:
            raise NotFound(f"no body named {body!r}", body=body)
        if specs[body].fixed:
            raise NotMovable(f"body {body!r} is fixed and cannot be moved", body=body)
        self.world.mark()
        return self.world.steps

    def _leaving(self, body: str) -> list[str]:
        """Bodies that taking `body` would move away: those brushed off it and whatever
        else the arm holds."""
        world = self.world
        leaving = [] if world.held == body else world.bodies_above(body)
        if world.held not in (None, body):
            leaving.append(world.held)
        return leaving

    def _take(self, body: str) -> list[str]:
        """Hold `body` (setting down any other held body first), brushing the bodies above
        it into storage; lift it clear of everything. Returns the brushed bodies."""
        world = self.world
        if world.held == body:
            return []
        if world.held is not None:
            world.move_to_storage(world.held)
        brushed = world.bodies_above(body)
        for name in brushed:
            world.move_to_storage(name)
        pose = world.poses()[body]
        world.hold(body)
        world.carry_to(body, pose.left, world.clear_height())
        return brushed

    def _finish(self, command: str, body: str, start_steps: int, brushed: list[str],
                put_level: int | None = None) -> ArmResult:
        """Settle, put fallen bodies back, and report. Taking a fallen body away can leave
        another one unsupported (lying on it), so settling and tidying repeat until
        nothing more is put back (bounded: each round stores at least one body)."""
        world = self.world
        marked = world.marked
        settled, fallen = world.settle(), {}
        for _ in range(len(world.names)):
            more = world.tidy()
            if not more:
                break
            fallen.update({k: v for k, v in more.items() if k not in fallen})
            settled = world.settle()
        fell = {name: marked[name] for name in brushed}
        for name, level in fallen.items():
            if name == body and put_level is not None:
                fell[name] = put_level
            elif level != STORAGE_LEVEL:
                fell[name] = level
        fell = {name: fell[name] for name in world.names if name in fell}
        sim_time = (world.steps - start_steps) * world.settings.dt
        return ArmResult(command, body, world.poses(), fell, tuple(brushed), settled.at_rest,
                         sim_time)

