"""The worlds a policy runs in, by name: the task's own model, the pymunk physics world
of its world: section, or a robot bridge over the link protocol. The runtime and the
hardware meet here and nowhere else."""

from __future__ import annotations


def make_world(kind: str, model, state, seed: int, link=None):
    """The world ``kind`` names ("model", "pymunk" or "tcp://HOST:PORT") starting in
    ``state``; ``link`` (hardware.tcp_arm.LinkSettings) for a bridge. ArmError when the
    bridge is unreachable or refuses; BadAddress for an address that is not one."""
    from ipu.runtime.execute import ModelWorld
    if kind == "model":
        return ModelWorld(model, state, seed)
    from ipu.hardware import ArmError
    from ipu.runtime.physical import PhysicalWorld
    if kind == "pymunk":
        from .pymunk_world import arm_factory
        make_arm = arm_factory(model.task.world)
    else:
        from ipu.hardware.tcp_arm import LinkSettings

        from .tcp_world import parse_address, tcp_arm_factory
        host, port = parse_address(kind)
        make_arm = tcp_arm_factory(model.task.world, host, port, link or LinkSettings())
    return PhysicalWorld(model, state, seed, make_arm, (ArmError,))


def true_state(model, hidden: str, seed: int):
    """The world's initial state: sampled from the model's initial belief, then the
    hidden values ``hidden`` names (``unknown_1.coin=1,...``). ValueError (message,
    hint) for an item that is not one."""
    state = model.sample_initial(1, seed + 104_729)[0].copy()
    names = {model.layout.names[s]: s for s in model.hidden_slots}
    for item in filter(None, (x.strip() for x in hidden.split(","))):
        name, sep, value = item.partition("=")
        if not sep or name.strip() not in names:
            raise ValueError(f"--hidden {item}: not NAME=VALUE with a hidden property NAME",
                             "hidden properties: " + ", ".join(names))
        slot = names[name.strip()]
        state[slot] = _hidden_value(model, slot, name.strip(), value.strip(), item)
    return state


def _hidden_value(model, slot: int, name: str, text: str, item: str) -> int:
    """The slot value of a --hidden item: an integer in the domain, an enum value's
    name, or true/false."""
    obj, prop = model.layout.slots[slot]
    decl = model.task.objects[obj]
    ty = model.task.types[decl.type_name].prop(prop).ty
    lo, hi = decl.domains[prop]
    words = {}
    if ty.kind == "enum":
        words = {v: i for i, v in enumerate(model.task.enums[ty.name])}
    elif ty.kind == "bool":
        words = {"false": 0, "true": 1}
    if text in words:
        return words[text]
    try:
        v = int(text)
    except ValueError:
        v = None
    if v is None or not lo <= v <= hi:
        takes = ", ".join(words) if words else f"{lo}..{hi}"
        raise ValueError(f"--hidden {item}: {name} takes {takes}",
                         f"e.g. --hidden {name}={next(iter(words), lo)}")
    return v
