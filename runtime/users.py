"""The people who answer the robot's questions: the world's truth, a noisy stand-in, and a
person at a terminal, who may not know or may not answer in time.

A user's ``answer(model, action, world_obs)`` is an observation symbol of the question,
or ``None``: no answer ("don't know", or nobody answered). The executor counts a
question without an answer as asked and learns nothing from it.
"""

from __future__ import annotations

import numpy as np

from ipu.compiler.evaluate import EvalError
from ipu.compiler.world_state import WorldMap

DONT_KNOW = ("?", "dk", "don't know", "dont know", "idk")
PICTURE_WIDTH = 40           # characters inside a drawn body


class TruthfulUser:
    """Answers as the world does (the task's own reliability and availability)."""

    def answer(self, model, action: int, world_obs: int) -> int:
        return world_obs


class NoisyUser:
    """Right with probability p; otherwise one of the other answers the object asked
    about can have (never "no answer", never a value outside its domain)."""

    def __init__(self, p: float, seed: int):
        self.p, self.rng = p, np.random.default_rng([seed, 17])

    def answer(self, model, action: int, world_obs: int) -> int:
        if self.rng.random() < self.p:
            return world_obs
        others = [o for o, _ in answer_choices(model, action) if o != world_obs]
        return int(self.rng.choice(others)) if others else world_obs


class AnswerTimeout(Exception):
    """Nobody answered within the time given (raised by a TerminalUser's ``ask``)."""


class TerminalUser:
    """A person at a terminal: the question, a picture of the body asked about with each
    possible answer at its place (when the task's world: section draws one), a numbered
    list, and "?" for don't know. ``ask(prompt)`` returns the typed line or raises
    AnswerTimeout; ``state`` (a callable) gives the true state for the picture's sizes."""

    def __init__(self, ask=input, say=print, state=None):
        self.ask, self.say, self.state = ask, say, state

    def answer(self, model, action: int, world_obs: int) -> int | None:
        choices = answer_choices(model, action)
        self.say(f"The robot asks: {question_text(model, action)}")
        if self.state is not None:
            for line in picture(model, action, self.state(), choices):
                self.say(line)
        for i, (symbol, _) in enumerate(choices, 1):
            self.say(f"  {i}. {model.describe_obs(symbol)}")
        self.say("  ?. don't know")
        while True:
            try:
                text = self.ask(f"answer 1-{len(choices)}, or ? if you don't know: ")
            except AnswerTimeout:
                self.say("no answer in time: the robot goes on without one")
                return None
            text = text.strip().lower()
            if text in DONT_KNOW:
                return None
            if text.isdigit() and 1 <= int(text) <= len(choices):
                return choices[int(text) - 1][0]
            self.say(f"please type a number from 1 to {len(choices)}, or ?")


def question_text(model, action: int) -> str:
    """'what is the coin of unknown_1?' for an oracle on an argument's property; for a
    yes/no question its doc (or its name) and the action; else the action's name."""
    target = _target(model, action)
    if target is None:
        schema = model.task.actions[model.task.ground_actions[int(action)].schema]
        name = model.describe_action(action)
        if schema.oracle is not None and not hasattr(schema.oracle.target, "prop"):
            doc = " ".join(schema.doc.split()).rstrip("?")
            return f"{doc}? ({name}; yes or no)" if doc else f"{name}: yes or no?"
        return name
    obj, prop = target
    return f"what is the {prop} of {model.task.objects[obj].name}?"


def signature(model, action: int):
    """The observation signature (channels, block of symbols) of a ground action."""
    return model.alphabet.signature_of(model.task.ground_actions[int(action)].schema)


def answers_of(model, action: int) -> list[int]:
    """The observation symbols an action can produce (its signature's block)."""
    sig = signature(model, action)
    return list(range(sig.offset, sig.offset + sig.size))


def no_answer_symbol(model, action: int) -> int | None:
    """The question's "no answer" symbol when its task declares availability."""
    sig = signature(model, action)
    if len(sig.channels) == 1 and sig.channels[0].availability is not None:
        return sig.offset + sig.size - 1
    return None


def answer_choices(model, action: int) -> list[tuple[int, int]]:
    """(symbol, value) of each answer the object asked about can have: its own domain,
    which may be narrower than the question's alphabet (a box of 3 cells among boxes of
    5), and never the "no answer" symbol."""
    sig = signature(model, action)
    values = sig.channels[0].values if len(sig.channels) == 1 else ()
    target = _target(model, action)
    if target is not None:
        lo, hi = model.task.objects[target[0]].domains[target[1]]
        return [(sig.offset + i, v) for i, v in enumerate(values) if lo <= v <= hi]
    silent = no_answer_symbol(model, action)
    return [(s, s - sig.offset) for s in answers_of(model, action) if s != silent]


def answer_places(model, action: int, state, choices) -> dict[int, float]:
    """Where each answer lies along the body asked about, as a share of its width
    (answer number, from 1, to 0..1): where the world binding puts the point mass (a
    coin in its cell) when the property takes that answer. Empty when no body shows it."""
    target = _target(model, action)
    if target is None or model.task.world is None:
        return {}
    obj, prop = target
    slot = model.layout.slot(obj, prop)
    world, places = WorldMap(model.task), {}
    try:
        for number, (_, value) in enumerate(choices, 1):
            trial = np.array(state, np.int32)
            trial[slot] = value
            body = next((b for b in world.bodies(trial) if b.obj == obj), None)
            if body is None:
                return {}
            places[number] = body.point_x / body.width
    except (EvalError, ValueError, ZeroDivisionError):
        return {}
    return places


def picture(model, action: int, state, choices) -> list[str]:
    """The body asked about as a box of text, each answer's number at its place
    (answer_places); no lines without such a body."""
    places = answer_places(model, action, state, choices)
    if not places:
        return []
    obj, prop = _target(model, action)
    row = [" "] * PICTURE_WIDTH
    for number, share in places.items():
        label = str(number)
        at = min(max(round(share * PICTURE_WIDTH) - len(label) // 2, 0),
                 PICTURE_WIDTH - len(label))
        row[at:at + len(label)] = label
    edge = "  +" + "-" * PICTURE_WIDTH + "+"
    return [f"  {model.task.objects[obj].name}, its {prop} at one of the numbered places:",
            edge, "  |" + "".join(row) + "|", edge]


def _target(model, action: int) -> tuple[int, str] | None:
    """(object index, property) an oracle asks about, when it is a parameter's."""
    ground = model.task.ground_actions[int(action)]
    schema = model.task.actions[ground.schema]
    target = schema.oracle.target if schema.oracle else None
    names = [v.name for v, _ in schema.params]
    var = getattr(getattr(target, "obj", None), "name", None)
    if var not in names:
        return None
    return ground.args[names.index(var)], target.prop
