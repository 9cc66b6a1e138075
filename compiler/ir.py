"""The typed intermediate representation produced by the checker.

Flat and explicit, so that code generation and the reference interpreter need no
name lookups: parameters are folded to constants, enum values are their index in the
enum, objects are global indices, every variable is a numbered ``Var``, and every
property read says whether it is static (a constant table) or part of the state.
Every node keeps the span of the task text it came from.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ipu.dsl.source import Span

from .types import Ty

# ---------------------------------------------------------------- expressions


@dataclass(frozen=True)
class Expr:
    ty: Ty
    span: Span | None


@dataclass(frozen=True)
class Const(Expr):
    value: int | float | bool          # enum values and objects are ints


@dataclass(frozen=True)
class ListConst(Expr):
    values: tuple


@dataclass(frozen=True)
class Var(Expr):
    """A bound variable: action argument, derived parameter or loop variable."""

    vid: int
    name: str


@dataclass(frozen=True)
class Prop(Expr):
    """``obj.prop``. ``state`` is false for static observable properties (tables)."""

    obj: Expr                          # an expression of object type
    type_name: str
    prop: str
    state: bool


@dataclass(frozen=True)
class Time(Expr):
    pass


@dataclass(frozen=True)
class Pre(Expr):
    """``pre(e)``: ``e`` evaluated in the state before the current action."""

    inner: Expr


@dataclass(frozen=True)
class Unary(Expr):
    op: str                            # "-", "not"
    operand: Expr


@dataclass(frozen=True)
class Bin(Expr):
    op: str                            # + - * / // % **
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Logic(Expr):
    op: str                            # and, or, implies
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Cmp(Expr):
    op: str                            # < <= > >= == !=
    left: Expr
    right: Expr


@dataclass(frozen=True)
class InRange(Expr):
    operand: Expr
    lo: Expr
    hi: Expr
    negate: bool = False


@dataclass(frozen=True)
class InSet(Expr):
    operand: Expr
    items: tuple[Expr, ...]
    negate: bool = False


@dataclass(frozen=True)
class Cond(Expr):
    cond: Expr
    then: Expr
    other: Expr


@dataclass(frozen=True)
class Func(Expr):
    """Built-in functions: abs min max sqrt exp log floor ceil round int float."""

    name: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class Index(Expr):
    base: Expr
    index: Expr


@dataclass(frozen=True)
class Source:
    """Where a loop variable ranges: the objects of a type, or ints lo..hi."""

    type_name: str = ""                # objects of this type, in declaration order
    lo: Expr | None = None
    hi: Expr | None = None
    bound: tuple[int, int] | None = None   # static bounds of an int range


@dataclass(frozen=True)
class Agg(Expr):
    """all any count sum min max argmin argmax over one or more generators."""

    kind: str
    gens: tuple[tuple[Var, Source], ...]
    cond: Expr | None
    body: Expr | None                  # None for count
    default: Expr | None


@dataclass(frozen=True)
class Call(Expr):
    """A call of a derived expression with parameters."""

    name: str
    args: tuple[Expr, ...]


# ---------------------------------------------------------------- statements


@dataclass(frozen=True)
class Stmt:
    span: Span | None


@dataclass(frozen=True)
class Assign(Stmt):
    target: Prop
    value: Expr


@dataclass(frozen=True)
class Resample(Stmt):
    target: Prop
    dist: tuple[tuple[int, Expr], ...] | None      # None: uniform over the domain


@dataclass(frozen=True)
class Every(Stmt):
    var: Var
    source: Source
    cond: Expr | None
    body: tuple[Stmt, ...]


@dataclass(frozen=True)
class If(Stmt):
    cond: Expr
    then: tuple[Stmt, ...]
    other: tuple[Stmt, ...]


@dataclass(frozen=True)
class OneOf(Stmt):
    branches: tuple[tuple[Expr, tuple[Stmt, ...]], ...]


# ---------------------------------------------------------------- declarations


@dataclass(frozen=True)
class PropDecl:
    name: str
    ty: Ty
    dynamic: bool
    observability: str                 # observable | hidden | unobservable
    span: Span | None
    doc: str = ""

    @property
    def in_state(self) -> bool:
        """Dynamic and not-observable static properties live in the state vector."""
        return self.dynamic or self.observability != "observable"


@dataclass(frozen=True)
class TypeDecl:
    name: str
    props: tuple[PropDecl, ...]
    span: Span | None
    doc: str = ""

    def prop(self, name: str) -> PropDecl | None:
        return next((p for p in self.props if p.name == name), None)


@dataclass(frozen=True)
class ObjectDecl:
    """One object with every property resolved for it.

    ``values`` holds static values and initial values of observable dynamic
    properties; ``priors`` the distribution of every hidden or unobservable one
    (static or dynamic) as (value, probability) pairs; ``domains`` the inclusive
    integer range of every discrete property of this object.
    """

    index: int                         # global index
    index_in_type: int
    name: str
    type_name: str
    values: dict[str, int | float | bool]
    priors: dict[str, tuple[tuple[int, float], ...]]
    domains: dict[str, tuple[int, int]]
    span: Span | None


@dataclass(frozen=True)
class Param:
    name: str
    ty: Ty
    value: int | float | bool
    doc: str
    span: Span | None


@dataclass(frozen=True)
class Derived:
    name: str
    params: tuple[Var, ...]
    body: Expr
    span: Span | None


@dataclass(frozen=True)
class Channel:
    """One observation channel: a named value, optionally noisy.

    ``values`` is the finite alphabet of the channel (ints: enum index or bool 0/1 or
    the int itself). ``accuracy``: the right value with this probability, else one of
    the others uniformly. ``distribution``: explicit probability per value.
    ``missing``: probability of no answer at all (an extra symbol, the last).
    """

    name: str
    ty: Ty
    expr: Expr | None
    values: tuple[int, ...]
    span: Span | None
    accuracy: Expr | None = None
    distribution: tuple[tuple[int, Expr], ...] | None = None
    availability: Expr | None = None


@dataclass(frozen=True)
class Oracle:
    target: Expr                       # a Prop (asks its value) or a condition (yes/no)
    reliability: Expr | None
    availability: Expr | None


@dataclass(frozen=True)
class ActionSchema:
    name: str
    params: tuple[tuple[Var, Source], ...]
    when: Expr | None
    effects: tuple[Stmt, ...]
    observe: tuple[Channel, ...] | None    # None: the default channels
    cost: Expr | None
    reward: Expr | None
    oracle: Oracle | None
    span: Span | None
    doc: str = ""


@dataclass(frozen=True)
class GroundAction:
    schema: str
    args: tuple[int, ...]              # object indices, ints, enum indices
    name: str                          # for people: move(blue_1, 3)


@dataclass(frozen=True)
class SettleRule:
    name: str
    after: frozenset[str] | None
    loop: tuple[Var, Source] | None
    when: Expr
    effects: tuple[Stmt, ...]
    stop: bool
    span: Span | None


@dataclass(frozen=True)
class Constraint:
    name: str
    expr: Expr
    scope: str                         # always | end | window
    window: tuple[int, int] | None
    span: Span | None


@dataclass(frozen=True)
class PropertyCheck:
    """A property of the model for `ipu test`: ``expr`` must hold in every reachable
    state (invariant), in none (never), in some (reachable), or after every step of
    ``action`` with its parameters bound (after)."""

    name: str
    kind: str                  # invariant | never | reachable | after | deterministic | stochastic
    expr: Expr | None          # None for deterministic and stochastic
    doc: str
    span: Span | None
    action: str | None = None  # after, deterministic, stochastic: the action schema
    observed: tuple = ()       # after: per channel of the action, the Var it binds (or None)


@dataclass(frozen=True)
class BodyBinding:
    """The objects of one type as rigid bodies of the physical world (task units, kg).

    ``var`` is bound to the object; ``facts`` are the variables a read-back expression
    sees besides it: tower_level, left_edge, fell_from.
    """

    var: Var
    type_name: str
    cond: Expr | None
    width: Expr
    height: Expr
    shell_mass: Expr
    point_mass: Expr
    point_x: Expr | None
    point_y: Expr | None
    fixed: Expr
    level: Expr
    x: Expr
    read: tuple[tuple[str, Expr], ...]
    facts: tuple[Var, Var, Var]
    span: Span | None


@dataclass(frozen=True)
class ArmMotion:
    """What the arm does for one action schema: put a body at x, store it, or nothing."""

    action: str
    primitive: str                     # "put" | "store" | "none"
    body: Expr | None
    x: Expr | None
    span: Span | None


@dataclass(frozen=True)
class WorldBinding:
    unit: float                        # metres per task length unit
    friction: float | None
    elasticity: float | None
    bodies: tuple[BodyBinding, ...]
    motions: dict[str, ArmMotion]
    span: Span | None


@dataclass
class TaskIR:
    """Everything the compiler needs, checked and resolved."""

    name: str
    file: str
    doc: str
    params: dict[str, Param]
    enums: dict[str, tuple[str, ...]]
    types: dict[str, TypeDecl]
    objects: list[ObjectDecl]
    derived: dict[str, Derived]
    actions: dict[str, ActionSchema]
    ground_actions: list[GroundAction]
    settle_rounds: int
    settle: list[SettleRule]
    observe: tuple[Channel, ...]
    goal: Expr | None
    risk: tuple[Expr, ...]
    reward_goal: float
    reward_risk: float
    reward_step: Expr | None
    discount: float
    horizon: int | None
    questions: int
    constraints: list[Constraint]
    world: WorldBinding | None = None
    properties: list[PropertyCheck] = field(default_factory=list)
    start: tuple[Expr, ...] = ()                 # the initial belief is conditioned on these
    imported: tuple = ()                         # (path, text) of the files imported
    warnings: list = field(default_factory=list)
    stats: dict = field(default_factory=dict)

    def objects_of(self, type_name: str) -> list[ObjectDecl]:
        return [o for o in self.objects if o.type_name == type_name]
