"""Planning a compiled task: a solver from the registry (or ``auto``), its settings from
the front end's options, and the :class:`Plan` that every front end shows and saves.

    request = PlanRequest("tasks/box_stacking.yaml", solver="auto", options={"seed": 0})
    plan = plan_task(model, task, request)
    plan.save("p.json")
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import asdict, dataclass, field

from ipu.runtime.documents import strict_json
from ipu.runtime.pgi import PGISettings, SettingsError
from ipu.runtime.solvers import Budget, Solution, SolverRefused, solve_auto, solver
from ipu.runtime.solvers.base import require_a_legal_start

from .tasks import param_text


@dataclass
class PlanRequest:
    """What to plan: the task's file (recorded in the policy file), the solver's name
    (or "auto"), the options by settings field (``length``, ``width``, ``particles``,
    ``iterations``, ``seed``, ``periodic``, ``objective``, ``evaluation``,
    ``time_limit``), a trial cap, the preference file, and what earlier trials learnt
    (``knowledge``: (marginals, trials), from ``knowledge_path``)."""

    task_path: str
    solver: str = "auto"
    options: dict = field(default_factory=dict)
    trials: int | None = None
    prefs_path: str | None = None
    knowledge_path: str | None = None
    knowledge: tuple = ({}, 0)

    @property
    def seed(self) -> int:
        return int(self.options.get("seed", 0))


@dataclass
class Plan:
    """A planned policy: which solver made it and why, its solution, the settings
    replanning uses, how long it took, and the policy file's document."""

    solver: str
    reason: str | None
    solution: Solution
    settings: PGISettings
    plan_s: float
    compile_s: float
    document: dict
    kind: str = "graph"                 # the solver's: graph, baseline or online
    model: object = field(default=None, repr=False, compare=False)   # what it plans

    @classmethod
    def load(cls, path, task=None, prefs=None) -> "Plan":
        """A policy file read back with the checks of `ipu simulate` (a damaged file,
        or one planned for another version of its task, raises PolicyFileError), its
        task compiled again; ``task``/``prefs``: the files, if they have moved."""
        from ipu.runtime.pgi import PGISettings
        from ipu.runtime.solvers import REGISTRY

        from .policies import load_policy_model, replan_settings
        doc, graph, model = load_policy_model(path, task, prefs)
        s = doc["solver"]
        solution = Solution(graph, _number(doc["value"]), s["iterations"], s["converged"],
                            list(s["notes"]), doc["constraint_value"])
        settings = replan_settings(doc, PGISettings)
        return cls(s["name"], None, solution, settings, 0.0, model.compile_s, doc,
                   REGISTRY[s["name"]].kind, model)

    @property
    def value(self) -> float:
        return self.solution.value

    @property
    def notes(self) -> list[str]:
        return self.solution.notes

    @property
    def graph(self):
        return self.solution.graph

    def summary(self, policy_path: str | None = None) -> dict:
        """The plan as `ipu plan --json` prints it and the web app shows it: strict
        JSON values (None where a number is undefined)."""
        s, honest = self.solution, self.solution.estimate
        return strict_json({
            "solver": self.solver, "solver_reason": self.reason, "value": s.value,
            "iterations": s.iterations, "converged": s.converged,
            "plan_s": round(self.plan_s, 3), "compile_s": round(self.compile_s, 3),
            "policy": policy_path, "constraint_value": s.constraint_value,
            "notes": s.notes,
            "value_stderr": honest.stderr if honest else None,
            "value_method": honest.method if honest else s.value_method,
            "fitted_value": honest.fitted if honest else None,
            "constraint_rate": honest.constraint_rate if honest else None})

    def save(self, path) -> None:
        """Write the policy file atomically."""
        from ipu.runtime.policy_file import write_policy
        write_policy(path, self.document)


# the solvers that keep a task's constraints: a trial of their policy replans with cPGI
CONSTRAINED_SOLVERS = ("cpgi", "cexact")


def recorded_settings(request: PlanRequest) -> PGISettings:
    """The PGI settings a policy file records (replanning during a trial uses them):
    the constrained planner's for the constrained solvers, for reward otherwise."""
    constrained = request.solver in CONSTRAINED_SOLVERS
    return solver("cpgi" if constrained else "pgi").settings(request.options)


def plan_task(model, task, request: PlanRequest, progress_for=None) -> Plan:
    """Plan ``model`` (compiled from ``task``) as ``request`` says. ``progress_for(solver)``
    is a context manager yielding the solver's progress callback, or None. Raises
    SolverRefused (message, hint) for a request the solver cannot serve."""
    progress_for = progress_for or (lambda s: contextlib.nullcontext())
    record = recorded_settings(request)
    try:
        record.validate()
    except SettingsError as exc:
        raise SolverRefused(str(exc), exc.hint or "see ipu plan --help") from None
    require_a_legal_start(model, record)
    budget = Budget(request.options.get("time_limit"), request.trials)
    start = time.perf_counter()
    reason = None
    if request.solver == "auto":
        chosen, used, solution, reason = solve_auto(model, request.options, budget,
                                                    progress_for)
    else:
        chosen = solver(request.solver)
        used = chosen.settings(request.options)
        with progress_for(chosen) as progress:
            solution = chosen.solve(model, used, budget, progress)
    plan_s = time.perf_counter() - start
    if reason:
        solution.notes.insert(0, f"solver auto chose {chosen.name}: {reason}")
    if request.solver == "auto" and chosen.name in CONSTRAINED_SOLVERS:
        record = recorded_settings(PlanRequest(request.task_path, "cpgi", request.options))
    doc = plan_document(model, task, request, chosen, record, solution, used)
    return Plan(chosen.name, reason, solution, record, plan_s, model.compile_s, doc,
                chosen.kind, model)


def plan_document(model, task, request: PlanRequest, chosen, settings: PGISettings,
                  solution: Solution, used=None) -> dict:
    """The policy file's document of ``chosen``'s solution; an online solver's own
    settings are recorded beside PGI's."""
    from ipu.runtime.node_statistics import node_statistics
    from ipu.runtime.knowledge import knowledge_json
    from ipu.runtime.policy_file import policy_document
    stats = {}
    if chosen.kind == "graph":
        stats = node_statistics(model, solution.graph,
                                model.sample_initial(settings.particles, settings.seed),
                                settings.seed)
    params = {name: param_text(p, task) for name, p in task.params.items()}
    doc = policy_document(model, solution.graph, task_path=request.task_path, params=params,
                          solver=chosen.name,
                          settings=asdict(settings) | {"prefs": request.prefs_path},
                          seed=request.seed, value=solution.value,
                          constraint_value=solution.constraint_value,
                          iterations=solution.iterations, converged=solution.converged,
                          notes=solution.notes, beliefs=stats)
    marginals, trials = request.knowledge
    if marginals:
        doc["knowledge"] = {"file": request.knowledge_path, "trials": trials,
                            "marginals": knowledge_json(model, marginals)}
    if solution.estimate is not None:
        doc["value_estimate"] = solution.estimate.as_dict()
    if chosen.kind == "online":
        doc["solver"]["online"] = asdict(used)
    return doc


def _number(value) -> float:
    return float("nan") if value is None else float(value)
