"""Faults a fake robot bridge injects on request, parsed from ``--fault`` words.

Each concerns the K-th motion command the bridge receives (pick, put, store, home;
counted from 1 over the bridge's life), or every one (K = all):

    refuse:N        close the first N connections at once (N may be "all")
    drop:K          carry out command K, then close the link without answering
    delay:K:S       answer command K only S seconds after it was carried out (its
                    resends too)
    malformed:K     answer command K with a line that is not JSON
    contradict:K:DX put the body of command K DX metres right of where it was told
    die:K:S         carry out command K, then die: close everything, forget the record,
                    and listen again after S seconds under a new boot id
"""

from __future__ import annotations

from dataclasses import dataclass, field

MAX_DELAY = 600.0             # s: a delay or downtime longer than this is refused


@dataclass
class Faults:
    refuse: int = 0                                   # -1: every connection
    drop: set = field(default_factory=set)            # command numbers; "all" in it: every
    delay: dict = field(default_factory=dict)         # number -> seconds
    malformed: set = field(default_factory=set)
    contradict: dict = field(default_factory=dict)    # number -> metres
    die: dict = field(default_factory=dict)           # number -> seconds down

    def at(self, kind: str, number: int):
        """The fault's argument for command `number` (True for a flag), or None."""
        table = getattr(self, kind)
        if isinstance(table, set):
            return True if number in table or "all" in table else None
        return table.get(number, table.get("all"))


def parse_fault(text: str, faults: Faults) -> None:
    """Add one ``--fault`` word to `faults`; ValueError (with the accepted forms) if bad."""
    kind, _, rest = text.partition(":")
    args = rest.split(":") if rest else []
    forms = {"refuse": 1, "drop": 1, "malformed": 1, "delay": 2, "contradict": 2, "die": 2}
    if kind not in forms:
        raise ValueError(f"unknown fault {text!r}; faults: refuse:N, drop:K, delay:K:S, "
                         "malformed:K, contradict:K:DX, die:K:S (K a command number or all)")
    defaults = {"contradict": "0.05", "die": "0.3"}
    if len(args) == 1 and kind in defaults:
        args.append(defaults[kind])
    if len(args) != forms[kind]:
        raise ValueError(f"fault {text!r}: {kind} takes {forms[kind]} argument(s)")
    number = _number(args[0], text)
    if kind == "refuse":
        faults.refuse = -1 if number == "all" else number
        return
    table = getattr(faults, kind)
    if isinstance(table, set):
        table.add(number)
        return
    value = _float(args[1], text)
    if kind in ("delay", "die") and not 0 <= value <= MAX_DELAY:
        raise ValueError(f"fault {text!r}: seconds must be in 0..{MAX_DELAY:g}")
    table[number] = value


def _number(text: str, where: str):
    if text == "all":
        return "all"
    if text.isdigit() and 0 < int(text) < 10**9:
        return int(text)
    raise ValueError(f"fault {where!r}: {text!r} is not a command number (1, 2, ...) or all")


def _float(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if value != value or abs(value) == float("inf"):
        raise ValueError(f"fault {where!r}: {text!r} is not a number")
    return value
