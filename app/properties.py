"""A task's properties tested against its model, and the model checked: what `ipu test`
prints and ``ipu.check_properties`` returns, the same numbers either way."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields

MAX_WALK = 30                   # actions per walk when the task's horizon is longer or none


@dataclass
class PropertyReport:
    """``ok`` when every property holds and the model passes its checks. ``states``
    visited in ``walks`` walks (every reachable one when ``exhaustive``), in
    ``seconds``; ``properties``: per property its ``name``, ``kind``, ``holds`` (True,
    False, or None: undecided), ``where`` (file:line:col), ``note`` and, when it fails,
    the counterexample's ``trace`` in the task's names; ``model_problems``; the steps
    on which the compiled kernels and the reference interpreter differ
    (``engine_mismatches``, of ``steps_compared``). ``search`` is the search's own
    report, for showing it to people; it is not part of the data."""

    task: str
    ok: bool
    exhaustive: bool
    states: int
    walks: int
    seconds: float
    properties: list[dict]
    model_problems: list[str]
    engine_mismatches: list[str]
    steps_compared: int
    search: object = field(default=None, repr=False, compare=False, metadata={"data": False})

    def as_dict(self) -> dict:
        """The JSON `ipu test --json` prints."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.metadata.get("data", True)}


def test_properties(model, task_path: str, walks: int = 20_000, examples: int = 200,
                    max_steps: int | None = None, seed: int = 0, exhaustive: bool = False,
                    max_states: int = 100_000, say=None, progress=None) -> PropertyReport:
    """Hunt for a state that breaks a property of the task: ``walks`` compiled random
    walks first, then ``examples`` walks per property that hypothesis drives and shrinks
    (``max_steps`` actions each: default the horizon, at most 30); or, ``exhaustive``,
    every reachable state (CheckError beyond ``max_states``). Then the model's
    consistency checks. ``say(text)`` hears what is about to take time,
    ``progress(done, total)`` how many properties are done."""
    from ipu.runtime.exhaustive import exhaust
    from ipu.runtime.model_checks import check_model
    from ipu.runtime.property_search import search
    started = time.perf_counter()
    if not exhaustive and walks and model.task.properties and say:
        say(f"testing: {walks:,} compiled random walks first")
    if exhaustive:
        report = exhaust(model, max_states)
    else:
        steps = max_steps or min(model.horizon or MAX_WALK, MAX_WALK)
        report = search(model, examples, seed, steps, fast=walks, progress=progress)
    report.model_problems = check_model(model, seed=seed)
    return property_report(model, report, task_path, time.perf_counter() - started)


test_properties.__test__ = False        # not a test for pytest to collect


def property_report(model, report, path: str, elapsed: float) -> PropertyReport:
    """The data of a search's report, states and actions in the task's names."""
    def trace(t):
        if t is None:
            return None
        return {"initial": model.describe_state(t.initial),
                "steps": [{"action": model.describe_action(s.action) if s.action >= 0
                           else None, "observation": model.describe_obs(s.obs)
                           if s.obs >= 0 else None, "state": model.describe_state(s.state)}
                          for s in t.steps]}
    return PropertyReport(
        task=path, ok=report.ok, exhaustive=report.exhaustive, states=report.states,
        walks=report.examples, seconds=round(elapsed, 3),
        properties=[{"name": o.name, "kind": o.kind, "holds": o.holds, "where": where(o.span),
                     "note": o.note, "trace": trace(o.trace) if o.holds is False else None}
                    for o in report.outcomes],
        model_problems=report.model_problems, engine_mismatches=report.engine_mismatches,
        steps_compared=report.compared, search=report)


def where(span) -> str:
    """file:line:col of a property, as a compiler would say it."""
    return f"{span.file}:{span.line}:{span.col}" if span is not None else ""
