"""What a physical world reports after a motion, checked before any state is read from
it. A robot (or a bridge, or anything between) may send numbers no world holds, levels
its own poses contradict, or the answer to another command; believing them would turn
a lie into a goal. `unbelievable` finds what no world of the task can show (the trial
then stops safely); `surprises` what physics may do but the motion did not ask for (the
executor then replans).

Poses are in metres; the task's bodies in task units (``unit`` metres each).
"""

from __future__ import annotations

import math

MAX_METRES = 10_000.0       # |x|, |y| and sizes of a pose no robot's world goes beyond
TOLERANCE = 0.25            # units: how far a size or a resting height may be off


class Before:
    """Where each body was before a motion: (level, left edge in units)."""

    def __init__(self, bodies):
        self.at = {b.name: (max(int(b.level), -1), float(b.x)) for b in bodies}

    def update(self, poses, unit: float) -> None:
        for name in self.at:
            pose = poses[name]
            self.at[name] = (int(pose.level), pose.left / unit)


def unbelievable(result, bodies, unit: float, before: Before, motion) -> str | None:
    """Why no world of the task can show ``result`` after ``motion`` (None when one can)."""
    names = [b.name for b in bodies]       # the task's order: the same message every run
    for name in names:
        if name not in result.poses:
            return f"the world did not report body {name}"
        if problem := _out_of_bounds(result.poses[name], len(bodies)):
            return f"{name}: {problem}"
    poses = {n: result.poses[n] for n in names}
    return (_wrong_size(poses, bodies, unit) or _floating(poses, unit)
            or _fell_levels(result.fell, names, len(bodies))
            or _moved_by_itself(poses, before, motion, unit))


def surprises(result, before: Before, motion, unit: float) -> list[str]:
    """What the motion did not ask for but physics may do: the put body resting away
    from where it was put, a body of the tower shifted without falling."""
    notes = []
    for name, (level, left) in before.at.items():
        pose = result.poses[name]
        now = pose.left / unit
        if motion.primitive == "put" and name == motion.body:
            if pose.level >= 0 and abs(now - motion.x) > TOLERANCE:
                notes.append(f"{name} rests at {now:.2f} units, not at {motion.x:g} where "
                             "it was put")
        elif level >= 0 and pose.level == level and abs(now - left) > TOLERANCE:
            notes.append(f"{name} moved from {left:.2f} to {now:.2f} units without "
                         "being moved")
    return notes


def _out_of_bounds(pose, n_bodies: int) -> str | None:
    for field in ("x", "y", "angle", "width", "height"):
        v = getattr(pose, field)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or abs(v) > MAX_METRES:
            return f"{field} = {v!r} is no position in a robot's world"
    if abs(pose.angle) > math.tau:
        return f"angle = {pose.angle!r} is not an angle in radians"
    if pose.width <= 0 or pose.height <= 0:
        return "a body has a positive width and height"
    level = pose.level
    if isinstance(level, bool) or not isinstance(level, int) or not -1 <= level < n_bodies:
        return f"level {level!r} is no level of a tower of {n_bodies} bodies"
    return None


def _wrong_size(poses, bodies, unit: float) -> str | None:
    for b in bodies:
        pose = poses[b.name]
        for field, size in (("width", b.width), ("height", b.height)):
            if abs(getattr(pose, field) / unit - size) > TOLERANCE:
                return (f"{b.name} is reported {getattr(pose, field) / unit:g} units "
                        f"{'wide' if field == 'width' else 'high'}; it is {size:g}")
    return None


def _floating(poses, unit: float) -> str | None:
    """A body said to be at level k > 0 that rests on no level k - 1 body, or at level 0
    off the floor: the levels contradict the poses."""
    slack = TOLERANCE * unit
    for name, pose in poses.items():
        if pose.level == 0 and abs(pose.bottom) > slack:
            return f"{name} is said to stand at level 0 but its bottom is {pose.bottom:g} m"
        if pose.level > 0 and not any(
                other.level == pose.level - 1 and abs(pose.bottom - other.top) <= slack
                and min(pose.right, other.right) - max(pose.left, other.left) > 0
                for other in poses.values()):
            return (f"{name} is said to be at level {pose.level} but rests on no body "
                    f"of level {pose.level - 1}")
    return None


def _fell_levels(fell, names, n_bodies: int) -> str | None:
    """The levels bodies of the task fell from (other names are not the task's, and
    are not read)."""
    for name in sorted(set(names) & set(fell)):
        level = fell[name]
        if isinstance(level, bool) or not isinstance(level, int) or not -1 <= level < n_bodies:
            return f"{name} fell from level {level!r}, no level of the tower"
    return None


def _moved_by_itself(poses, before: Before, motion, unit: float) -> str | None:
    """A body the arm did not move that came into the tower or went up it; or a stored
    body still in the tower."""
    for name, (level, _) in before.at.items():
        now = poses[name].level
        if motion.primitive in ("put", "store") and name == motion.body:
            if motion.primitive == "store" and now >= 0:
                return f"{name} is still in the tower at level {now} after it was stored"
            continue
        if now > level:
            where = "came into the tower" if level < 0 else f"went up from level {level}"
            return f"{name} {where} (to level {now}) though the arm did not move it"
    return None
