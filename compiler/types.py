"""Types of the task language: the values an expression can have."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Ty:
    """A value type. ``kind`` is int, float, bool, enum, obj, list or enumlit.

    ``name`` is the enum or object type name; ``elem`` the element type of a list;
    ``enumlit`` is the type of a bare enum value before the context says which enum
    it belongs to (``yellow`` in ``b.color == yellow``).
    """

    kind: str
    name: str = ""
    elem: "Ty | None" = None

    def __str__(self) -> str:
        if self.kind == "enum":
            return f"enum {self.name}"
        if self.kind == "obj":
            return f"object of type {self.name}"
        if self.kind == "list":
            return f"list of {self.elem}"
        if self.kind == "enumlit":
            return f"enum value '{self.name}'"
        return self.kind

    @property
    def numeric(self) -> bool:
        return self.kind in ("int", "float")

    @property
    def discrete(self) -> bool:
        """Types that fit an int32 state slot or an observation symbol."""
        return self.kind in ("int", "bool", "enum")


INT = Ty("int")
FLOAT = Ty("float")
BOOL = Ty("bool")


def enum(name: str) -> Ty:
    return Ty("enum", name)


def obj(type_name: str) -> Ty:
    return Ty("obj", type_name)


def list_of(elem: Ty) -> Ty:
    return Ty("list", elem=elem)


def join_numeric(a: Ty, b: Ty) -> Ty:
    """Result type of arithmetic on two numbers (bools count as ints)."""
    return FLOAT if FLOAT in (a, b) else INT
