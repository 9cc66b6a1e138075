"""Tower levels, storage and landing spots from bodies' corners: pure geometry, no physics.

The world hands this module one `Outline` per body (its four world corners); everything
the arm and the read-back need to know about the tower is derived from those alone, so a
settled world is read the same way whatever happened before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

from .bodies import STORAGE_LEVEL, Extent

# Two x-intervals that share less than this (m) are side by side, not one on the other.
OVERLAP_EPSILON = 1e-6
# A body whose right edge is at most this far (m) right of storage_x is in storage.
STORAGE_MARGIN = 0.01


def normalise_angle(angle: float) -> float:
    """The same angle in (-π, π]."""
    a = math.remainder(angle, math.tau)
    return math.pi if a == -math.pi else a


@dataclass(frozen=True)
class Outline(Extent):
    """A body's current footprint: four world corners plus what kind of body it is."""

    name: str
    corners: tuple[tuple[float, float], ...]
    angle: float                # normalised
    fixed: bool = False
    held: bool = False


def x_overlap(a_left: float, a_right: float, b_left: float, b_right: float) -> float:
    """Length shared by [a_left, a_right] and [b_left, b_right] (negative when apart)."""
    return min(a_right, b_right) - max(a_left, b_left)


def _rests_on(body: Outline, support: Outline, tolerance: float) -> bool:
    return (abs(body.bottom - support.top) <= tolerance
            and x_overlap(body.left, body.right, support.left, support.right)
            > OVERLAP_EPSILON)


def tower_levels(outlines: Sequence[Outline], level_tolerance: float,
                 upright_tolerance: float) -> dict[str, int]:
    """Each body's tower level from geometry, -1 for bodies not in the tower.

    Level 0 is a fixed body standing upright on the floor; a non-fixed upright body whose
    bottom is within level_tolerance of the top of a level-k body, with their x-intervals
    overlapping, is level k+1 (the lowest such k). Held bodies are never in the tower.
    """
    levels = {o.name: STORAGE_LEVEL for o in outlines}

    def upright(o: Outline) -> bool:
        return abs(o.angle) < upright_tolerance and not o.held

    current = [o for o in outlines
               if o.fixed and upright(o) and abs(o.bottom) <= level_tolerance]
    for o in current:
        levels[o.name] = 0
    k = 0
    while current:
        upper = [o for o in outlines
                 if levels[o.name] == STORAGE_LEVEL and not o.fixed and upright(o)
                 and any(_rests_on(o, s, level_tolerance) for s in current)]
        k += 1
        for o in upper:
            levels[o.name] = k
        current = upper
    return levels


def is_stored(outline: Outline, storage_x: float) -> bool:
    """Whether a body lies in the storage area (left of storage_x, with a small margin)."""
    return not outline.held and outline.right <= storage_x + STORAGE_MARGIN


def landing_spot(outlines: Iterable[Outline], left: float, width: float
                 ) -> tuple[float, str | None]:
    """Where a body lowered with its left edge at `left` would first touch: the highest top
    among the floor (y = 0) and the given bodies whose x-interval overlaps
    [left, left + width], and that body's name (None for the floor).

    Bounding-box tops are used, which is exact for upright bodies and conservative for
    tilted ones. Ties go to the body given first.
    """
    best_y, best = 0.0, None
    for o in outlines:
        if x_overlap(o.left, o.right, left, left + width) > OVERLAP_EPSILON and o.top > best_y:
            best_y, best = o.top, o.name
    return best_y, best

