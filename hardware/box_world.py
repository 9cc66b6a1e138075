"""The pymunk world of boxes: a floor, a fixed foundation, boxes with a hidden coin, and
the storage area where people put fallen boxes back by hand."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import pymunk

from . import arrangement, physics
from .bodies import (STORAGE_LEVEL, BodyDrawing, BodySpec, Placement, Pose, Settled,
                     WorldSettings, rectangle_corners)
from .errors import NotFound, NotHeld, NotMovable
from .geometry import Outline, is_stored, landing_spot, normalise_angle, tower_levels

CARRY_CLEARANCE = 0.05       # m a carried body hovers above the highest body


@dataclass
class _Entry:
    spec: BodySpec
    body: pymunk.Body
    shape: pymunk.Poly
    slot_x: float | None        # left edge of its storage slot; None for fixed bodies
    held: bool = False


class BoxWorld:
    """A deterministic 2-D world of rectangular bodies on a floor at y = 0.

    Each body's mass is a uniform shell plus a point mass (the coin), so its centre of
    gravity is the composite one. Modelling choice: a body's moment of inertia is floored
    at 10% of the moment of the same mass spread uniformly (bodies.MOMENT_FLOOR, which says
    why not less), because a point-mass-only body has zero moment, which a rigid-body
    solver cannot take.

    Fixed bodies are static and stand where their level-0 placement says; the tower is
    wherever they are. Bodies placed at level k >= 1 start stacked in level order; all other
    non-fixed bodies start upright in their own storage slot, leftwards of storage_x.
    Bodies are always iterated in the order given, and nothing is random: two worlds built
    and driven alike have bit-identical poses.
    """

    def __init__(self, bodies: Sequence[BodySpec], placements: Sequence[Placement] = (),
                 settings: WorldSettings = WorldSettings()):
        arrangement.check_names(bodies, placements)
        self.settings = settings
        self.space = physics.new_space(settings)
        slots = arrangement.storage_slots(bodies, settings.storage_x, settings.storage_gap)
        physics.add_floor(self.space, arrangement.floor_span(bodies, placements, slots,
                                                        settings.reach), settings)
        starts = arrangement.start_positions(bodies, placements, slots)
        self._entries: dict[str, _Entry] = {}
        for spec in bodies:
            body, shape = physics.add_box(self.space, spec, starts[spec.name], settings)
            self._entries[spec.name] = _Entry(spec, body, shape, slots.get(spec.name))
        self._steps = 0
        self._marked: dict[str, int] = {}
        self.mark()

    # ---- reading the world -------------------------------------------------------------

    @property
    def names(self) -> list[str]:
        return list(self._entries)

    @property
    def specs(self) -> dict[str, BodySpec]:
        return {n: e.spec for n, e in self._entries.items()}

    @property
    def time(self) -> float:
        """Simulated seconds stepped since the world was built."""
        return self._steps * self.settings.dt

    @property
    def steps(self) -> int:
        """Physics steps taken since the world was built."""
        return self._steps

    @property
    def held(self) -> str | None:
        """The body the arm holds, if any."""
        return next((n for n, e in self._entries.items() if e.held), None)

    def _entry(self, name: str) -> _Entry:
        try:
            return self._entries[name]
        except KeyError:
            raise NotFound(f"no body named {name!r}", body=name) from None

    def _outline(self, e: _Entry) -> Outline:
        p, angle = e.body.position, normalise_angle(e.body.angle)
        corners = rectangle_corners(p.x, p.y, angle, e.spec.width, e.spec.height)
        return Outline(e.spec.name, corners, angle, e.spec.fixed, e.held)

    def outlines(self) -> list[Outline]:
        """Every body's current corners, in the order bodies were given."""
        return [self._outline(e) for e in self._entries.values()]

    def levels(self) -> dict[str, int]:
        """Every body's tower level from the current geometry (-1 when not in the tower)."""
        s = self.settings
        return tower_levels(self.outlines(), s.level_tolerance, s.upright_tolerance)

    def poses(self) -> dict[str, Pose]:
        """Every body's pose, in the order bodies were given."""
        outlines = self.outlines()
        s = self.settings
        levels = tower_levels(outlines, s.level_tolerance, s.upright_tolerance)
        out = {}
        for o in outlines:
            spec = self._entries[o.name].spec
            x, y = o.corners[0]
            out[o.name] = Pose(o.name, x, y, o.angle, levels[o.name],
                               is_stored(o, s.storage_x), spec.width, spec.height, o.held)
        return out

    def level_of(self, name: str) -> int:
        """The body's tower level now, -1 when it is not in the tower."""
        self._entry(name)
        return self.levels()[name]

    def bodies_above(self, name: str) -> list[str]:
        """Tower bodies at higher levels than `name`, bottom-up (lowest level first, ties in
        the order bodies were given); empty when `name` is not in the tower."""
        self._entry(name)
        levels = self.levels()
        own = levels[name]
        if own < 0:
            return []
        above = [n for n in self._entries if levels[n] > own]
        return sorted(above, key=lambda n: levels[n])

    def landing_height(self, name: str, x: float, ignore: Iterable[str] = ()
                       ) -> tuple[float, str | None]:
        """Where `name`'s bottom would first touch if lowered upright with its left edge at
        x: the highest top among the floor and the bodies overlapping [x, x + width] (not
        `name`, not held bodies, not those in `ignore`), and that body (None for the floor).
        """
        width = self._entry(name).spec.width
        skip = {name, *ignore}
        others = [o for o in self.outlines() if o.name not in skip and not o.held]
        return landing_spot(others, x, width)

    def clear_height(self, ignore: Iterable[str] = ()) -> float:
        """A height (m) above every body but held ones and `ignore`: where the arm carries."""
        skip = set(ignore)
        tops = [o.top for o in self.outlines() if not o.held and o.name not in skip]
        return max([0.0, *tops]) + CARRY_CLEARANCE

    def snapshot(self) -> list[BodyDrawing]:
        """What a picture of the world needs, in the order bodies were given."""
        poses = self.poses()
        out = []
        for name, e in self._entries.items():
            pose = poses[name]
            c, s = math.cos(pose.angle), math.sin(pose.angle)
            u, v = e.spec.point_x, e.spec.point_y
            point = (pose.x + c * u - s * v, pose.y + s * u + c * v) \
                if e.spec.point_mass > 0 else None
            out.append(BodyDrawing(name, pose.corners, point, e.spec.fixed, pose.stored,
                                   e.held))
        return out

    # ---- moving things -----------------------------------------------------------------

    def _movable(self, name: str) -> _Entry:
        e = self._entry(name)
        if e.spec.fixed:
            raise NotMovable(f"body {name!r} is fixed", body=name)
        return e

    def _held(self, name: str) -> _Entry:
        e = self._movable(name)
        if not e.held:
            raise NotHeld(f"the arm does not hold {name!r}", body=name)
        return e

    def move_to_storage(self, name: str) -> None:
        """Put a body in its storage slot by hand: upright, on the floor, at rest. A held
        body is released first."""
        e = self._movable(name)
        if e.held:
            self.release(name)
        physics.teleport(self.space, e.body, e.slot_x, 0.0)

    def hold(self, name: str) -> None:
        """The arm takes the body: kinematic, still, and colliding with nothing."""
        e = self._movable(name)
        if e.held:
            return
        physics.make_kinematic(e.body, e.shape)
        e.held = True

    def release(self, name: str) -> None:
        """The arm lets go where the body is: dynamic again, at rest, colliding."""
        e = self._held(name)
        physics.make_dynamic(self.space, e.body, e.shape, e.spec)
        e.held = False

    def carry_to(self, name: str, x: float, y: float) -> None:
        """Teleport the held body upright to lower-left corner (x, y), touching nothing."""
        e = self._held(name)
        e.shape.filter = physics.COLLIDE_NOTHING
        physics.teleport(self.space, e.body, x, y)

    def lower(self, name: str, stop_y: float) -> int:
        """Lower the held body at settings.lower_speed, stepping the world, until its shape
        touches something or its bottom reaches stop_y; returns the steps taken.

        Contact is a shape query after each step (kinematic-static pairs get no arbiter in
        Chipmunk, so arbiters would miss the foundation and the floor).
        """
        e = self._held(name)
        s = self.settings
        e.shape.filter = physics.COLLIDE_ALL
        e.body.velocity = (0.0, -s.lower_speed)
        drop = e.body.position.y - stop_y
        limit = max(0, math.ceil(drop / (s.lower_speed * s.dt))) + 2
        taken = 0
        while taken < limit and e.body.position.y > stop_y:
            self.step()
            taken += 1
            if self.space.shape_query(e.shape):
                break
        e.body.velocity = (0.0, 0.0)
        return taken

    def step(self, n: int = 1) -> None:
        """Advance the physics by n fixed steps."""
        dt = self.settings.dt
        for _ in range(n):
            self.space.step(dt)
        self._steps += n

    def settle(self) -> Settled:
        """Step until every dynamic body stays below rest_speed and rest_spin for hold_time,
        or until settle_budget is spent (at_rest False). With a zero budget nothing is
        stepped and at_rest is False."""
        bodies = [e.body for e in self._entries.values() if not e.spec.fixed and not e.held]
        settled = physics.step_until_still(self.space, bodies, self.settings)
        self._steps += settled.steps
        return settled

    def mark(self) -> dict[str, int]:
        """Remember every body's tower level now (the arm calls this at the start of each
        command); tidy() reports fallen bodies with these levels. Returns them."""
        self._marked = self.levels()
        return dict(self._marked)

    @property
    def marked(self) -> dict[str, int]:
        """The tower levels recorded by the last mark()."""
        return dict(self._marked)

    def tidy(self) -> dict[str, int]:
        """Put every body that is neither in the tower nor stored (nor held) back in storage
        by hand, as the thesis' people did; returns name -> its level at the last mark()
        (-1 for one that was not in the tower then, such as a body the arm has just put)."""
        levels = self.levels()
        fallen = {}
        for o in self.outlines():
            if o.fixed or o.held or levels[o.name] >= 0 or is_stored(o, self.settings.storage_x):
                continue
            self.move_to_storage(o.name)
            fallen[o.name] = self._marked.get(o.name, STORAGE_LEVEL)
        return fallen

