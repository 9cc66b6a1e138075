"""Where bodies start: storage slots and the initial tower, from specs and placements."""

from __future__ import annotations

from typing import Sequence

from .bodies import STORAGE_LEVEL, BodySpec, Placement


def check_names(bodies: Sequence[BodySpec], placements: Sequence[Placement]) -> None:
    """ValueError for duplicate bodies, unknown or repeated placements, or a fixed body
    that does not stand on the floor."""
    names = [b.name for b in bodies]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"duplicate body names: {', '.join(dup)}")
    if not bodies:
        raise ValueError("a world needs at least one body")
    placed = [p.name for p in placements]
    for p in placements:
        if p.name not in names:
            raise ValueError(f"placement of unknown body {p.name!r}")
        if placed.count(p.name) > 1:
            raise ValueError(f"body {p.name!r} is placed twice")
    by_name = {p.name: p for p in placements}
    for b in bodies:
        if b.fixed and (b.name not in by_name or by_name[b.name].level != 0):
            raise ValueError(f"fixed body {b.name!r} needs a placement at level 0")


def storage_slots(bodies: Sequence[BodySpec], storage_x: float, gap: float
                  ) -> dict[str, float]:
    """Left edge of each non-fixed body's storage slot, by the order given: slot i's right
    edge is storage_x - i·(widest + gap), so a slot never moves whatever is stored."""
    movable = [b for b in bodies if not b.fixed]
    if not movable:
        return {}
    pitch = max(b.width for b in movable) + gap
    return {b.name: storage_x - i * pitch - b.width for i, b in enumerate(movable)}


def start_positions(bodies: Sequence[BodySpec], placements: Sequence[Placement],
                    slots: dict[str, float]) -> dict[str, tuple[float, float]]:
    """The lower-left corner of every body at the start, upright.

    Level 0 stands on the floor at x; level k >= 1 sits on the highest top among the
    bodies placed at level k-1; everything else is in its storage slot.
    """
    specs = {b.name: b for b in bodies}
    by_name = {p.name: p for p in placements}
    corner: dict[str, tuple[float, float]] = {}
    for b in bodies:
        p = by_name.get(b.name)
        if p is None or p.level == STORAGE_LEVEL:
            corner[b.name] = (slots[b.name], 0.0)
    tops: dict[int, float] = {}
    for p in sorted((p for p in placements if p.level >= 0), key=lambda p: p.level):
        if p.level == 0:
            y = 0.0
        elif p.level - 1 in tops:
            y = tops[p.level - 1]
        else:
            raise ValueError(f"body {p.name!r} is placed at level {p.level} "
                             f"but nothing is placed at level {p.level - 1}")
        corner[p.name] = (p.x, y)
        tops[p.level] = max(tops.get(p.level, 0.0), y + specs[p.name].height)
    return {b.name: corner[b.name] for b in bodies}


def floor_span(bodies: Sequence[BodySpec], placements: Sequence[Placement],
               slots: dict[str, float], reach: tuple[float, float]) -> tuple[float, float]:
    """An x range for the floor well past the storage area, the reach and every start."""
    widest = max(b.width for b in bodies)
    xs = [reach[0], reach[1], *slots.values(), *(p.x for p in placements)]
    return min(xs) - 2.0 - widest, max(xs) + 2.0 + widest
