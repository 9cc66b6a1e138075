"""Plain data of the hardware: what a body is, where it starts, how the world behaves, and
where a body is now.

Everything here is in metres, kilograms, seconds and radians. Nothing here knows pymunk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

# A body's moment of inertia is floored at this fraction of what the same total mass spread
# uniformly over its rectangle would have: a point-mass-only body has zero moment about its
# centre of gravity, which no rigid-body solver can integrate. 10%, not 1%: at 1% Chipmunk's
# iterative contact solver never brings a coin-only box to rest on a corner support (it
# jitters at ~1 rad/s) and stable 5-box towers collapse; at 10% (a radius of gyration a third
# of the uniform box's, about that of a real coin's own spread) simulated stability matched
# the static centre-of-gravity test in every one of ~500 puts with margins >= 2 mm. The floor
# changes no centre of gravity, so it changes which towers stand only through dynamics.
MOMENT_FLOOR = 0.1

STORAGE_LEVEL = -1

# Contact-solver passes one settling or lowering may take (its physics steps times
# `iterations`): the defaults take about 40,000; a bound keeps a scene from asking for a
# put that never finishes (iterations 10**8 would hold the world for days).
MAX_SOLVER_WORK = 4_000_000


def _require_finite(obj, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")


@dataclass(frozen=True)
class BodySpec:
    """A rectangular body: a uniform shell plus a point mass (the hidden coin).

    point_x and point_y are measured from the body's lower-left corner. A fixed body (the
    foundation) is held still by the world and never moved by the arm.
    """

    name: str
    width: float
    height: float
    shell_mass: float
    point_mass: float
    point_x: float
    point_y: float
    fixed: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        _require_finite(self, ("width", "height", "shell_mass", "point_mass",
                               "point_x", "point_y"))
        for name in ("width", "height"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("shell_mass", "point_mass"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.shell_mass + self.point_mass <= 0:
            raise ValueError(f"shell_mass + point_mass must be > 0 for body {self.name!r}")
        if not 0 <= self.point_x <= self.width:
            raise ValueError(f"point_x must be within [0, width={self.width}], "
                             f"got {self.point_x!r}")
        if not 0 <= self.point_y <= self.height:
            raise ValueError(f"point_y must be within [0, height={self.height}], "
                             f"got {self.point_y!r}")

    @property
    def mass(self) -> float:
        """Total mass, kg."""
        return self.shell_mass + self.point_mass

    @property
    def center_of_gravity(self) -> tuple[float, float]:
        """The composite centre of gravity in the body frame (from the lower-left corner)."""
        m = self.mass
        cx = (self.shell_mass * self.width / 2 + self.point_mass * self.point_x) / m
        cy = (self.shell_mass * self.height / 2 + self.point_mass * self.point_y) / m
        return cx, cy

    @property
    def moment(self) -> float:
        """Moment of inertia about the composite centre of gravity, kg·m², floored.

        Shell: the rectangle's own moment moved to the composite centre by the parallel-axis
        rule; coin: point_mass·d². The floor (MOMENT_FLOOR of the uniform body's moment)
        only binds for bodies whose shell is (nearly) massless.
        """
        cx, cy = self.center_of_gravity
        diagonal_sq = self.width ** 2 + self.height ** 2
        shell = self.shell_mass * (diagonal_sq / 12
                                   + (self.width / 2 - cx) ** 2 + (self.height / 2 - cy) ** 2)
        point = self.point_mass * ((self.point_x - cx) ** 2 + (self.point_y - cy) ** 2)
        return max(shell + point, MOMENT_FLOOR * self.mass * diagonal_sq / 12)


@dataclass(frozen=True)
class Placement:
    """Where a body starts: level 0 on the floor at x, level k on the level k-1 body,
    -1 in storage (x is then ignored)."""

    name: str
    level: int
    x: float = 0.0

    def __post_init__(self):
        if isinstance(self.level, bool) or not isinstance(self.level, int):
            raise ValueError(f"level must be an int, got {self.level!r}")
        if self.level < STORAGE_LEVEL:
            raise ValueError(f"level must be >= -1, got {self.level!r}")
        _require_finite(self, ("x",))


@dataclass(frozen=True)
class WorldSettings:
    """How the simulated world behaves; see the field comments for units."""

    gravity: float = 9.81
    friction: float = 0.6
    elasticity: float = 0.0
    dt: float = 1 / 240           # s per physics step (fixed, for determinism)
    rest_speed: float = 0.003     # m/s: a body below this speed ...
    rest_spin: float = 0.03       # rad/s: ... and this angular speed ...
    hold_time: float = 0.15       # s: ... for this long is at rest
    settle_budget: float = 4.0    # s of simulated time settle() may use
    storage_x: float = -1.5       # m: right edge of the storage area; slots go leftwards
    storage_gap: float = 0.02     # m between stored bodies
    reach: tuple[float, float] = (-1.0, 1.0)   # m: x range for a put body's left edge
    level_tolerance: float = 0.005  # m: a bottom this close to a support's top rests on it
    upright_tolerance: float = 0.06  # rad: tilted more than this is not in the tower
    lower_speed: float = 0.02     # m/s: the arm's speed for the last approach
    approach_gap: float = 0.003   # m: the fast move stops this far above the first contact
    carry_height: float = 1.0     # m: the arm cannot set a body down with its bottom above this
    iterations: int = 40          # contact solver passes per step (stacks need more than 10)

    def __post_init__(self):
        numbers = tuple(f.name for f in fields(self) if f.name not in ("reach", "iterations"))
        _require_finite(self, numbers)
        for name in ("dt", "rest_speed", "rest_spin", "lower_speed", "approach_gap"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("hold_time", "settle_budget", "storage_gap", "level_tolerance",
                     "upright_tolerance", "friction", "elasticity"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if len(self.reach) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                           for v in self.reach) \
                or not self.reach[0] < self.reach[1]:
            raise ValueError(f"reach must be (low, high) with low < high, got {self.reach!r}")
        if self.reach[0] <= self.storage_x:
            raise ValueError("reach must lie right of storage_x")
        if isinstance(self.iterations, bool) or not isinstance(self.iterations, int) \
                or self.iterations < 1:
            raise ValueError(f"iterations must be a positive int, got {self.iterations!r}")
        if self.solver_work > MAX_SOLVER_WORK:
            raise ValueError(f"these settings ask for {self.solver_work:.3g} contact-solver "
                             f"passes in one settling or lowering, over the "
                             f"{MAX_SOLVER_WORK:,} a command may take (fewer iterations, a "
                             "shorter settle_budget or a longer dt)")

    @property
    def solver_work(self) -> float:
        """Contact-solver passes of the longest settling or lowering these settings allow."""
        steps = max(self.settle_budget, self.approach_gap / self.lower_speed) / self.dt
        return steps * self.iterations


def rectangle_corners(x: float, y: float, angle: float, width: float,
                      height: float) -> tuple[tuple[float, float], ...]:
    """World corners of a width×height rectangle whose lower-left corner is at (x, y) and
    which is turned by angle about that corner: lower-left, lower-right, upper-right,
    upper-left."""
    c, s = math.cos(angle), math.sin(angle)
    local = ((0.0, 0.0), (width, 0.0), (width, height), (0.0, height))
    return tuple((x + c * u - s * v, y + s * u + c * v) for u, v in local)


class Extent:
    """The extremes of anything with four world ``corners``, in metres."""

    @property
    def left(self) -> float:
        return min(p[0] for p in self.corners)

    @property
    def right(self) -> float:
        return max(p[0] for p in self.corners)

    @property
    def bottom(self) -> float:
        return min(p[1] for p in self.corners)

    @property
    def top(self) -> float:
        return max(p[1] for p in self.corners)


@dataclass(frozen=True)
class Pose(Extent):
    """Where a body is: its lower-left corner in the body frame (so tilted bodies are well
    defined), its angle in (-π, π], its tower level (-1 when not in the tower) and whether
    it is in the storage area.

    width and height are the body's size, kept so `left`, `bottom`, `corners` need nothing
    else; held is true while the arm carries the body.
    """

    name: str
    x: float
    y: float
    angle: float
    level: int
    stored: bool
    width: float = 0.0
    height: float = 0.0
    held: bool = False

    @property
    def corners(self) -> tuple[tuple[float, float], ...]:
        return rectangle_corners(self.x, self.y, self.angle, self.width, self.height)

    @property
    def in_tower(self) -> bool:
        return self.level >= 0


@dataclass(frozen=True)
class Settled:
    """How settle() ended: at rest, or out of budget with bodies still moving."""

    at_rest: bool
    time: float      # simulated seconds used
    steps: int


@dataclass(frozen=True)
class BodyDrawing:
    """What render.draw needs of one body, in world metres."""

    name: str
    corners: tuple[tuple[float, float], ...]
    point: tuple[float, float] | None   # world position of the coin; None without one
    fixed: bool
    stored: bool
    held: bool = False
