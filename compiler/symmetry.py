"""Objects a task cannot tell apart: the symmetry the exact solver searches modulo.

Two objects of one type are interchangeable when swapping them everywhere maps every
transition to a transition: same values of the static properties the dynamics read
(an `id` only constraints use does not count), same initial values, priors, domains,
never named by the task's dynamics, and never distinguished by their order — the
language has a few constructs that do (argmin/argmax ties go to the first object, a
settle rule loops over objects in order and may stop, object ids compared with <, and
an `every` loop whose iterations could see each other's writes). The exact solver then
treats beliefs that differ by such a swap as one, which for box stacking's identical
boxes shrinks the search by one to two orders of magnitude.

The analysis is conservative: anything it cannot show order-free makes the type's
objects distinct (the search is then only slower, never wrong). What goes into a
transition is what is scanned: actions, derived values they call, settle rules,
observations, goal, risk, rewards and start conditions; constraints and properties do
not change what happens and are left out.
"""

from __future__ import annotations

import dataclasses
from itertools import combinations

from . import ir

ORDERED = ("<", "<=", ">", ">=")


def interchangeable_objects(task: ir.TaskIR) -> list[tuple[int, ...]]:
    """Classes of at least two interchangeable objects (global indices, in order)."""
    scan = _Scan(task)
    for root in _dynamics(task):
        scan.visit(root)
    groups: dict[tuple, list[int]] = {}
    for o in task.objects:
        if o.index in scan.named or o.type_name in scan.ordered_types:
            continue
        statics = scan.static_reads.get(o.type_name, set())
        # static values; initial values of dynamic properties are point-mass priors
        values = {p: v for p, v in o.values.items() if p in statics}
        key = (o.type_name, _items(values), _items(o.priors), _items(o.domains))
        groups.setdefault(key, []).append(o.index)
    classes = [tuple(members) for members in groups.values() if len(members) > 1]
    return [c for c in classes if _grounding_is_closed(task, c)]


def _items(d: dict) -> tuple:
    return tuple(sorted(d.items()))


def _dynamics(task: ir.TaskIR):
    yield from task.actions.values()
    yield from task.settle
    yield from task.observe
    yield from (e for e in (task.goal, task.reward_step) if e is not None)
    yield from task.risk
    yield from task.start
    # derived values are scanned where they are called (Call below)


def object_arguments(task: ir.TaskIR, g: ir.GroundAction) -> list[int]:
    """Positions of a ground action's arguments that are objects (the rest are ints
    and enum values, which a swap of objects leaves alone)."""
    return [i for i, (_, src) in enumerate(task.actions[g.schema].params) if src.type_name]


def swapped_arguments(task: ir.TaskIR, g: ir.GroundAction, swap: dict) -> tuple:
    """g's arguments with the objects in ``swap`` (object -> object) replaced."""
    args = list(g.args)
    for i in object_arguments(task, g):
        args[i] = swap.get(args[i], args[i])
    return tuple(args)


def _grounding_is_closed(task: ir.TaskIR, members: tuple[int, ...]) -> bool:
    """Swapping two members maps every ground action to a ground action."""
    ground = {(g.schema, g.args) for g in task.ground_actions}
    for x, y in combinations(members, 2):
        swap = {x: y, y: x}
        for g in task.ground_actions:
            if (g.schema, swapped_arguments(task, g, swap)) not in ground:
                return False
    return True


class _Scan:
    """Walks the IR; collects named objects and types whose order matters."""

    def __init__(self, task: ir.TaskIR):
        self.task = task
        self.named: set[int] = set()
        self.ordered_types: set[str] = set()
        self.static_reads: dict[str, set[str]] = {}      # type -> static props read
        self._derived_seen: set[str] = set()

    def visit(self, node) -> None:
        if isinstance(node, (list, tuple)):
            for item in node:
                self.visit(item)
            return
        if not dataclasses.is_dataclass(node) or isinstance(node, type):
            return
        self._check(node)
        for f in dataclasses.fields(node):
            if f.name not in ("ty", "span"):
                self.visit(getattr(node, f.name))

    def _check(self, node) -> None:
        if isinstance(node, ir.Prop) and not node.state:
            self.static_reads.setdefault(node.type_name, set()).add(node.prop)
        if isinstance(node, ir.Const) and node.ty.kind == "obj":
            self.named.add(int(node.value))
        elif isinstance(node, ir.ListConst) and node.ty.elem is not None \
                and node.ty.elem.kind == "obj":
            self.named.update(int(v) for v in node.values)
        elif isinstance(node, ir.Cmp) and node.op in ORDERED:
            self._ordered(node.left, node.right)
        elif isinstance(node, (ir.Bin, ir.Func, ir.InRange)):
            operands = {ir.Bin: lambda n: (n.left, n.right), ir.Func: lambda n: n.args,
                        ir.InRange: lambda n: (n.operand,)}[type(node)](node)
            self._ordered(*operands)
        elif isinstance(node, ir.Agg) and node.kind in ("argmin", "argmax"):
            self.ordered_types.update(s.type_name for _, s in node.gens if s.type_name)
        elif isinstance(node, ir.SettleRule) and node.loop and node.loop[1].type_name:
            self.ordered_types.add(node.loop[1].type_name)
        elif isinstance(node, ir.Every) and node.source.type_name:
            if not _order_free(self.task, node):
                self.ordered_types.add(node.source.type_name)
        elif isinstance(node, ir.Call) and node.name in self.task.derived \
                and node.name not in self._derived_seen:
            self._derived_seen.add(node.name)
            self.visit(self.task.derived[node.name].body)

    def _ordered(self, *operands) -> None:
        for e in operands:
            if isinstance(e, ir.Expr) and e.ty.kind == "obj":
                self.ordered_types.add(e.ty.name)


def _order_free(task: ir.TaskIR, loop: ir.Every) -> bool:
    """Whether the iterations of an `every` loop over objects can run in any order:
    each writes properties of its own object only, and reads another object's copy of
    a property the loop writes only where its condition rules that object out."""
    u = loop.var.vid
    written: set[str] = set()
    for target in _targets(loop.body):
        if not (isinstance(target.obj, ir.Var) and target.obj.vid == u):
            return False
        written.add(target.prop)
    excluded = _ruled_out(loop.cond, u) if loop.cond is not None else set()
    for e in ([loop.cond] if loop.cond is not None else []) + list(loop.body):
        for read in _reads(task, e, set()):
            if read is _ANY:
                return False
            obj, prop = read
            if prop in written and obj != u and obj not in excluded:
                return False
    return True


_ANY = object()          # a read of every object's property (an aggregate, a derived)


def _targets(stmts):
    for s in stmts:
        if isinstance(s, (ir.Assign, ir.Resample)):
            yield s.target
        elif isinstance(s, ir.Every):
            yield from _targets(s.body)
        elif isinstance(s, ir.If):
            yield from _targets(s.then)
            yield from _targets(s.other)
        elif isinstance(s, ir.OneOf):
            for _, branch in s.branches:
                yield from _targets(branch)


def _reads(task, node, seen):
    """(variable id, property) of every state read through a variable; _ANY for reads
    this analysis cannot attribute to one object."""
    if isinstance(node, (list, tuple)):
        for item in node:
            yield from _reads(task, item, seen)
        return
    if not dataclasses.is_dataclass(node) or isinstance(node, type):
        return
    if isinstance(node, ir.Prop) and node.state:
        if isinstance(node.obj, ir.Var):
            yield (node.obj.vid, node.prop)
        else:
            yield _ANY
    if isinstance(node, ir.Agg) and any(s.type_name for _, s in node.gens):
        yield _ANY
        return
    if isinstance(node, ir.Call):
        yield _ANY                  # a derived value may read any object
        return
    for f in dataclasses.fields(node):
        if f.name not in ("ty", "span"):
            yield from _reads(task, getattr(node, f.name), seen)


def _ruled_out(cond, u: int) -> set[int]:
    """Variables the condition proves differ from variable u: a conjunct u != x, or a
    strict comparison of one property of u and x (u.level > b.level)."""
    out: set[int] = set()
    for c in _conjuncts(cond):
        if not isinstance(c, ir.Cmp) or c.op not in ("!=", "<", ">"):
            continue
        left, right = c.left, c.right
        if isinstance(left, ir.Var) and isinstance(right, ir.Var):
            pair = (left.vid, right.vid)
        elif (isinstance(left, ir.Prop) and isinstance(right, ir.Prop)
              and left.prop == right.prop and isinstance(left.obj, ir.Var)
              and isinstance(right.obj, ir.Var)):
            pair = (left.obj.vid, right.obj.vid)
        else:
            continue
        if u in pair and pair[0] != pair[1]:
            out.add(pair[1] if pair[0] == u else pair[0])
    return out


def _conjuncts(e):
    if isinstance(e, ir.Logic) and e.op == "and":
        yield from _conjuncts(e.left)
        yield from _conjuncts(e.right)
    else:
        yield e
