"""`ipu plan`, `ipu simulate`, `ipu graph`: plan a policy, evaluate it, draw it."""

from __future__ import annotations

import sys
from pathlib import Path

from ipu.app.planning import CONSTRAINED_SOLVERS, PlanRequest, plan_task
from ipu.app.policies import load_policy_model as _load_policy_model
from ipu.runtime.solvers import AUTO_ORDER, REGISTRY, SolverRefused

from .commands import (add_task_options, compile_checked, count, load_checked, seconds,
                       seed, unwritable)
from .messages import EXIT_OK, bad_input, print_json, print_warnings
from .progress import hsvi_progress, planning_progress

# Baselines and what they do: no plan, a rule applied at every step.
BASELINES = {name: s.summary for name, s in REGISTRY.items() if s.kind == "baseline"}


# ---------------------------------------------------------------- plan


def add_plan(sub) -> None:
    p = sub.add_parser("plan", help="plan a policy graph and write a policy file",
                       description="Plan a policy. By default (--solver auto) the best "
                       "solver that takes the task: with constraints, the exact constrained "
                       "optimum (cexact) when the task is small and deterministic, else "
                       "cpgi; the exact optimum when it is deterministic and the search fits; hsvi when it "
                       "is stochastic and its flat model fits; else the online search, which "
                       "plans at every step (pgi for deterministic tasks past the exact "
                       "search). The choice and its reason are printed. Name a solver to "
                       "plan with it: pgi is the thesis' planner.",
                       epilog="example: ipu plan tasks/box_stacking.yaml -p boxes=6 -o p.json")
    add_task_options(p)
    p.add_argument("--solver", choices=("auto",) + tuple(REGISTRY), default="auto",
                   help="auto (the default) asks " + ", ".join(AUTO_ORDER) + " in that "
                   "order and plans with the first that takes the task within its limits, "
                   "the reason printed; or name one: " + "; ".join(
                       f"{name}: {s.summary}" for name, s in REGISTRY.items()))
    p.add_argument("--length", type=count(1, 1_000), default=15, metavar="N",
                   help="policy length N: layers of the graph (default 15)")
    p.add_argument("--width", type=count(1, 1_000), default=15, metavar="M",
                   help="policy width M: nodes per layer (default 15)")
    p.add_argument("--particles", type=count(1, 1_000_000), default=1000, metavar="B",
                   help="belief particles B; a deterministic task whose prior has at most "
                   "B states plans on all of them exactly (default 1000)")
    p.add_argument("--iterations", type=count(1, 100_000), default=30, metavar="I",
                   help="most improvement iterations; planning stops earlier when the "
                   "value stops rising (default 30)")
    p.add_argument("--time-limit", type=seconds(0, 31_536_000), default=None,
                   metavar="S",
                   help="pgi/cpgi: start no iteration after S seconds and keep the best "
                   "graph so far; hsvi: start no trial after S seconds (default 120) "
                   "(the plan then depends on the machine's speed)")
    p.add_argument("--trials", type=count(1, 100_000_000), default=None, metavar="N",
                   help="hsvi: at most N trials, and no time limit unless --time-limit "
                   "is given (the same N gives the same policy on any machine)")
    p.add_argument("--seed", type=seed, default=0, metavar="S",
                   help="random seed: the same task, settings and seed give the same "
                   "policy (default 0)")
    add_online_budget(p, "1", default=1.0)
    p.add_argument("--objective", choices=("constraint", "thesis"), default="constraint",
                   help="cpgi: constraint first with reward to break ties, one objective "
                   "per iteration (default), or the thesis' alternating rule")
    p.add_argument("--periodic", choices=("auto", "yes", "no"), default="auto",
                   help="a periodic (infinite-horizon) graph; auto: when the task has "
                   "neither goal nor horizon")
    p.add_argument("--evaluation", choices=("auto", "rollout", "exact"), default="auto",
                   help="node values by particle rollouts, or exactly over the task's "
                   "flat model (small stochastic tasks); auto: exact for a stochastic "
                   "task with at most 2,000 states planned for reward")
    p.add_argument("--threads", type=count(1, 1_024), default=None, metavar="T",
                   help="threads for the rollouts of stochastic tasks (default: all "
                   "cores); results do not depend on it")
    p.add_argument("--knowledge", metavar="FILE",
                   help="start from what earlier trials learnt (written by ipu run "
                   "--knowledge FILE); a missing file is no knowledge yet")
    p.add_argument("-o", "--output", metavar="POLICY", default="policy.json")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run_plan)


def plan_request(args) -> PlanRequest:
    """The plan the command line asks for."""
    periodic = {"auto": None, "yes": True, "no": False}[args.periodic]
    options = {"length": args.length, "width": args.width, "particles": args.particles,
               "iterations": args.iterations, "seed": args.seed, "periodic": periodic,
               "objective": args.objective, "evaluation": args.evaluation,
               "time_limit": args.time_limit, "time_per_step": args.time_per_step,
               "trials_per_step": args.trials_per_step}
    return PlanRequest(args.task, args.solver, options, args.trials, args.prefs,
                       args.knowledge)


def run_plan(args) -> int:
    from ipu.runtime.evaluation import interval_text
    from ipu.runtime.knowledge import apply_knowledge, read_knowledge
    if problem := unwritable("-o", args.output):
        return bad_input(*problem)
    spec, task = load_checked(args)
    print_warnings(task.warnings)
    model = compile_checked(args, task)
    request = plan_request(args)
    request.knowledge = read_knowledge(args.knowledge, model) if args.knowledge else ({}, 0)
    model = apply_knowledge(model, request.knowledge[0])
    if args.threads:
        import numba
        numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    try:
        plan = plan_task(model, task, request, progress_for(args))
    except SolverRefused as exc:
        return bad_input(exc.message, exc.hint)
    plan.save(args.output)
    if args.json:
        print_json(plan.summary(args.output))
        return EXIT_OK
    if plan.kind == "online":
        shown = "no estimate" if plan.value != plan.value else f"{plan.value:.4f}"
        print(f"{args.output}: online policy (a search at every step); the first step's "
              f"value estimate {shown}, searched in {plan.plan_s:.2f} s (compile "
              f"{plan.compile_s:.2f} s)")
        for note in plan.notes:
            print(f"  note: {note}")
        return EXIT_OK
    if plan.kind == "baseline":
        print(f"{args.output}: the {plan.solver} baseline ({BASELINES[plan.solver]}); it "
              "has no graph and no planned value: ipu simulate runs it")
        return EXIT_OK
    honest, s = plan.solution.estimate, plan.solution
    shown = interval_text(honest) if honest else f"{s.value:.4f}"
    print(f"{args.output}: {plan.solver} policy, value {shown} after {s.iterations} "
          f"{s.steps_name} ({s.stop_words[not s.converged]}), planned in "
          f"{plan.plan_s:.2f} s (compile {plan.compile_s:.2f} s)")
    if honest and plan.solver in CONSTRAINED_SOLVERS:
        where = (f"of the {honest.episodes:,} fresh episodes" if honest.episodes
                 else "of trials (exactly)")
        print(f"  constraints kept in {100 * honest.constraint_rate:.1f}% {where}")
    if honest and honest.method != "exact":
        print(f"  diagnostic: the search measured {honest.fitted:.4f} on the particles "
              "and random numbers it fitted")
    for note in s.notes:
        print(f"  note: {note}")
    return EXIT_OK


def progress_for(args):
    """``progress_for(solver)`` for the application layer: the progress display of the
    solver's kind on stderr (nothing with --quiet or --json)."""
    import contextlib

    def show(solver):
        if solver.progress_kind == "trials":
            return hsvi_progress(args)
        if solver.progress_kind == "iterations":
            return planning_progress(args, args.iterations, solver.name)
        return contextlib.nullcontext()
    return show


# ---------------------------------------------------------------- policy → model


def load_policy_model(path, task_override=None, prefs_override=None):
    """(document, graph, model) of a policy file, the cache's note shown."""
    doc, graph, model = _load_policy_model(path, task_override, prefs_override)
    if model.cache_note:
        print(f"ipu: note: {model.cache_note}", file=sys.stderr)
    return doc, graph, model


# ---------------------------------------------------------------- simulate


def add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="run a policy many times in the model",
                       description="Run the policy from sampled hidden values; report success "
                       "rate, actions, discounted reward with a 95% interval, constraint "
                       "satisfaction and questions asked.",
                       epilog="example: ipu simulate p.json --episodes 1000 --json")
    p.add_argument("policy", metavar="POLICY")
    p.add_argument("--episodes", type=count(1, 10_000_000), default=1000, metavar="E")
    p.add_argument("--seed", type=seed, default=0, metavar="S")
    p.add_argument("--task", metavar="TASK", help="the task file, if it has moved")
    p.add_argument("--prefs", metavar="FILE", help="the preference file, if it has moved")
    add_online_budget(p, "the policy file's")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_simulate)


def add_online_budget(p, default_text: str, default: float | None = None) -> None:
    """--time-per-step and --trials-per-step of an online policy."""
    p.add_argument("--time-per-step", type=seconds(0, 3600), default=default, metavar="S",
                   help=f"online: seconds of search at every step (default: {default_text})")
    p.add_argument("--trials-per-step", type=count(1, 100_000_000), default=None,
                   metavar="N", help="online: exactly N simulations at every step instead, "
                   "the same actions on any machine")


def run_simulate(args) -> int:
    from ipu.app.simulation import simulate_policy
    from ipu.runtime.pgi import SettingsError
    doc, graph, model = load_policy_model(args.policy, args.task, args.prefs)
    try:
        stats = simulate_policy(model, doc, graph, args.episodes, args.seed,
                                args.time_per_step, args.trials_per_step)
    except SettingsError as exc:
        return bad_input(f"{args.policy}: {exc}", exc.hint)
    out = stats.as_dict()
    if args.json:
        print_json(out)
        return EXIT_OK
    for key, value in out.items():
        print(f"  {key:<24} {value:.4f}" if isinstance(value, float) else f"  {key:<24} {value}")
    return EXIT_OK


# ---------------------------------------------------------------- graph


def add_graph(sub) -> None:
    p = sub.add_parser("graph", help="draw a policy graph (DOT, or SVG/PNG with Graphviz)",
                       description="Draw the policy graph: nodes show the action and what "
                       "the particles there believe about hidden properties; edges show "
                       "the observation and its probability.",
                       epilog="example: ipu graph p.json -o p.dot")
    p.add_argument("policy", metavar="POLICY")
    p.add_argument("-o", "--output", metavar="FILE", default="policy.dot",
                   help="FILE.dot, FILE.svg or FILE.png (the last two need Graphviz)")
    p.set_defaults(run=run_graph)


def run_graph(args) -> int:
    from ipu.runtime.policy_file import atomic_write_bytes, read_policy
    from ipu.runtime.graph_drawing import NoGraphviz, render_image, to_dot
    if problem := unwritable("-o", args.output):
        return bad_input(*problem)
    doc = read_policy(args.policy)
    solver = doc["solver"]["name"]
    if solver == "online":
        return bad_input(f"{args.policy}: an online policy has no graph to draw: it "
                         "searches at every step", "ipu simulate or ipu run it; plan with "
                         "--solver pgi or hsvi for a graph")
    if solver in BASELINES:
        return bad_input(f"{args.policy}: the {solver} baseline has no graph to draw "
                         f"({BASELINES[solver]})", "plan with --solver pgi for a graph; "
                         "ipu simulate runs baselines")
    dot = to_dot(doc)
    suffix = Path(args.output).suffix.lower()
    if suffix not in (".dot", ".svg", ".png"):
        return bad_input(f"cannot write '{args.output}'", "use a .dot, .svg or .png file name")
    try:
        data = dot.encode() if suffix == ".dot" else render_image(dot, suffix[1:])
    except NoGraphviz as exc:
        beside = Path(args.output).with_suffix(".dot")
        atomic_write_bytes(beside, dot.encode())
        return bad_input(f"cannot write {args.output}: {exc}; the graph was written as "
                         f"{beside} instead", "install graphviz (apt-get install graphviz) "
                         f"or render it yourself: dot -T{suffix[1:]} {beside}")
    atomic_write_bytes(Path(args.output), data)
    print(f"{args.output}: {dot.count(' [label=') - dot.count(' -> ')} nodes drawn")
    return EXIT_OK
