"""pymunk plumbing for the world: the space, the floor, box bodies, teleports, kinematic
and dynamic switching, and the stillness test. Nothing here knows towers or storage."""

from __future__ import annotations

import math

import pymunk

from .bodies import BodySpec, Settled, WorldSettings

# Chipmunk's default slop (0.1 length units) is 10 cm here; half a millimetre lets
# resting contacts persist without visibly sinking 5 cm boxes into each other.
COLLISION_SLOP = 0.0005
FLOOR_RADIUS = 0.01          # m; the floor segment is centred this far below y = 0
COLLIDE_ALL = pymunk.ShapeFilter()
COLLIDE_NOTHING = pymunk.ShapeFilter(categories=0, mask=0)


def new_space(settings: WorldSettings) -> pymunk.Space:
    space = pymunk.Space()
    space.gravity = (0.0, -settings.gravity)
    space.iterations = settings.iterations
    space.collision_slop = COLLISION_SLOP
    if hasattr(pymunk, "SolverMode"):
        # The original solver, pinned (pymunk >= 7.4): the accelerated ones order contacts
        # differently per CPU, so results would differ between machines.
        space.solver_mode = pymunk.SolverMode.BASELINE
    return space


def add_floor(space: pymunk.Space, span: tuple[float, float], settings: WorldSettings) -> None:
    """A static segment whose top surface is y = 0 over the x range `span`."""
    floor = pymunk.Segment(space.static_body, (span[0], -FLOOR_RADIUS),
                           (span[1], -FLOOR_RADIUS), FLOOR_RADIUS)
    floor.friction, floor.elasticity = settings.friction, settings.elasticity
    space.add(floor)


def apply_mass(body: pymunk.Body, spec: BodySpec) -> None:
    # Shapes carry no density, so the body's mass data is set by hand; Chipmunk resets it
    # to zero whenever a body turns dynamic, hence a helper for release too.
    body.mass = spec.mass
    body.moment = spec.moment
    body.center_of_gravity = spec.center_of_gravity


def add_box(space: pymunk.Space, spec: BodySpec, corner: tuple[float, float],
            settings: WorldSettings) -> tuple[pymunk.Body, pymunk.Poly]:
    """A body whose origin is its lower-left corner, upright at `corner`; fixed bodies are
    static (they never move, and cost the solver nothing)."""
    if spec.fixed:
        body = pymunk.Body(body_type=pymunk.Body.STATIC)
    else:
        body = pymunk.Body()
        apply_mass(body, spec)
    body.position = corner
    shape = pymunk.Poly(body, [(0.0, 0.0), (spec.width, 0.0),
                               (spec.width, spec.height), (0.0, spec.height)], radius=0.0)
    shape.friction, shape.elasticity = settings.friction, settings.elasticity
    space.add(body, shape)
    return body, shape


def _drop_bias(body: pymunk.Body) -> None:
    # The solver's position-correction velocity from the last step is applied at the start
    # of the next one; a zero-length integration applies nothing and clears it, so a
    # teleported (or newly held) body does not drift by what its old contacts wanted.
    pymunk.Body.update_position(body, 0.0)


def teleport(space: pymunk.Space, body: pymunk.Body, x: float, y: float) -> None:
    """Put the body upright with its lower-left corner at (x, y), at rest."""
    _drop_bias(body)
    # Angle before position: Chipmunk turns a body about its centre of gravity.
    body.angle = 0.0
    body.position = (x, y)
    body.velocity = (0.0, 0.0)
    body.angular_velocity = 0.0
    space.reindex_shapes_for_body(body)


def make_kinematic(body: pymunk.Body, shape: pymunk.Poly) -> None:
    _drop_bias(body)
    body.body_type = pymunk.Body.KINEMATIC
    body.velocity = (0.0, 0.0)
    body.angular_velocity = 0.0
    shape.filter = COLLIDE_NOTHING


def make_dynamic(space: pymunk.Space, body: pymunk.Body, shape: pymunk.Poly,
                 spec: BodySpec) -> None:
    """Dynamic again where the body is, at rest and colliding."""
    position, angle = body.position, body.angle
    body.body_type = pymunk.Body.DYNAMIC
    apply_mass(body, spec)
    body.angle = angle
    body.position = position
    body.velocity = (0.0, 0.0)
    body.angular_velocity = 0.0
    shape.filter = COLLIDE_ALL
    space.reindex_shapes_for_body(body)


def is_still(body: pymunk.Body, speed_sq: float, spin: float) -> bool:
    v = body.velocity
    return v.x * v.x + v.y * v.y < speed_sq and abs(body.angular_velocity) < spin


def step_until_still(space: pymunk.Space, bodies: list[pymunk.Body],
                     settings: WorldSettings) -> Settled:
    """Step with the fixed dt until every body in `bodies` stays below rest_speed and
    rest_spin for hold_time, or settle_budget is spent (at_rest False)."""
    s = settings
    hold_steps = max(1, math.ceil(s.hold_time / s.dt - 1e-9))
    budget = math.floor(s.settle_budget / s.dt + 1e-9)
    speed_sq, spin = s.rest_speed ** 2, s.rest_spin
    quiet = 0
    for i in range(budget):
        space.step(s.dt)
        if all(is_still(b, speed_sq, spin) for b in bodies):
            quiet += 1
            if quiet >= hold_steps:
                return Settled(True, (i + 1) * s.dt, i + 1)
        else:
            quiet = 0
    return Settled(False, budget * s.dt, budget)
