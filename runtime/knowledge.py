"""Knowledge kept across trials (thesis §3.4.1).

After a trial, what the robot has learned about the objects' hidden *static* properties
(the coins in the boxes) is still true in the next trial with the same objects; dynamic
properties start again from the task's initial state. A knowledge file holds the final
belief's marginal of every hidden static property; the next plan starts from them
(``Model.with_knowledge``). Marginals, not the joint: the thesis keeps one distribution
per object, and a file people can read and edit needs no more.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from ipu.dsl.errors import shown

from .documents import (InputFileError, atomic_write_bytes, is_version, read_json,
                        validated)

FORMAT = "ipu-knowledge"
VERSION = 1
START_AFRESH = "delete it to start without knowledge"


class KnowledgeError(InputFileError):
    """A knowledge file that cannot be used (damaged, another task's, unknown names)."""


Probability = Annotated[float, Field(ge=0, le=1)]


Count = Annotated[int, Field(ge=0, le=2**63 - 1)]
Text = Annotated[str, Field(max_length=20_000)]


class LastTrial(BaseModel):
    """How the trial that wrote the file went (for people; planning never reads it)."""

    model_config = ConfigDict(strict=True, extra="forbid")
    world: Text
    outcome: Literal["goal", "failed", "stopped"]
    actions: Count
    questions: Count
    unanswered: Count = 0
    surprises: Count = 0
    stopped: Text | None = None


class KnowledgeFile(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid")
    format: Literal[FORMAT]
    version: Literal[VERSION]
    task: str
    trials: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    marginals: dict[str, dict[str, Probability]]
    last_trial: LastTrial | None = None


def static_hidden_slots(model) -> list[int]:
    """State slots of hidden (or unobservable) properties that never change."""
    types, objects = model.task.types, model.task.objects
    out = []
    for slot in model.hidden_slots:
        obj, prop = model.layout.slots[slot]
        if not types[objects[obj].type_name].prop(prop).dynamic:
            out.append(slot)
    return out


def knowledge_document(model, marginals: dict, trials: int,
                       last_trial: dict | None = None) -> dict:
    """``marginals``: slot name ("box_1.coin") -> {value: probability}; ``last_trial``:
    the fields of LastTrial."""
    doc = {"format": FORMAT, "version": VERSION, "task": model.task.name,
           "trials": trials,
           "marginals": {name: {str(v): p for v, p in dist.items()}
                         for name, dist in sorted(marginals.items())}}
    if last_trial is not None:
        doc["last_trial"] = LastTrial(**last_trial).model_dump()
    return doc


# What a trial in a physical world learnt is held with this much doubt: physics can
# mislead the model without a surprise (a fall the shell caused, explained by the
# other coin), and knowledge held as certain would make later trials impossible.
PHYSICAL_DOUBT = 0.05


def with_doubt(model, marginals: dict, share: float) -> dict:
    """Each marginal mixed with the uniform distribution over its property's domain."""
    slot_of = {name: i for i, name in enumerate(model.layout.names)}
    out = {}
    for name, dist in marginals.items():
        obj, prop = model.layout.slots[slot_of[name]]
        lo, hi = model.task.objects[obj].domains[prop]
        even = share / (hi - lo + 1)
        out[name] = {v: (1 - share) * dist.get(v, 0.0) + even for v in range(lo, hi + 1)}
    return out


def write_knowledge(path, model, marginals: dict, trials: int,
                    last_trial: dict | None = None) -> None:
    text = json.dumps(knowledge_document(model, marginals, trials, last_trial), indent=1,
                      sort_keys=True)
    atomic_write_bytes(Path(path), (text + "\n").encode("utf-8"))


def read_knowledge(path, model) -> tuple[dict, int]:
    """(marginals for ``Model.with_knowledge``, trials so far); a missing file is no
    knowledge yet. Refuses a damaged file, another task's, or names and values the task
    does not have, and leaves the file as it is."""
    path = Path(path)
    if not path.exists():
        return {}, 0
    doc = read_json(path, KnowledgeError, "knowledge file", START_AFRESH)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or \
            not is_version(doc.get("version"), VERSION):
        raise KnowledgeError(f"{path}: not an ipu knowledge file (version {VERSION})",
                             START_AFRESH)
    checked = validated(KnowledgeFile, doc, path, KnowledgeError, START_AFRESH)
    if checked.task != model.task.name:
        raise KnowledgeError(f"{path}: knowledge about task '{shown(checked.task)}', not "
                             f"'{model.task.name}'", "use another --knowledge file")
    return knowledge_from_json(model, checked.marginals, f"{path}: "), checked.trials


def knowledge_from_json(model, data: dict, where: str = "") -> dict:
    """{"box_1.coin": {"0": p, ...}} -> {("box_1", "coin"): {0: p, ...}}, each value in
    its property's domain and each distribution summing to 1."""
    names = {model.layout.names[s]: s for s in static_hidden_slots(model)}
    if not isinstance(data, dict):
        raise KnowledgeError(f"{where}marginals: not a mapping of property to distribution",
                             START_AFRESH)
    marginals = {}
    for name, dist in data.items():
        if name not in names:
            raise KnowledgeError(f"{where}'{name}' is not a hidden static property of "
                                 f"this task", "known: " + ", ".join(sorted(names)))
        obj, prop = model.layout.slots[names[name]]
        lo, hi = model.task.objects[obj].domains[prop]
        marginals[(model.task.objects[obj].name, prop)] = _distribution(
            dist, lo, hi, f"{where}marginals.{name}")
    return marginals


def _distribution(dist, lo: int, hi: int, where: str) -> dict[int, float]:
    if not isinstance(dist, dict) or not dist:
        raise KnowledgeError(f"{where}: not a distribution (value: probability)", START_AFRESH)
    out = {}
    for key, p in dist.items():
        if not (isinstance(key, str) and key.lstrip("-").isdigit()) \
                or not lo <= int(key) <= hi:
            raise KnowledgeError(f"{where}: '{key}' is not a value of this property "
                                 f"({lo}..{hi})", START_AFRESH)
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0 <= p <= 1:
            raise KnowledgeError(f"{where}['{key}']: {p!r} is not a probability", START_AFRESH)
        out[int(key)] = float(p)
    total = math.fsum(out.values())
    if abs(total - 1) > 1e-6:
        raise KnowledgeError(f"{where}: the probabilities sum to {total:.6g}, not 1",
                             START_AFRESH)
    return out


def knowledge_json(model, marginals: dict) -> dict:
    """The inverse of ``knowledge_from_json``."""
    return {f"{name}.{prop}": {str(v): p for v, p in sorted(dist.items())}
            for (name, prop), dist in sorted(marginals.items())}


def apply_knowledge(model, marginals: dict):
    """The model whose initial belief takes the kept marginals."""
    if not marginals:
        return model
    if model.task.start:
        # Kept knowledge is one distribution per property; conditioned again on the
        # start conditions it would not be the belief the trials ended with.
        raise KnowledgeError(f"task {model.task.name} has start conditions (a joint "
                             "prior), which knowledge kept per property cannot carry over",
                             "plan without --knowledge; give what is known as the "
                             "objects' values or priors instead")
    try:
        return model.with_knowledge(marginals)
    except ValueError as exc:
        raise KnowledgeError(f"the knowledge does not fit this task: {exc}",
                             "delete the knowledge file or plan without --knowledge") from None
